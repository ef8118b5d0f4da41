//! The swimmer in moving fluid: Galilean invariance in uniform flow and
//! Jeffery's rotation of a slender rod in simple shear.

mod common;

use common::*;
use flagellum_core::config::Model;
use flagellum_core::fluid::Flow;
use flagellum_core::integrate::Rk4;
use flagellum_core::sim::TorqueSystem;
use nalgebra::Vector2;

#[test]
fn uniform_flow_advects_a_low_re_swimmer() {
    // At low Re a uniform stream U adds U t to the still-fluid motion.
    let u = [0.004, -0.002, 0.003, 0.001];
    let mut still = uniform_chain(5, 0.1, 0.03, 0.06, 0.0, Model::LowRe);
    let z0 = still
        .pose_to_z(0.3, [0.1, 0.0], &[0.2, -0.3, 0.1, 0.4])
        .unwrap();
    let mut a = z0.clone();
    Rk4::new(7)
        .integrate(
            &mut TorqueSystem {
                swimmer: &mut still,
                torque: &u,
            },
            0.0,
            &mut a,
            1e-3,
            2000,
        )
        .unwrap();
    let mut moving = uniform_chain(5, 0.1, 0.03, 0.06, 0.0, Model::LowRe);
    let stream = Vector2::new(0.02, -0.01);
    moving.set_flow(Flow::Uniform(stream));
    let mut b = z0.clone();
    Rk4::new(7)
        .integrate(
            &mut TorqueSystem {
                swimmer: &mut moving,
                torque: &u,
            },
            0.0,
            &mut b,
            1e-3,
            2000,
        )
        .unwrap();
    for i in 0..5 {
        assert!((a[i] - b[i]).abs() < 1e-12, "angles unchanged");
    }
    assert!((b[5] - a[5] - stream.x * 2.0).abs() < 1e-12);
    assert!((b[6] - a[6] - stream.y * 2.0).abs() < 1e-12);
}

#[test]
fn straight_chain_in_shear_tumbles_like_jefferys_slender_rod() {
    // v = (gamma y, 0): a slender rod at angle theta turns at -gamma sin^2(theta)
    // and its centre moves with the fluid there. Free (passive, spring-less) joints.
    let gamma = 0.8;
    let mut sw = uniform_chain(4, 0.1, 0.03, 0.06, 0.0, Model::LowRe);
    let mut cfg_j = sw.joints().clone();
    cfg_j.actuated = vec![false; 3];
    sw = flagellum_core::swimmer::Swimmer::new(
        sw.links().clone(),
        cfg_j,
        Model::LowRe,
        Flow::Shear(gamma),
    );
    for theta in [0.0, 0.4, 1.0, std::f64::consts::FRAC_PI_2, 2.3] {
        let z = sw.pose_to_z(theta, [0.05, 0.2], &[0.0; 3]).unwrap();
        let mut zdot = vec![0.0; 6];
        sw.low_re_velocity(0.0, &z, &[0.0; 3], &mut zdot).unwrap();
        let expect = -gamma * theta.sin().powi(2);
        for (i, w) in zdot[..4].iter().enumerate() {
            assert!(
                (w - expect).abs() < 1e-12,
                "theta {theta}: link {i} turns at {w} vs {expect}"
            );
        }
        // The rod's centre moves with the fluid there; the head turns with the rod about it.
        let p = sw.link_positions(&z).unwrap();
        let c = [(p[1][0] + p[2][0]) / 2.0, (p[1][1] + p[2][1]) / 2.0];
        let r = [p[3][0] - c[0], p[3][1] - c[1]];
        let vx = gamma * c[1] - expect * r[1];
        let vy = expect * r[0];
        assert!(
            (zdot[4] - vx).abs() < 1e-12 && (zdot[5] - vy).abs() < 1e-12,
            "{zdot:?}"
        );
    }
}
