//! Closed-loop joint tracking runs: the robot's actuated joints follow a
//! [`JointReference`] through the sampled [`ClosedLoop`] for a given
//! duration; the runner records the trace and measures ITAE and IAE per
//! joint [4.36-4.37], the mechanical, electrical and propulsive power and the
//! efficiency [6.1].

use serde::Serialize;

use super::closed_loop::ClosedLoop;
use super::spec::ControllerSpec;
use crate::actuator::Actuator;
use crate::error::{Error, Result, require_non_negative, require_positive};
use crate::swimmer::Swimmer;
use crate::waveform::JointReference;

/// Options of a tracking run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackingOptions {
    /// Simulated time (s), > 0.
    pub duration: f64,
    /// Controller sample time (s), > 0. The default 0.1 ms resolves the DC motor's
    /// mechanical time constant (reflected inertia over damping, ~0.3-2 ms): at 1 ms
    /// the thesis's gains make the sampled loop chatter between the voltage limits.
    pub ts: f64,
    /// Physics step (s), > 0; each sample takes ceil(ts / dt) RK4 steps.
    pub dt: f64,
    /// Leading time excluded from the power and speed averages (s), in [0, duration).
    pub transient: f64,
    /// Start with the joints at the reference (true) or straight (false).
    pub start_at_reference: bool,
    /// Initial head angle (rad).
    pub theta0: f64,
}

impl Default for TrackingOptions {
    fn default() -> Self {
        TrackingOptions {
            duration: 10.0,
            ts: 1e-4,
            dt: 1e-4,
            transient: 2.0,
            start_at_reference: true,
            theta0: 0.0,
        }
    }
}

/// Sampled signals of a tracking run (row-major, samples x joints).
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub struct TrackingTrace {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Joint angles (rad).
    pub alpha: Vec<f64>,
    /// Reference joint angles (rad).
    pub alpha_ref: Vec<f64>,
    /// Controller command per joint (N m, V or servo input).
    pub command: Vec<f64>,
    /// Joint torque per joint (N m).
    pub torque: Vec<f64>,
    /// Motor current per joint (A; zero without a motor).
    pub current: Vec<f64>,
    /// Total electrical power V I (W; zero without a motor).
    pub electrical_power: Vec<f64>,
    /// Total mechanical joint power sum u alphadot (W).
    pub joint_power: Vec<f64>,
    /// Copper plus rotor damping losses of the motors (W).
    pub motor_losses: Vec<f64>,
    /// Rate of change of the motors' kinetic energy, joint side, sum J_ref alphadot alphaddot (W).
    pub rotor_power: Vec<f64>,
    /// Power dissipated in the fluid (W).
    pub dissipated_power: Vec<f64>,
    /// Power dissipated in the joint dampers (W).
    pub damper_power: Vec<f64>,
    /// Head pose (theta, x, y).
    pub head_pose: Vec<[f64; 3]>,
}

/// What a tracking run measured.
#[derive(Debug, Clone, Serialize, PartialEq, serde::Deserialize)]
pub struct TrackingSummary {
    /// Controller name.
    pub controller: String,
    /// Actuator name.
    pub actuator: String,
    /// ITAE = int t |e| dt per joint (rad s^2), index 0 the joint nearest the tail tip.
    pub itae: Vec<f64>,
    /// IAE = int |e| dt per joint (rad s).
    pub iae: Vec<f64>,
    /// Largest |e| per joint after the transient (rad).
    pub max_abs_error: Vec<f64>,
    /// Mean electrical power sum V I after the transient (W; 0 without motors).
    pub mean_electrical_power: f64,
    /// Mean mechanical joint power sum u alphadot after the transient (W).
    pub mean_joint_power: f64,
    /// Propulsive power c_par,head U^2: towing the head at the mean forward speed U (W).
    pub propulsive_power: f64,
    /// Efficiency [6.1]: propulsive power / mean electrical power (0 without motors).
    pub efficiency: f64,
    /// Net head speed after the transient (m/s).
    pub mean_speed: f64,
    /// Speed along the mean heading, head first positive (m/s).
    pub forward_speed: f64,
}

fn validate(opts: &TrackingOptions) -> Result<()> {
    require_positive("duration", opts.duration)?;
    require_positive("ts", opts.ts)?;
    require_positive("dt", opts.dt)?;
    require_non_negative("transient", opts.transient)?;
    if opts.transient >= opts.duration {
        return Err(Error::config(
            "transient",
            format!(
                "must be below duration = {}, got {}",
                opts.duration, opts.transient
            ),
        ));
    }
    if opts.duration / opts.ts > 1e8 {
        return Err(Error::config("ts", "more than 1e8 controller samples"));
    }
    if !opts.theta0.is_finite() {
        return Err(Error::config("theta0", "must be finite"));
    }
    Ok(())
}

fn actuator_name(a: &Actuator) -> &'static str {
    match a {
        Actuator::Torque => "torque",
        Actuator::Servo(_) => "servo",
        Actuator::DcMotor(_) => "dc",
    }
}

/// Runs the closed loop and measures it. PFL needs the torque actuator; the
/// servo needs every joint actuated.
pub fn run_tracking(
    swimmer: &mut Swimmer,
    reference: &dyn JointReference,
    spec: &ControllerSpec,
    actuator: Actuator,
    opts: &TrackingOptions,
) -> Result<(TrackingTrace, TrackingSummary)> {
    validate(opts)?;
    let n = swimmer.n_links();
    let nj = n - 1;
    let mut cl = ClosedLoop::new(
        swimmer,
        reference,
        spec,
        actuator,
        opts.ts,
        opts.dt,
        opts.start_at_reference,
        opts.theta0,
        [0.0, 0.0],
    )?;
    let samples = (opts.duration / opts.ts).round() as usize;
    let mut trace = TrackingTrace::default();
    let (mut itae, mut iae, mut emax) = (vec![0.0; nj], vec![0.0; nj], vec![0.0f64; nj]);
    for s in 0..=samples {
        let t = s as f64 * opts.ts;
        let smp = cl.sample(swimmer, reference, t)?;
        let e = &smp.error;
        // Errors are integrated over the whole run (rectangle rule at the samples).
        if s < samples {
            for k in 0..nj {
                itae[k] += t * e[k].abs() * opts.ts;
                iae[k] += e[k].abs() * opts.ts;
            }
        }
        if t >= opts.transient {
            for k in 0..nj {
                emax[k] = emax[k].max(e[k].abs());
            }
        }
        trace.time.push(t);
        trace.alpha.extend_from_slice(&smp.alpha);
        trace.alpha_ref.extend_from_slice(&smp.alpha_ref);
        trace.command.extend_from_slice(&smp.command);
        trace.torque.extend_from_slice(&smp.torque);
        trace.current.extend_from_slice(&smp.current);
        trace.electrical_power.push(smp.electrical_power);
        trace.joint_power.push(smp.joint_power);
        trace.motor_losses.push(smp.motor_losses);
        trace.rotor_power.push(smp.rotor_power);
        trace.dissipated_power.push(smp.dissipated_power);
        trace.damper_power.push(smp.damper_power);
        trace.head_pose.push(smp.head_pose);
        if s == samples {
            break;
        }
        cl.step(swimmer, t)?;
    }
    let summary = summarize(
        &trace,
        opts,
        swimmer.links().c_par[n - 1],
        spec.name(),
        actuator_name(&actuator),
        (itae, iae, emax),
        cl.has_motor(),
    );
    Ok((trace, summary))
}

fn summarize(
    trace: &TrackingTrace,
    opts: &TrackingOptions,
    c_par_head: f64,
    controller: &str,
    actuator: &str,
    (itae, iae, max_abs_error): (Vec<f64>, Vec<f64>, Vec<f64>),
    has_motor: bool,
) -> TrackingSummary {
    let first = trace
        .time
        .iter()
        .position(|&t| t >= opts.transient)
        .unwrap_or(0);
    let last = trace.time.len() - 1;
    let m = (last - first).max(1) as f64;
    let mean = |v: &[f64]| v[first..last].iter().sum::<f64>() / m;
    let duration = trace.time[last] - trace.time[first];
    let (h0, h1) = (trace.head_pose[first], trace.head_pose[last]);
    let (dx, dy) = (h1[1] - h0[1], h1[2] - h0[2]);
    let (mut sc, mut ss) = (0.0, 0.0);
    for hp in &trace.head_pose[first..last] {
        sc += hp[0].cos();
        ss += hp[0].sin();
    }
    let heading = ss.atan2(sc);
    let forward_speed = (dx * heading.cos() + dy * heading.sin()) / duration;
    let mean_electrical_power = if has_motor {
        mean(&trace.electrical_power)
    } else {
        0.0
    };
    let propulsive_power = c_par_head * forward_speed * forward_speed;
    TrackingSummary {
        controller: controller.to_string(),
        actuator: actuator.to_string(),
        itae,
        iae,
        max_abs_error,
        mean_electrical_power,
        mean_joint_power: mean(&trace.joint_power),
        propulsive_power,
        efficiency: if has_motor && mean_electrical_power > 0.0 {
            propulsive_power / mean_electrical_power
        } else {
            0.0
        },
        mean_speed: (dx * dx + dy * dy).sqrt() / duration,
        forward_speed,
    }
}
