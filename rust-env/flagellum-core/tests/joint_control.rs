//! Closed-loop joint tracking through actuators: PFL error dynamics, DC-motor
//! power balance, and tracking of the thesis's waveform.

#![allow(clippy::needless_range_loop)]
mod common;

use flagellum_core::actuator::{Actuator, DcMotor, Servo};
use flagellum_core::config::{Model, builtin};
use flagellum_core::joint_control::{ControllerSpec, TrackingOptions, run_tracking};
use flagellum_core::swimmer::Swimmer;
use flagellum_core::waveform::WaveformReference;

fn robot(model: Model) -> (Swimmer, WaveformReference) {
    let mut cfg = builtin("six_link").unwrap();
    cfg.model = model;
    let sw = Swimmer::from_config(&cfg).unwrap();
    let wave = WaveformReference::new(&cfg.waveform, &sw.links().length).unwrap();
    (sw, wave)
}

#[test]
fn pfl_medium_re_error_follows_critically_damped_dynamics() {
    // e'' + K_d e' + K_p e = 0 with K_p = w^2, K_d = 2 w; start straight at rest.
    let (mut sw, wave) = robot(Model::MediumRe);
    let w = 8.0;
    let spec = ControllerSpec::Pfl {
        kp: w * w,
        kd: 2.0 * w,
    };
    let opts = TrackingOptions {
        duration: 1.5,
        ts: 5e-4,
        dt: 5e-4,
        transient: 0.5,
        start_at_reference: false,
        theta0: 0.0,
    };
    let (tr, _) = run_tracking(&mut sw, &wave, &spec, Actuator::Torque, &opts).unwrap();
    let nj = 6;
    let (mut a, mut ad, mut add) = (vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]);
    use flagellum_core::waveform::JointReference;
    wave.eval(0.0, &mut a, &mut ad, &mut add);
    let mut worst: f64 = 0.0;
    let scale = a.iter().chain(&ad).fold(0.0f64, |m, v| m.max(v.abs()));
    for (s, &t) in tr.time.iter().enumerate() {
        for k in 0..nj {
            let (e0, ed0) = (a[k], ad[k]);
            let exact = (e0 + (ed0 + w * e0) * t) * (-w * t).exp();
            let e = tr.alpha_ref[s * nj + k] - tr.alpha[s * nj + k];
            worst = worst.max((e - exact).abs());
        }
    }
    println!("PFL medium Re: max |e - e_linear| = {worst:.2e} (scale {scale:.3})");
    assert!(worst < 0.01 * scale, "{worst}");
}

#[test]
fn pfl_low_re_error_decays_exponentially() {
    let (mut sw, wave) = robot(Model::LowRe);
    let kp = 10.0;
    let opts = TrackingOptions {
        duration: 1.0,
        ts: 5e-4,
        dt: 5e-4,
        transient: 0.5,
        start_at_reference: false,
        theta0: 0.0,
    };
    let (tr, sum) = run_tracking(
        &mut sw,
        &wave,
        &ControllerSpec::Pfl { kp, kd: 0.0 },
        Actuator::Torque,
        &opts,
    )
    .unwrap();
    let nj = 6;
    let mut worst: f64 = 0.0;
    let e0: Vec<f64> = (0..nj).map(|k| tr.alpha_ref[k] - tr.alpha[k]).collect();
    for (s, &t) in tr.time.iter().enumerate() {
        for k in 0..nj {
            let e = tr.alpha_ref[s * nj + k] - tr.alpha[s * nj + k];
            worst = worst.max((e - e0[k] * (-kp * t).exp()).abs());
        }
    }
    let scale = e0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!(
        "PFL low Re: max |e - e0 exp(-kp t)| = {worst:.2e} (scale {scale:.3}), IAE {:?}",
        sum.iae
    );
    assert!(worst < 0.01 * scale, "{worst}");
}

#[test]
fn dc_motor_power_balance_and_pid_tracking() {
    // Electrical in = copper + rotor damping + (fluid + joint damper dissipation +
    // rotor kinetic power) / eta_g: the fluid part comes from the engine's power budget
    // of the motion the coupled motor produced (the rotors are the only inertia at low Re).
    let (mut sw, wave) = robot(Model::LowRe);
    let opts = TrackingOptions {
        duration: 3.0,
        ts: 1e-4,
        dt: 1e-4,
        transient: 2.0,
        start_at_reference: true,
        theta0: 0.0,
    };
    let m = DcMotor::default();
    let (tr, sum) = run_tracking(
        &mut sw,
        &wave,
        &ControllerSpec::thesis_pid(),
        Actuator::DcMotor(m),
        &opts,
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for s in 0..tr.time.len() {
        let rhs = tr.motor_losses[s]
            + (tr.dissipated_power[s] + tr.damper_power[s] + tr.rotor_power[s]) / m.gear_efficiency;
        worst = worst.max((tr.electrical_power[s] - rhs).abs());
        // joint power = fluid dissipation (no springs at low Re)
        assert!((tr.joint_power[s] - tr.dissipated_power[s] - tr.damper_power[s]).abs() < 1e-9);
    }
    assert!(
        worst < 1e-9 * sum.mean_electrical_power.max(1.0),
        "power balance off by {worst} W"
    );
    assert!(tr.command.iter().all(|v| v.abs() <= 5.0));
    // Tracking: errors well below the joint amplitude (~0.3-0.6 rad), forward swimming.
    let amp = tr.alpha_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!(
        "PID+DC: ITAE {:?}\nIAE {:?}\nmax|e| {:?}, amp {amp:.3}",
        sum.itae, sum.iae, sum.max_abs_error
    );
    println!(
        "P_e {:.3} W, P_joint {:.3e} W, P_prop {:.3e} W, eta {:.3e}, U {:.4} m/s",
        sum.mean_electrical_power,
        sum.mean_joint_power,
        sum.propulsive_power,
        sum.efficiency,
        sum.forward_speed
    );
    assert!(sum.max_abs_error.iter().all(|e| *e < 0.1 * amp));
    assert!(sum.forward_speed > 0.0);
    assert!(sum.mean_electrical_power > sum.mean_joint_power);
}

#[test]
fn servo_and_pdmu_track() {
    let (mut sw, wave) = robot(Model::LowRe);
    let opts = TrackingOptions {
        duration: 2.0,
        ts: 1e-4,
        dt: 1e-4,
        transient: 1.0,
        start_at_reference: true,
        theta0: 0.0,
    };
    let servo = Actuator::Servo(Servo {
        gain: 1.0,
        tau: 0.02,
    });
    let pd = ControllerSpec::PdMuGl {
        kp: 40.0,
        kd: 2.0,
        mu: 0.8,
        window: 500,
    };
    let (_, s) = run_tracking(&mut sw, &wave, &pd, servo, &opts).unwrap();
    println!("PDmu+servo max|e| {:?}", s.max_abs_error);
    assert!(s.max_abs_error.iter().all(|e| *e < 0.1));
    let (_, s2) = run_tracking(
        &mut sw,
        &wave,
        &ControllerSpec::thesis_pdmu(),
        Actuator::DcMotor(DcMotor::default()),
        &opts,
    )
    .unwrap();
    println!(
        "PDmu+DC max|e| {:?} P_e {}",
        s2.max_abs_error, s2.mean_electrical_power
    );
    assert!(s2.max_abs_error.iter().all(|e| *e < 0.1));
}

#[test]
fn bad_combinations_are_errors() {
    let (mut sw, wave) = robot(Model::LowRe);
    let opts = TrackingOptions::default();
    let pfl = ControllerSpec::Pfl { kp: 1.0, kd: 0.0 };
    assert!(
        run_tracking(
            &mut sw,
            &wave,
            &pfl,
            Actuator::DcMotor(DcMotor::default()),
            &opts
        )
        .is_err()
    );
    let bad = TrackingOptions { ts: 0.0, ..opts };
    assert!(
        run_tracking(
            &mut sw,
            &wave,
            &ControllerSpec::thesis_pid(),
            Actuator::Torque,
            &bad
        )
        .is_err()
    );
    assert!(Actuator::from_name("hydraulic").is_err());
}
