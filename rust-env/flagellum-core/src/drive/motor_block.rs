//! Whole controller samples of one motor joint as one linear map (the lifted
//! sampled system of the fast loop in `drive/motor.rs`).
//!
//! While the PID's output stays inside the supply (no saturation, so no
//! anti-windup), one sample of a joint (PID update, then the exact step of
//! `J w' = c V - b w - u` under the held voltage) is linear in
//!
//! ```text
//! zeta = (alpha, w, I, D, e_prev, c0, c1, c2, c3, l0, l1):
//! ```
//!
//! the joint's angle and rate, the PID's integral, filtered derivative and
//! last error, the reference at the k-th sample r_k = c0 + c1 k + c2 k^2 +
//! c3 k^3 (the quarter's cubic Hermite, a cubic in k) and the load at its
//! start u_k = l0 + l1 k (linear in time). So n samples are one matrix X_n
//! (the state after them), the electrical energy and the losses over them the
//! quadratic forms zeta^T Q_n zeta, and the k-th sample's PID output the row
//! h_k zeta. [`LiftedSamples::new`] builds them by running the sample's own
//! arithmetic on linear functionals of zeta (so they are the per-sample loop,
//! regrouped), for every n up to [`MAX_BLOCK`]; [`LiftedSamples::apply`]
//! takes a joint across n samples at ~1/10 of the per-sample cost, and
//! declines (the caller steps sample by sample) when a sample's output would
//! leave the supply. Tested against the per-sample loop in `drive/motor.rs`.

use std::sync::{Arc, Mutex, OnceLock};

use super::motor::ExpStep;

/// Components of zeta.
pub(super) const ZETA: usize = 11;
/// Most samples in one block (longer runs are several blocks).
pub(super) const MAX_BLOCK: usize = 64;

type Lin = [f64; ZETA];
type Quad = [[f64; ZETA]; ZETA];
/// A symmetric quadratic form packed as its upper triangle (off-diagonal
/// terms doubled), padded to a multiple of 4: z^T Q z = packed . (z_i z_j)_{i<=j}.
const PACKED: usize = (ZETA * (ZETA + 1) / 2).div_ceil(4) * 4;
type Packed = [f64; PACKED];

/// One joint's sample: the PID, the motor's constants and the exact step
/// over a whole sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SampleModel {
    /// PID gains K_p (V/rad), K_i (V/(rad s)), K_d (V s/rad), filter T_f (s).
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub tf: f64,
    /// Sample time (s).
    pub ts: f64,
    /// Torque per volt c (N m/V), reflected inertia J (kg m^2).
    pub c: f64,
    pub j: f64,
    /// Back-EMF at the joint K_em n_g (V s/rad), armature resistance R_m
    /// (ohm), reflected rotor damping B_m n_g^2 (N m s/rad).
    pub back_emf: f64,
    pub resistance: f64,
    pub rotor_damping: f64,
    /// The exact step over one sample.
    pub step: ExpStep,
}

/// What [`LiftedSamples::apply`] returns for one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Block {
    /// (alpha, w, I, D, e_prev) after the samples.
    pub state: [f64; 5],
    /// Electrical energy and losses over them (J).
    pub energy: f64,
    pub losses: f64,
    /// Largest |PID output| of a sample, and the last sample's output (V).
    pub max_voltage: f64,
    pub last_voltage: f64,
}

/// The lifted maps for every block length up to [`MAX_BLOCK`].
#[derive(Debug)]
pub(super) struct LiftedSamples {
    /// `x[n - 1]`: the state (alpha, w, I, D, e_prev) after n samples.
    x: Vec<[Lin; 5]>,
    /// `energy[n - 1]`, `losses[n - 1]`: their quadratic forms over n samples.
    energy: Vec<Packed>,
    losses: Vec<Packed>,
    /// `h[i][k]`: component i of the k-th sample's PID output (stored by
    /// component, so the outputs of a block are sums of contiguous rows).
    h: [[f64; MAX_BLOCK]; ZETA],
}

fn unit(i: usize) -> Lin {
    let mut v = [0.0; ZETA];
    v[i] = 1.0;
    v
}

fn comb(terms: &[(f64, &Lin)]) -> Lin {
    let mut v = [0.0; ZETA];
    for (a, x) in terms {
        for (vi, xi) in v.iter_mut().zip(x.iter()) {
            *vi += a * xi;
        }
    }
    v
}

/// q += a x y^T.
fn add_outer(q: &mut Quad, a: f64, x: &Lin, y: &Lin) {
    for (row, xi) in q.iter_mut().zip(x.iter()) {
        for (qij, yj) in row.iter_mut().zip(y.iter()) {
            *qij += a * xi * yj;
        }
    }
}

fn dot(x: &Lin, y: &[f64; ZETA]) -> f64 {
    x.iter().zip(y.iter()).map(|(a, b)| a * b).sum()
}

/// `q` packed ([`Packed`]).
fn pack(q: &Quad) -> Packed {
    let mut p = [0.0; PACKED];
    let mut at = 0;
    for i in 0..ZETA {
        p[at] = q[i][i];
        for j in i + 1..ZETA {
            p[at + j - i] = q[i][j] + q[j][i];
        }
        at += ZETA - i;
    }
    p
}

/// The products z_i z_j, i <= j, in [`pack`]'s order.
fn products(z: &[f64; ZETA]) -> Packed {
    let mut p = [0.0; PACKED];
    let mut at = 0;
    for i in 0..ZETA {
        for j in i..ZETA {
            p[at + j - i] = z[i] * z[j];
        }
        at += ZETA - i;
    }
    p
}

/// a . b in four independent lanes.
fn dot_packed(a: &Packed, b: &Packed) -> f64 {
    let mut acc = [0.0; 4];
    for (ca, cb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += ca[l] * cb[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// Most sample models whose maps [`LiftedSamples::shared`] keeps.
const SHARED_MODELS: usize = 8;

/// The maps built so far, by sample model.
type SharedMaps = Mutex<Vec<(SampleModel, Arc<LiftedSamples>)>>;

impl LiftedSamples {
    /// The maps of `m`, shared by every joint set with the same model (a
    /// batch of envs reads one copy, which stays in cache: 160 kB each).
    pub fn shared(m: &SampleModel) -> Arc<LiftedSamples> {
        static SHARED: OnceLock<SharedMaps> = OnceLock::new();
        let mut cache = SHARED
            .get_or_init(|| Mutex::new(Vec::new()))
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, maps)) = cache.iter().find(|(k, _)| k == m) {
            return maps.clone();
        }
        let maps = Arc::new(LiftedSamples::new(m));
        if cache.len() == SHARED_MODELS {
            cache.remove(0);
        }
        cache.push((*m, maps.clone()));
        maps
    }

    /// Runs [`MAX_BLOCK`] samples of `m` on linear functionals of zeta.
    pub fn new(m: &SampleModel) -> LiftedSamples {
        let st = &m.step;
        // State functionals: alpha, w, I, D, e_prev.
        let mut s: [Lin; 5] = std::array::from_fn(unit);
        let mut energy = [[0.0; ZETA]; ZETA];
        let mut losses = [[0.0; ZETA]; ZETA];
        let mut out = LiftedSamples {
            x: Vec::with_capacity(MAX_BLOCK),
            energy: Vec::with_capacity(MAX_BLOCK),
            losses: Vec::with_capacity(MAX_BLOCK),
            h: [[0.0; MAX_BLOCK]; ZETA],
        };
        // f1 = -(load rate) / J, the load rate being l1 / ts.
        let f1 = comb(&[(-1.0 / (m.ts * m.j), &unit(10))]);
        for k in 0..MAX_BLOCK {
            let kf = k as f64;
            let (c0, c1, c2, c3) = (unit(5), unit(6), unit(7), unit(8));
            let r = comb(&[(1.0, &c0), (kf, &c1), (kf * kf, &c2), (kf * kf * kf, &c3)]);
            let u0 = comb(&[(1.0, &unit(9)), (kf, &unit(10))]);
            let [alpha, w, integral, deriv, e_prev] = s;
            // The PID sample (joint_control::Pid::step, unsaturated).
            let e = comb(&[(1.0, &r), (-1.0, &alpha)]);
            let inv = 1.0 / (m.tf + m.ts);
            let deriv = comb(&[(m.tf * inv, &deriv), (inv, &e), (-inv, &e_prev)]);
            let v = comb(&[(m.kp, &e), (1.0, &integral), (m.kd, &deriv)]);
            let integral = comb(&[(1.0, &integral), (m.ki * m.ts, &e)]);
            // The exact step under the held voltage.
            let f0 = comb(&[(m.c / m.j, &v), (-1.0 / m.j, &u0)]);
            let da = comb(&[(st.p1, &w), (st.p2, &f0), (st.p3, &f1)]);
            let w1 = comb(&[(st.e, &w), (st.p1, &f0), (st.p2, &f1)]);
            // V (V tau - K da) / R, and the trapezoid of R I^2 + B w^2.
            add_outer(&mut energy, st.tau / m.resistance, &v, &v);
            add_outer(&mut energy, -m.back_emf / m.resistance, &v, &da);
            for wk in [&w, &w1] {
                let di = comb(&[(1.0, &v), (-m.back_emf, wk)]);
                add_outer(&mut losses, 0.5 * st.tau / m.resistance, &di, &di);
                add_outer(&mut losses, 0.5 * st.tau * m.rotor_damping, wk, wk);
            }
            s = [comb(&[(1.0, &alpha), (1.0, &da)]), w1, integral, deriv, e];
            for (hi, vi) in out.h.iter_mut().zip(v) {
                hi[k] = vi;
            }
            out.x.push(s);
            out.energy.push(pack(&energy));
            out.losses.push(pack(&losses));
        }
        out
    }

    /// One joint across `n` (1..=[`MAX_BLOCK`]) samples from `zeta`, or None
    /// if a sample's PID output leaves +-`v_max` (the saturated loop is not
    /// linear).
    pub fn apply(&self, n: usize, zeta: &[f64; ZETA], v_max: f64) -> Option<Block> {
        // The outputs four samples at a time (the accumulators stay in registers).
        let (mut max_voltage, mut last_voltage) = (0.0f64, 0.0);
        for c in 0..n.div_ceil(4) {
            let mut v = [0.0; 4];
            for (hi, zi) in self.h.iter().zip(zeta) {
                for (vl, hl) in v.iter_mut().zip(&hi[4 * c..4 * c + 4]) {
                    *vl += zi * hl;
                }
            }
            for (l, vl) in v.iter().enumerate().take(n - 4 * c) {
                max_voltage = max_voltage.max(vl.abs());
                if 4 * c + l == n - 1 {
                    last_voltage = *vl;
                }
            }
        }
        if max_voltage > v_max {
            return None;
        }
        let x = &self.x[n - 1];
        let zz = products(zeta);
        let energy = dot_packed(&self.energy[n - 1], &zz);
        let losses = dot_packed(&self.losses[n - 1], &zz);
        Some(Block {
            state: std::array::from_fn(|i| dot(&x[i], zeta)),
            energy,
            losses,
            max_voltage,
            last_voltage,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::DcMotor;
    use crate::joint_control::{Pid, PidParams};
    use rand::{RngExt, SeedableRng};

    /// The thesis's motor and PID, one 0.1 ms sample.
    fn model() -> (SampleModel, PidParams, f64) {
        let m = DcMotor::default();
        let p = PidParams::default();
        let ts = 1e-4;
        let beta = m.joint_damping() / m.joint_inertia();
        let sm = SampleModel {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            tf: p.tf,
            ts,
            c: m.torque_per_volt(),
            j: m.joint_inertia(),
            back_emf: m.k_em * m.gear_ratio,
            resistance: m.resistance,
            rotor_damping: m.damping * m.gear_ratio * m.gear_ratio,
            step: ExpStep::new(beta, ts),
        };
        (sm, p, m.v_max)
    }

    /// The per-sample loop: `joint_control::Pid` and the exact step, sample
    /// by sample (as `MotorJoints::sample_joint` and `step_joint`).
    fn per_sample(m: &SampleModel, p: &PidParams, v_max: f64, n: usize, z: &[f64; ZETA]) -> Block {
        let mut pid = Pid::new(p.kp, p.ki, p.kd, p.tf, m.ts, Some(v_max)).unwrap();
        // A first sample whose error is e_prev, then the state set as zeta's.
        pid.step(z[4]);
        pid.set_linear_state([z[2], z[3], z[4]], 0.0);
        let (mut alpha, mut w) = (z[0], z[1]);
        let (mut energy, mut losses, mut max_v, mut last_v) = (0.0, 0.0, 0.0f64, 0.0);
        let st = &m.step;
        let loss = |v: f64, w: f64| {
            let di = v - m.back_emf * w;
            di * di / m.resistance + m.rotor_damping * w * w
        };
        for k in 0..n {
            let kf = k as f64;
            let r = z[5] + z[6] * kf + z[7] * kf * kf + z[8] * kf * kf * kf;
            let v = pid.step(r - alpha);
            max_v = max_v.max(pid.demand().abs());
            last_v = pid.demand();
            let rate = z[10] / m.ts;
            let u0 = z[9] + z[10] * kf;
            let f0 = (m.c * v - u0) / m.j;
            let f1 = -rate / m.j;
            let da = st.p1 * w + st.p2 * f0 + st.p3 * f1;
            let w1 = st.e * w + st.p1 * f0 + st.p2 * f1;
            energy += v * (v * st.tau - m.back_emf * da) / m.resistance;
            losses += 0.5 * st.tau * (loss(v, w) + loss(v, w1));
            alpha += da;
            w = w1;
        }
        let [i, d, e] = pid.linear_state().unwrap();
        Block {
            state: [alpha, w, i, d, e],
            energy,
            losses,
            max_voltage: max_v,
            last_voltage: last_v,
        }
    }

    #[test]
    fn a_block_is_the_per_sample_loop_regrouped() {
        let (m, p, v_max) = model();
        let lifted = LiftedSamples::new(&m);
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
        let (mut checked, mut declined) = (0, 0);
        for trial in 0..200 {
            let n = [2, 7, 23, 63, MAX_BLOCK][trial % 5];
            // A joint near its reference (mrad), moving, with a slowly turning
            // reference and a load of ~1 mN m.
            let z: [f64; ZETA] = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-0.5..0.5),
                rng.random_range(-2.0..2.0),
                rng.random_range(-2e-3..2e-3),
                0.0,
                rng.random_range(-3e-4..3e-4),
                rng.random_range(-1e-7..1e-7),
                rng.random_range(-1e-9..1e-9),
                rng.random_range(-2e-3..2e-3),
                rng.random_range(-1e-6..1e-6),
            ];
            let mut z = z;
            z[5] = z[0] + rng.random_range(-2e-3..2e-3);
            let reference = per_sample(&m, &p, v_max, n, &z);
            match lifted.apply(n, &z, v_max) {
                Some(b) => {
                    checked += 1;
                    for (x, y) in b.state.iter().zip(&reference.state) {
                        assert!(
                            (x - y).abs() <= 1e-10 * (1.0 + y.abs()),
                            "{b:?} vs {reference:?}"
                        );
                    }
                    // The voltages to round-off; the energies to 1e-7: their
                    // quadratic forms sum terms of the PID's gains (K_p 467 V/rad)
                    // that cancel to the small energy of a joint near its reference.
                    for (x, y, tol) in [
                        (b.energy, reference.energy, 1e-7),
                        (b.losses, reference.losses, 1e-7),
                        (b.max_voltage, reference.max_voltage, 1e-10),
                        (b.last_voltage, reference.last_voltage, 1e-10),
                    ] {
                        assert!((x - y).abs() <= tol * y.abs(), "{b:?} vs {reference:?}");
                    }
                }
                // Declined exactly when a sample of the loop saturated.
                None => {
                    declined += 1;
                    assert!(reference.max_voltage > v_max, "{reference:?}");
                }
            }
            if reference.max_voltage <= v_max {
                assert!(lifted.apply(n, &z, v_max).is_some());
            }
        }
        // Both branches ran (83 inside the supply, 117 declined, with this seed).
        assert!(
            checked > 50 && declined > 50,
            "{checked} inside, {declined} declined"
        );
    }
}
