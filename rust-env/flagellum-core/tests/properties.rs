//! Property tests (issue 12): over random robot configs, CVS parameters, gait tables
//! and Swim actions, every case ends in finite results or a named error
//! (`InvalidConfig`/`InvalidInput` with a non-empty field, or `Numerical`), never a
//! panic, a hang or a silent NaN. Budgets are small so `cargo test` stays fast.

use flagellum_core::Error;
use flagellum_core::cardio::{CvsNumerics, CvsParams, settled_beat};
use flagellum_core::config::RobotConfig;
use flagellum_core::env::{SwimConfig, SwimEnv};
use flagellum_core::sim::check_prescribed;
use flagellum_core::sim::{RunOptions, run_prescribed};
use flagellum_core::swimmer::Swimmer;
use flagellum_core::waveform::{GaitTable, JointReference, WaveformReference};
use proptest::prelude::*;
use serde_json::json;

/// A float that is often ordinary, sometimes zero, negative, huge, tiny or not finite.
fn wild(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        16 => lo..hi,
        1 => Just(0.0),
        1 => -hi..-lo,
        1 => prop_oneof![Just(1e19), Just(1e300), Just(1e-300), Just(-1e30)],
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ]
}

/// JSON number or, for non-finite values, the string the core must refuse.
fn num(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or_else(|| json!(v.to_string()), serde_json::Value::Number)
}

fn named(e: &Error) -> bool {
    match e {
        Error::InvalidConfig { field, reason } | Error::InvalidInput { field, reason } => {
            !field.is_empty() && !reason.is_empty() && e.to_string().len() < 500
        }
        Error::Numerical(m) => !m.is_empty(),
        Error::Interrupted => false,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Robot configs: validated with a named error, or swim half a beat with finite results.
    #[test]
    fn robot_configs_run_finite_or_fail_named(
        n_links in 2usize..6,
        length in wild(0.005, 0.2),
        radius in wild(0.0005, 0.02),
        mass in wild(0.0, 0.1),
        viscosity in wild(1e-3, 1.0),
        amplitude in wild(0.001, 0.1),
        frequency in wild(0.5, 3.0),
        medium in any::<bool>(),
    ) {
        let cfg = json!({
            "model": if medium { "medium_re" } else { "low_re" },
            "fluid": {"viscosity": num(viscosity)},
            "body": {"n_links": n_links, "length": num(length), "radius": num(radius),
                     "mass": num(mass), "head_mass": num(mass)},
            "waveform": {"amplitude": num(amplitude), "frequency": num(frequency),
                         "wavelength": 0.4},
        });
        let parsed = RobotConfig::from_json(&cfg.to_string());
        let cfg = match parsed {
            Ok(c) => c,
            Err(e) => { prop_assert!(named(&e), "{e:?}"); return Ok(()); }
        };
        let resolved = cfg.resolve().and_then(|(links, _)| {
            let sw = Swimmer::from_config(&cfg)?;
            let wave = WaveformReference::new(&cfg.waveform, &links.length)?;
            Ok((sw, wave))
        });
        let (mut sw, wave) = match resolved {
            Ok(x) => x,
            Err(e) => { prop_assert!(named(&e), "{e:?}"); return Ok(()); }
        };
        let opts = RunOptions { periods: 0.5, transient_periods: 0.0, samples_per_period: 20,
                                ..RunOptions::default() };
        if let Err(e) = check_prescribed(&opts, wave.period(), sw.n_links()) {
            prop_assert!(named(&e), "{e:?}");
            return Ok(());
        }
        match run_prescribed(&mut sw, &wave, &opts) {
            Ok((traj, sum)) => {
                prop_assert!(sum.mean_speed.is_finite() && sum.mean_joint_power.is_finite());
                prop_assert!(traj.head_pose.iter().flatten().all(|v| v.is_finite()));
            }
            Err(e) => prop_assert!(named(&e), "{e:?}"),
        }
    }

    /// CVS parameters: a settled beat with finite, non-negative pressures, or a named error.
    #[test]
    fn cvs_params_settle_finite_or_fail_named(
        r_s in wild(0.3, 3.0),
        c_s in wild(0.3, 3.0),
        v0 in wild(0.0, 60.0),
        hr in wild(40.0, 180.0),
        e_max in wild(0.5, 4.0),
        lvv in wild(60.0, 200.0),
    ) {
        let p = json!({"r_s": num(r_s), "c_s": num(c_s), "v0": num(v0), "hr": num(hr),
                       "e_max": num(e_max), "initial": {"lvv": num(lvv)}});
        let params = match CvsParams::from_json(&p.to_string()) {
            Ok(p) => p,
            Err(e) => { prop_assert!(named(&e), "{e:?}"); return Ok(()); }
        };
        let numerics = CvsNumerics { beats: 2, ..CvsNumerics::default() };
        match settled_beat(&params, &numerics) {
            Ok(b) => {
                let ap = &b.samples.x[2];
                prop_assert!(ap.iter().all(|v| v.is_finite() && *v > -0.5));
                prop_assert!(b.indices.sv_ml.is_finite());
            }
            Err(e) => prop_assert!(named(&e), "{e:?}"),
        }
    }

    /// Gait tables: built (and evaluated finite over a period) or refused with a named error.
    #[test]
    fn gait_tables_build_finite_or_fail_named(
        rows in 1usize..8,
        step in wild(0.01, 1.0),
        angles in proptest::collection::vec(wild(-1.0, 1.0), 16),
        period in proptest::option::of(wild(0.5, 10.0)),
    ) {
        let times: Vec<f64> = (0..rows).map(|k| k as f64 * step).collect();
        let a: Vec<f64> = angles.iter().cycle().take(2 * rows).copied().collect();
        match GaitTable::new(&times, &a, 2, period) {
            Ok(g) => {
                let (mut al, mut ad, mut add) = ([0.0; 2], [0.0; 2], [0.0; 2]);
                for k in 0..10 {
                    g.eval(g.period() * k as f64 / 10.0, &mut al, &mut ad, &mut add);
                    prop_assert!(al.iter().chain(&ad).chain(&add).all(|v| v.is_finite()));
                }
            }
            Err(e) => prop_assert!(named(&e), "{e:?}"),
        }
    }

    /// Swim actions of any value: finite observations and rewards, or a named input error.
    #[test]
    fn swim_actions_give_finite_steps_or_named_errors(
        actions in proptest::collection::vec(
            prop_oneof![4 => -1.0f32..1.0, 1 => Just(f32::NAN), 1 => Just(f32::INFINITY),
                        1 => Just(1e30f32), 1 => Just(-1e30f32)], 2..40),
        seed in any::<u64>(),
    ) {
        let mut env = SwimEnv::new(SwimConfig::default()).unwrap();
        let mut obs = vec![0f32; env.obs_dim()];
        env.reset(Some(seed), &mut obs).unwrap();
        for pair in actions.chunks(env.action_dim()) {
            if pair.len() < env.action_dim() { break; }
            match env.step(pair, &mut obs) {
                Ok(out) => {
                    prop_assert!(out.reward.is_finite());
                    prop_assert!(obs.iter().all(|v| v.is_finite()));
                    if out.terminated || out.truncated { env.reset(None, &mut obs).unwrap(); }
                }
                Err(e) => {
                    prop_assert!(matches!(e, Error::InvalidInput { .. }) && named(&e), "{e:?}");
                    prop_assert!(pair.iter().any(|v| !v.is_finite()));
                }
            }
        }
    }
}
