//! Cost of one `Swim` decision (4 RK4 steps of 0.01 s with the joint stops,
//! the observation, reward and info) against the bare 4 RK4 steps of the
//! torque-driven dynamics it wraps, and of batches of 256 and 1024 on 1 and 2
//! threads.
//!
//! Run with `cargo bench -p flagellum-core --bench env`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use flagellum_core::env::{AutoresetMode, BatchEnv, BatchStorage, N_INFO, SwimConfig, SwimEnv};
use flagellum_core::integrate::Rk4;
use flagellum_core::sim::TorqueSystem;
use flagellum_core::swimmer::Swimmer;

/// Decisions per iteration.
const STEPS: u64 = 100;

fn actions(k: u64) -> [f32; 2] {
    let t = k as f32 * 0.04;
    [(6.0 * t).sin(), (6.0 * t + 1.2).sin()]
}

fn bench(c: &mut Criterion) {
    let cfg = SwimConfig::default();
    let mut g = c.benchmark_group("swim");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(STEPS));

    let mut swimmer = Swimmer::from_config(&cfg.robot).unwrap();
    let y0 = swimmer
        .initial_state(0.0, [0.0, 0.0], &[0.1, -0.1])
        .unwrap();
    let mut rk = Rk4::new(y0.len());
    g.bench_function("bare_4_rk4_steps", |b| {
        b.iter(|| {
            let mut y = y0.clone();
            for k in 0..STEPS {
                let a = actions(k);
                let u = [f64::from(a[0]) * 1e-3, f64::from(a[1]) * 1e-3];
                let mut sys = TorqueSystem {
                    swimmer: &mut swimmer,
                    torque: &u,
                };
                rk.integrate(&mut sys, 0.0, &mut y, 0.01, 4).unwrap();
            }
            black_box(y)
        })
    });

    let mut env = SwimEnv::new(SwimConfig {
        max_episode_steps: 0,
        ..cfg.clone()
    })
    .unwrap();
    let mut obs = vec![0f32; env.obs_dim()];
    g.bench_function("env_step", |b| {
        b.iter(|| {
            env.reset(Some(1), &mut obs).unwrap();
            for k in 0..STEPS {
                black_box(env.step(&actions(k), &mut obs).unwrap());
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("swim_batch");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    for (m, threads) in [(256, 1), (256, 2), (1024, 1), (1024, 2)] {
        g.throughput(Throughput::Elements(m as u64 * 10));
        let mut batch = BatchEnv::new(&cfg, m, threads, AutoresetMode::NextStep).unwrap();
        let mut storage = BatchStorage::new(m, batch.obs_dim(), N_INFO);
        let mut bufs = storage.view();
        batch.reset(None, &mut bufs).unwrap();
        let acts: Vec<f32> = (0..m as u64).flat_map(actions).collect();
        let id = BenchmarkId::new(format!("step_{m}"), threads);
        g.bench_with_input(id, &threads, |b, _| {
            b.iter(|| {
                for _ in 0..10 {
                    batch.step(&acts, &mut bufs).unwrap();
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
