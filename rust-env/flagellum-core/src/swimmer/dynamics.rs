//! Equations of motion (MODEL.md sections 2-3, thesis [3.13-3.57]).
//!
//! Fluid forces on link i with relative velocity w_i = v_i - v_f,i:
//!
//! ```text
//! F_v,i   = -R_i w_i,          R_i = c_par t t^T + c_perp n n^T         [3.13-3.17]
//! tau_v,i = -c_rot (thetadot_i - Omega_f,i),  Omega_f,i = n_i . (grad v_f t_i)
//! F_a,i   = -A_i (a_i - vdot_f,i) - thetadot_i (ca_par (w.n) t - ca_perp (w.t) n)   [3.18-3.23]
//! tau_a,i = -ca_rot thetaddot_i,  A_i = ca_par t t^T + ca_perp n n^T
//! ```
//!
//! where vdot_f,i is the rate of change of the fluid velocity seen along the
//! link's path, dv_f/dt + (grad v_f) v_i. Generalized forces come by virtual
//! work (J_i^T F, tau e_i) and joints add D^T (u - K alpha - B alphadot).

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::cholesky::cholesky_solve;
use super::{Swimmer, check_len};
use crate::config::Model;
use crate::error::{Error, Result};

/// The link tensor `c_t t t^T + c_n n n^T` of a unit tangent t = (c, s) and
/// its normal n = (-s, c) (the resistance R_i or added mass A_i), written
/// out entrywise: `[[c_t c^2 + c_n s^2, (c_t - c_n) c s], [.., c_t s^2 + c_n c^2]]`.
#[inline]
fn link_tensor(t: &Vector2<f64>, c_t: f64, c_n: f64) -> Matrix2<f64> {
    let (cc, ss, cs) = (t.x * t.x, t.y * t.y, t.x * t.y);
    let off = (c_t - c_n) * cs;
    Matrix2::new(c_t * cc + c_n * ss, off, off, c_t * ss + c_n * cc)
}

/// The low-Re rigid-motion balance A y = b of a prescribed shape and the
/// sums of its power budget ([`Swimmer::low_re_body_rates`]).
#[derive(Default)]
struct BodyBalance {
    a: Matrix3<f64>,
    b: Vector3<f64>,
    /// Dissipation with the body held still, sum w^T R w + c_rot sigma^2 (W).
    c: f64,
    /// The exchange with the fluid is beta . y - gamma (W).
    beta: Vector3<f64>,
    gamma: f64,
}

impl BodyBalance {
    /// (Dissipated power c - b . y, exchanged power beta . y - gamma) at the
    /// solution y of A y = b (W); the dissipation is clamped at 0 against
    /// round-off.
    fn power(&self, y: &Vector3<f64>) -> (f64, f64) {
        (
            (self.c - self.b.dot(y)).max(0.0),
            self.beta.dot(y) - self.gamma,
        )
    }
}

impl Swimmer {
    /// Fills the frames from `theta`, and positions and fluid samples where
    /// the fluid moves (at rest, `ws.flow` holds [`crate::fluid::FlowSample::REST`], kept so
    /// by [`Swimmer::set_flow`]).
    pub(super) fn prepare(&mut self, t: f64, theta: &[f64], q: Vector2<f64>) {
        let n = self.n_links();
        let ws = &mut self.ws;
        self.geometry.frames(theta, &mut ws.tangent, &mut ws.normal);
        if !self.flow.is_rest() {
            self.geometry.positions(q, &ws.tangent, &mut ws.pos);
            self.flow.sample_points(&ws.pos[..n], t, &mut ws.flow[..n]);
        }
    }

    /// Solves `(K + D^T B D) x = b` in place (`x` holds b on entry), K the
    /// chain matrix of `ws.mats` and the rotational terms (the links' `c_rot`
    /// at low Re, `ws.rot` at medium Re), B the joint damping if `damped`.
    /// Undamped, K's chain structure gives an O(N) solve; with damping, K is
    /// assembled (lower triangle of `ws.k`, left holding its factor) and
    /// factored densely.
    fn solve_chain(&mut self, low_re: bool, damped: bool, x: &mut [f64]) -> Result<()> {
        let ws = &mut self.ws;
        let rot: &[f64] = if low_re { &self.links.c_rot } else { &ws.rot };
        let ok = if damped {
            self.geometry.assemble(&ws.mats, rot, &ws.normal, &mut ws.k);
            super::add_joint_damping(&self.joints.damping, &mut ws.k);
            cholesky_solve(ws.k.as_mut_slice(), x.len(), x)
        } else {
            ws.solver
                .solve(&self.geometry, &ws.mats, rot, &ws.normal, x)
        };
        if ok {
            Ok(())
        } else {
            Err(not_positive_definite())
        }
    }

    /// Joint torque term `u - K alpha` (and `- B alphadot` if `with_damping`)
    /// into `ws.joint`; passive joints take no actuator torque.
    fn joint_torque(&mut self, u: &[f64], with_damping: bool) {
        let ws = &mut self.ws;
        let j = &self.joints;
        for (k, tau) in ws.joint.iter_mut().enumerate() {
            let act = if j.actuated[k] { u[k] } else { 0.0 };
            *tau = act - j.stiffness[k] * ws.alpha[k];
            if with_damping {
                *tau -= j.damping[k] * ws.alphadot[k];
            }
        }
    }

    /// Low-Re generalized velocity: solves
    /// `(R(z) + D^T B D) zdot = sum J^T R v_f + sum c_rot Omega_f e + D^T (u - K alpha)`
    /// [3.46-3.51] for `zdot` (N+2). Entries of `u` at passive joints are ignored.
    pub fn low_re_velocity(
        &mut self,
        t: f64,
        z: &[f64],
        u: &[f64],
        zdot: &mut [f64],
    ) -> Result<()> {
        let n = self.n_links();
        check_len("z", z, n + 2)?;
        check_len("u", u, n - 1)?;
        check_len("zdot", zdot, n + 2)?;
        self.prepare(t, &z[..n], Vector2::new(z[n], z[n + 1]));
        let l = &self.links;
        let ws = &mut self.ws;
        let rest = self.flow.is_rest();
        // The resistance tensors R_i are stored for the fluid force and the
        // dense (damped) solve; the structured solve forms them itself.
        if self.damped || !rest {
            for (m, (t, (cp, cn))) in ws
                .mats
                .iter_mut()
                .zip(ws.tangent.iter().zip(l.c_par.iter().zip(&l.c_perp)))
            {
                *m = link_tensor(t, *cp, *cn);
            }
        }
        // The right-hand side is assembled in `zdot` and solved in place:
        // D^T (u - K alpha), alpha_k = theta_{k+1} - theta_k (the arithmetic of
        // `joint_angles`, `joint_torque`, `add_joint_torques`), plus the fluid term.
        let j = &self.joints;
        let taus = z[..n]
            .windows(2)
            .zip(u.iter().zip(&j.actuated[..n - 1]))
            .zip(&j.stiffness[..n - 1])
            .map(|((w, (u, act)), k)| if *act { *u } else { 0.0 } - k * (w[1] - w[0]));
        if rest {
            // Fluid at rest: only the joints drive the chain,
            // rhs_k = tau_{k-1} - tau_k (tau_{-1} = tau_{N-1} = 0).
            let (angles, q) = zdot.split_at_mut(n);
            let mut prev = 0.0;
            for (r, tau) in angles.iter_mut().zip(taus) {
                *r = prev - tau;
                prev = tau;
            }
            angles[n - 1] = prev;
            q.fill(0.0);
        } else {
            for i in 0..n {
                let s = &ws.flow[i];
                ws.force[i] = ws.mats[i] * s.velocity;
                ws.torque[i] = l.c_rot[i] * ws.normal[i].dot(&(s.gradient * ws.tangent[i]));
            }
            self.geometry
                .generalized_force(&ws.force, &ws.torque, &ws.normal, zdot);
            for (k, tau) in taus.enumerate() {
                zdot[k] -= tau;
                zdot[k + 1] += tau;
            }
        }
        if self.damped {
            return self.solve_chain(true, true, zdot);
        }
        let ok = ws.solver.solve_link_frames(
            &self.geometry,
            (&l.c_par, &l.c_perp),
            &l.c_rot,
            &ws.tangent,
            &ws.normal,
            zdot,
        );
        if ok {
            Ok(())
        } else {
            Err(not_positive_definite())
        }
    }

    /// Medium-Re per-link forces and torques, except the joint terms, into
    /// `ws.force` / `ws.torque`, and the per-link inertias (mass matrix
    /// terms) into `ws.mats` / `ws.rot`. Needs `ws.thetadot` set and `prepare`
    /// called.
    fn medium_re_forces(&mut self, qdot: Vector2<f64>) {
        let n = self.n_links();
        let l = &self.links;
        let ws = &mut self.ws;
        self.geometry
            .velocities(&ws.thetadot, qdot, &ws.normal, &mut ws.vel);
        self.geometry
            .bias_accelerations(&ws.thetadot, &ws.tangent, &mut ws.bias);
        for i in 0..n {
            let (t, nr) = (ws.tangent[i], ws.normal[i]);
            let s = &ws.flow[i];
            let w = ws.vel[i] - s.velocity;
            let drag = link_tensor(&t, l.c_par[i], l.c_perp[i]);
            let added = link_tensor(&t, l.ca_par[i], l.ca_perp[i]);
            let inertia = added + Matrix2::identity() * l.mass[i];
            let vdot_f = s.dvdt + s.gradient * ws.vel[i];
            let omega_f = nr.dot(&(s.gradient * t));
            let thd = ws.thetadot[i];
            ws.force[i] = -(drag * w) + added * vdot_f
                - (t * (l.ca_par[i] * w.dot(&nr)) - nr * (l.ca_perp[i] * w.dot(&t))) * thd
                - inertia * ws.bias[i];
            ws.torque[i] = -l.c_rot[i] * (thd - omega_f);
            ws.mats[i] = inertia;
            ws.rot[i] = l.inertia[i] + l.ca_rot[i];
        }
    }

    /// The mass matrix M(z) of the medium-Re terms in `ws.mats` / `ws.rot`
    /// into `ws.k` (both triangles).
    fn assemble_mass_matrix(&mut self) {
        let ws = &mut self.ws;
        self.geometry
            .assemble(&ws.mats, &ws.rot, &ws.normal, &mut ws.k);
        super::mirror_lower(&mut ws.k);
    }

    /// Medium-Re generalized acceleration: solves `M(z) zddot = Q(z, zdot, t) +
    /// D^T (u - K alpha - B alphadot)` [3.24-3.34] for `zddot` (N+2).
    pub fn medium_re_acceleration(
        &mut self,
        t: f64,
        z: &[f64],
        zdot: &[f64],
        u: &[f64],
        zddot: &mut [f64],
    ) -> Result<()> {
        let n = self.n_links();
        check_len("z", z, n + 2)?;
        check_len("zdot", zdot, n + 2)?;
        check_len("u", u, n - 1)?;
        check_len("zddot", zddot, n + 2)?;
        self.prepare(t, &z[..n], Vector2::new(z[n], z[n + 1]));
        self.ws.thetadot.copy_from_slice(&zdot[..n]);
        self.medium_re_forces(Vector2::new(zdot[n], zdot[n + 1]));
        let ws = &mut self.ws;
        self.geometry
            .generalized_force(&ws.force, &ws.torque, &ws.normal, zddot);
        super::joint_angles(&z[..n], &mut ws.alpha);
        super::joint_angles(&zdot[..n], &mut ws.alphadot);
        self.joint_torque(u, true);
        super::add_joint_torques(&self.ws.joint, zddot);
        // Damping acts through the right-hand side here: M keeps its structure.
        self.solve_chain(false, false, zddot)
    }

    /// Time derivative of the torque-driven state (see [`Swimmer::state_dim`]).
    pub fn torque_rhs(
        &mut self,
        t: f64,
        state: &[f64],
        u: &[f64],
        dstate: &mut [f64],
    ) -> Result<()> {
        let m = self.n_links() + 2;
        check_len("state", state, self.state_dim())?;
        check_len("dstate", dstate, self.state_dim())?;
        match self.model {
            Model::LowRe => self.low_re_velocity(t, state, u, dstate),
            Model::MediumRe => {
                let (z, zdot) = state.split_at(m);
                let (dz, dzdot) = dstate.split_at_mut(m);
                dz.copy_from_slice(zdot);
                self.medium_re_acceleration(t, z, zdot, u, dzdot)
            }
        }
    }

    /// Link angles from the head angle and joint angles into `ws.theta`, and
    /// the shape part of the rates `-sum_{k>=i} alphadot_k` into `shape`.
    fn shape_angles(&mut self, theta_head: f64, alpha: &[f64]) {
        let n = self.n_links();
        let th = &mut self.ws.theta;
        th[n - 1] = theta_head;
        for i in (0..n - 1).rev() {
            th[i] = th[i + 1] - alpha[i];
        }
    }

    /// `out[i] = -sum_{k >= i} rate_k` for the angle block, zero for q: the
    /// generalized velocity (or acceleration) of a pure shape change that keeps
    /// the head fixed.
    fn shape_vector(rate: &[f64], out: &mut [f64]) {
        let n = rate.len() + 1;
        out[n - 1] = 0.0;
        for i in (0..n - 1).rev() {
            out[i] = out[i + 1] - rate[i];
        }
        out[n] = 0.0;
        out[n + 1] = 0.0;
    }

    /// Low-Re drag of the prepared pose: per-link resistance matrices R_i
    /// (MODEL.md section 2), the flow's drag force R_i v_f and rotational torque
    /// c_rot n . (grad v_f) t at each link, and the chain matrix K (lower
    /// triangle) assembled from them.
    fn low_re_drag(&mut self) {
        let l = &self.links;
        let ws = &mut self.ws;
        for i in 0..l.c_par.len() {
            ws.mats[i] = link_tensor(&ws.tangent[i], l.c_par[i], l.c_perp[i]);
            let s = &ws.flow[i];
            ws.force[i] = ws.mats[i] * s.velocity;
            ws.torque[i] = l.c_rot[i] * ws.normal[i].dot(&(s.gradient * ws.tangent[i]));
        }
        self.geometry
            .assemble(&ws.mats, &l.c_rot, &ws.normal, &mut ws.k);
    }

    /// Projects the balance `E^T (K x - g) = 0` onto the three body
    /// coordinates y = (theta_head, q): `E^T K E y = E^T g`, with E mapping y
    /// to a rigid motion of z. Reads `ws.k`, `ws.gforce` (g); returns y.
    fn solve_body(&self) -> Result<Vector3<f64>> {
        let n = self.n_links();
        let k = &self.ws.k;
        let g = &self.ws.gforce;
        // Columns of K E: angle-block row sums, then the q columns.
        let mut a = Matrix3::zeros();
        let mut b = Vector3::zeros();
        let mut ke = [[0.0; 3]; 2];
        for r in 0..n + 2 {
            let mut s = 0.0;
            for c in 0..n {
                s += k[(r, c)];
            }
            let row = [s, k[(r, n)], k[(r, n + 1)]];
            if r < n {
                for c in 0..3 {
                    a[(0, c)] += row[c];
                }
                b[0] += g[r];
            } else {
                ke[r - n] = row;
                b[r - n + 1] = g[r];
            }
        }
        for c in 0..3 {
            a[(1, c)] = ke[0][c];
            a[(2, c)] = ke[1][c];
        }
        a.cholesky().map(|ch| ch.solve(&b)).ok_or_else(|| {
            Error::Numerical("body resistance matrix is not positive definite".into())
        })
    }

    /// Low-Re body rates ydot = (omega, v) of a prescribed shape, in O(N): the
    /// prepared frames (and fluid samples), the shape part of the link rates
    /// `s` (N+2, [`Swimmer::shape_vector`]) and the head position `q`; with
    /// `power` also the (power dissipated in the fluid, power exchanged with
    /// the moving fluid) of that motion (W), else zeros.
    ///
    /// Link i moves with v_i = v + omega r_i^perp + u_i, r_i = p_i - q,
    /// r^perp = (-r_y, r_x), u_i the link velocity of the shape change with
    /// the head held still, and turns at omega + s_i. Zero net fluid force and
    /// torque about q (the projection E^T of the generalized balance onto the
    /// rigid motions) give the 3 x 3 SPD system A y = b,
    ///
    /// ```text
    /// [ sum r^T R r + c_rot   sum (R r)^T ] [omega]   [ sum r^T R w + c_rot sigma_i ]
    /// [ sum R r               sum R       ] [  v  ] = [ sum R w                     ]
    /// ```
    ///
    /// (r = r_i^perp, R = R_i, w = v_f,i - u_i, sigma_i = Omega_f,i - s_i),
    /// solved by Cholesky. Equal to the dense projection `E^T K E y = E^T (g -
    /// K s)` to round-off (tested).
    ///
    /// The power comes from the same sums ([`BodyBalance::power`]): the
    /// dissipation `sum (J_i y - w)^T R (J_i y - w) + c_rot (omega - sigma_i)^2`
    /// is the quadratic `y^T A y - 2 b . y + c` with `c = sum w^T R w + c_rot
    /// sigma_i^2`, which at the balance A y = b is `c - b . y`; the exchange
    /// with the fluid `sum (J_i y - w)^T R v_f + c_rot (omega - sigma_i) Omega_f`
    /// is linear in y. Equal to the per-link sums to round-off (tested).
    // Six per-link arrays are read at the same index: a range reads clearest.
    #[allow(clippy::needless_range_loop)]
    fn low_re_body_rates(
        &mut self,
        s: &[f64],
        q: Vector2<f64>,
        power: bool,
    ) -> Result<(Vector3<f64>, (f64, f64))> {
        let n = self.n_links();
        let l = &self.links;
        let ws = &mut self.ws;
        if self.flow.is_rest() {
            // (Where the fluid moves, `prepare` placed the links to sample it.)
            self.geometry.positions(q, &ws.tangent, &mut ws.pos);
        }
        self.geometry
            .velocities(&s[..n], Vector2::zeros(), &ws.normal, &mut ws.vel);
        let mut bal = BodyBalance::default();
        let (a, b) = (&mut bal.a, &mut bal.b);
        for i in 0..n {
            let (t, nr) = (ws.tangent[i], ws.normal[i]);
            let r = ws.pos[i] - q;
            let (cp, cn, cr) = (l.c_par[i], l.c_perp[i], l.c_rot[i]);
            // In the link's frame (t, n), R = c_par t t^T + c_perp n n^T is
            // diagonal: with r^perp = (-r_y, r_x) = rt t + rn n and w = wt t + wn n,
            // R r^perp = c_par rt t + c_perp rn n, r^perp . R r^perp = c_par rt^2
            // + c_perp rn^2 and r^perp . R w = c_par rt wt + c_perp rn wn.
            let (rt, rn) = (t.y * r.x - t.x * r.y, t.dot(&r));
            let rr = t * (cp * rt) + nr * (cn * rn);
            let fl = &ws.flow[i];
            let w = fl.velocity - ws.vel[i];
            let (wt, wn) = (t.dot(&w), nr.dot(&w));
            let rw = t * (cp * wt) + nr * (cn * wn);
            let omega_f = nr.dot(&(fl.gradient * t));
            let sigma = omega_f - s[i];
            let d = cp - cn;
            a[(0, 0)] += cp * rt * rt + cn * rn * rn + cr;
            a[(1, 0)] += rr.x;
            a[(2, 0)] += rr.y;
            a[(1, 1)] += cn + d * t.x * t.x;
            a[(2, 1)] += d * t.x * t.y;
            a[(2, 2)] += cn + d * t.y * t.y;
            b[0] += cp * rt * wt + cn * rn * wn + cr * sigma;
            b[1] += rw.x;
            b[2] += rw.y;
            if power {
                let vf = fl.velocity;
                let (vt, vn) = (cp * t.dot(&vf), cn * nr.dot(&vf));
                let rvf = t * vt + nr * vn;
                bal.c += cp * wt * wt + cn * wn * wn + cr * sigma * sigma;
                bal.beta[0] += rt * vt + rn * vn + cr * omega_f;
                bal.beta[1] += rvf.x;
                bal.beta[2] += rvf.y;
                bal.gamma += wt * vt + wn * vn + cr * sigma * omega_f;
            }
        }
        a[(0, 1)] = a[(1, 0)];
        a[(0, 2)] = a[(2, 0)];
        a[(1, 2)] = a[(2, 1)];
        let y = bal.a.cholesky().map(|ch| ch.solve(&bal.b)).ok_or_else(|| {
            Error::Numerical("body resistance matrix is not positive definite".into())
        })?;
        Ok((y, if power { bal.power(&y) } else { (0.0, 0.0) }))
    }

    /// Joint power of the springs and dampers, sum_k (K_k alpha_k + B_k
    /// alphadot_k) alphadot_k (W): the actuators' share beyond the fluid's
    /// (u = tau + K alpha + B alphadot).
    fn elastic_power(&self, alpha: &[f64], alphadot: &[f64]) -> f64 {
        let j = &self.joints;
        (0..alpha.len())
            .map(|k| (j.stiffness[k] * alpha[k] + j.damping[k] * alphadot[k]) * alphadot[k])
            .sum()
    }

    /// Prescribed-shape body dynamics ("ideal discretized motion"): the joint
    /// angles follow `alpha(t)` exactly (with rates `alphadot` and, at medium
    /// Re, accelerations `alphaddot`), and the body coordinates
    /// y = (theta_head, q_x, q_y) move so that net fluid force and torque
    /// balance (low Re) or obey Newton's laws (medium Re). `body` is y (low Re)
    /// or (y, ydot) (medium Re); writes its time derivative into `dbody`.
    #[allow(clippy::too_many_arguments)]
    pub fn prescribed_rhs(
        &mut self,
        t: f64,
        body: &[f64],
        alpha: &[f64],
        alphadot: &[f64],
        alphaddot: &[f64],
        dbody: &mut [f64],
    ) -> Result<()> {
        self.prescribed_rhs_power(t, body, alpha, alphadot, alphaddot, dbody, false)
            .map(|_| ())
    }

    /// [`Swimmer::prescribed_rhs`] that also returns the instantaneous (power
    /// dissipated in the fluid, joint power sum_k u_k alphadot_k) in W if
    /// `power` (else zeros). Low Re: O(N) from the quantities of the body
    /// balance, no allocation; medium Re: the joint torques come from the
    /// dense reconstruction ([`crate::swimmer::prescribed_motion`]), which allocates.
    #[allow(clippy::too_many_arguments)]
    pub fn prescribed_rhs_power(
        &mut self,
        t: f64,
        body: &[f64],
        alpha: &[f64],
        alphadot: &[f64],
        alphaddot: &[f64],
        dbody: &mut [f64],
        power: bool,
    ) -> Result<(f64, f64)> {
        let n = self.n_links();
        check_len("body", body, self.body_state_dim())?;
        check_len("dbody", dbody, self.body_state_dim())?;
        check_len("alpha", alpha, n - 1)?;
        check_len("alphadot", alphadot, n - 1)?;
        check_len("alphaddot", alphaddot, n - 1)?;
        self.shape_angles(body[0], alpha);
        let theta = std::mem::take(&mut self.ws.theta);
        self.prepare(t, &theta, Vector2::new(body[1], body[2]));
        self.ws.theta = theta;
        let mut shape = std::mem::take(&mut self.ws.shape);
        match self.model {
            Model::LowRe => {
                Self::shape_vector(alphadot, &mut shape);
                let q = Vector2::new(body[1], body[2]);
                let res = self.low_re_body_rates(&shape, q, power);
                self.ws.shape = shape;
                let (y, (diss, exchange)) = res?;
                dbody.copy_from_slice(y.as_slice());
                if !power {
                    return Ok((0.0, 0.0));
                }
                // The joints' power: the fluid's share plus the springs' and dampers'.
                let joint = diss + exchange + self.elastic_power(alpha, alphadot);
                Ok((diss, joint))
            }
            Model::MediumRe => {
                Self::shape_vector(alphadot, &mut shape);
                for (thd, s) in self.ws.thetadot.iter_mut().zip(&shape) {
                    *thd = body[3] + s;
                }
                self.medium_re_forces(Vector2::new(body[4], body[5]));
                self.assemble_mass_matrix();
                let ws = &mut self.ws;
                self.geometry
                    .generalized_force(&ws.force, &ws.torque, &ws.normal, &mut ws.gforce);
                Self::shape_vector(alphaddot, &mut shape);
                subtract_product(&ws.k, &shape, &mut ws.gforce);
                let y = self.solve_body();
                self.ws.shape = shape;
                let y = y?;
                dbody[..3].copy_from_slice(&body[3..]);
                dbody[3..].copy_from_slice(y.as_slice());
                if !power {
                    return Ok((0.0, 0.0));
                }
                let (z, zdot, u) =
                    super::prescribed_motion(self, t, body, alpha, alphadot, alphaddot)?;
                let p = self.power(t, &z, &zdot, &u)?;
                Ok((p.dissipated, p.joint.iter().sum()))
            }
        }
    }

    /// Full generalized coordinates and velocities of a prescribed-shape state:
    /// returns (z, zdot) from the body state and the shape (alpha, alphadot).
    /// At low Re the body rates are computed from the balance (needs `t`).
    pub fn prescribed_full_state(
        &mut self,
        t: f64,
        body: &[f64],
        alpha: &[f64],
        alphadot: &[f64],
        alphaddot: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = self.n_links();
        let z = self.pose_to_z(body[0], [body[1], body[2]], alpha)?;
        let ydot: Vec<f64> = match self.model {
            Model::LowRe => {
                let mut d = vec![0.0; 3];
                self.prescribed_rhs(t, body, alpha, alphadot, alphaddot, &mut d)?;
                d
            }
            Model::MediumRe => body[3..6].to_vec(),
        };
        let mut zdot = vec![0.0; n + 2];
        Self::shape_vector(alphadot, &mut zdot);
        for v in zdot.iter_mut().take(n) {
            *v += ydot[0];
        }
        zdot[n] = ydot[1];
        zdot[n + 1] = ydot[2];
        Ok((z, zdot))
    }

    /// Joint torques u (N m) that make the motion (z, zdot[, zddot]) happen:
    /// the actuator torque at every joint (springs and dampers supply their
    /// share), from the balance `D^T (u - K alpha - B alphadot) = K zdot - Q`
    /// (low Re) or `M zddot - Q` (medium Re). Used to report the torques of
    /// prescribed-shape runs, where every joint acts as an ideal servo.
    pub fn joint_torques_for_motion(
        &mut self,
        t: f64,
        z: &[f64],
        zdot: &[f64],
        zddot: Option<&[f64]>,
    ) -> Result<Vec<f64>> {
        let n = self.n_links();
        check_len("z", z, n + 2)?;
        check_len("zdot", zdot, n + 2)?;
        self.prepare(t, &z[..n], Vector2::new(z[n], z[n + 1]));
        let acc_or_vel: Vec<f64> = match self.model {
            Model::LowRe => {
                self.low_re_drag();
                zdot.to_vec()
            }
            Model::MediumRe => {
                let zddot = zddot.ok_or_else(|| Error::input("zddot", "needed at medium Re"))?;
                check_len("zddot", zddot, n + 2)?;
                self.ws.thetadot.copy_from_slice(&zdot[..n]);
                self.medium_re_forces(Vector2::new(zdot[n], zdot[n + 1]));
                self.assemble_mass_matrix();
                zddot.to_vec()
            }
        };
        let ws = &mut self.ws;
        super::mirror_lower(&mut ws.k);
        self.geometry
            .generalized_force(&ws.force, &ws.torque, &ws.normal, &mut ws.gforce);
        // g = K x - Q = D^T tau, tau the net joint torque.
        let g: Vec<f64> =
            ws.k.row_iter()
                .zip(&ws.gforce)
                .map(|(row, q)| row.iter().zip(&acc_or_vel).fold(-q, |s, (k, x)| s + k * x))
                .collect();
        // (D^T tau)_j = tau_{j-1} - tau_j  =>  tau_j = tau_{j-1} - g_j.
        let mut u = vec![0.0; n - 1];
        let mut prev = 0.0;
        for j in 0..n - 1 {
            let tau = prev - g[j];
            let alpha = z[j + 1] - z[j];
            let alphadot = zdot[j + 1] - zdot[j];
            u[j] = tau + self.joints.stiffness[j] * alpha + self.joints.damping[j] * alphadot;
            prev = tau;
        }
        Ok(u)
    }
}

/// The error of a chain solve whose matrix is not positive definite.
fn not_positive_definite() -> Error {
    Error::Numerical("chain matrix is not positive definite (non-finite state?)".into())
}

/// `g -= K x` for the dense chain matrix.
fn subtract_product(k: &nalgebra::DMatrix<f64>, x: &[f64], g: &mut [f64]) {
    let m = x.len();
    for c in 0..m {
        let xc = x[c];
        if xc != 0.0 {
            for r in 0..m {
                g[r] -= k[(r, c)] * xc;
            }
        }
    }
}

#[cfg(test)]
mod tests;
