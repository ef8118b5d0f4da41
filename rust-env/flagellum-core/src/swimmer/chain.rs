//! Kinematics of the planar chain and the operators built on its Jacobians
//! (MODEL.md section 1, thesis [3.3-3.7]).
//!
//! Links are indexed 0..N-1 from the tail tip to the head (MODEL.md's
//! i = 1..N shifted by one), z = (theta_0..theta_{N-1}, q_x, q_y) with q the
//! head's centre of mass. Each link's tangent t_i = (cos theta_i, sin theta_i)
//! points toward the head; link i sits behind link i+1:
//!
//! ```text
//! p_i = p_{i+1} - (l_i/2) t_i - (l_{i+1}/2) t_{i+1},   p_{N-1} = q.
//! ```
//!
//! Hence `d p_i / d theta_j = -c_ij n_j` with c_ij = l_i/2 for j = i < N-1,
//! c_ij = l_j for i < j < N-1, c_ij = l_{N-1}/2 for j = N-1 > i, and 0 otherwise.
//! Writing `chat_j` (the coefficient for every i < j) and `cdiag_j` (for i = j),
//! every Jacobian product is a prefix or suffix sum, so the generalized force
//! is O(N) and the chain matrix `sum_i J_i^T A_i J_i` is O(N^2) with a few
//! flops per entry.
//!
//! The same prefix sums show that the chain matrix K is *semiseparable*: with
//! r_j = P_j n_j (see [`ChainGeometry::assemble`]) and u_k = chat_k n_k, every
//! entry below the diagonal is a dot product of two 2-vectors,
//!
//! ```text
//! K[k][j] = u_k . r_j   (k > j),   u_{q_x} = (-1, 0),  u_{q_y} = (0, -1),
//! ```
//!
//! and the unit lower factor L of K = L D L^T inherits the form, L[k][j] =
//! u_k . w_j. So the hot path solves `K x = b` in O(N) without forming K
//! ([`ChainSolver`]); the dense matrix (an (N+2) x (N+2) column-major `DMatrix`, lower triangle written by
//! [`ChainGeometry::assemble`]) is kept for the prescribed-shape projections and
//! for joint damping, which breaks the structure. Nothing here allocates.

use nalgebra::{DMatrix, Matrix2, Vector2};

/// Geometry coefficients of the chain Jacobians.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ChainGeometry {
    /// Link lengths l_i (m).
    pub length: Vec<f64>,
    /// chat_j: coefficient of `-n_j` in `d p_i / d theta_j` for every i < j (m).
    pub chat: Vec<f64>,
    /// cdiag_j: coefficient of `-n_j` in `d p_j / d theta_j` (m); zero for the head.
    pub cdiag: Vec<f64>,
}

impl ChainGeometry {
    /// Builds the coefficients from the link lengths (index 0 = tail tip).
    pub fn new(length: &[f64]) -> ChainGeometry {
        let n = length.len();
        let mut chat = length.to_vec();
        let mut cdiag: Vec<f64> = length.iter().map(|l| 0.5 * l).collect();
        chat[n - 1] = 0.5 * length[n - 1];
        cdiag[n - 1] = 0.0;
        ChainGeometry {
            length: length.to_vec(),
            chat,
            cdiag,
        }
    }

    /// Number of links N.
    pub fn n(&self) -> usize {
        self.length.len()
    }

    /// Link tangents and normals from the link angles (one `sincos` per
    /// link: the pure-Rust, inlinable port of FreeBSD's msun, < 1 ulp).
    pub fn frames(&self, theta: &[f64], t: &mut [Vector2<f64>], nrm: &mut [Vector2<f64>]) {
        for ((th, ti), ni) in theta.iter().zip(t.iter_mut()).zip(nrm.iter_mut()) {
            let (s, c) = libm::sincos(*th);
            *ti = Vector2::new(c, s);
            *ni = Vector2::new(-s, c);
        }
    }

    /// Centres of mass p_i from the head position `q` and the tangents.
    pub fn positions(&self, q: Vector2<f64>, t: &[Vector2<f64>], p: &mut [Vector2<f64>]) {
        let n = self.n();
        p[n - 1] = q;
        for i in (0..n - 1).rev() {
            p[i] = p[i + 1] - t[i] * (0.5 * self.length[i]) - t[i + 1] * (0.5 * self.length[i + 1]);
        }
    }

    /// Link velocities v_i = J_i zdot from the angular rates and the head velocity.
    pub fn velocities(
        &self,
        thetadot: &[f64],
        qdot: Vector2<f64>,
        nrm: &[Vector2<f64>],
        v: &mut [Vector2<f64>],
    ) {
        let n = self.n();
        v[n - 1] = qdot;
        for i in (0..n - 1).rev() {
            v[i] = v[i + 1]
                - nrm[i] * (0.5 * self.length[i] * thetadot[i])
                - nrm[i + 1] * (0.5 * self.length[i + 1] * thetadot[i + 1]);
        }
    }

    /// Velocity-product accelerations `Jdot_i zdot` (centripetal part of a_i).
    pub fn bias_accelerations(&self, thetadot: &[f64], t: &[Vector2<f64>], a: &mut [Vector2<f64>]) {
        let n = self.n();
        a[n - 1] = Vector2::zeros();
        for i in (0..n - 1).rev() {
            a[i] = a[i + 1]
                + t[i] * (0.5 * self.length[i] * thetadot[i].powi(2))
                + t[i + 1] * (0.5 * self.length[i + 1] * thetadot[i + 1].powi(2));
        }
    }

    /// Generalized force `Q = sum_i J_i^T f_i + sum_i tau_i e_i` (virtual work)
    /// of per-link forces `f` (N) and torques `tau` (N m); `out` has N+2 entries.
    pub fn generalized_force(
        &self,
        f: &[Vector2<f64>],
        tau: &[f64],
        nrm: &[Vector2<f64>],
        out: &mut [f64],
    ) {
        let n = self.n();
        let mut prefix = Vector2::zeros();
        for j in 0..n {
            let lever = prefix * self.chat[j] + f[j] * self.cdiag[j];
            out[j] = tau[j] - nrm[j].dot(&lever);
            prefix += f[j];
        }
        out[n] = prefix.x;
        out[n + 1] = prefix.y;
    }

    /// Assembles the lower triangle (row >= column) of
    /// `K = sum_i J_i^T A_i J_i + diag(d)` (d on the angle block) into `k`
    /// ((N+2) x (N+2); the strict upper triangle is not touched, see
    /// [`mirror_lower`] for the full symmetric matrix). `a` are the per-link
    /// 2x2 symmetric matrices (drag R_i or mass m_i I + A_i), `d` the
    /// rotational terms.
    ///
    /// With S_j = sum_{i<j} A_i (a prefix sum) and P_j = chat_j S_j + cdiag_j A_j,
    /// the entries are
    ///
    /// ```text
    /// K[j][j] = n_j . (chat_j^2 S_j + cdiag_j^2 A_j) n_j + d_j
    /// K[k][j] = chat_k n_k . P_j n_j          (j < k < N)
    /// K[q][j] = -P_j n_j,   K[q][q] = S_N = sum_i A_i
    /// ```
    ///
    /// so column j (rows j..N+1) is written front to back in one pass.
    pub fn assemble(
        &self,
        a: &[Matrix2<f64>],
        d: &[f64],
        nrm: &[Vector2<f64>],
        k: &mut DMatrix<f64>,
    ) {
        let n = self.n();
        let m = n + 2;
        assert_eq!(k.shape(), (m, m), "chain matrix must be (N+2) x (N+2)");
        let cols = k.as_mut_slice();
        let mut prefix = Matrix2::zeros();
        for (j, col) in cols.chunks_exact_mut(m).take(n).enumerate() {
            let (chat, cdiag) = (self.chat[j], self.cdiag[j]);
            let pj = prefix * chat + a[j] * cdiag;
            let wj = prefix * chat.powi(2) + a[j] * cdiag.powi(2);
            let row = pj.transpose() * nrm[j]; // (n_j^T P_j)^T
            // Rows j (diagonal), j+1..N-1 (angles) and N, N+1 (q) of column j.
            let (diag, below) = col[j..].split_at_mut(1);
            let (angles, q) = below.split_at_mut(n - 1 - j);
            diag[0] = nrm[j].dot(&(wj * nrm[j])) + d[j];
            for ((kv, ck), nk) in angles
                .iter_mut()
                .zip(&self.chat[j + 1..])
                .zip(&nrm[j + 1..])
            {
                *kv = ck * row.dot(nk);
            }
            q[0] = -row.x;
            q[1] = -row.y;
            prefix += a[j];
        }
        // The q block: K[n][n], K[n+1][n] (column n) and K[n+1][n+1].
        cols[n * m + n] = prefix[(0, 0)];
        cols[n * m + n + 1] = prefix[(1, 0)];
        cols[(n + 1) * m + n + 1] = prefix[(1, 1)];
    }

    /// The dense Jacobian J_i (2 x (N+2)) of link i's centre of mass, for tests
    /// and diagnostics (allocates).
    pub fn jacobian(
        &self,
        i: usize,
        nrm: &[Vector2<f64>],
    ) -> nalgebra::OMatrix<f64, nalgebra::U2, nalgebra::Dyn> {
        let n = self.n();
        let mut j = nalgebra::OMatrix::<f64, nalgebra::U2, nalgebra::Dyn>::zeros(n + 2);
        for col in i..n {
            let c = if col == i {
                self.cdiag[col]
            } else {
                self.chat[col]
            };
            j[(0, col)] = -c * nrm[col].x;
            j[(1, col)] = -c * nrm[col].y;
        }
        j[(0, n)] = 1.0;
        j[(1, n + 1)] = 1.0;
        j
    }
}

/// O(N) solve of the chain system `K x = b`, K = sum_i J_i^T A_i J_i +
/// diag(d) as in [`ChainGeometry::assemble`], using its semiseparable form
/// (module docs): K's lower triangle is `K[k][j] = u_k . r_j`, diagonal d_j.
///
/// It factors `K = L D L^T` (L unit lower triangular, D diagonal), the
/// square-root-free form of the Cholesky factorization: L has
/// `L[k][j] = u_k . w_j` below the diagonal, with, for
/// W_j = sum_{i<j} D_i w_i w_i^T,
///
/// ```text
/// D_j = d_j - u_j . W_j u_j,   w_j = (r_j - W_j u_j) / D_j
/// ```
///
/// (the entries of `K = L D L^T` written out). The forward substitution
/// `y_j = b_j - u_j . sum_{i<j} w_i y_i` runs in the same pass and stores
/// `y_j / D_j`; the backward one is `x_j = y_j / D_j - w_j . sum_{k>j} u_k x_k`.
/// D_j is the square of the Cholesky pivot, so `D_j > 0` for every j exactly
/// when K is positive definite, and the results agree with the dense Cholesky
/// solve to round-off; one division per column and no square root keep the
/// serial chain of the factorization short. Holds the generators (no
/// allocation per solve).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct ChainSolver {
    /// Per coordinate of z: the row generator u_k and the factor's column
    /// generator w_k.
    cols: Vec<Generators>,
}

/// The generators of one row and column of the factor L.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
struct Generators {
    /// u_k: `L[k][j] = u_k . w_j` for j < k.
    u: Vector2<f64>,
    /// w_j: `L[k][j] = u_k . w_j` for k > j.
    w: Vector2<f64>,
}

/// A symmetric 2x2 matrix by its three distinct entries (the chain solve's
/// running sums; half the flops of a general `Matrix2`).
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
struct Sym2 {
    xx: f64,
    xy: f64,
    yy: f64,
}

impl Sym2 {
    /// The lower triangle of a symmetric `m`.
    #[inline(always)]
    fn lower(m: &Matrix2<f64>) -> Sym2 {
        Sym2 {
            xx: m[(0, 0)],
            xy: m[(1, 0)],
            yy: m[(1, 1)],
        }
    }

    /// The link tensor `c_t t t^T + c_n n n^T` of a unit tangent t = (c, s)
    /// and its normal n = (-s, c), entrywise as `link_tensor` in dynamics.rs.
    #[inline(always)]
    fn link_tensor(t: &Vector2<f64>, c_t: f64, c_n: f64) -> Sym2 {
        let (cc, ss, cs) = (t.x * t.x, t.y * t.y, t.x * t.y);
        Sym2 {
            xx: c_t * cc + c_n * ss,
            xy: (c_t - c_n) * cs,
            yy: c_t * ss + c_n * cc,
        }
    }

    /// `self * v`.
    #[inline(always)]
    fn mul(&self, v: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(self.xx * v.x + self.xy * v.y, self.xy * v.x + self.yy * v.y)
    }

    /// `self += o`.
    #[inline(always)]
    fn add(&mut self, o: Sym2) {
        self.xx += o.xx;
        self.xy += o.xy;
        self.yy += o.yy;
    }

    /// `self += w v^T` for parallel w and v (a symmetric rank-one update).
    #[inline(always)]
    fn add_outer(&mut self, w: Vector2<f64>, v: Vector2<f64>) {
        self.xx += w.x * v.x;
        self.xy += w.x * v.y;
        self.yy += w.y * v.y;
    }
}

/// Running sums of the forward pass of [`ChainSolver::solve`].
#[derive(Default)]
struct Forward {
    /// W_j = sum_{i<j} D_i w_i w_i^T.
    ww: Sym2,
    /// sum_{i<j} w_i y_i.
    wy: Vector2<f64>,
}

impl Forward {
    /// Column j of the factor from its generators u_j, r_j and diagonal
    /// entry `diag` of K, and the forward substitution for `b` = b_j (left
    /// holding y_j / D_j). Returns false if the pivot D_j is not positive.
    #[inline(always)]
    fn pivot(
        &mut self,
        col: &mut Generators,
        u: Vector2<f64>,
        r: Vector2<f64>,
        diag: f64,
        b: &mut f64,
    ) -> bool {
        let wu = self.ww.mul(u);
        let pivot = diag - u.dot(&wu);
        // Not `> 0` (including NaN): not positive definite.
        if pivot.is_nan() || pivot <= 0.0 {
            return false;
        }
        let inv = 1.0 / pivot;
        let v = r - wu;
        let w = v * inv;
        let y = *b - u.dot(&self.wy);
        *b = y * inv;
        self.ww.add_outer(w, v);
        self.wy += w * y;
        *col = Generators { u, w };
        true
    }
}

impl ChainSolver {
    /// Workspace for a chain of `n` links (N+2 coordinates).
    pub(crate) fn new(n: usize) -> ChainSolver {
        ChainSolver {
            cols: vec![Generators::default(); n + 2],
        }
    }

    /// Solves `K x = b` for the chain matrix of `geometry` with per-link
    /// symmetric 2x2 matrices `a`, rotational terms `d` and normals `nrm`; `b`
    /// (N+2) is overwritten by x. Returns false if K is not positive definite
    /// (or not finite).
    ///
    /// Column j's generator is `r_j = P_j n_j = chat_j S_j n_j + cdiag_j A_j n_j`
    /// and its diagonal `n_j . (chat_j^2 S_j + cdiag_j^2 A_j) n_j + d_j`, with the
    /// prefix sum S_j = sum_{i<j} A_i (see [`ChainGeometry::assemble`]); only
    /// the products S_j n_j and A_j n_j are formed, one pass front to back.
    pub(crate) fn solve(
        &mut self,
        geometry: &ChainGeometry,
        a: &[Matrix2<f64>],
        d: &[f64],
        nrm: &[Vector2<f64>],
        b: &mut [f64],
    ) -> bool {
        let n = geometry.n();
        let links = a[..n].iter().zip(&nrm[..n]).map(|(a, nj)| {
            let a = Sym2::lower(a);
            (a, a.mul(*nj))
        });
        self.solve_links(geometry, links, d, nrm, b)
    }

    /// [`ChainSolver::solve`] for link matrices of the link-frame form
    /// `A_i = c_t,i t_i t_i^T + c_n,i n_i n_i^T` (the resistance tensors R_i),
    /// given by their coefficients `(c_t, c_n)` and the link tangents `t`:
    /// A_i is not stored, and `A_i n_i = c_n,i n_i` is used as such.
    pub(crate) fn solve_link_frames(
        &mut self,
        geometry: &ChainGeometry,
        (c_t, c_n): (&[f64], &[f64]),
        d: &[f64],
        t: &[Vector2<f64>],
        nrm: &[Vector2<f64>],
        b: &mut [f64],
    ) -> bool {
        let n = geometry.n();
        let links = t[..n]
            .iter()
            .zip(&nrm[..n])
            .zip(c_t[..n].iter().zip(&c_n[..n]))
            .map(|((ti, ni), (ct, cn))| (Sym2::link_tensor(ti, *ct, *cn), ni * *cn));
        self.solve_links(geometry, links, d, nrm, b)
    }

    /// The solve from the per-link pairs (A_j, A_j n_j), j = 0..N-1.
    #[inline(always)]
    fn solve_links(
        &mut self,
        geometry: &ChainGeometry,
        links: impl Iterator<Item = (Sym2, Vector2<f64>)>,
        d: &[f64],
        nrm: &[Vector2<f64>],
        b: &mut [f64],
    ) -> bool {
        let n = geometry.n();
        let (d, nrm) = (&d[..n], &nrm[..n]);
        let (chat, cdiag) = (&geometry.chat[..n], &geometry.cdiag[..n]);
        let b = &mut b[..n + 2];
        let cols = &mut self.cols[..n + 2];
        let mut fw = Forward::default();
        // Angle columns.
        let mut prefix = Sym2::default();
        let (b_angles, b_q) = b.split_at_mut(n);
        let (c_angles, c_q) = cols.split_at_mut(n);
        for (((col, bj), ((aj, an), nj)), (dj, (ch, cd))) in c_angles
            .iter_mut()
            .zip(b_angles.iter_mut())
            .zip(links.zip(nrm))
            .zip(d.iter().zip(chat.iter().zip(cdiag)))
        {
            let nj = *nj;
            let sn = prefix.mul(nj);
            let r = sn * *ch + an * *cd;
            let diag = nj.dot(&(sn * (ch * ch) + an * (cd * cd))) + dj;
            if !fw.pivot(col, nj * *ch, r, diag, bj) {
                return false;
            }
            prefix.add(aj);
        }
        // The q columns: K[q][q] = S_N, so r_{q_x} = (0, -S_N[1][0]).
        let (ux, uy) = (Vector2::new(-1.0, 0.0), Vector2::new(0.0, -1.0));
        let ([cx, cy], [bx, by]) = (c_q, b_q) else {
            unreachable!("two q coordinates")
        };
        if !fw.pivot(cx, ux, Vector2::new(0.0, -prefix.xy), prefix.xx, bx)
            || !fw.pivot(cy, uy, Vector2::zeros(), prefix.yy, by)
        {
            return false;
        }
        // Backward substitution, h = sum_{k>j} u_k x_k.
        let mut h = Vector2::zeros();
        for (x, g) in b.iter_mut().zip(cols.iter()).rev() {
            *x -= g.w.dot(&h);
            h += g.u * *x;
        }
        true
    }
}

/// Adds the joint-difference term `D^T v` to a generalized force: with
/// alpha_k = theta_{k+1} - theta_k, `(D^T v)_j = v_{j-1} - v_j`.
pub fn add_joint_torques(v: &[f64], out: &mut [f64]) {
    for (k, vk) in v.iter().enumerate() {
        out[k] -= vk;
        out[k + 1] += vk;
    }
}

/// Joint angles alpha = D theta.
pub fn joint_angles(theta: &[f64], alpha: &mut [f64]) {
    for (a, w) in alpha.iter_mut().zip(theta.windows(2)) {
        *a = w[1] - w[0];
    }
}

/// Copies the lower triangle of the square matrix `k` onto its upper
/// triangle, completing a matrix from [`ChainGeometry::assemble`].
pub fn mirror_lower(k: &mut DMatrix<f64>) {
    k.fill_upper_triangle_with_lower_triangle();
}

/// Adds `D^T B D` (joint damping B_k) to the angle block of `k` (both
/// triangles).
pub fn add_joint_damping(b: &[f64], k: &mut DMatrix<f64>) {
    for (j, bj) in b.iter().enumerate() {
        if *bj != 0.0 {
            k[(j, j)] += bj;
            k[(j + 1, j + 1)] += bj;
            k[(j, j + 1)] -= bj;
            k[(j + 1, j)] -= bj;
        }
    }
}

#[cfg(test)]
mod tests;
