//! Tests of the chain geometry: the holonomic constraints, Jacobians against
//! finite differences, the structured solve against dense Cholesky.

use super::*;
use nalgebra::DVector;

fn setup() -> (ChainGeometry, Vec<f64>, Vector2<f64>) {
    let g = ChainGeometry::new(&[0.1, 0.08, 0.12, 0.09, 0.15]);
    let theta = vec![0.3, -0.4, 1.1, 0.2, -0.7];
    (g, theta, Vector2::new(0.2, -0.1))
}

fn frames(g: &ChainGeometry, theta: &[f64]) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
    let mut t = vec![Vector2::zeros(); g.n()];
    let mut n = vec![Vector2::zeros(); g.n()];
    g.frames(theta, &mut t, &mut n);
    (t, n)
}

#[test]
fn holonomic_constraints_hold() {
    let (g, theta, q) = setup();
    let (t, _) = frames(&g, &theta);
    let mut p = vec![Vector2::zeros(); g.n()];
    g.positions(q, &t, &mut p);
    // The front end of link i coincides with the rear end of link i+1.
    for i in 0..g.n() - 1 {
        let front_i = p[i] + t[i] * (0.5 * g.length[i]);
        let rear_next = p[i + 1] - t[i + 1] * (0.5 * g.length[i + 1]);
        assert!((front_i - rear_next).norm() < 1e-15);
    }
    assert_eq!(p[g.n() - 1], q);
}

#[test]
fn jacobians_match_finite_differences() {
    let (g, theta, q) = setup();
    let n = g.n();
    let (_, nrm) = frames(&g, &theta);
    let pos = |z: &[f64]| {
        let (t, _) = frames(&g, &z[..n]);
        let mut p = vec![Vector2::zeros(); n];
        g.positions(Vector2::new(z[n], z[n + 1]), &t, &mut p);
        p
    };
    let mut z: Vec<f64> = theta.clone();
    z.extend([q.x, q.y]);
    let h = 1e-6;
    for i in 0..n {
        let jac = g.jacobian(i, &nrm);
        for c in 0..n + 2 {
            let mut zp = z.clone();
            let mut zm = z.clone();
            zp[c] += h;
            zm[c] -= h;
            let fd = (pos(&zp)[i] - pos(&zm)[i]) / (2.0 * h);
            assert!((fd.x - jac[(0, c)]).abs() < 1e-9, "J[{i}] col {c}");
            assert!((fd.y - jac[(1, c)]).abs() < 1e-9, "J[{i}] col {c}");
        }
    }
}

#[test]
fn velocities_and_bias_match_dense_jacobian_and_its_derivative() {
    let (g, theta, _) = setup();
    let n = g.n();
    let (t, nrm) = frames(&g, &theta);
    let thd = [0.5, -1.2, 0.3, 2.0, -0.4];
    let qd = Vector2::new(0.03, -0.02);
    let mut v = vec![Vector2::zeros(); n];
    g.velocities(&thd, qd, &nrm, &mut v);
    let mut zd: Vec<f64> = thd.to_vec();
    zd.extend([qd.x, qd.y]);
    let zd = nalgebra::DVector::from_vec(zd);
    for (i, vi) in v.iter().enumerate() {
        let dense = g.jacobian(i, &nrm) * &zd;
        assert!((dense - vi).norm() < 1e-14);
    }
    // Jdot zdot by central difference of J along theta(t) = theta + thd t.
    let mut a = vec![Vector2::zeros(); n];
    g.bias_accelerations(&thd, &t, &mut a);
    let h = 1e-6;
    let tp: Vec<f64> = theta.iter().zip(&thd).map(|(x, d)| x + d * h).collect();
    let tm: Vec<f64> = theta.iter().zip(&thd).map(|(x, d)| x - d * h).collect();
    let (_, np) = frames(&g, &tp);
    let (_, nm) = frames(&g, &tm);
    for (i, ai) in a.iter().enumerate() {
        let fd = (g.jacobian(i, &np) * &zd - g.jacobian(i, &nm) * &zd) / (2.0 * h);
        assert!((fd - ai).norm() < 1e-8, "bias {i}");
    }
}

#[test]
fn structured_solve_matches_dense_cholesky() {
    for (lengths, theta) in [
        (
            vec![0.1, 0.08, 0.12, 0.09, 0.15],
            vec![0.3, -0.4, 1.1, 0.2, -0.7],
        ),
        (vec![0.1, 0.1], vec![3.0, -3.0]),
        // A long, tightly coiled chain.
        (
            vec![0.05; 16],
            (0..16)
                .map(|i| 2.5 * i as f64 - 0.1 * (i * i) as f64)
                .collect(),
        ),
    ] {
        let g = ChainGeometry::new(&lengths);
        let n = g.n();
        let (t, nrm) = frames(&g, &theta);
        let coef = |i: usize| (0.02 + 0.003 * i as f64, 0.05 - 0.001 * i as f64);
        let a: Vec<Matrix2<f64>> = (0..n)
            .map(|i| {
                let (cp, cn) = coef(i);
                t[i] * t[i].transpose() * cp + nrm[i] * nrm[i].transpose() * cn
            })
            .collect();
        let d: Vec<f64> = (0..n).map(|i| 1e-4 * (i + 1) as f64).collect();
        let b: Vec<f64> = (0..n + 2).map(|i| (0.7 * i as f64).sin()).collect();
        let mut k = DMatrix::zeros(n + 2, n + 2);
        g.assemble(&a, &d, &nrm, &mut k);
        mirror_lower(&mut k);
        let dense = k
            .clone()
            .cholesky()
            .unwrap()
            .solve(&DVector::from_column_slice(&b));
        let mut x = b.clone();
        assert!(ChainSolver::new(n).solve(&g, &a, &d, &nrm, &mut x));
        let scale = dense.amax();
        for (xi, di) in x.iter().zip(dense.iter()) {
            assert!((xi - di).abs() <= 1e-12 * scale, "{x:?} vs {dense}");
        }
        // K x = b.
        let kx = &k * DVector::from_column_slice(&x);
        for (r, bi) in kx.iter().zip(&b) {
            assert!((r - bi).abs() < 1e-12, "residual {r} vs {bi}");
        }
        // The link-frame form of the same matrices (A_i not stored).
        let (cp, cn): (Vec<f64>, Vec<f64>) = (0..n).map(coef).unzip();
        let mut xf = b.clone();
        assert!(ChainSolver::new(n).solve_link_frames(&g, (&cp, &cn), &d, &t, &nrm, &mut xf));
        for (xi, di) in xf.iter().zip(dense.iter()) {
            assert!((xi - di).abs() <= 1e-12 * scale, "{xf:?} vs {dense}");
        }
        // Not positive definite: reported, not solved.
        let bad: Vec<f64> = d.iter().map(|v| -1.0 - v).collect();
        assert!(!ChainSolver::new(n).solve(&g, &a, &bad, &nrm, &mut x));
        let nan = vec![f64::NAN; n];
        assert!(!ChainSolver::new(n).solve(&g, &a, &nan, &nrm, &mut x));
    }
}

#[test]
fn structured_solve_matches_dense_cholesky_on_random_chains() {
    // xorshift64*: a fixed, dependency-free stream of uniforms in [0, 1).
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..300 {
        let n = 1 + case % 20;
        let lengths: Vec<f64> = (0..n).map(|_| 0.01 + 0.2 * uniform()).collect();
        let theta: Vec<f64> = (0..n).map(|_| 8.0 * uniform() - 4.0).collect();
        let g = ChainGeometry::new(&lengths);
        let (_, nrm) = frames(&g, &theta);
        // General symmetric positive definite per-link matrices (not
        // aligned with the link), as the medium-Re mass terms can be.
        let a: Vec<Matrix2<f64>> = (0..n)
            .map(|_| {
                let (p, q) = (0.01 + uniform(), 0.01 + uniform());
                let (s, c) = (6.3 * uniform()).sin_cos();
                let e = Vector2::new(c, s);
                let f = Vector2::new(-s, c);
                e * e.transpose() * p + f * f.transpose() * q
            })
            .collect();
        let d: Vec<f64> = (0..n).map(|_| 1e-3 * (0.1 + uniform())).collect();
        let b: Vec<f64> = (0..n + 2).map(|_| 2.0 * uniform() - 1.0).collect();
        let mut k = DMatrix::zeros(n + 2, n + 2);
        g.assemble(&a, &d, &nrm, &mut k);
        mirror_lower(&mut k);
        let dense = k
            .clone()
            .cholesky()
            .expect("SPD")
            .solve(&DVector::from_column_slice(&b));
        let mut x = b.clone();
        assert!(ChainSolver::new(n).solve(&g, &a, &d, &nrm, &mut x));
        // Both are backward stable: compare to the conditioning's scale.
        let cond = {
            let ev = k.clone().symmetric_eigenvalues();
            ev.max() / ev.min()
        };
        let scale = dense.amax();
        for (xi, di) in x.iter().zip(dense.iter()) {
            assert!(
                (xi - di).abs() <= 1e-14 * cond.max(1.0) * scale,
                "case {case}: {x:?} vs {dense}"
            );
        }
    }
}

#[test]
fn assembly_and_generalized_force_match_dense_products() {
    let (g, theta, _) = setup();
    let n = g.n();
    let (t, nrm) = frames(&g, &theta);
    let a: Vec<Matrix2<f64>> = (0..n)
        .map(|i| {
            let (cp, cn) = (0.02 + 0.01 * i as f64, 0.05 - 0.003 * i as f64);
            t[i] * t[i].transpose() * cp + nrm[i] * nrm[i].transpose() * cn
        })
        .collect();
    let d: Vec<f64> = (0..n).map(|i| 1e-3 * (i + 1) as f64).collect();
    // Poison the upper triangle: assemble must write the lower one only.
    let mut k = DMatrix::from_element(n + 2, n + 2, f64::NAN);
    g.assemble(&a, &d, &nrm, &mut k);
    mirror_lower(&mut k);
    assert!(
        k.iter().all(|v| v.is_finite()),
        "lower triangle not fully written"
    );
    let mut dense = DMatrix::<f64>::zeros(n + 2, n + 2);
    for i in 0..n {
        let j = g.jacobian(i, &nrm);
        dense += j.transpose() * a[i] * &j;
        dense[(i, i)] += d[i];
    }
    assert!((&k - &dense).amax() < 1e-15, "{k} vs {dense}");

    let f: Vec<Vector2<f64>> = (0..n)
        .map(|i| Vector2::new(0.1 * i as f64 - 0.2, 0.05 + 0.02 * i as f64))
        .collect();
    let tau: Vec<f64> = (0..n).map(|i| 0.01 * i as f64).collect();
    let mut q = vec![0.0; n + 2];
    g.generalized_force(&f, &tau, &nrm, &mut q);
    let mut qd = nalgebra::DVector::<f64>::zeros(n + 2);
    for i in 0..n {
        qd += g.jacobian(i, &nrm).transpose() * f[i];
        qd[i] += tau[i];
    }
    for c in 0..n + 2 {
        assert!((q[c] - qd[c]).abs() < 1e-15);
    }
}
