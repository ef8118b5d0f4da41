//! Shared helpers of the integration tests.
#![allow(dead_code)]

use flagellum_core::config::{JointParams, LinkParams, Model, RobotConfig};
use flagellum_core::env::{AutoresetMode, BatchEnv, BatchTask};
use flagellum_core::fluid::Flow;
use flagellum_core::integrate::Rk4;
use flagellum_core::sim::PrescribedSystem;
use flagellum_core::swimmer::Swimmer;
use flagellum_core::waveform::JointReference;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

/// A closure writing joint angles, rates and accelerations at time t.
pub type RefFn = Box<dyn Fn(f64, &mut [f64], &mut [f64], &mut [f64]) + Send + Sync>;

/// A joint reference given by closures (value, first and second derivative).
pub struct FnRef {
    pub nj: usize,
    pub period: f64,
    pub f: RefFn,
}

impl JointReference for FnRef {
    fn n_joints(&self) -> usize {
        self.nj
    }
    fn period(&self) -> f64 {
        self.period
    }
    fn eval(&self, t: f64, a: &mut [f64], ad: &mut [f64], add: &mut [f64]) {
        (self.f)(t, a, ad, add)
    }
}

/// A chain of `n` equal links of length `l` with drag (c_par, c_perp), c_rot =
/// c_perp l^2 / 12, masses `m` and added masses zero.
pub fn uniform_chain(n: usize, l: f64, c_par: f64, c_perp: f64, m: f64, model: Model) -> Swimmer {
    let links = LinkParams {
        length: vec![l; n],
        radius: vec![0.01; n],
        mass: vec![m; n],
        inertia: vec![m * l * l / 12.0; n],
        c_par: vec![c_par; n],
        c_perp: vec![c_perp; n],
        c_rot: vec![c_perp * l * l / 12.0; n],
        ca_par: vec![0.0; n],
        ca_perp: vec![0.0; n],
        ca_rot: vec![0.0; n],
    };
    let joints = JointParams {
        actuated: vec![true; n - 1],
        stiffness: vec![0.0; n - 1],
        damping: vec![0.0; n - 1],
    };
    Swimmer::new(links, joints, model, Flow::Rest)
}

/// The thesis's 6-link robot.
pub fn six_link() -> Swimmer {
    Swimmer::from_config(&flagellum_core::config::builtin("six_link").unwrap()).unwrap()
}

/// Integrates the prescribed-shape body state from `body` over `[t0, t1]` by RK4 with step `dt`.
pub fn run_body(
    swimmer: &mut Swimmer,
    reference: &dyn JointReference,
    body: &mut [f64],
    t0: f64,
    t1: f64,
    dt: f64,
) {
    let steps = ((t1 - t0) / dt).round() as usize;
    let mut rk = Rk4::new(body.len());
    let mut sys = PrescribedSystem::new(swimmer, reference).unwrap();
    rk.integrate(&mut sys, t0, body, (t1 - t0) / steps as f64, steps)
        .unwrap();
}

/// Config of the 6-link robot with a changed waveform shape.
pub fn six_link_config() -> RobotConfig {
    flagellum_core::config::builtin("six_link").unwrap()
}

/// J0 Bessel function by its power series (|x| < 10).
pub fn bessel_j0(x: f64) -> f64 {
    let mut term = 1.0;
    let mut sum = 1.0;
    let q = -(x * x) / 4.0;
    for k in 1..80 {
        term *= q / (k as f64 * k as f64);
        sum += term;
    }
    sum
}

/// Owned buffers for a batch of `m` envs of `d` observations and `k` infos.
pub type Bufs = flagellum_core::env::BatchStorage;

/// Runs a batch of clones of `env`, one per seed, for `k` steps of uniform
/// random actions (generator seeded `action_seed`) and checks every row, bit
/// for bit, against a single env driven with NEXT_STEP or SAME_STEP
/// semantics by hand; returns how many episodes ended.
pub fn check_parity<E: BatchTask>(
    env: &E,
    mode: AutoresetMode,
    threads: usize,
    seeds: &[u64],
    action_seed: u64,
    k: usize,
) -> usize {
    let m = seeds.len();
    let mut batch = BatchEnv::from_env(env.clone(), m, threads, mode).unwrap();
    let (d, a, n) = (batch.obs_dim(), batch.action_dim(), batch.n_info());
    assert_eq!((d, a, n), (env.obs_dim(), env.action_dim(), env.n_info()));
    let mut b = Bufs::new(m, d, n);
    batch.reset(Some(seeds), &mut b.view()).unwrap();
    let mut singles = vec![env.clone(); m];
    let mut obs = vec![vec![0f32; d]; m];
    let mut pending = vec![false; m];
    for i in 0..m {
        singles[i].reset(Some(seeds[i]), &mut obs[i]).unwrap();
        assert_eq!(&b.obs[i * d..(i + 1) * d], &obs[i][..]);
        assert_eq!(&b.info[i * n..(i + 1) * n], singles[i].info());
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(action_seed);
    let mut ended = 0;
    for _ in 0..k {
        let acts: Vec<f32> = (0..m * a)
            .map(|_| rng.random_range(-1.0f32..=1.0))
            .collect();
        batch.step(&acts, &mut b.view()).unwrap();
        for i in 0..m {
            let env = &mut singles[i];
            let (mut r, mut te, mut tr, mut fin) = (0.0, false, false, None);
            if pending[i] {
                env.reset(None, &mut obs[i]).unwrap();
                pending[i] = false;
            } else {
                let out = env.step(&acts[i * a..(i + 1) * a], &mut obs[i]).unwrap();
                (r, te, tr) = (out.reward, out.terminated, out.truncated);
                if te || tr {
                    ended += 1;
                    match mode {
                        AutoresetMode::NextStep => pending[i] = true,
                        AutoresetMode::SameStep => {
                            fin = Some((obs[i].clone(), env.info().to_vec()));
                            env.reset(None, &mut obs[i]).unwrap();
                        }
                    }
                }
            }
            assert_eq!(&b.obs[i * d..(i + 1) * d], &obs[i][..], "obs of env {i}");
            assert_eq!(b.reward[i].to_bits(), r.to_bits());
            assert_eq!((b.terminated[i], b.truncated[i]), (te, tr));
            assert_eq!(&b.info[i * n..(i + 1) * n], env.info());
            assert_eq!(b.final_mask[i], fin.is_some());
            if let Some((fo, fi)) = fin {
                assert_eq!(&b.final_obs[i * d..(i + 1) * d], &fo[..]);
                assert_eq!(&b.final_info[i * n..(i + 1) * n], &fi[..]);
            }
        }
    }
    ended
}
