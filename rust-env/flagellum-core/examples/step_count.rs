//! Fixed workload for instruction counting (the box is shared, so wall time
//! is noisy): `step_count torque N STEPS` runs STEPS RK4 steps of 1 ms of the
//! torque-driven low-Re dynamics of the `six_link` robot resized to N links
//! (the `torque_low_re` bench case); `step_count env - STEPS` runs STEPS
//! `Swim-v0` decisions (the `env_step` bench case); `step_count batch M,T STEPS`
//! runs STEPS batch steps of M `Swim-v0` envs on T threads (CPU time with
//! `perf stat -e task-clock`); `step_count path TASK-MODE[-DT] STEPS` runs
//! STEPS decisions of a path task (TASK `pf` or `vessel`, MODE an action
//! mode, DT an optional fixed RK4 step forcing the old integration, e.g.
//! `pf-waveform-0.001`, or `motor` for motor actuation, e.g. `vessel-joint-motor`; a last `-random`
//! draws uniform random actions instead of the smooth ones);
//! `step_count pathbatch SPEC,M,T STEPS` runs STEPS batch steps of M such
//! envs (SPEC as for `path`, random actions) on T threads and prints the
//! decisions/s, set-up included (difference two STEPS values). Count with
//!
//! ```text
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/step_count torque 3 1000
//! ```
//!
//! and difference two STEPS values to remove the set-up cost.

use flagellum_core::config::{Model, builtin};
use flagellum_core::env::{AutoresetMode, BatchEnv, BatchStorage, BatchTask, SwimConfig, SwimEnv};
use flagellum_core::integrate::Rk4;
use flagellum_core::sim::TorqueSystem;
use flagellum_core::swimmer::Swimmer;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args[3].parse().expect("STEPS");
    match args[1].as_str() {
        "torque" => {
            let n: usize = args[2].parse().expect("N");
            let mut cfg = builtin("six_link").expect("built-in config");
            cfg.body.n_links = n;
            cfg.model = Model::LowRe;
            let mut swimmer = Swimmer::from_config(&cfg).expect("swimmer");
            let nj = swimmer.n_joints();
            let alpha: Vec<f64> = (0..nj)
                .map(|k| 0.4 * (0.9 * k as f64 + 0.3).sin())
                .collect();
            let u: Vec<f64> = (0..nj)
                .map(|k| if k % 2 == 0 { 2e-4 } else { -2e-4 } * (1.0 + 0.3 * k as f64))
                .collect();
            let mut y = swimmer.pose_to_z(0.2, [0.05, -0.02], &alpha).expect("pose");
            let mut rk4 = Rk4::new(y.len());
            let mut sys = TorqueSystem {
                swimmer: &mut swimmer,
                torque: &u,
            };
            rk4.integrate(&mut sys, 0.0, &mut y, 1e-3, steps)
                .expect("step");
            println!("{y:?}");
        }
        "path" => {
            let random = args[2].ends_with("-random");
            let mut env = path_env(&args[2]);
            let mut obs = vec![0f32; env.obs_dim()];
            env.reset(Some(1), &mut obs).expect("reset");
            let mut r = 0.0;
            let mut rng = <rand::rngs::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(5);
            for k in 0..steps {
                let a: Vec<f32> = (0..env.action_dim())
                    .map(|j| {
                        if random {
                            rand::RngExt::random_range(&mut rng, -1.0f32..=1.0)
                        } else {
                            (0.7 * k as f32 + 1.3 * j as f32).sin()
                        }
                    })
                    .collect();
                let out = env.step(&a, &mut obs).expect("step");
                r += out.reward;
                if out.terminated || out.truncated {
                    env.reset(None, &mut obs).expect("reset");
                }
            }
            println!("{r}");
        }
        "env" => {
            let cfg = SwimConfig {
                max_episode_steps: 0,
                ..SwimConfig::default()
            };
            let mut env = SwimEnv::new(cfg).expect("env");
            let mut obs = vec![0f32; env.obs_dim()];
            env.reset(Some(1), &mut obs).expect("reset");
            let mut r = 0.0;
            for k in 0..steps {
                let t = k as f32 * 0.04;
                let a = [(6.0 * t).sin(), (6.0 * t + 1.2).sin()];
                r += env.step(&a, &mut obs).expect("step").reward;
            }
            println!("{r:.17e} {obs:?}");
        }
        "batch" => {
            let (m, threads) = args[2].split_once(',').expect("M,T");
            let (m, threads): (usize, usize) = (m.parse().expect("M"), threads.parse().expect("T"));
            let env = SwimEnv::new(SwimConfig::default()).expect("env");
            let total = run_batch(env, m, threads, steps, |k, e, a| {
                let (t, p) = (k as f32 * 0.04, 0.1 * e as f32);
                a[0] = (6.0 * t + p).sin();
                a[1] = (6.0 * t + p + 1.2).sin();
            });
            println!("{total:.17e}");
        }
        "pathbatch" => {
            let (spec, mt) = args[2].split_once(',').expect("SPEC,M,T");
            let (m, threads) = mt.split_once(',').expect("M,T");
            let (m, threads): (usize, usize) = (m.parse().expect("M"), threads.parse().expect("T"));
            let mut rng = <rand::rngs::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(5);
            let start = std::time::Instant::now();
            let total = run_batch(path_env(spec), m, threads, steps, |_, _, a| {
                a.iter_mut()
                    .for_each(|x| *x = rand::RngExt::random_range(&mut rng, -1.0f32..=1.0));
            });
            let rate = (m * steps) as f64 / start.elapsed().as_secs_f64();
            println!("{total:.17e} ({rate:.0} decisions/s with the set-up)");
        }
        other => panic!("unknown workload {other}"),
    }
}

/// The path task of `spec` (TASK-MODE[-DT|-motor][-random]).
fn path_env(spec: &str) -> flagellum_core::env::PathEnv {
    use flagellum_core::env::{ActionMode, Actuation, PathEnv, PathFollowingConfig};
    let spec: Vec<&str> = spec.split('-').collect();
    let mut cfg = match spec[0] {
        "vessel" => PathFollowingConfig::vessel_navigation(),
        _ => PathFollowingConfig::default(),
    };
    cfg.action_mode = match spec[1] {
        "heading" => ActionMode::Heading,
        "joint" => ActionMode::Joint,
        "torque" => ActionMode::Torque,
        _ => ActionMode::Waveform,
    };
    match spec.get(2) {
        Some(&"motor") => cfg.actuation = Actuation::Motor,
        Some(&"random") | None => {}
        Some(d) => cfg.fixed_dt = Some(d.parse().expect("DT")),
    }
    cfg.max_episode_steps = 0;
    cfg.corridor = 100.0;
    PathEnv::new(cfg).expect("env")
}

/// `steps` steps of a batch of `m` clones of `env` on `threads` threads, the
/// actions written by `act(step, env index, action)`: the summed reward.
fn run_batch<E: BatchTask>(
    env: E,
    m: usize,
    threads: usize,
    steps: usize,
    mut act: impl FnMut(usize, usize, &mut [f32]),
) -> f64 {
    let mut batch = BatchEnv::from_env(env, m, threads, AutoresetMode::NextStep).expect("batch");
    let a = batch.action_dim();
    let mut storage = BatchStorage::new(m, batch.obs_dim(), batch.n_info());
    let mut bufs = storage.view();
    batch.reset(None, &mut bufs).expect("reset");
    let mut total = 0.0;
    let mut acts = vec![0f32; a * m];
    for k in 0..steps {
        for (e, x) in acts.chunks_mut(a).enumerate() {
            act(k, e, x);
        }
        batch.step(&acts, &mut bufs).expect("step");
        total += bufs.reward.iter().sum::<f64>();
    }
    total
}
