//! Line-of-sight guidance [4.48-4.54] with the sign conventions of MODEL.md
//! section 6.

use super::wrap_angle;
use crate::error::{Error, Result, require_positive};

/// Position in the frame of the segment from `w0` to `w1`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathFrame {
    /// Path-tangential angle beta_k = atan2 of the segment [4.48] (rad).
    pub beta: f64,
    /// Along-track distance s_w from `w0` (m) [4.51].
    pub along: f64,
    /// Cross-track error e_w (m), positive left of the path [4.51].
    pub cross: f64,
    /// Segment length |w1 - w0| (m).
    pub length: f64,
}

/// The path-frame coordinates of `q` for the segment w0 -> w1 [4.48-4.51]:
/// with (dx, dy) = q - w0, s_w = cos(beta) dx + sin(beta) dy and
/// e_w = -sin(beta) dx + cos(beta) dy.
pub fn path_frame(w0: [f64; 2], w1: [f64; 2], q: [f64; 2]) -> PathFrame {
    let (sx, sy) = (w1[0] - w0[0], w1[1] - w0[1]);
    let beta = sy.atan2(sx);
    let (s, c) = beta.sin_cos();
    let (dx, dy) = (q[0] - w0[0], q[1] - w0[1]);
    PathFrame {
        beta,
        along: c * dx + s * dy,
        cross: -s * dx + c * dy,
        length: sx.hypot(sy),
    }
}

/// Lookahead heading reference [4.53]: theta_ref = beta + atan(-e_w / Delta),
/// wrapped to (-pi, pi]. `delta` > 0 (m).
pub fn los_heading(beta: f64, cross: f64, delta: f64) -> f64 {
    wrap_angle(beta + (-cross / delta).atan())
}

/// Proportional heading law [4.54]: phi_t = K_ph wrap(theta_ref - mean theta_N),
/// saturated to [-phi_max, phi_max] (rad).
pub fn heading_law(theta_ref: f64, mean_theta: f64, k_ph: f64, phi_max: f64) -> f64 {
    (k_ph * wrap_angle(theta_ref - mean_theta)).clamp(-phi_max, phi_max)
}

/// The LOS heading loop over arrays: per element, [`heading_law`] of
/// [`los_heading`] (phi_t in rad). `beta`, `cross` and `mean_theta` have one
/// length; `lookahead`, `k_ph` and `phi_max` are finite and > 0 (errors name
/// the field).
pub fn los_phi_t(
    beta: &[f64],
    cross: &[f64],
    mean_theta: &[f64],
    lookahead: f64,
    k_ph: f64,
    phi_max: f64,
) -> Result<Vec<f64>> {
    for (name, v) in [
        ("lookahead", lookahead),
        ("k_ph", k_ph),
        ("phi_max", phi_max),
    ] {
        require_positive(name, v)?;
    }
    if cross.len() != beta.len() || mean_theta.len() != beta.len() {
        return Err(Error::input(
            "cross/mean_theta",
            format!(
                "must have the length of beta ({}), got {} and {}",
                beta.len(),
                cross.len(),
                mean_theta.len()
            ),
        ));
    }
    Ok((0..beta.len())
        .map(|i| {
            let theta_ref = los_heading(beta[i], cross[i], lookahead);
            heading_law(theta_ref, mean_theta[i], k_ph, phi_max)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    #[test]
    fn path_frame_of_a_north_segment() {
        // Segment (1, 1) -> (1, 3) points north (beta = pi/2); a point east of
        // it is right of the path (e_w < 0), one to the west is left (> 0).
        let f = path_frame([1.0, 1.0], [1.0, 3.0], [1.5, 2.0]);
        assert!((f.beta - FRAC_PI_2).abs() < 1e-15);
        assert!((f.along - 1.0).abs() < 1e-15);
        assert!((f.cross + 0.5).abs() < 1e-15);
        assert!((f.length - 2.0).abs() < 1e-15);
        let f = path_frame([1.0, 1.0], [1.0, 3.0], [0.2, 0.5]);
        assert!((f.along + 0.5).abs() < 1e-15 && (f.cross - 0.8).abs() < 1e-15);
    }

    #[test]
    fn commanded_heading_points_at_the_lookahead_point() {
        // The reference points from q to the path point Delta ahead of q's
        // projection, for several segments, offsets and sides.
        for &(w0, w1) in &[
            ([0.0, 0.0], [1.0, 0.0]),
            ([0.2, 0.0], [0.2, 1.0]),
            ([1.0, 1.0], [1.5, 0.0]),
            ([0.0, 0.0], [-1.0, -0.1]),
        ] {
            for &q in &[[0.3, 0.4], [0.1, -0.2], [0.9, 0.6]] {
                let delta = 0.3;
                let f = path_frame(w0, w1, q);
                let th = los_heading(f.beta, f.cross, delta);
                let u = [(w1[0] - w0[0]) / f.length, (w1[1] - w0[1]) / f.length];
                let p = [
                    w0[0] + (f.along + delta) * u[0],
                    w0[1] + (f.along + delta) * u[1],
                ];
                let expect = (p[1] - q[1]).atan2(p[0] - q[0]);
                assert!(wrap_angle(th - expect).abs() < 1e-12, "{w0:?} {w1:?} {q:?}");
            }
        }
        // Far left of an eastward path: head almost straight south (to the right).
        let th = los_heading(0.0, 100.0, 0.1);
        assert!((th + FRAC_PI_2).abs() < 2e-3);
        // On the path: follow it.
        assert_eq!(los_heading(FRAC_PI_4, 0.0, 0.5), FRAC_PI_4);
    }

    #[test]
    fn heading_law_wraps_and_saturates() {
        // Reference just past +pi, heading just below -pi... i.e. 0.02 rad apart.
        let phi = heading_law(PI - 0.01, -PI + 0.01, 1.4, 1.0);
        assert!((phi + 1.4 * 0.02).abs() < 1e-12, "{phi}");
        assert_eq!(heading_law(1.0, 0.0, 2.0, 0.5), 0.5);
        assert_eq!(heading_law(-1.0, 0.0, 2.0, 0.5), -0.5);
        assert!((heading_law(0.1, 0.0, 1.4, 0.5) - 0.14).abs() < 1e-15);
    }
}
