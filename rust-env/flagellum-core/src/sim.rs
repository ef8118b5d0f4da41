//! Running a swimmer: ODE adaptors for the prescribed-shape and torque-driven
//! dynamics, sampled trajectories and the per-run swimming summary.

use serde::Serialize;

use crate::config::Model;
use crate::error::{Error, Result};
use crate::fluid::first_contact;
use crate::integrate::{DormandPrince, OdeSystem, Rk4};
use crate::swimmer::{PrescribedOde, ShapeBuffers, Swimmer, check_reference};
use crate::waveform::JointReference;

/// Prescribed-shape dynamics as an ODE in the body state (3 or 6 numbers):
/// the joint angles come from `reference` (a [`PrescribedOde`] that owns its
/// evaluation buffers and integrates no energies).
pub struct PrescribedSystem<'a> {
    /// The robot.
    pub swimmer: &'a mut Swimmer,
    /// The joint-angle reference.
    pub reference: &'a dyn JointReference,
    shape: ShapeBuffers,
}

impl<'a> PrescribedSystem<'a> {
    /// Couples a swimmer with a reference of matching joint count.
    pub fn new(swimmer: &'a mut Swimmer, reference: &'a dyn JointReference) -> Result<Self> {
        check_reference(swimmer, reference)?;
        let shape = ShapeBuffers::new(swimmer.n_joints());
        Ok(PrescribedSystem {
            swimmer,
            reference,
            shape,
        })
    }
}

impl OdeSystem for PrescribedSystem<'_> {
    fn dim(&self) -> usize {
        self.swimmer.body_state_dim()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        PrescribedOde {
            swimmer: self.swimmer,
            source: self.reference,
            shape: &mut self.shape,
            energy: false,
        }
        .rhs(t, y, dydt)
    }
}

/// Torque-driven dynamics with the joint torques held constant (zero-order
/// hold over a control interval).
pub struct TorqueSystem<'a> {
    /// The robot.
    pub swimmer: &'a mut Swimmer,
    /// Joint torques u (N m), one per joint; ignored at passive joints.
    pub torque: &'a [f64],
}

impl OdeSystem for TorqueSystem<'_> {
    fn dim(&self) -> usize {
        self.swimmer.state_dim()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        self.swimmer.torque_rhs(t, y, self.torque, dydt)
    }
}

/// Which integrator a run uses.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Integrator {
    /// Fixed-step RK4 with step `dt` (s).
    Rk4 {
        /// Physics step (s).
        dt: f64,
    },
    /// Adaptive Dormand-Prince 5(4) between samples.
    Adaptive {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

/// Options of a prescribed-shape swimming run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunOptions {
    /// Beat periods simulated in all, > 0.
    pub periods: f64,
    /// Leading periods discarded before measuring (start-up transient), >= 0 and < periods.
    pub transient_periods: f64,
    /// Samples recorded per period, >= 1.
    pub samples_per_period: usize,
    /// The integrator.
    pub integrator: Integrator,
    /// Initial head angle (rad); the robot starts with its head at the origin.
    pub theta0: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            periods: 6.0,
            transient_periods: 1.0,
            samples_per_period: 50,
            integrator: Integrator::Rk4 { dt: 1e-3 },
            theta0: 0.0,
        }
    }
}

/// A sampled trajectory. Row-major arrays: `link_pose` is samples x N x 3
/// (theta_i, x_i, y_i), the joint arrays samples x (N-1).
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub struct Trajectory {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Head pose (theta_head rad, q_x m, q_y m) per sample.
    pub head_pose: Vec<[f64; 3]>,
    /// Head velocity (thetadot_head rad/s, qdot_x, qdot_y m/s) per sample.
    pub head_velocity: Vec<[f64; 3]>,
    /// Every link's angle and centre of mass, samples x N x 3.
    pub link_pose: Vec<f64>,
    /// Joint angles alpha (rad), samples x (N-1).
    pub alpha: Vec<f64>,
    /// Joint rates alphadot (rad/s), samples x (N-1).
    pub alphadot: Vec<f64>,
    /// Joint torques u (N m), samples x (N-1).
    pub torque: Vec<f64>,
    /// Mechanical power per joint u_k alphadot_k (W), samples x (N-1).
    pub joint_power: Vec<f64>,
    /// Power dissipated in the fluid (W) per sample.
    pub dissipated_power: Vec<f64>,
    /// Wall clearance of the chain per sample (m, [`crate::fluid::Vessel::chain_clearance`]);
    /// empty unless the fluid is a vessel.
    pub wall_clearance: Vec<f64>,
}

/// What a swimming run measured (over the periods after the transient).
#[derive(Debug, Clone, Serialize, PartialEq, serde::Deserialize)]
pub struct SwimSummary {
    /// Net head displacement over the measured periods divided by their duration (m/s).
    pub mean_speed: f64,
    /// Signed speed along the mean head direction, positive head first (m/s).
    pub forward_speed: f64,
    /// Net head displacement [dx, dy] over the measured periods (m).
    pub net_displacement: [f64; 2],
    /// Net change of the head angle over the measured periods (rad).
    pub net_rotation: f64,
    /// Beat period (s).
    pub period: f64,
    /// Number of periods measured.
    pub periods_measured: f64,
    /// Total chain length (m).
    pub body_length: f64,
    /// Mean speed in body lengths per second.
    pub speed_body_lengths: f64,
    /// Mean total joint power over the measured periods (W).
    pub mean_joint_power: f64,
    /// Mean power dissipated in the fluid over the measured periods (W).
    pub mean_dissipated_power: f64,
    /// In a vessel: the first time (s, over the whole run, transient included)
    /// a link's capsule touches the wall, interpolated between samples
    /// ([`crate::fluid::first_contact`]); `None` without contact or vessel.
    pub wall_contact_time: Option<f64>,
}

fn validate(opts: &RunOptions) -> Result<()> {
    if !(opts.periods.is_finite() && opts.periods > 0.0 && opts.periods <= 1e6) {
        return Err(Error::input(
            "periods",
            format!("must be in (0, 1e6], got {}", opts.periods),
        ));
    }
    if !(opts.transient_periods.is_finite()
        && opts.transient_periods >= 0.0
        && opts.transient_periods < opts.periods)
    {
        return Err(Error::input(
            "transient_periods",
            format!(
                "must be in [0, periods = {}), got {}",
                opts.periods, opts.transient_periods
            ),
        ));
    }
    if opts.samples_per_period == 0 || opts.samples_per_period > 100_000 {
        return Err(Error::input("samples_per_period", "must be in [1, 100000]"));
    }
    match opts.integrator {
        Integrator::Rk4 { dt } => {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(Error::input("dt", format!("must be > 0, got {dt}")));
            }
        }
        Integrator::Adaptive { rtol, atol } => {
            if !(rtol > 0.0 && atol > 0.0 && rtol.is_finite() && atol.is_finite()) {
                return Err(Error::input("rtol/atol", "must be finite and > 0"));
            }
        }
    }
    if !opts.theta0.is_finite() {
        return Err(Error::input("theta0", "must be finite"));
    }
    Ok(())
}

/// Runs the prescribed-shape ("ideal discretized") motion of `swimmer`
/// under `reference` and measures it; its size is checked first
/// ([`check_prescribed`]).
pub fn run_prescribed(
    swimmer: &mut Swimmer,
    reference: &dyn JointReference,
    opts: &RunOptions,
) -> Result<(Trajectory, SwimSummary)> {
    // The work-size limits first (with no samples, validate names that).
    if opts.samples_per_period > 0 {
        check_prescribed(opts, reference.period(), swimmer.n_links())?;
    }
    validate(opts)?;
    let period = reference.period();
    let n = swimmer.n_links();
    let nj = n - 1;
    let total_samples = (opts.periods * opts.samples_per_period as f64).round() as usize;
    let sample_dt = period / opts.samples_per_period as f64;
    let first_measured = (opts.transient_periods * opts.samples_per_period as f64).round() as usize;

    let mut body = vec![0.0; swimmer.body_state_dim()];
    body[0] = opts.theta0;
    let mut traj = Trajectory::default();
    let (mut a, mut ad, mut add) = (vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]);
    let mut rk4 = Rk4::new(body.len());
    let mut dp = match opts.integrator {
        Integrator::Adaptive { rtol, atol } => {
            Some(DormandPrince::with_tolerances(body.len(), rtol, atol))
        }
        Integrator::Rk4 { .. } => None,
    };
    for s in 0..=total_samples {
        let t = s as f64 * sample_dt;
        if s > 0 {
            let t0 = (s - 1) as f64 * sample_dt;
            let mut sys = PrescribedSystem::new(swimmer, reference)?;
            match (&mut dp, opts.integrator) {
                (Some(dp), _) => {
                    dp.integrate(&mut sys, t0, &mut body, t)?;
                }
                (None, Integrator::Rk4 { dt }) => {
                    let steps = (sample_dt / dt).ceil().max(1.0) as usize;
                    rk4.integrate(&mut sys, t0, &mut body, sample_dt / steps as f64, steps)?;
                }
                _ => unreachable!("adaptive integrator without workspace"),
            }
        }
        // Record the sample.
        reference.eval(t, &mut a, &mut ad, &mut add);
        let (z, zdot, u) = prescribed_motion(swimmer, t, &body, &a, &ad, &add)?;
        let pw = swimmer.power(t, &z, &zdot, &u)?;
        let pos = swimmer.link_positions(&z)?;
        traj.time.push(t);
        traj.head_pose.push([z[n - 1], z[n], z[n + 1]]);
        traj.head_velocity.push([zdot[n - 1], zdot[n], zdot[n + 1]]);
        for i in 0..n {
            traj.link_pose.extend([z[i], pos[i][0], pos[i][1]]);
        }
        if let Some(v) = swimmer.flow().vessel() {
            let l = swimmer.links();
            let pose = &traj.link_pose[traj.link_pose.len() - 3 * n..];
            traj.wall_clearance
                .push(v.chain_clearance(pose, &l.length, &l.radius));
        }
        traj.alpha.extend_from_slice(&a);
        traj.alphadot.extend_from_slice(&ad);
        traj.torque.extend_from_slice(&u);
        traj.joint_power.extend_from_slice(&pw.joint);
        traj.dissipated_power.push(pw.dissipated);
        if traj
            .head_pose
            .last()
            .is_some_and(|h| h.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::Numerical(format!("non-finite head pose at t = {t}")));
        }
    }
    let mut summary = summarize(&traj, first_measured, period, swimmer.body_length(), nj);
    summary.wall_contact_time = first_contact(&traj.time, &traj.wall_clearance);
    Ok((traj, summary))
}

/// Measures a trajectory from sample `first` to the end.
pub fn summarize(
    traj: &Trajectory,
    first: usize,
    period: f64,
    body_length: f64,
    nj: usize,
) -> SwimSummary {
    let last = traj.time.len() - 1;
    let duration = traj.time[last] - traj.time[first];
    let (h0, h1) = (traj.head_pose[first], traj.head_pose[last]);
    let dx = h1[1] - h0[1];
    let dy = h1[2] - h0[2];
    let mean_speed = (dx * dx + dy * dy).sqrt() / duration;
    // Circular mean of the head angle over the measured samples.
    let (mut sc, mut ss) = (0.0, 0.0);
    for h in &traj.head_pose[first..last] {
        sc += h[0].cos();
        ss += h[0].sin();
    }
    let heading = ss.atan2(sc);
    let forward_speed = (dx * heading.cos() + dy * heading.sin()) / duration;
    let m = (last - first).max(1) as f64;
    let mean_joint_power = (first..last)
        .map(|s| traj.joint_power[s * nj..(s + 1) * nj].iter().sum::<f64>())
        .sum::<f64>()
        / m;
    let mean_dissipated_power = traj.dissipated_power[first..last].iter().sum::<f64>() / m;
    SwimSummary {
        mean_speed,
        forward_speed,
        net_displacement: [dx, dy],
        net_rotation: h1[0] - h0[0],
        period,
        periods_measured: duration / period,
        body_length,
        speed_body_lengths: mean_speed / body_length,
        mean_joint_power,
        mean_dissipated_power,
        wall_contact_time: None,
    }
}

/// A torque-driven rollout, row-major: `state` is (K+1) x state_dim, the
/// power arrays have one row per control interval, taken at its start.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub struct TorqueTrajectory {
    /// Times of the states (s), K+1.
    pub time: Vec<f64>,
    /// States at the interval boundaries, (K+1) x state_dim.
    pub state: Vec<f64>,
    /// Joint power u_k alphadot_k at each interval's start (W), K x (N-1).
    pub joint_power: Vec<f64>,
    /// Fluid dissipation at each interval's start (W), K.
    pub dissipated_power: Vec<f64>,
    /// Wall clearance of the chain at each state (m), K+1; empty unless the
    /// fluid is a vessel.
    pub wall_clearance: Vec<f64>,
    /// First wall contact time (s), interpolated between the states; `None`
    /// without contact or vessel.
    pub wall_contact_time: Option<f64>,
}

/// Advances the torque-driven `state` in place by `n_steps` RK4 steps of
/// `h` s from time `t` with the joint torques `torque` (N m) held. Refuses a
/// wrong `torque` length or more than [`crate::integrate::MAX_STEPS_PER_CALL`]
/// steps, naming the argument.
pub fn step_torque(
    swimmer: &mut Swimmer,
    state: &mut [f64],
    torque: &[f64],
    t: f64,
    h: f64,
    n_steps: usize,
) -> Result<()> {
    crate::integrate::check_work("n_steps", n_steps as f64, "this call")?;
    let nj = swimmer.n_joints();
    if torque.len() != nj {
        return Err(Error::input(
            "torque",
            format!("expected {nj} values, got {}", torque.len()),
        ));
    }
    let mut rk = Rk4::new(state.len());
    let mut sys = TorqueSystem { swimmer, torque };
    rk.integrate(&mut sys, t, state, h, n_steps).map(|_| ())
}

/// Runs the torque-driven dynamics from `state` under a torque schedule:
/// `torques` holds K rows of N-1 torques (N m), row k held for `substeps`
/// RK4 steps of `dt` (zero-order hold, as a controller would apply them).
pub fn run_torque(
    swimmer: &mut Swimmer,
    state: &[f64],
    torques: &[f64],
    substeps: usize,
    dt: f64,
) -> Result<TorqueTrajectory> {
    let dim = swimmer.state_dim();
    let n = swimmer.n_links();
    let nj = n - 1;
    crate::swimmer::check_len("state", state, dim)?;
    if !torques.len().is_multiple_of(nj) {
        return Err(Error::input(
            "torques",
            format!(
                "length {} is not a multiple of the {nj} joints",
                torques.len()
            ),
        ));
    }
    if let Some(i) = torques.iter().position(|v| !v.is_finite()) {
        return Err(Error::input(
            "torques",
            format!("element {i} is not finite"),
        ));
    }
    if !(dt.is_finite() && dt > 0.0) || substeps == 0 {
        return Err(Error::input("dt/substeps", "need dt > 0 and substeps >= 1"));
    }
    let k = torques.len() / nj;
    crate::integrate::check_work("torques", (k * substeps) as f64, "K rows x substeps")?;
    let mut out = TorqueTrajectory::default();
    let mut y = state.to_vec();
    let mut dy = vec![0.0; dim];
    let mut rk = Rk4::new(dim);
    out.time.push(0.0);
    out.state.extend_from_slice(&y);
    record_clearance(swimmer, &y[..n + 2], &mut out.wall_clearance)?;
    for row in 0..k {
        let u = &torques[row * nj..(row + 1) * nj];
        let t0 = row as f64 * substeps as f64 * dt;
        swimmer.torque_rhs(t0, &y, u, &mut dy)?;
        let zdot = match swimmer.model() {
            Model::LowRe => &dy[..n + 2],
            Model::MediumRe => &y[n + 2..],
        };
        let p = swimmer.power(t0, &y[..n + 2], zdot, u)?;
        out.joint_power.extend_from_slice(&p.joint);
        out.dissipated_power.push(p.dissipated);
        let mut sys = TorqueSystem { swimmer, torque: u };
        let t1 = rk.integrate(&mut sys, t0, &mut y, dt, substeps)?;
        out.time.push(t1);
        out.state.extend_from_slice(&y);
        record_clearance(swimmer, &y[..n + 2], &mut out.wall_clearance)?;
    }
    out.wall_contact_time = first_contact(&out.time, &out.wall_clearance);
    Ok(out)
}

/// Appends the chain's wall clearance at z if the swimmer is in a vessel.
fn record_clearance(swimmer: &Swimmer, z: &[f64], out: &mut Vec<f64>) -> Result<()> {
    if let Some(v) = swimmer.flow().vessel() {
        let pos = swimmer.link_positions(z)?;
        let pose: Vec<f64> = pos
            .iter()
            .enumerate()
            .flat_map(|(i, p)| [z[i], p[0], p[1]])
            .collect();
        let l = swimmer.links();
        out.push(v.chain_clearance(&pose, &l.length, &l.radius));
    }
    Ok(())
}

pub(crate) use crate::swimmer::prescribed_motion;

/// Most RK4 steps of one prescribed-shape run (1e7: about 15 minutes of the
/// 6-link robot at 95 us a step, which solves the body balances every stage).
pub const MAX_PRESCRIBED_STEPS: f64 = 1e7;

/// Most trajectory samples x links one prescribed-shape run may record (5e7,
/// about 1 GB of trajectory arrays).
pub const MAX_SAMPLE_VALUES: f64 = 5e7;

/// Most fixed steps per beat period of a prescribed-shape run (1e6): the step
/// size floor relative to the period.
pub const MAX_STEPS_PER_PERIOD: f64 = 1e6;

/// Checks the size of a prescribed-shape run ([`run_prescribed`])
/// of a reference with `period` (s) on `n_links` links before it starts: at
/// least one measured sample after the transient (else `mean_speed` would be
/// 0/0), at most [`MAX_SAMPLE_VALUES`] recorded values, a step `dt` (fixed
/// RK4) of at least `period / MAX_STEPS_PER_PERIOD` and at most
/// [`MAX_PRESCRIBED_STEPS`] steps in all. Each failure names the argument.
pub fn check_prescribed(opts: &RunOptions, period: f64, n_links: usize) -> Result<()> {
    use crate::error::fmt_num;
    if !(period.is_finite() && period > 0.0) {
        return Err(Error::input(
            "reference",
            format!(
                "its period must be a finite number > 0, got {}",
                fmt_num(period)
            ),
        ));
    }
    for (field, v) in [
        ("periods", opts.periods),
        ("transient_periods", opts.transient_periods),
    ] {
        if !v.is_finite() {
            return Err(Error::input(field, format!("must be finite, got {v}")));
        }
    }
    let spp = opts.samples_per_period as f64;
    let total = (opts.periods * spp).round();
    let first = (opts.transient_periods * spp).round();
    if opts.periods > 0.0 && opts.transient_periods >= 0.0 && total <= first {
        return Err(Error::input(
            "transient_periods",
            format!(
                "leaves no measured sample: periods - transient_periods = {} must be at least one sample interval, 1/samples_per_period = {}",
                fmt_num(opts.periods - opts.transient_periods),
                fmt_num(1.0 / spp)
            ),
        ));
    }
    if total * n_links as f64 > MAX_SAMPLE_VALUES {
        return Err(Error::input(
            "periods",
            format!(
                "periods x samples_per_period x n_links = {} exceeds the limit of {:.0e} recorded values; lower periods or samples_per_period",
                fmt_num(total * n_links as f64),
                MAX_SAMPLE_VALUES
            ),
        ));
    }
    if let Integrator::Rk4 { dt } = opts.integrator {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::input(
                "dt",
                format!("must be a finite number > 0, got {}", fmt_num(dt)),
            ));
        }
        let floor = period / MAX_STEPS_PER_PERIOD;
        if dt < floor {
            return Err(Error::input(
                "dt",
                format!(
                    "must be at least period / {:.0e} = {} s (the step size floor relative to the period {} s), got {}",
                    MAX_STEPS_PER_PERIOD,
                    fmt_num(floor),
                    fmt_num(period),
                    fmt_num(dt)
                ),
            ));
        }
        let sample_dt = period / spp.max(1.0);
        let steps = total * (sample_dt / dt).ceil().max(1.0);
        if steps.is_nan() || steps > MAX_PRESCRIBED_STEPS {
            return Err(Error::input(
                "periods",
                format!(
                    "this run needs {} RK4 steps (periods x period / dt), more than the limit of {:.0e} per run; lower periods or raise dt",
                    fmt_num(steps),
                    MAX_PRESCRIBED_STEPS
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prescribed_runs_without_a_measured_sample_or_endless_are_refused() {
        let mut o = RunOptions {
            periods: 2.0,
            transient_periods: 1.99,
            ..Default::default()
        };
        let e = check_prescribed(&o, 2.0, 7).unwrap_err();
        assert!(e.to_string().contains("`transient_periods`"), "{e}");
        o.transient_periods = 1.0;
        assert!(check_prescribed(&o, 2.0, 7).is_ok());
        let e = check_prescribed(&o, 2e6, 7).unwrap_err();
        assert!(e.to_string().contains("`dt`"), "{e}");
        o.periods = 1e4;
        let e = check_prescribed(&o, 2.0, 7).unwrap_err();
        assert!(e.to_string().contains("`periods`"), "{e}");
    }
}
