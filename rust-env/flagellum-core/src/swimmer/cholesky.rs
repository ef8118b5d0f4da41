//! The dense Cholesky solve of the chain's damped and medium-Re systems.

/// Cholesky factorization and solve in place: `k` is an `m` x `m` symmetric
/// positive definite matrix in column-major order of which only the lower
/// triangle is read; it is overwritten by its factor L (K = L L^T, lower
/// triangle), and `b` (m) by the solution x of K x = b. Returns false, with
/// `k` and `b` partly overwritten, if a pivot is not positive (K not positive
/// definite, or not finite).
///
/// Left-looking column form: column j of L is column j of K minus
/// `L[j][c] * (column c of L)` for every finished column c < j, scaled by
/// the square root of its diagonal entry; then L y = b forward by columns
/// and L^T x = y backward by dot products. Every inner loop runs over
/// contiguous column slices.
pub(super) fn cholesky_solve(k: &mut [f64], m: usize, b: &mut [f64]) -> bool {
    debug_assert_eq!(k.len(), m * m);
    debug_assert_eq!(b.len(), m);
    for j in 0..m {
        let (done, rest) = k.split_at_mut(j * m);
        let col = &mut rest[j..m];
        for prev in done.chunks_exact(m) {
            let f = -prev[j];
            for (x, l) in col.iter_mut().zip(&prev[j..]) {
                *x += f * l;
            }
        }
        let (diag, below) = col.split_at_mut(1);
        // Not `> 0` (including NaN): not positive definite.
        if diag[0].is_nan() || diag[0] <= 0.0 {
            return false;
        }
        let ljj = diag[0].sqrt();
        diag[0] = ljj;
        for x in below {
            *x /= ljj;
        }
    }
    // L y = b.
    for (j, col) in k.chunks_exact(m).enumerate() {
        let (done, rest) = b.split_at_mut(j + 1);
        let yj = done[j] / col[j];
        done[j] = yj;
        for (bi, l) in rest.iter_mut().zip(&col[j + 1..]) {
            *bi -= l * yj;
        }
    }
    // L^T x = y.
    for (j, col) in k.chunks_exact(m).enumerate().rev() {
        let (head, tail) = b.split_at_mut(j + 1);
        let s: f64 = col[j + 1..]
            .iter()
            .zip(tail.iter())
            .map(|(l, x)| l * x)
            .sum();
        head[j] = (head[j] - s) / col[j];
    }
    true
}
