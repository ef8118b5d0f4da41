//! Tests of the motor actuation against the thesis loop.

use super::*;
use crate::actuator::Actuator;
use crate::config::builtin;
use crate::joint_control::{ClosedLoop, ControllerSpec};
use crate::waveform::{Discretization, WaveformReference};

/// The split integration against the thesis loop (the same PID and motor
/// model, every 0.1 ms sample integrated by 10 RK4 steps of the full
/// dynamics with the rotor rates as states): 2 s of the 6-link robot's
/// harmonic beat from rest on the reference, head and joints.
#[test]
fn split_integration_matches_the_thesis_loop() {
    let mut cfg = builtin("six_link").unwrap();
    cfg.waveform.discretization = Discretization::Projection;
    cfg.waveform.phi_t = 0.1;
    let mut sw = Swimmer::from_config(&cfg).unwrap();
    let reference = WaveformReference::new(&cfg.waveform, &sw.links().length).unwrap();
    let mut mc = MotorConfig::default();
    if let Ok(v) = std::env::var("BODY_DT") {
        mc.body_dt = v.parse().unwrap();
    }
    let spec: ControllerSpec = mc.pid.into();
    let (theta0, q) = (0.3, [0.1, -0.2]);
    let ts = mc.ts;
    let mut cl = ClosedLoop::new(
        &sw,
        &reference,
        &spec,
        Actuator::DcMotor(mc.dc_motor),
        ts,
        1e-5,
        true,
        theta0,
        q,
    )
    .unwrap();
    let mut fast_sw = Swimmer::from_config(&cfg).unwrap();
    let mut mj = MotorJoints::new(&fast_sw, &mc).unwrap();
    let mut shape = ShapeBuffers::new(sw.n_joints());
    shape.eval(&reference, 0.0);
    mj.restart(&shape.alpha, 0.0);
    let mut state = vec![theta0, q[0], q[1], 0.0, 0.0];
    let mut last = cl.sample(&mut sw, &reference, 0.0).unwrap();
    let (mut electrical, mut worst_pos, mut worst_ang, mut worst_joint) =
        (0.0, 0.0f64, 0.0f64, 0.0f64);
    let (h, per) = (0.05, 500);
    let mut src = &reference;
    for i in 0..40 {
        let t0 = i as f64 * h;
        for k in 0..per {
            electrical += last.electrical_power * ts;
            let t = t0 + k as f64 * ts;
            cl.step(&mut sw, t).unwrap();
            last = cl.sample(&mut sw, &reference, t + ts).unwrap();
        }
        mj.run(&mut fast_sw, &mut src, &mut state, t0, h).unwrap();
        let p = last.head_pose;
        if i % 8 == 0 || i == 39 {
            println!(
                "t {:.2}: head {:.2e} m {:.2e} rad",
                t0 + h,
                (p[1] - state[1]).hypot(p[2] - state[2]),
                p[0] - state[0]
            );
        }
        worst_ang = worst_ang.max((p[0] - state[0]).abs());
        worst_pos = worst_pos.max((p[1] - state[1]).hypot(p[2] - state[2]));
        for (a, b) in last.alpha.iter().zip(mj.joints().0) {
            worst_joint = worst_joint.max((a - b).abs());
        }
    }
    let tracking = last.error.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    let report = mj.report();
    println!("body steps {}", mj.body_steps());
    println!(
        "split vs thesis loop over 2 s: head {worst_pos:.2e} m, {worst_ang:.2e} rad, joints {worst_joint:.2e} rad \
         (tracking error {tracking:.2e} rad); electrical {:.6} vs {electrical:.6} J",
        report.electrical_energy
    );
    assert!(
        tracking > 1e-4,
        "the loops must track imperfectly to be compared: {tracking}"
    );
    assert!(worst_pos < 1e-5, "head position {worst_pos:e} m");
    assert!(worst_ang < 1e-5, "head angle {worst_ang:e} rad");
    assert!(worst_joint < 1e-5, "joint angles {worst_joint:e} rad");
    // The thesis loop's rectangle rule at the samples against the exact integral.
    assert!((report.electrical_energy / electrical - 1.0).abs() < 1e-2);
}

#[test]
fn exponential_step_constants_match_their_integrals() {
    // w' = -beta w + f0 + f1 s from w0, by fine RK4, against the closed form.
    for &(beta, tau) in &[(440.0, 1e-4), (440.0, 3e-5), (1e-2, 1e-4), (5e3, 2e-3)] {
        let st = ExpStep::new(beta, tau);
        let (w0, f0, f1) = (0.7, -3.0, 250.0);
        let f = |s: f64, y: [f64; 2]| [-beta * y[0] + f0 + f1 * s, y[0]];
        let (mut y, n) = ([w0, 0.0], 20_000);
        let dh = tau / n as f64;
        for i in 0..n {
            let s = i as f64 * dh;
            let k1 = f(s, y);
            let k2 = f(
                s + dh / 2.0,
                [y[0] + dh / 2.0 * k1[0], y[1] + dh / 2.0 * k1[1]],
            );
            let k3 = f(
                s + dh / 2.0,
                [y[0] + dh / 2.0 * k2[0], y[1] + dh / 2.0 * k2[1]],
            );
            let k4 = f(s + dh, [y[0] + dh * k3[0], y[1] + dh * k3[1]]);
            for j in 0..2 {
                y[j] += dh / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        let w = st.e * w0 + st.p1 * f0 + st.p2 * f1;
        let a = st.p1 * w0 + st.p2 * f0 + st.p3 * f1;
        assert!(
            (w - y[0]).abs() < 1e-10 * (1.0 + y[0].abs()),
            "beta {beta}: w {w} vs {}",
            y[0]
        );
        assert!(
            (a - y[1]).abs() < 1e-12 + 1e-9 * y[1].abs(),
            "beta {beta}: alpha {a} vs {}",
            y[1]
        );
    }
}

#[test]
fn bad_motor_config_names_the_field() {
    let field = |c: MotorConfig| match c.validate("motor") {
        Err(Error::InvalidConfig { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let c = MotorConfig {
        ts: 0.0,
        ..MotorConfig::default()
    };
    assert_eq!(field(c), "motor.ts");
    let mut c = MotorConfig::default();
    c.dc_motor.v_max = -1.0;
    assert_eq!(field(c), "motor.dc_motor.v_max");
    let mut c = MotorConfig::default();
    c.pid.kp = -1.0;
    assert_eq!(field(c), "motor.pid.kp");
    let c = MotorConfig {
        body_dt: 1e-5,
        ..MotorConfig::default()
    };
    assert_eq!(field(c), "motor.body_dt");
    let mut c = MotorConfig::default();
    c.dc_motor.rotor_inertia = 0.0;
    c.dc_motor.gear_inertia = 0.0;
    assert_eq!(field(c), "motor.dc_motor.rotor_inertia");
}
