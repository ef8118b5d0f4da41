//! Throughput of the hot loop: fixed-step RK4 (dt = 1 ms) on the swimmer
//! dynamics. Every benchmark runs `STEPS` steps per iteration from the same
//! start and reports `Throughput::Elements(STEPS)`, so criterion's
//! "elem/s" is RK4 steps per second (4 right-hand-side evaluations each).
//!
//! - `torque_low_re/N`: low-Re torque-driven dynamics, state z (N+2);
//! - `torque_medium_re/N`: medium-Re torque-driven dynamics, state (z, zdot);
//! - `prescribed_low_re/N`: low-Re prescribed shape under the config's
//!   default waveform (`WaveformReference`), body state (theta_head, q).
//!
//! N = 7 is the built-in `six_link` robot; N = 3 and N = 16 are the same
//! robot with fewer or more links (scaling).
//!
//! Run with `cargo bench -p flagellum-core --bench step`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use flagellum_core::config::{Model, RobotConfig, builtin};
use flagellum_core::integrate::Rk4;
use flagellum_core::sim::{PrescribedSystem, TorqueSystem};
use flagellum_core::swimmer::Swimmer;
use flagellum_core::waveform::WaveformReference;

/// RK4 steps per benchmark iteration.
const STEPS: u64 = 100;
/// Physics step (s), the simulator's default.
const DT: f64 = 1e-3;
/// Chain lengths measured: the built-in 7-link robot and two scaling points.
const LINKS: [usize; 3] = [3, 7, 16];

/// The built-in 6-link robot (7 links with the head), resized to `n` links.
fn config(n: usize, model: Model) -> RobotConfig {
    let mut cfg = builtin("six_link").expect("built-in config");
    cfg.body.n_links = n;
    cfg.model = model;
    cfg
}

/// A fixed, non-trivial joint torque vector (N m), alternating in sign and
/// growing toward the head.
fn torques(nj: usize) -> Vec<f64> {
    (0..nj)
        .map(|k| {
            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
            s * 2e-4 * (1.0 + 0.3 * k as f64)
        })
        .collect()
}

/// A bent start: joint angles of a sampled sine, head tilted and off the origin.
fn bent_state(swimmer: &Swimmer) -> Vec<f64> {
    let nj = swimmer.n_joints();
    let alpha: Vec<f64> = (0..nj)
        .map(|k| 0.4 * (0.9 * k as f64 + 0.3).sin())
        .collect();
    let mut y = swimmer.pose_to_z(0.2, [0.05, -0.02], &alpha).expect("pose");
    if swimmer.model() == Model::MediumRe {
        // Small non-zero rates so the velocity-dependent terms do work.
        let m = y.len();
        y.extend((0..m).map(|i| 0.05 * ((i as f64) * 0.7).cos()));
    }
    y
}

fn torque_driven(c: &mut Criterion, group_name: &str, model: Model) {
    let mut group = c.benchmark_group(group_name);
    group.throughput(Throughput::Elements(STEPS));
    for n in LINKS {
        let cfg = config(n, model);
        let mut swimmer = Swimmer::from_config(&cfg).expect("swimmer");
        let y0 = bent_state(&swimmer);
        let u = torques(swimmer.n_joints());
        let mut rk4 = Rk4::new(y0.len());
        let mut y = y0.clone();
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                y.copy_from_slice(&y0);
                let mut sys = TorqueSystem {
                    swimmer: &mut swimmer,
                    torque: &u,
                };
                let t = rk4
                    .integrate(&mut sys, 0.0, &mut y, DT, STEPS as usize)
                    .expect("step");
                black_box((t, &y));
            })
        });
    }
    group.finish();
}

fn torque_low_re(c: &mut Criterion) {
    torque_driven(c, "torque_low_re", Model::LowRe);
}

fn torque_medium_re(c: &mut Criterion) {
    torque_driven(c, "torque_medium_re", Model::MediumRe);
}

fn prescribed_low_re(c: &mut Criterion) {
    let mut group = c.benchmark_group("prescribed_low_re");
    group.throughput(Throughput::Elements(STEPS));
    for n in LINKS {
        let cfg = config(n, Model::LowRe);
        let (links, _) = cfg.resolve().expect("resolve");
        let reference = WaveformReference::new(&cfg.waveform, &links.length).expect("waveform");
        let mut swimmer = Swimmer::from_config(&cfg).expect("swimmer");
        let mut rk4 = Rk4::new(swimmer.body_state_dim());
        let y0 = vec![0.2, 0.05, -0.02];
        let mut y = y0.clone();
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                y.copy_from_slice(&y0);
                let mut sys = PrescribedSystem::new(&mut swimmer, &reference).expect("system");
                let t = rk4
                    .integrate(&mut sys, 0.0, &mut y, DT, STEPS as usize)
                    .expect("step");
                black_box((t, &y));
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = torque_low_re, torque_medium_re, prescribed_low_re
}
criterion_main!(benches);
