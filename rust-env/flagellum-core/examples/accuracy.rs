//! Accuracy and cost of the path tasks' default integration against a fixed
//! RK4 step of 1e-4 s, per task and action mode:
//! `cargo run --release --example accuracy [-- DT ...]` (DT: fixed steps to compare too).
use std::time::Instant;

use flagellum_core::env::{ActionMode, PathEnv, PathFollowingConfig, path_info_index};
use rand::{RngExt, SeedableRng};

fn run(mut cfg: PathFollowingConfig, dt: Option<f64>, n: usize) -> (Vec<[f64; 3]>, f64) {
    cfg.fixed_dt = dt;
    cfg.max_episode_steps = 0;
    cfg.corridor = 100.0;
    let mut env = PathEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(7), &mut obs).unwrap();
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(11);
    let mut out = vec![];
    let t = Instant::now();
    let idx = ["theta_head", "x_position", "y_position"].map(path_info_index);
    for _ in 0..n {
        let a: Vec<f32> = (0..env.action_dim())
            .map(|_| rng.random_range(-1.0f32..=1.0))
            .collect();
        let o = env.step(&a, &mut obs).unwrap();
        out.push(idx.map(|i| env.info()[i]));
        if o.terminated {
            eprintln!("terminated {:?}", env.failure_message());
            break;
        }
    }
    (out, t.elapsed().as_secs_f64())
}

fn main() {
    let dts: Vec<Option<f64>> = std::iter::once(None)
        .chain(std::env::args().skip(1).map(|s| Some(s.parse().unwrap())))
        .collect();
    for vessel in [false, true] {
        for mode in [
            ActionMode::Waveform,
            ActionMode::Heading,
            ActionMode::Joint,
            ActionMode::Torque,
        ] {
            let mut cfg = if vessel {
                PathFollowingConfig::vessel_navigation()
            } else {
                PathFollowingConfig::default()
            };
            cfg.action_mode = mode;
            let (r, tr) = run(cfg.clone(), Some(1e-4), 40);
            for &dt in &dts {
                let (x, tx) = run(cfg.clone(), dt, 40);
                let (mut ep, mut ea) = (0.0f64, 0.0f64);
                for (a, b) in r.iter().zip(&x) {
                    ea = ea.max((a[0] - b[0]).abs());
                    ep = ep.max((a[1] - b[1]).hypot(a[2] - b[2]));
                }
                let name = dt.map_or("default".to_string(), |d| format!("{d:e}"));
                println!(
                    "vessel={vessel} {mode:?} {name}: pos err {ep:.2e} m, angle err {ea:.2e} rad, {:.0} decisions/s (ref {:.1})",
                    x.len() as f64 / tx,
                    r.len() as f64 / tr
                );
            }
        }
    }
}
