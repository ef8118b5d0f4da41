//! Tests of the equations of motion: the structured solves against dense ones, the power balance, the prescribed motion against its oracle.

use super::*;
use crate::config::builtin;
use crate::fluid::Flow;

/// The oracles of these tests: the engine's former dense and per-link paths.
impl Swimmer {
    /// The per-link power budget (the engine's former path, the oracle of
    /// `BodyBalance::power`) of the low-Re prescribed motion just solved by
    /// [`Swimmer::low_re_body_rates`] (its frames, positions, shape
    /// velocities and fluid samples still in the workspace), body rates `y`,
    /// shape rates `s`, joint angles and rates `alpha`, `alphadot`: (power
    /// dissipated in the fluid, joint power sum_k u_k alphadot_k) in W, O(N).
    ///
    /// With w_i = v_i - v_f,i and the link's rotation relative to the fluid
    /// thetadot_i - Omega_f,i, the dissipation is `sum w^T R w + c_rot
    /// (thetadot - Omega_f)^2`; the zero-net-force balance gives the joint power
    /// `tau . alphadot = dissipation + sum (w^T R v_f + c_rot (thetadot -
    /// Omega_f) Omega_f)` (the second sum, the work done against the moving
    /// fluid, vanishes at rest), and the actuators add the springs' and dampers'
    /// share `K alpha alphadot + B alphadot^2` (u = tau + K alpha + B alphadot).
    #[allow(clippy::needless_range_loop)]
    fn low_re_prescribed_power(
        &self,
        y: &Vector3<f64>,
        s: &[f64],
        q: Vector2<f64>,
        alpha: &[f64],
        alphadot: &[f64],
    ) -> (f64, f64) {
        let l = &self.links;
        let ws = &self.ws;
        let (mut diss, mut exchange) = (0.0, 0.0);
        for i in 0..self.n_links() {
            let (t, nr) = (ws.tangent[i], ws.normal[i]);
            let r = ws.pos[i] - q;
            let fl = &ws.flow[i];
            let v = Vector2::new(y[1] - y[0] * r.y, y[2] + y[0] * r.x) + ws.vel[i];
            let w = v - fl.velocity;
            let (wt, wn) = (t.dot(&w), nr.dot(&w));
            let omega_f = nr.dot(&(fl.gradient * t));
            let rel = y[0] + s[i] - omega_f;
            diss += l.c_par[i] * wt * wt + l.c_perp[i] * wn * wn + l.c_rot[i] * rel * rel;
            exchange += l.c_par[i] * wt * t.dot(&fl.velocity)
                + l.c_perp[i] * wn * nr.dot(&fl.velocity)
                + l.c_rot[i] * rel * omega_f;
        }
        let j = &self.joints;
        let elastic: f64 = (0..alpha.len())
            .map(|k| (j.stiffness[k] * alpha[k] + j.damping[k] * alphadot[k]) * alphadot[k])
            .sum();
        (diss, diss + exchange + elastic)
    }

    /// The dense low-Re prescribed-shape projection `E^T K E y = E^T (g - K s)`
    /// (the engine's former path, O(N^2)): the oracle of `low_re_body_rates`.
    fn prescribed_low_re_dense(
        &mut self,
        t: f64,
        body: &[f64],
        alpha: &[f64],
        alphadot: &[f64],
    ) -> Result<Vector3<f64>> {
        self.shape_angles(body[0], alpha);
        let theta = std::mem::take(&mut self.ws.theta);
        self.prepare(t, &theta, Vector2::new(body[1], body[2]));
        self.ws.theta = theta;
        let mut shape = std::mem::take(&mut self.ws.shape);
        self.low_re_drag();
        let ws = &mut self.ws;
        crate::swimmer::mirror_lower(&mut ws.k);
        self.geometry
            .generalized_force(&ws.force, &ws.torque, &ws.normal, &mut ws.gforce);
        Self::shape_vector(alphadot, &mut shape);
        subtract_product(&ws.k, &shape, &mut ws.gforce);
        let y = self.solve_body();
        self.ws.shape = shape;
        y
    }
}

#[test]
fn link_tensor_is_the_outer_product_form() {
    for angle in [0.0, 0.3, -1.2, 2.9, 7.5] {
        let (s, c) = f64::sin_cos(angle);
        let (t, n) = (Vector2::new(c, s), Vector2::new(-s, c));
        let (ct, cn) = (0.013, 0.031);
        let outer = t * t.transpose() * ct + n * n.transpose() * cn;
        let m = link_tensor(&t, ct, cn);
        assert!((m - outer).amax() < 1e-17, "{m} vs {outer}");
        // Eigenpairs (c_t, t), (c_n, n).
        assert!((m * t - t * ct).norm() < 1e-17);
        assert!((m * n - n * cn).norm() < 1e-17);
    }
}

#[test]
fn rest_flow_after_a_moving_one_drops_the_old_samples() {
    let cfg = builtin("six_link").expect("built-in config");
    let mut fresh = Swimmer::from_config(&cfg).expect("swimmer");
    let mut reused = fresh.clone();
    let z = fresh
        .pose_to_z(0.2, [0.05, -0.02], &[0.3, -0.2, 0.1, 0.4, -0.1, 0.2])
        .unwrap();
    let u = vec![1e-4; fresh.n_joints()];
    let (mut a, mut b) = (vec![0.0; z.len()], vec![0.0; z.len()]);
    reused.set_flow(Flow::Shear(2.0));
    reused
        .medium_re_acceleration(0.0, &z, &vec![0.1; z.len()], &u, &mut b)
        .unwrap();
    reused.low_re_velocity(0.0, &z, &u, &mut b).unwrap();
    fresh.low_re_velocity(0.0, &z, &u, &mut a).unwrap();
    assert!(a.iter().zip(&b).any(|(x, y)| x != y), "shear had no effect");
    reused.set_flow(Flow::Rest);
    reused
        .medium_re_acceleration(0.0, &z, &vec![0.1; z.len()], &u, &mut b)
        .unwrap();
    fresh
        .medium_re_acceleration(0.0, &z, &vec![0.1; z.len()], &u, &mut a)
        .unwrap();
    assert_eq!(a, b);
    reused.low_re_velocity(0.0, &z, &u, &mut b).unwrap();
    fresh.low_re_velocity(0.0, &z, &u, &mut a).unwrap();
    assert_eq!(a, b);
}

#[test]
fn low_re_body_rates_equal_the_dense_projection() {
    let cfg = builtin("six_link").expect("built-in config");
    let alpha = [0.3, -0.2, 0.1, 0.4, -0.1, 0.2];
    let alphadot = [0.5, 0.1, -0.7, 0.2, 0.3, -0.4];
    for flow in [
        Flow::Rest,
        Flow::Shear(2.0),
        Flow::Uniform(Vector2::new(0.01, -0.02)),
    ] {
        let mut sw = Swimmer::from_config(&cfg).expect("swimmer");
        sw.set_flow(flow);
        let body = [0.7, 0.05, -0.3];
        let dense = sw
            .prescribed_low_re_dense(0.3, &body, &alpha, &alphadot)
            .unwrap();
        let mut fast = [0.0; 3];
        sw.prescribed_rhs(0.3, &body, &alpha, &alphadot, &[0.0; 6], &mut fast)
            .unwrap();
        for k in 0..3 {
            let scale = dense.amax().max(1e-12);
            assert!(
                (fast[k] - dense[k]).abs() < 1e-12 * scale,
                "ydot[{k}]: {} vs {}",
                fast[k],
                dense[k]
            );
        }
    }
}

#[test]
fn power_from_the_balance_equals_the_per_link_sums() {
    let cfg = builtin("six_link").expect("built-in config");
    let alpha = [0.3, -0.2, 0.1, 0.4, -0.1, 0.2];
    let alphadot = [0.5, 0.1, -0.7, 0.2, 0.3, -0.4];
    for flow in [
        Flow::Rest,
        Flow::Shear(2.0),
        Flow::Uniform(Vector2::new(0.01, -0.02)),
    ] {
        let mut sw = Swimmer::from_config(&cfg).expect("swimmer");
        sw.set_flow(flow);
        let body = [0.7, 0.05, -0.3];
        let mut y = [0.0; 3];
        let (diss, joint) = sw
            .prescribed_rhs_power(0.3, &body, &alpha, &alphadot, &[0.0; 6], &mut y, true)
            .unwrap();
        let shape = sw.ws.shape.clone();
        let q = Vector2::new(body[1], body[2]);
        let (d0, j0) = sw.low_re_prescribed_power(&Vector3::from(y), &shape, q, &alpha, &alphadot);
        assert!(diss > 0.0);
        assert!((diss - d0).abs() < 1e-12 * d0, "dissipation {diss} vs {d0}");
        assert!(
            (joint - j0).abs() < 1e-12 * d0,
            "joint power {joint} vs {j0}"
        );
    }
}
