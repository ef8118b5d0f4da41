//! The full nested controller (MODEL.md section 6, thesis Figure 4.11): the
//! guidance loops drive the 6-link robot through torque-driven joint loops
//! (projection discretization [4.13]), checked against the prescribed-shape
//! (ideal servo) runs and the motors' power balance.

use flagellum_core::actuator::{Actuator, DcMotor};
use flagellum_core::config::{RobotConfig, builtin};
use flagellum_core::follow::{FollowConfig, FollowResult, run_follow, run_follow_torque};
use flagellum_core::guidance::PathSpec;
use flagellum_core::joint_control::ControllerSpec;
use flagellum_core::waveform::Discretization;

fn six_link() -> RobotConfig {
    let mut r = builtin("six_link").unwrap();
    r.waveform.discretization = Discretization::Projection;
    r
}

fn follow_cfg(points: Vec<[f64; 2]>, t_max: f64) -> FollowConfig {
    FollowConfig {
        path: PathSpec::Waypoints(points),
        t_max,
        ..Default::default()
    }
}

/// Largest distance between the head positions of two runs at the same control samples (m).
fn max_head_gap(a: &FollowResult, b: &FollowResult) -> f64 {
    a.record
        .head_pose
        .iter()
        .zip(&b.record.head_pose)
        .map(|(p, q)| (p[1] - q[1]).hypot(p[2] - q[2]))
        .fold(0.0, f64::max)
}

fn report(name: &str, r: &FollowResult) {
    let m = &r.metrics;
    println!(
        "{name}: reached {}/{} in {:.2} s, mean|e| {:.4} m, max|e| {:.4} m, energy {:.4e} J, \
         dissipated {:.4e} J, electrical {:?} J, swum {:.3} m",
        m.reached,
        m.total,
        m.time,
        m.mean_abs_cross_track,
        m.max_abs_cross_track,
        m.energy,
        m.dissipated_energy,
        m.electrical_energy,
        m.path_length_swum
    );
}

#[test]
fn stiff_pfl_loop_reproduces_the_prescribed_shape_run() {
    // At low Re, PFL with the torque actuator makes each joint error obey
    // edot = -K_p e between samples, the held torque adding O(ts) per sample:
    // at K_p = 200 /s and ts = 0.1 ms the joints stay within ~1e-6 rad of the
    // reference, so the head (0.3 m body) should stay within ~1e-6 m of the
    // ideal-servo run. Asserted: 1e-5 m, the same waypoint times.
    let robot = six_link();
    let spec = ControllerSpec::Pfl { kp: 200.0, kd: 0.0 };
    let cfg = follow_cfg(vec![[0.0, 0.0], [0.3, 0.0]], 30.0);
    let ideal = run_follow(&robot, &cfg).unwrap();
    let torque = run_follow_torque(&robot, &cfg, &spec, Actuator::Torque, 1e-4).unwrap();
    report("ideal", &ideal);
    report("pfl", &torque);
    let gap = max_head_gap(&ideal, &torque);
    println!("max head gap {gap:.3e} m");
    assert!(ideal.metrics.completed && torque.metrics.completed);
    assert_eq!(ideal.record.time.len(), torque.record.time.len());
    assert!(gap < 1e-5, "head gap {gap} m");
    assert!((ideal.metrics.time - torque.metrics.time).abs() < 1e-9);
    assert!(torque.metrics.electrical_energy.is_none());
    // Low Re: all joint work is dissipated in the fluid.
    let m = &torque.metrics;
    assert!((m.energy - m.dissipated_energy).abs() < 1e-9 * m.energy);
    // With phi_t held (tiny saturation) the sampled joint power is the same
    // signal in both runs: equal energies. (While phi_t ramps, the ideal loop
    // samples the power without the ramp's rate and the two differ by ~2 %.)
    let mut held = cfg.clone();
    held.guidance.heading.phi_max = 1e-9;
    held.t_max = 4.0;
    let ei = run_follow(&robot, &held).unwrap().metrics.energy;
    let et = run_follow_torque(&robot, &held, &spec, Actuator::Torque, 1e-4)
        .unwrap()
        .metrics
        .energy;
    println!("held phi_t: energy ideal {ei:.6e} J, pfl {et:.6e} J");
    assert!((ei - et).abs() < 1e-3 * ei, "{ei} vs {et}");
}

#[test]
fn pid_dc_motor_at_table_6_1_gains_follows_a_turning_path() {
    // Table 6.1's ITAE PID through the Table 5.2 DC motor tracks the joints to
    // ~3e-3 rad (0.35 % of the 0.8 rad amplitude; tests/joint_control.rs), so
    // speed and turning differ from the ideal servos at that order: ~1 mm over
    // the 0.35 m swum. Asserted: both complete, head within 5 mm throughout.
    let robot = six_link();
    let cfg = follow_cfg(vec![[0.0, 0.0], [0.2, 0.0], [0.4, 0.1]], 40.0);
    let ideal = run_follow(&robot, &cfg).unwrap();
    let m = DcMotor::default();
    let pid = run_follow_torque(
        &robot,
        &cfg,
        &ControllerSpec::thesis_pid(),
        Actuator::DcMotor(m),
        1e-4,
    )
    .unwrap();
    report("ideal", &ideal);
    report("pid+dc", &pid);
    let gap = max_head_gap(&ideal, &pid);
    println!("max head gap {gap:.3e} m");
    assert!(ideal.metrics.completed && pid.metrics.completed);
    assert_eq!(pid.metrics.reached, 2);
    assert!(gap < 5e-3, "head gap {gap} m");
    assert!((pid.metrics.time - ideal.metrics.time).abs() < 1.0);
    // The motors deliver the joint work through the gearbox and lose heat:
    // electrical energy > joint work / eta_g.
    let e = pid.metrics.electrical_energy.expect("motor energy");
    assert!(e > pid.metrics.energy / m.gear_efficiency, "{e} J");
}

/// docs/guidance.md section 4: Figure 6.7's path with the PID through DC
/// motors. About 6 min of CPU (3.2 million controller samples), so it is
/// `#[ignore]`d in `make test` and run by its own bounded step in `.ci/run`
/// (`make test-thesis`).
#[test]
#[ignore = "the thesis path takes ~6 min of CPU; `make test-thesis` (run by .ci/run)"]
fn thesis_path_with_pid_and_dc_motor() {
    let robot = six_link();
    let cfg = FollowConfig::default();
    let ideal = run_follow(&robot, &cfg).unwrap();
    let m = DcMotor::default();
    let pid = run_follow_torque(
        &robot,
        &cfg,
        &ControllerSpec::thesis_pid(),
        Actuator::DcMotor(m),
        1e-4,
    )
    .unwrap();
    report("ideal", &ideal);
    report("pid+dc", &pid);
    let gap = max_head_gap(&ideal, &pid);
    println!("max head gap {gap:.3e} m");
    // The PID tracks the joints to ~3e-3 rad, so the guidance sees the robot
    // of the ideal-servo run: every waypoint, the same time and joint work to
    // 1 % (measured 320.55 vs 319.50 s, 1.896 vs 1.897 J), the head within
    // 5 cm of the ideal run's over the 10.8 m swum (measured 2.5 cm).
    let (i, p) = (&ideal.metrics, &pid.metrics);
    assert!(i.completed && p.completed);
    assert_eq!((i.reached, p.reached), (i.total, p.total));
    assert!(
        (p.time - i.time).abs() < 0.01 * i.time,
        "{} vs {} s",
        p.time,
        i.time
    );
    assert!(
        (p.energy - i.energy).abs() < 0.01 * i.energy,
        "{} vs {} J",
        p.energy,
        i.energy
    );
    assert!(gap < 0.05, "head gap {gap} m");
    // The motors deliver the joint work through the gearbox and lose heat.
    let e = p.electrical_energy.expect("motor energy");
    assert!(e > p.energy / m.gear_efficiency, "{e} J");
}
