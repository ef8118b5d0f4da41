//! The IPMC 3-link robot's propulsion control (thesis Sections 6.2.3-6.2.4):
//! each link tracks its share of a linear Carangiform wave (Table 6.5) under a
//! PID [6.12] or the fractional integrator K / s^lambda [6.13] realised by its
//! 4-pole Oustaloup approximation [6.14], and the achieved motion drives the
//! `ipmc_3link` robot.
//!
//! Loop of link q: controller + the identified link model P_Lq(s) =
//! s^-0.5 G_1,Lq(s) (Table 6.3, [`IpmcLink`]), which already maps voltage to
//! bending in water, so no robot dynamics is in the loop. Everything runs at
//! one sample time `ts` with a one-sample computational delay (the error uses
//! the previous output sample).
//!
//! References: the wave y_w = c1 x sin(2 pi / lambda (x - lambda f t)) [2.9]
//! (c0 = c2 = 0) is discretised by the projection method [4.13] on link ends
//! x_q = q l, q = 1..3, with the clamp on the axis (phi_0 = 0): chord angles
//! phi_q = atan2(y_w(x_q) - y_w(x_{q-1}), l). Link q's reference is its tip
//! deflection relative to the prolonged previous chord, d_q = l sin(phi_q -
//! phi_{q-1}) (the "amplitude instead of the angle" of Section 6.2.3.1), and an
//! achieved deflection d maps back to the joint angle alpha_q = asin(d / l).

use num_complex::Complex64;

use super::Pid;
use crate::actuator::IpmcLink;
use crate::config::RobotConfig;
use crate::error::{Error, Result, require_positive};
use crate::fractional::{Oustaloup, OustaloupFilter};
use crate::sim::{Integrator, RunOptions, SwimSummary, run_prescribed};
use crate::swimmer::Swimmer;
use crate::waveform::GaitTable;

/// Linear Carangiform reference of the IPMC robot (Table 6.5) and its
/// per-link deflections.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CarangiformReference {
    /// Amplitude slope c1 (m of amplitude per m along the body).
    pub c1: f64,
    /// Wavelength lambda (m).
    pub wavelength: f64,
    /// Frequency f (Hz).
    pub frequency: f64,
    /// Link length l (m).
    pub link_length: f64,
    /// Number of links.
    pub n_links: usize,
}

impl CarangiformReference {
    /// Table 6.5 on three 10 mm links: c1 = 200 read as um of amplitude per mm
    /// of body (0.2; the literal dimensionless 200 would be metres of
    /// amplitude), lambda = 32 mm, f = 0.01 Hz.
    pub fn thesis() -> Self {
        CarangiformReference {
            c1: 0.2,
            wavelength: 0.032,
            frequency: 0.01,
            link_length: 0.010,
            n_links: 3,
        }
    }

    /// Checks every field is finite and > 0 (n_links >= 1).
    pub fn validate(&self) -> Result<()> {
        require_positive("reference.c1", self.c1)?;
        require_positive("reference.wavelength", self.wavelength)?;
        require_positive("reference.frequency", self.frequency)?;
        require_positive("reference.link_length", self.link_length)?;
        if self.n_links == 0 {
            return Err(Error::input("reference.n_links", "must be >= 1"));
        }
        Ok(())
    }

    /// Period 1 / f (s).
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }

    fn y(&self, x: f64, t: f64) -> f64 {
        let k = 2.0 * std::f64::consts::PI / self.wavelength;
        self.c1 * x * (k * (x - self.wavelength * self.frequency * t)).sin()
    }

    /// Reference tip deflections d_q (m) of links 1..n at time t (s); `out`
    /// has length n_links.
    pub fn deflections(&self, t: f64, out: &mut [f64]) {
        let l = self.link_length;
        let (mut phi_prev, mut y_prev) = (0.0, self.y(0.0, t));
        for (q, d) in out.iter_mut().enumerate() {
            let y = self.y((q + 1) as f64 * l, t);
            let phi = (y - y_prev).atan2(l);
            *d = l * (phi - phi_prev).sin();
            (phi_prev, y_prev) = (phi, y);
        }
    }
}

/// A tracking controller of one IPMC link.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum IpmcController {
    /// Parallel PID [6.12] with derivative filter s / (t_f s + 1).
    Pid {
        /// K_p.
        kp: f64,
        /// K_i (1/s).
        ki: f64,
        /// K_d (s).
        kd: f64,
        /// Derivative filter time constant t_f (s).
        tf: f64,
    },
    /// K / s^lambda [6.13] by an `n`-pole Oustaloup approximation on [w_b, w_h].
    FracIntegrator {
        /// Gain K.
        k: f64,
        /// Order lambda in (0, 1].
        lambda: f64,
        /// Lower band edge (rad/s).
        w_b: f64,
        /// Upper band edge (rad/s).
        w_h: f64,
        /// Pole/zero pairs.
        n: usize,
    },
}

impl IpmcController {
    /// The thesis's PID: K_p 8.12, K_i 53.36, K_d 0.61 (derivative filtered
    /// at t_f = 5 ms, our choice: the thesis does not give one).
    pub fn thesis_pid() -> Self {
        IpmcController::Pid {
            kp: 8.12,
            ki: 53.36,
            kd: 0.61,
            tf: 0.005,
        }
    }

    /// The thesis's 15.62 / s^0.62 by 4 poles on [0.001, 100] rad/s [6.14].
    pub fn thesis_fractional() -> Self {
        IpmcController::FracIntegrator {
            k: 15.62,
            lambda: 0.62,
            w_b: 1e-3,
            w_h: 100.0,
            n: 4,
        }
    }

    /// Short name (`pid`, `fi`).
    pub fn name(&self) -> &'static str {
        match self {
            IpmcController::Pid { .. } => "pid",
            IpmcController::FracIntegrator { .. } => "fi",
        }
    }

    /// Continuous frequency response C(jw) (the Oustaloup approximation, not
    /// the ideal K / s^lambda, for the fractional integrator).
    pub fn freq_response(&self, w: f64) -> Result<Complex64> {
        let s = Complex64::new(0.0, w);
        Ok(match *self {
            IpmcController::Pid { kp, ki, kd, tf } => kp + ki / s + kd * s / (tf * s + 1.0),
            IpmcController::FracIntegrator {
                k,
                lambda,
                w_b,
                w_h,
                n,
            } => Oustaloup::new(-lambda, w_b, w_h, n)?.freq_response(w) * k,
        })
    }

    fn discretize(&self, ts: f64) -> Result<Discrete> {
        Ok(match *self {
            IpmcController::Pid { kp, ki, kd, tf } => {
                Discrete::Pid(Pid::new(kp, ki, kd, tf, ts, None)?)
            }
            IpmcController::FracIntegrator {
                k,
                lambda,
                w_b,
                w_h,
                n,
            } => {
                if !(lambda > 0.0 && lambda <= 1.0) {
                    return Err(Error::input(
                        "controller.lambda",
                        format!("must be in (0, 1], got {lambda}"),
                    ));
                }
                require_positive("controller.k", k)?;
                Discrete::Frac(k, OustaloupFilter::design(-lambda, w_b, w_h, n, ts)?)
            }
        })
    }
}

enum Discrete {
    Pid(Pid),
    Frac(f64, OustaloupFilter),
}

impl Discrete {
    fn step(&mut self, e: f64) -> f64 {
        match self {
            Discrete::Pid(p) => p.step(e),
            Discrete::Frac(k, f) => *k * f.step(e),
        }
    }
}

/// Sampling and plant-approximation options of a tracking run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IpmcTrackingOptions {
    /// Sample time (s) of controller and plant (Tustin).
    pub ts: f64,
    /// Run length (s).
    pub duration: f64,
    /// Band [w_b, w_h] (rad/s) of the plant's s^-0.5 Oustaloup filter.
    pub plant_band: (f64, f64),
    /// Pole/zero pairs of the plant's s^-0.5 filter.
    pub plant_pairs: usize,
}

impl Default for IpmcTrackingOptions {
    /// 1 ms, two periods of the 0.01 Hz reference (200 s), s^-0.5 by 14
    /// pairs on [1e-4, 1e3] rad/s.
    fn default() -> Self {
        IpmcTrackingOptions {
            ts: 1e-3,
            duration: 200.0,
            plant_band: (1e-4, 1e3),
            plant_pairs: 14,
        }
    }
}

/// One link's closed-loop run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinkTracking {
    /// Sample times t_k = k ts (s).
    pub time: Vec<f64>,
    /// Reference r_k (m).
    pub reference: Vec<f64>,
    /// Output (deflection) y_k (m).
    pub output: Vec<f64>,
    /// Command u_k (V).
    pub command: Vec<f64>,
    /// ITAE = int t |e| dt (m s^2).
    pub itae: f64,
    /// IAE = int |e| dt (m s).
    pub iae: f64,
}

/// Runs link model `link` under `controller` tracking `r(t)` (m).
pub fn track_link(
    link: &IpmcLink,
    controller: &IpmcController,
    r: impl Fn(f64) -> f64,
    opts: &IpmcTrackingOptions,
) -> Result<LinkTracking> {
    require_positive("ts", opts.ts)?;
    require_positive("duration", opts.duration)?;
    let steps = (opts.duration / opts.ts).round() as usize;
    if steps > 50_000_000 {
        return Err(Error::input("duration", "more than 5e7 samples"));
    }
    let mut plant = link.discretize(
        opts.ts,
        opts.plant_band.0,
        opts.plant_band.1,
        opts.plant_pairs,
    )?;
    let mut ctrl = controller.discretize(opts.ts)?;
    let mut out = LinkTracking {
        time: Vec::with_capacity(steps + 1),
        reference: Vec::with_capacity(steps + 1),
        output: Vec::with_capacity(steps + 1),
        command: Vec::with_capacity(steps + 1),
        itae: 0.0,
        iae: 0.0,
    };
    let mut y = 0.0;
    for k in 0..=steps {
        let t = k as f64 * opts.ts;
        let rk = r(t);
        let e = rk - y;
        let u = ctrl.step(e);
        if !(u.is_finite() && y.is_finite()) {
            return Err(Error::input(
                "controller",
                format!("loop diverged at t = {t} s"),
            ));
        }
        // Trapezoidal rule: the first and last samples get half weight.
        let w = if k == 0 || k == steps { 0.5 } else { 1.0 } * opts.ts;
        out.iae += w * e.abs();
        out.itae += w * t * e.abs();
        out.time.push(t);
        out.reference.push(rk);
        out.output.push(y);
        out.command.push(u);
        y = plant.step(u);
    }
    Ok(out)
}

/// Every link's reference tracking under one controller: link q uses Table
/// 6.3's model of link q and the reference deflection d_q.
pub fn track_robot(
    reference: &CarangiformReference,
    controller: &IpmcController,
    opts: &IpmcTrackingOptions,
) -> Result<Vec<LinkTracking>> {
    reference.validate()?;
    if reference.n_links != 3 {
        return Err(Error::input("reference.n_links", "Table 6.3 has 3 links"));
    }
    (0..3)
        .map(|q| {
            let link = IpmcLink::thesis(q + 1)?;
            let r = |t: f64| {
                let mut d = [0.0; 3];
                reference.deflections(t, &mut d);
                d[q]
            };
            track_link(&link, controller, r, opts)
        })
        .collect()
}

/// Joint angle alpha_q = asin(d_q / l) (rad) of a tip deflection d_q (m).
pub fn deflection_to_angle(d: f64, link_length: f64) -> f64 {
    (d / link_length).clamp(-1.0, 1.0).asin()
}

/// The periodic gait of the `ipmc_3link` robot from per-link deflection
/// series (`series[q][k]` at `time[k]`, uniform steps) over their last
/// `period` s, resampled to `rows` rows. The engine's chain has the first
/// IPMC link as its head, so its joints are links 2 and 3 relative to their
/// predecessors (engine alpha_0 = tail joint = -alpha_3, alpha_1 = -alpha_2:
/// the engine measures theta_{k+1} - theta_k from the tail; the sign is a
/// mirror image and does not change the speed); link 1's angle to the clamp
/// has no counterpart in a free swimmer.
pub fn gait_from_deflections(
    time: &[f64],
    series: &[Vec<f64>],
    link_length: f64,
    period: f64,
    rows: usize,
) -> Result<GaitTable> {
    if series.len() != 3 || series.iter().any(|s| s.len() != time.len()) {
        return Err(Error::input("series", "need 3 series as long as `time`"));
    }
    let n = time.len();
    if n < 2 || time[n - 1] - time[0] < period || rows < 3 {
        return Err(Error::input(
            "series",
            "need at least one period and 3 rows",
        ));
    }
    let dt = time[1] - time[0];
    let t0 = time[n - 1] - period;
    let mut times = Vec::with_capacity(rows);
    let mut angles = Vec::with_capacity(2 * rows);
    for i in 0..rows {
        let t = t0 + period * i as f64 / rows as f64;
        let k = (((t - time[0]) / dt).round() as usize).min(n - 1);
        times.push(t - t0);
        angles.push(-deflection_to_angle(series[2][k], link_length));
        angles.push(-deflection_to_angle(series[1][k], link_length));
    }
    GaitTable::new(&times, &angles, 2, Some(period))
}

/// Swims the `ipmc_3link` robot (prescribed shape) with `gait` for `periods`
/// periods (the first discarded), RK4 at `dt` s.
pub fn swim_gait(gait: &GaitTable, periods: f64, dt: f64) -> Result<SwimSummary> {
    let cfg = RobotConfig::from_toml(crate::config::builtin_toml("ipmc_3link")?)?;
    let mut sw = Swimmer::from_config(&cfg)?;
    let opts = RunOptions {
        periods,
        transient_periods: 1.0,
        samples_per_period: 100,
        integrator: Integrator::Rk4 { dt },
        theta0: 0.0,
    };
    Ok(run_prescribed(&mut sw, gait, &opts)?.1)
}

/// The IPMC robot's experiment (Table 6.6): every link tracks Table 6.5's
/// references under `controller` (None: ideal, the references themselves;
/// the PID still runs for the sample times), then `ipmc_3link` swims the
/// achieved angles for `swim_periods` at RK4 step `swim_dt`. Refuses more
/// than [`crate::integrate::MAX_STEPS_PER_CALL`] samples, naming `duration`.
/// Returns each link's tracking and the swim.
pub fn robot_run(
    controller: Option<IpmcController>,
    opts: &IpmcTrackingOptions,
    swim_periods: f64,
    swim_dt: f64,
) -> Result<(Vec<LinkTracking>, SwimSummary)> {
    crate::integrate::check_work("duration", opts.duration / opts.ts, "duration / ts")?;
    let r = CarangiformReference::thesis();
    let ideal = controller.is_none();
    let pid = controller.unwrap_or(IpmcController::thesis_pid());
    let tr = track_robot(&r, &pid, opts)?;
    let series: Vec<Vec<f64>> = tr
        .iter()
        .map(|t| match ideal {
            false => t.output.clone(),
            true => t.reference.clone(),
        })
        .collect();
    let g = gait_from_deflections(&tr[0].time, &series, r.link_length, r.period(), 200)?;
    let s = swim_gait(&g, swim_periods, swim_dt)?;
    Ok((tr, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Least-squares amplitude of a sinusoid at w in samples t >= t0.
    fn amplitude(t: &[f64], e: &[f64], w: f64, t0: f64) -> f64 {
        let (mut ss, mut sc, mut cc, mut es, mut ec) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (&t, &e) in t.iter().zip(e).filter(|(t, _)| **t >= t0) {
            let (s, c) = (w * t).sin_cos();
            ss += s * s;
            sc += s * c;
            cc += c * c;
            es += e * s;
            ec += e * c;
        }
        let det = ss * cc - sc * sc;
        let a = (es * cc - ec * sc) / det;
        let b = (ec * ss - es * sc) / det;
        a.hypot(b)
    }

    #[test]
    fn pid_sine_error_matches_sensitivity() {
        // r = sin(w t), w = 0.5 rad/s: the steady error amplitude is |1 / (1 + C P)(jw)|.
        let link = IpmcLink::thesis(3).unwrap();
        let c = IpmcController::thesis_pid();
        let w = 0.5;
        let opts = IpmcTrackingOptions {
            duration: 20.0 * std::f64::consts::TAU / w,
            ..Default::default()
        };
        let tr = track_link(&link, &c, |t| (w * t).sin(), &opts).unwrap();
        let e: Vec<f64> = tr
            .reference
            .iter()
            .zip(&tr.output)
            .map(|(r, y)| r - y)
            .collect();
        let got = amplitude(&tr.time, &e, w, opts.duration / 2.0);
        let l = c.freq_response(w).unwrap() * link.freq_response(w);
        let want = (1.0 / (1.0 + l)).norm();
        println!("sine error amplitude {got:.5} vs |S(jw)| {want:.5}");
        assert!((got - want).abs() / want < 0.03, "{got} vs {want}");
    }

    #[test]
    fn step_error_vanishes_for_integrating_controllers() {
        let opts = IpmcTrackingOptions {
            duration: 100.0,
            ..Default::default()
        };
        for c in [
            IpmcController::thesis_pid(),
            IpmcController::thesis_fractional(),
        ] {
            for q in 1..=3 {
                let link = IpmcLink::thesis(q).unwrap();
                let tr = track_link(&link, &c, |_| 1.0, &opts).unwrap();
                let e = 1.0 - tr.output.last().unwrap();
                let e_half = 1.0 - tr.output[tr.output.len() / 2];
                assert!(e.abs() < 2e-3, "{} link {q}: error {e}", c.name());
                if c.name() == "pid" {
                    // True integral action: the error keeps shrinking (slowly: the
                    // s^-0.5 plant leaves a fractional tail).
                    assert!(e.abs() < e_half.abs(), "link {q}: {e} after {e_half}");
                } else {
                    // The Oustaloup filters have finite DC gains, so C_I* leaves the
                    // floor 1 / (1 + C*(0) P*(0)) (~1e-4).
                    let (wb, wh) = opts.plant_band;
                    let p0 = Oustaloup::new(-0.5, wb, wh, opts.plant_pairs).unwrap();
                    let l0 = c.freq_response(1e-9).unwrap() * p0.freq_response(1e-9) * link.a0;
                    let floor = (1.0 / (1.0 + l0)).norm();
                    assert!(
                        e.abs() > 0.5 * floor && e.abs() < 2.0 * floor,
                        "link {q}: {e} vs {floor}"
                    );
                }
            }
        }
    }

    #[test]
    fn reference_deflections_small_angle_limit() {
        // For small amplitudes d_q -> y(x_q) - 2 y(x_{q-1}) + y(x_{q-2}) (second difference).
        let mut r = CarangiformReference::thesis();
        r.c1 = 1e-6;
        let mut d = [0.0; 3];
        r.deflections(7.0, &mut d);
        let y: Vec<f64> = (0..=3).map(|q| r.y(q as f64 * 0.01, 7.0)).collect();
        let ext = |i: usize| if i == 0 { 0.0 } else { y[i] - y[i - 1] };
        for (q, dq) in d.iter().enumerate() {
            let want = ext(q + 1) - ext(q);
            assert!((dq - want).abs() < 1e-9 * want.abs().max(1e-12), "{q}");
        }
        assert!((deflection_to_angle(0.01 * 0.5f64.sin(), 0.01) - 0.5).abs() < 1e-14);
    }

    #[test]
    fn robot_tracking_finite_and_ordered() {
        let r = CarangiformReference::thesis();
        let opts = IpmcTrackingOptions::default();
        let pid = track_robot(&r, &IpmcController::thesis_pid(), &opts).unwrap();
        let fi = track_robot(&r, &IpmcController::thesis_fractional(), &opts).unwrap();
        for (p, f) in pid.iter().zip(&fi) {
            assert!(p.iae.is_finite() && p.itae.is_finite() && p.iae > 0.0);
            // Loop gain at 0.063 rad/s: PID ~ K_i / w, C_I ~ K / w^0.62, 6x less.
            assert!(p.iae < f.iae && p.itae < f.itae);
            // ITAE of a two-period run lies between IAE T/4 and IAE T.
            assert!(f.itae > f.iae * 50.0 && f.itae < f.iae * 200.0);
        }
    }

    #[test]
    fn table_6_6_and_swimming() {
        // Prints the docs' Table 6.6 (mm s, mm s^2) and the swimming speeds.
        let r = CarangiformReference::thesis();
        let opts = IpmcTrackingOptions::default();
        let mut gaits = Vec::new();
        for c in [
            IpmcController::thesis_pid(),
            IpmcController::thesis_fractional(),
        ] {
            let tr = track_robot(&r, &c, &opts).unwrap();
            for (q, t) in tr.iter().enumerate() {
                let peak = t.reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let upeak = t.command.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                println!(
                    "{} link {}: IAE {:.4} mm s, ITAE {:.3} mm s^2, |d| max {:.3} mm, |u| max {upeak:.3}",
                    c.name(),
                    q + 1,
                    t.iae * 1e3,
                    t.itae * 1e3,
                    peak * 1e3
                );
            }
            let ys: Vec<Vec<f64>> = tr.iter().map(|t| t.output.clone()).collect();
            gaits.push((c.name(), ys));
        }
        let time = track_link(
            &IpmcLink::thesis(1).unwrap(),
            &IpmcController::thesis_pid(),
            |_| 0.0,
            &opts,
        )
        .unwrap()
        .time;
        let ideal: Vec<Vec<f64>> = (0..3)
            .map(|q| {
                time.iter()
                    .map(|&t| {
                        let mut d = [0.0; 3];
                        r.deflections(t, &mut d);
                        d[q]
                    })
                    .collect()
            })
            .collect();
        gaits.insert(0, ("ideal", ideal));
        let mut speeds = Vec::new();
        for (name, ys) in &gaits {
            let g = gait_from_deflections(&time, ys, r.link_length, r.period(), 200).unwrap();
            let s = swim_gait(&g, 3.0, 0.01).unwrap();
            println!(
                "{name}: forward speed {:.4e} m/s ({:.4e} body lengths per s)",
                s.forward_speed, s.speed_body_lengths
            );
            assert!(s.forward_speed.is_finite());
            speeds.push(s.forward_speed);
        }
        // Tracking errors are below 1 % (PID) and 5 % (C_I*) of the references, so
        // the achieved gaits swim within a few per cent of the ideal one.
        assert!(speeds[0] > 0.0);
        assert!((speeds[1] / speeds[0] - 1.0).abs() < 0.02);
        assert!((speeds[2] / speeds[0] - 1.0).abs() < 0.1);
    }

    #[test]
    fn rejects_bad_input() {
        // The kind, the field and the allowed range, in the error and its message.
        let mut r = CarangiformReference::thesis();
        r.wavelength = -1.0;
        let e = track_robot(&r, &IpmcController::thesis_pid(), &Default::default()).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidConfig { field, .. } if field == "reference.wavelength"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "invalid config field `reference.wavelength`: must be a finite number > 0, got -1"
        );
        let c = IpmcController::FracIntegrator {
            k: 1.0,
            lambda: 1.5,
            w_b: 1e-3,
            w_h: 1e2,
            n: 4,
        };
        let link = IpmcLink::thesis(1).unwrap();
        let e = track_link(&link, &c, |_| 0.0, &Default::default()).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidInput { field, .. } if field == "controller.lambda"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "invalid input `controller.lambda`: must be in (0, 1], got 1.5"
        );
        // The same controller with an order inside (0, 1] tracks.
        let c = IpmcController::FracIntegrator {
            k: 1.0,
            lambda: 0.62,
            w_b: 1e-3,
            w_h: 1e2,
            n: 4,
        };
        let short = IpmcTrackingOptions {
            duration: 1.0,
            ..Default::default()
        };
        assert!(track_link(&link, &c, |_| 0.0, &short).is_ok());
    }
}
