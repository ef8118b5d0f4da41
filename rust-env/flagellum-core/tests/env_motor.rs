//! Motor actuation of the path tasks (issue 18): the joints track the ideal
//! references through the thesis's PID (Table 6.1) and geared DC motors
//! (Table 5.2). Checked against independent expectations: stiffer loops with
//! a larger supply converge to the ideal servos (a PID's tracking error falls
//! with its gains), the motors' power balance closes (electrical = copper and
//! rotor losses + rotor kinetic energy + joint work / eta_g, the terms from
//! different computations), and the thesis path through the env stays near
//! the ideal-servo run at the electrical cost docs/guidance.md section 4
//! measured with the guidance loops' own motor loop. The split integration
//! against the thesis loop itself is `drive/motor.rs`'s unit test.

use flagellum_core::config::builtin;
use flagellum_core::drive::{JointLevel, MotorConfig, MotorJoints, PrescribedLoop};
use flagellum_core::env::{
    ActionMode, Actuation, PathConfig, PathEnv, PathFollowingConfig, path_info_index,
};
use flagellum_core::guidance::{GaitCommand, InnerLoop};
use flagellum_core::waveform::{Discretization, WaveShape};
use rand::{RngExt, SeedableRng};

fn info(env: &PathEnv, key: &str) -> f64 {
    env.info()[path_info_index(key)]
}

/// Head poses (theta, x, y) and the joint angles after each of `n` seeded
/// random decisions; the summed (electrical energy, joint work).
fn random_run(cfg: PathFollowingConfig, n: usize) -> (Vec<[f64; 3]>, Vec<Vec<f32>>, f64, f64) {
    let mut env = PathEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(5), &mut obs).unwrap();
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
    let (mut poses, mut joints, mut elec, mut work) = (vec![], vec![], 0.0, 0.0);
    for _ in 0..n {
        let a: Vec<f32> = (0..env.action_dim())
            .map(|_| rng.random_range(-1.0f32..=1.0))
            .collect();
        let o = env.step(&a, &mut obs).unwrap();
        assert!(!o.terminated, "{:?}", env.failure_message());
        poses.push(["theta_head", "x_position", "y_position"].map(|k| info(&env, k)));
        joints.push(obs[16..16 + 6].to_vec());
        elec += info(&env, "electrical_energy");
        work += info(&env, "joint_energy");
    }
    (poses, joints, elec, work)
}

fn worst(a: &[[f64; 3]], b: &[[f64; 3]]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(p, t), (x, y)| {
        (
            p.max((x[1] - y[1]).hypot(x[2] - y[2])),
            t.max((x[0] - y[0]).abs()),
        )
    })
}

fn joint_cfg() -> PathFollowingConfig {
    PathFollowingConfig {
        action_mode: ActionMode::Joint,
        joint_max: 0.5,
        corridor: 100.0,
        max_episode_steps: 0,
        ..PathFollowingConfig::default()
    }
}

#[test]
fn stiffer_motor_loops_converge_to_the_ideal_servos() {
    let n = 6;
    let (ideal, ideal_j, e0, _) = random_run(joint_cfg(), n);
    assert_eq!(e0, 0.0, "ideal actuation draws no electrical energy");
    let motor = PathFollowingConfig {
        actuation: Actuation::Motor,
        ..joint_cfg()
    };
    let (table, table_j, elec, work) = random_run(motor.clone(), n);
    // Ten times the gains (the poles ten times faster), sampled ten times
    // faster, with a supply that never saturates.
    let mut stiff = motor;
    let m = &mut stiff.motor;
    m.pid.kp *= 10.0;
    m.pid.ki *= 10.0;
    m.pid.kd *= 10.0;
    m.pid.tf /= 10.0;
    m.ts /= 10.0;
    m.dc_motor.v_max = 1e4;
    let (fast, fast_j, _, _) = random_run(stiff, n);
    let joint_err = |a: &[Vec<f32>], b: &[Vec<f32>]| {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| f64::from((p - q).abs())))
            .fold(0.0f64, f64::max)
    };
    let (j1, j10) = (joint_err(&ideal_j, &table_j), joint_err(&ideal_j, &fast_j));
    let (p1, t1) = worst(&ideal, &table);
    let (p10, t10) = worst(&ideal, &fast);
    println!(
        "joint mode vs ideal: Table 6.1 gains {j1:.2e} rad joints, head {p1:.2e} m {t1:.2e} rad; \
         10x gains {j10:.2e} rad, {p10:.2e} m {t10:.2e} rad; electrical {elec:.3} J for {work:.4} J of joint work"
    );
    assert!(j1 > 1e-4, "the thesis gains track imperfectly: {j1:e}");
    assert!(j10 < j1 / 5.0, "joints: {j10:e} vs {j1:e}");
    assert!(p10 < p1 / 5.0 && t10 < t1 / 5.0, "head: {p10:e} vs {p1:e}");
    assert!(
        elec > work / 0.73,
        "{elec} J electrical for {work} J of joint work"
    );
}

#[test]
fn motor_power_balance_closes() {
    // Waveform drive under changing commands: the electrical energy (exact
    // integral of V I in the fast loop) against the copper and rotor losses,
    // the rotors' kinetic energy and the joint work the body integration sees
    // through the fluid model, divided by the gear efficiency.
    let mut cfg = builtin("six_link").unwrap();
    cfg.waveform.shape = WaveShape::Fractional;
    cfg.waveform.discretization = Discretization::Projection;
    let mut lp = PrescribedLoop::new(&cfg, 0.0, [0.0, 0.0]).unwrap();
    let mc = MotorConfig::default();
    let motor = MotorJoints::new(lp.swimmer(), &mc).unwrap();
    lp.ode_mut().set_motor(Some(motor));
    lp.restart(0.0, [0.0, 0.0], 0.0).unwrap();
    for k in 0..16 {
        let cmd = GaitCommand {
            alpha_w: 0.2 + 0.05 * (k % 5) as f64,
            phi_t: 0.3 * ((k as f64) * 0.7).sin(),
        };
        lp.advance(cmd, 0.5).unwrap();
    }
    let (dissipated, work) = lp.energy();
    let m = lp.motor().unwrap();
    let r = m.report();
    let eta = mc.dc_motor.gear_efficiency;
    let balance = r.losses + m.rotor_kinetic_energy() + work / eta;
    println!(
        "8 s: electrical {:.6} J = losses {:.6} + rotor {:.2e} + work {work:.6} / {eta} -> {balance:.6} J; dissipated {dissipated:.6} J",
        r.electrical_energy,
        r.losses,
        m.rotor_kinetic_energy()
    );
    assert!(work > 0.0 && r.electrical_energy > work / eta);
    assert!(
        (r.electrical_energy - balance).abs() < 1e-4 * r.electrical_energy,
        "{} vs {balance}",
        r.electrical_energy
    );
    // Low Re: all the joint work is dissipated in the fluid.
    assert!((dissipated - work).abs() < 1e-6 * work);
}

#[test]
fn motor_actuation_errors_name_the_field() {
    let field = |cfg: PathFollowingConfig| match PathEnv::new(cfg) {
        Err(flagellum_core::Error::InvalidConfig { field, .. }) => field,
        Err(other) => panic!("{other:?}"),
        Ok(_) => panic!("accepted"),
    };
    let motor = PathFollowingConfig {
        actuation: Actuation::Motor,
        ..PathFollowingConfig::default()
    };
    let torque = PathFollowingConfig {
        action_mode: ActionMode::Torque,
        ..motor.clone()
    };
    assert_eq!(field(torque), "actuation");
    let mut bad = motor.clone();
    bad.motor.ts = -1.0;
    assert_eq!(field(bad), "motor.ts");
    let mut bad = motor.clone();
    bad.motor.dc_motor.gear_ratio = 0.0;
    assert_eq!(field(bad), "motor.dc_motor.gear_ratio");
    let bad = PathFollowingConfig {
        fixed_dt: Some(1e-3),
        ..motor
    };
    assert_eq!(field(bad), "fixed_dt");
}

/// The thesis path (Figure 6.7) through the env in the waveform mode with
/// docs/guidance.md section 4's gait (the harmonic wave, alpha_w = 0;
/// projection discretization) and its heading law phi_t = -K_ph (theta_bar -
/// theta_LOS) (K_ph = 2 L, Delta = 0.3 m) applied per decision from the
/// observation, ideal servos against the
/// motors: the heads stay together and the motors draw ~30x the joint work
/// (section 4: 56.8 J for 1.896 J with the guidance loops' own PID + DC
/// motor loop, `tests/guidance_torque.rs`).
#[test]
fn thesis_path_with_motors_stays_near_the_ideal_run() {
    let base = PathFollowingConfig {
        action_mode: ActionMode::Waveform,
        path: PathConfig {
            name: Some("thesis".into()),
            ..PathConfig::default()
        },
        reset_noise_scale: 0.0,
        max_episode_steps: 2000,
        corridor: 10.0,
        ..PathFollowingConfig::default()
    };
    let run = |cfg: PathFollowingConfig| {
        let mut env = PathEnv::new(cfg).unwrap();
        let l = env.body_length();
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Some(0), &mut obs).unwrap();
        let (mut heads, mut elec, mut work) = (vec![], 0.0, 0.0);
        loop {
            let err = f64::from(obs[4]).atan2(f64::from(obs[5]));
            let phi = (-2.0 * l * err / 0.8).clamp(-1.0, 1.0) as f32;
            let o = env.step(&[-1.0, phi], &mut obs).unwrap();
            heads.push(["theta_head", "x_position", "y_position"].map(|k| info(&env, k)));
            elec += info(&env, "electrical_energy");
            work += info(&env, "joint_energy");
            if o.terminated || o.truncated {
                return (info(&env, "success"), heads, elec, work);
            }
        }
    };
    let (ok_i, ideal, _, work_i) = run(base.clone());
    let (ok_m, motor, elec, work_m) = run(PathFollowingConfig {
        actuation: Actuation::Motor,
        ..base
    });
    let n = ideal.len().min(motor.len());
    let (pos, _) = worst(&ideal[..n], &motor[..n]);
    println!(
        "thesis path: ideal {} decisions, motor {} decisions; heads within {pos:.4} m; \
         joint work {work_i:.3} / {work_m:.3} J; electrical {elec:.2} J",
        ideal.len(),
        motor.len()
    );
    assert_eq!((ok_i, ok_m), (1.0, 1.0));
    assert!(ideal.len().abs_diff(motor.len()) <= 4);
    assert!(pos < 0.05, "heads {pos} m apart");
    assert!((work_m / work_i - 1.0).abs() < 0.02);
    // Section 4: 56.8 J / 1.896 J = 30.0.
    assert!(
        elec > 25.0 * work_m && elec < 35.0 * work_m,
        "{elec} J for {work_m} J"
    );
}

/// Wall time per decision of each actuation (`cargo test --release --test
/// env_motor -- --ignored --nocapture timing`); prints, asserts nothing.
#[test]
#[ignore]
fn timing() {
    for (mode, actuation) in [
        (ActionMode::Waveform, Actuation::Ideal),
        (ActionMode::Waveform, Actuation::Motor),
        (ActionMode::Joint, Actuation::Motor),
        (ActionMode::Heading, Actuation::Motor),
    ] {
        let cfg = PathFollowingConfig {
            action_mode: mode,
            actuation,
            ..joint_cfg()
        };
        let n = 200;
        let t = std::time::Instant::now();
        let _ = random_run(cfg, n);
        let dt = t.elapsed().as_secs_f64() / n as f64;
        println!("{mode:?} {actuation:?}: {:.1} us per decision", dt * 1e6);
    }
}

/// The adaptive body steps (up to 25 ms) against body steps of at most
/// 0.4 ms, over 40 seeded random decisions of each motor mode: the same fast
/// loop, so this isolates the body integration and the load extrapolation
/// (the fast loop itself against the thesis loop is `drive/motor.rs`'s test).
#[test]
fn adaptive_body_steps_match_fine_ones_over_40_decisions() {
    for mode in [ActionMode::Waveform, ActionMode::Heading, ActionMode::Joint] {
        let cfg = PathFollowingConfig {
            action_mode: mode,
            actuation: Actuation::Motor,
            ..joint_cfg()
        };
        let mut fine = cfg.clone();
        fine.motor.body_dt = 4e-4;
        let (a, _, ea, _) = random_run(cfg, 40);
        let (b, _, eb, _) = random_run(fine, 40);
        let (pos, ang) = worst(&a, &b);
        println!(
            "{mode:?}: adaptive vs 0.4 ms body steps: {pos:.1e} m, {ang:.1e} rad; electrical {ea:.6} vs {eb:.6} J"
        );
        // The heading mode's loops re-command the gait from the head angle every
        // 0.05 s and feed any difference back: the motor bound, 1e-4
        // (measured 1.3e-5 m, 3.1e-5 rad); the open-loop modes 1e-5 (waveform
        // 8.3e-8 m, 6.2e-7 rad; joint 6.2e-7 m, 4.1e-6 rad).
        let tol = if mode == ActionMode::Heading {
            1e-4
        } else {
            1e-5
        };
        assert!(pos < tol && ang < tol, "{mode:?}: {pos:e} m, {ang:e} rad");
        // The load the fast loop sees is extrapolated over the body step (the
        // secant of the quadratic through the last three nodes): the electrical
        // energy moves by 5e-5 (waveform), 1.3e-4 (heading), 7.5e-4 (joint).
        assert!((ea / eb - 1.0).abs() < 1e-3, "{mode:?}: {ea} vs {eb} J");
    }
}
