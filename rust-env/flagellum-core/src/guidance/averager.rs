//! Moving averages over one beat period (MODEL.md section 6: the head
//! oscillates with the beat, so the heading and speed loops see averages).

use super::wrap_angle;
use crate::error::{Error, Result};

/// Moving average of the head angle and position over one beat, and the
/// beat-averaged forward speed, on an allocation-free ring buffer.
///
/// Samples come every `h` s; the window holds the last `m = round(T / h)`
/// samples (one beat) plus the one a beat earlier. The head angle is unwrapped
/// as it arrives (consecutive samples differ by less than pi), so the mean is
/// right across +-pi. With `m` equally spaced samples over one period the mean
/// of a periodic signal is exact for its harmonics below m/2.
///
/// Forward speed: the displacement of the head over the last beat,
/// q(t) - q(t - m h), projected on the mean head direction, over m h [the
/// beat-averaged x_n' of 4.47]. Before a full beat has been seen the averages
/// use the samples available and [`BeatAverager::is_full`] is false.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct BeatAverager {
    h: f64,
    m: usize,
    /// (unwrapped theta, x, y), capacity m + 1.
    buf: Vec<[f64; 3]>,
    /// Index of the next write.
    next: usize,
    len: usize,
    last_unwrapped: f64,
}

impl BeatAverager {
    /// A window of one beat `period` (s) sampled every `h` s (h <= period / 2).
    pub fn new(period: f64, h: f64) -> Result<BeatAverager> {
        if !(period.is_finite() && period > 0.0 && h.is_finite() && h > 0.0 && 2.0 * h <= period) {
            return Err(Error::config(
                "control_dt",
                format!("must be in (0, period / 2 = {}], got {h}", period / 2.0),
            ));
        }
        let m = (period / h).round() as usize;
        Ok(BeatAverager {
            h,
            m,
            buf: vec![[0.0; 3]; m + 1],
            next: 0,
            len: 0,
            last_unwrapped: 0.0,
        })
    }

    /// Samples per beat window m.
    pub fn window(&self) -> usize {
        self.m
    }

    /// True once a whole beat (m + 1 samples) has been seen.
    pub fn is_full(&self) -> bool {
        self.len == self.m + 1
    }

    /// Forgets every sample.
    pub fn reset(&mut self) {
        self.next = 0;
        self.len = 0;
    }

    /// Adds a sample: head angle theta (rad, any branch) and head position (m).
    pub fn push(&mut self, theta: f64, x: f64, y: f64) {
        let unwrapped = if self.len == 0 {
            theta
        } else {
            self.last_unwrapped + wrap_angle(theta - self.last_unwrapped)
        };
        self.last_unwrapped = unwrapped;
        self.buf[self.next] = [unwrapped, x, y];
        self.next = (self.next + 1) % self.buf.len();
        self.len = (self.len + 1).min(self.buf.len());
    }

    /// The i-th most recent sample (0 = newest), i < len.
    fn recent(&self, i: usize) -> &[f64; 3] {
        let cap = self.buf.len();
        &self.buf[(self.next + cap - 1 - i) % cap]
    }

    /// Samples in the averaging window (the last m, or all before a full beat).
    fn n_avg(&self) -> usize {
        self.len.min(self.m)
    }

    /// Mean unwrapped head angle over the window (rad, continuous in time);
    /// NaN before the first sample.
    pub fn mean_theta_unwrapped(&self) -> f64 {
        let n = self.n_avg();
        (0..n).map(|i| self.recent(i)[0]).sum::<f64>() / n as f64
    }

    /// Mean head angle over the window, wrapped to (-pi, pi].
    pub fn mean_theta(&self) -> f64 {
        wrap_angle(self.mean_theta_unwrapped())
    }

    /// Mean head position over the window (m).
    pub fn mean_position(&self) -> [f64; 2] {
        let n = self.n_avg();
        let (mut sx, mut sy) = (0.0, 0.0);
        for i in 0..n {
            let s = self.recent(i);
            sx += s[1];
            sy += s[2];
        }
        [sx / n as f64, sy / n as f64]
    }

    /// Beat-averaged forward speed (m/s, positive head first): displacement
    /// over the window along the mean head direction. 0 with fewer than 2 samples.
    pub fn forward_speed(&self) -> f64 {
        if self.len < 2 {
            return 0.0;
        }
        let (a, b) = (self.recent(0), self.recent(self.len - 1));
        let th = self.mean_theta_unwrapped();
        let span = (self.len - 1) as f64 * self.h;
        ((a[1] - b[1]) * th.cos() + (a[2] - b[2]) * th.sin()) / span
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    #[test]
    fn averages_a_sinusoid_to_its_mean_and_measures_drift() {
        // theta = 0.3 + 0.2 sin(2 pi t / T) + 0.1 sin(6 pi t / T); x = v t cos(0.3) + wiggle.
        let (period, h) = (2.0, 0.05);
        let mut b = BeatAverager::new(period, h).unwrap();
        assert_eq!(b.window(), 40);
        let v = 0.03;
        for k in 0..200 {
            let t = k as f64 * h;
            let w = TAU * t / period;
            let th = 0.3 + 0.2 * w.sin() + 0.1 * (3.0 * w).sin();
            let x = v * t * 0.3f64.cos() - 0.01 * w.sin() * 0.3f64.sin();
            let y = v * t * 0.3f64.sin() + 0.01 * w.sin() * 0.3f64.cos();
            b.push(th, x, y);
            if k >= 40 {
                assert!(b.is_full());
                assert!((b.mean_theta() - 0.3).abs() < 1e-12, "k={k}");
                assert!((b.forward_speed() - v).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn mean_is_right_across_pi() {
        // Oscillation about pi: raw samples jump between ~pi and ~-pi.
        let mut b = BeatAverager::new(1.0, 0.1).unwrap();
        for k in 0..30 {
            let th = PI + 0.2 * (TAU * k as f64 * 0.1).sin();
            b.push(wrap_angle(th), 0.0, 0.0);
        }
        let m = b.mean_theta();
        assert!((m.cos() + 1.0).abs() < 1e-12, "{m}");
        // Steady rotation: the unwrapped mean keeps growing past pi.
        let mut b = BeatAverager::new(1.0, 0.1).unwrap();
        for k in 0..=100 {
            b.push(wrap_angle(0.5 * k as f64 * 0.1), 0.0, 0.0);
        }
        // Mean of the last 10 samples of 0.05 k, k = 91..100.
        assert!((b.mean_theta_unwrapped() - 0.05 * 95.5).abs() < 1e-9);
    }

    #[test]
    fn partial_window_and_validation() {
        let mut b = BeatAverager::new(1.0, 0.25).unwrap();
        assert_eq!(b.forward_speed(), 0.0);
        b.push(0.0, 0.0, 0.0);
        b.push(0.0, 0.1, 0.0);
        assert!(!b.is_full());
        assert!((b.forward_speed() - 0.4).abs() < 1e-12);
        assert!(BeatAverager::new(1.0, 0.6).is_err());
        assert!(BeatAverager::new(1.0, 0.0).is_err());
        assert!(BeatAverager::new(f64::NAN, 0.1).is_err());
    }
}
