//! Sampled beats and their hemodynamic indices (thesis Tables 6.7, 6.8), the
//! pressure-volume loop's end-systolic point and the ESPVR fit.

use serde::Serialize;

use super::model::{CvsModel, Flows};
use super::params::CvsParams;

/// One beat sampled on a uniform grid, 0 to t_c inclusive.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct BeatSamples {
    /// Time since the start of the beat (s).
    pub t: Vec<f64>,
    /// The thesis's states x1..x7 (index 0 = x1 = LVP mmHg, ..., 6 = x7 ml/s), one vector each.
    pub x: [Vec<f64>; 7],
    /// Left-ventricular volume LVV (ml).
    pub lvv: Vec<f64>,
    /// Elastance E(t) (mmHg/ml).
    pub elastance: Vec<f64>,
    /// Aortic-valve flow Q_A (ml/s).
    pub q_aortic_valve: Vec<f64>,
    /// Mitral-valve flow Q_M (ml/s).
    pub q_mitral: Vec<f64>,
    /// Return flow into the atrium, systemic plus carotid (ml/s).
    pub q_return: Vec<f64>,
    /// Total stressed volume V_tot (ml).
    pub vtot: Vec<f64>,
}

/// Per-beat hemodynamic indices. Field names carry their units; "AP" is the
/// descending-aorta pressure x3 and "AoP" the ascending-aorta pressure x4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[allow(non_snake_case)]
pub struct HemoIndices {
    /// Heart rate (bpm).
    pub hr_bpm: f64,
    /// Systolic (max) descending-aorta pressure x3 (mmHg).
    pub ap_sys_mmHg: f64,
    /// Diastolic (min) descending-aorta pressure x3 (mmHg).
    pub ap_dia_mmHg: f64,
    /// Time-mean descending-aorta pressure x3, MAP (mmHg).
    pub ap_mean_mmHg: f64,
    /// Systolic ascending-aorta pressure x4 (mmHg).
    pub aop_sys_mmHg: f64,
    /// Diastolic ascending-aorta pressure x4 (mmHg).
    pub aop_dia_mmHg: f64,
    /// Time-mean ascending-aorta pressure x4 (mmHg).
    pub aop_mean_mmHg: f64,
    /// Stroke volume SV = max LVV - min LVV (ml).
    pub sv_ml: f64,
    /// Cardiac output CO = SV HR (l/min).
    pub co_l_min: f64,
    /// Ejection fraction SV / EDV (%).
    pub ef_percent: f64,
    /// Systolic (max) LVP (mmHg).
    pub lvp_max_mmHg: f64,
    /// Minimum LVP over the beat (mmHg).
    pub lvp_min_mmHg: f64,
    /// End-diastolic LVP, at the maximum volume (mmHg).
    pub lvp_ed_mmHg: f64,
    /// Maximum (end-diastolic) LVV, EDV (ml).
    pub lvv_max_ml: f64,
    /// Minimum (end-systolic) LVV, ESV (ml).
    pub lvv_min_ml: f64,
    /// Systolic (max) LAP x2 (mmHg).
    pub lap_max_mmHg: f64,
    /// Diastolic (min) LAP x2 (mmHg).
    pub lap_min_mmHg: f64,
    /// Time-mean LAP (mmHg).
    pub lap_mean_mmHg: f64,
    /// Max carotid pressure x6 (mmHg).
    pub lcp_max_mmHg: f64,
    /// Min carotid pressure x6 (mmHg).
    pub lcp_min_mmHg: f64,
    /// Mean carotid pressure x6 (mmHg).
    pub lcp_mean_mmHg: f64,
    /// Max carotid flow x7 (ml/s).
    pub lcf_max_ml_s: f64,
    /// Min carotid flow x7 (ml/s); negative when it reverses in diastole.
    pub lcf_min_ml_s: f64,
    /// Mean carotid flow x7 (ml/s).
    pub lcf_mean_ml_s: f64,
    /// Mean aortic flow x5 (ml/s); equals SV / t_c on a periodic beat.
    pub f_mean_ml_s: f64,
    /// Mean aortic-valve flow Q_A (ml/s).
    pub q_av_mean_ml_s: f64,
    /// Mean mitral flow Q_M (ml/s).
    pub q_mitral_mean_ml_s: f64,
    /// Mean return flow into the atrium (ml/s).
    pub q_return_mean_ml_s: f64,
    /// Volume ejected through the aortic valve, the integral of Q_A (ml).
    pub ejected_ml: f64,
    /// End-systolic volume, at aortic-valve closure (ml).
    pub esv_ml: f64,
    /// End-systolic pressure, LVP at aortic-valve closure (mmHg).
    pub esp_mmHg: f64,
    /// Slope of the line from (V_0, 0) to the end-systolic point (mmHg/ml).
    pub es_elastance_mmHg_ml: f64,
    /// Total stressed volume at the end of the beat (ml).
    pub vtot_ml: f64,
}

fn extremes(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

/// Time mean over a uniformly sampled closed interval (trapezoidal rule).
fn mean(v: &[f64]) -> f64 {
    let n = v.len() - 1;
    let inner: f64 = v[1..n].iter().sum();
    (inner + 0.5 * (v[0] + v[n])) / n as f64
}

impl BeatSamples {
    /// Empty samples with room for `n` points.
    pub fn with_capacity(n: usize) -> BeatSamples {
        let v = || Vec::with_capacity(n);
        BeatSamples {
            t: v(),
            x: std::array::from_fn(|_| v()),
            lvv: v(),
            elastance: v(),
            q_aortic_valve: v(),
            q_mitral: v(),
            q_return: v(),
            vtot: v(),
        }
    }

    /// Appends the sample of integrated state `y` at absolute time `t_abs`,
    /// stored at beat-relative time `t_rel`.
    pub fn push(&mut self, m: &CvsModel, t_rel: f64, t_abs: f64, y: &[f64]) {
        let mut x = [0.0; 7];
        x.copy_from_slice(&y[..7]);
        x[0] = m.lvp(t_abs, y);
        let q = m.flows(t_abs, y);
        let e = m.elastance().e(t_abs);
        self.push_values(t_rel, &x, y[0], e, &q, m.stressed_volume(y));
    }

    /// Appends one sample given by value: states x1..x7, LVV (ml), elastance
    /// (mmHg/ml), flows and total stressed volume (ml).
    pub fn push_values(
        &mut self,
        t_rel: f64,
        x: &[f64; 7],
        lvv: f64,
        e: f64,
        q: &Flows,
        vtot: f64,
    ) {
        self.t.push(t_rel);
        for (xi, &v) in self.x.iter_mut().zip(x) {
            xi.push(v);
        }
        self.lvv.push(lvv);
        self.elastance.push(e);
        self.q_aortic_valve.push(q.aortic_valve);
        self.q_mitral.push(q.mitral);
        self.q_return.push(q.systemic_return + q.carotid_return);
        self.vtot.push(vtot);
    }

    /// Index of the end-systolic sample: the first one at the beat's minimum
    /// volume, which is where the aortic valve closes (the volume is constant
    /// during isovolumic relaxation).
    pub fn end_systole(&self) -> usize {
        let (lo, _) = extremes(&self.lvv);
        self.lvv.iter().position(|&v| v == lo).unwrap_or(0)
    }

    /// Hemodynamic indices of the beat of parameters `p`.
    pub fn indices(&self, p: &CvsParams) -> HemoIndices {
        let t_c = p.period();
        let (ap_lo, ap_hi) = extremes(&self.x[2]);
        let (aop_lo, aop_hi) = extremes(&self.x[3]);
        let (lvp_lo, lvp_hi) = extremes(&self.x[0]);
        let (lvv_lo, lvv_hi) = extremes(&self.lvv);
        let (lap_lo, lap_hi) = extremes(&self.x[1]);
        let (lcp_lo, lcp_hi) = extremes(&self.x[5]);
        let (lcf_lo, lcf_hi) = extremes(&self.x[6]);
        let i_ed = self.lvv.iter().position(|&v| v == lvv_hi).unwrap_or(0);
        let i_es = self.end_systole();
        let sv = lvv_hi - lvv_lo;
        let (esv, esp) = (self.lvv[i_es], self.x[0][i_es]);
        HemoIndices {
            hr_bpm: p.hr,
            ap_sys_mmHg: ap_hi,
            ap_dia_mmHg: ap_lo,
            ap_mean_mmHg: mean(&self.x[2]),
            aop_sys_mmHg: aop_hi,
            aop_dia_mmHg: aop_lo,
            aop_mean_mmHg: mean(&self.x[3]),
            sv_ml: sv,
            co_l_min: sv * p.hr / 1000.0,
            ef_percent: 100.0 * sv / lvv_hi,
            lvp_max_mmHg: lvp_hi,
            lvp_min_mmHg: lvp_lo,
            lvp_ed_mmHg: self.x[0][i_ed],
            lvv_max_ml: lvv_hi,
            lvv_min_ml: lvv_lo,
            lap_max_mmHg: lap_hi,
            lap_min_mmHg: lap_lo,
            lap_mean_mmHg: mean(&self.x[1]),
            lcp_max_mmHg: lcp_hi,
            lcp_min_mmHg: lcp_lo,
            lcp_mean_mmHg: mean(&self.x[5]),
            lcf_max_ml_s: lcf_hi,
            lcf_min_ml_s: lcf_lo,
            lcf_mean_ml_s: mean(&self.x[6]),
            f_mean_ml_s: mean(&self.x[4]),
            q_av_mean_ml_s: mean(&self.q_aortic_valve),
            q_mitral_mean_ml_s: mean(&self.q_mitral),
            q_return_mean_ml_s: mean(&self.q_return),
            ejected_ml: mean(&self.q_aortic_valve) * t_c,
            esv_ml: esv,
            esp_mmHg: esp,
            es_elastance_mmHg_ml: esp / (esv - p.v0),
            vtot_ml: *self.vtot.last().unwrap_or(&f64::NAN),
        }
    }
}

/// Least-squares ESPVR line P = slope (V - V_intercept) through end-systolic
/// points (ESV ml, ESP mmHg); returns (slope mmHg/ml, volume intercept ml), or
/// `None` for fewer than two distinct volumes.
pub fn espvr_fit(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mv = points.iter().map(|p| p.0).sum::<f64>() / n;
    let mp = points.iter().map(|p| p.1).sum::<f64>() / n;
    let svv: f64 = points.iter().map(|p| (p.0 - mv).powi(2)).sum();
    if svv <= 1e-12 * mv.abs().max(1.0).powi(2) {
        return None;
    }
    let svp: f64 = points.iter().map(|p| (p.0 - mv) * (p.1 - mp)).sum();
    let slope = svp / svv;
    Some((slope, mv - mp / slope))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn espvr_fit_recovers_a_line() {
        let pts: Vec<(f64, f64)> = [40.0, 55.0, 70.0]
            .iter()
            .map(|&v| (v, 2.0 * (v - 10.0)))
            .collect();
        let (s, v0) = espvr_fit(&pts).unwrap();
        assert!((s - 2.0).abs() < 1e-12 && (v0 - 10.0).abs() < 1e-10);
        assert!(espvr_fit(&pts[..1]).is_none());
    }

    #[test]
    fn trapezoid_mean_of_a_periodic_sine_is_its_offset() {
        let v: Vec<f64> = (0..=100)
            .map(|k| 3.0 + (2.0 * std::f64::consts::PI * k as f64 / 100.0).sin())
            .collect();
        assert!((mean(&v) - 3.0).abs() < 1e-14);
    }
}
