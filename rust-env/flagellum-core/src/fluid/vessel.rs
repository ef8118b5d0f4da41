//! A straight blood vessel as a flow field (MODEL.md section 7): pulsatile
//! plug or Poiseuille flow along an axis, the wall the swimmer can hit, and the
//! dynamic-similarity scaling from a physiological vessel to a test platform.
//!
//! Planar model. The swimmer lives in the plane through the vessel axis. A
//! point p at signed distance s = (p - a) . n from the axis line (a a point on
//! the axis, e its unit direction, n = e rotated by +90 deg) sees the axial
//! velocity of the axisymmetric profile at radius r = |s|:
//!
//! * Poiseuille: u(r, t) = 2 U(t) (1 - r^2 / R^2),
//! * plug: u(r, t) = U(t),
//!
//! with the mean (bulk) velocity U(t) = Q(t) / (pi R^2). The "section" whose
//! flux is Q is the vessel's circular cross-section: 2 pi int_0^R u(r) r dr = Q
//! (the planar slice only samples the profile). Outside the lumen (r > R) there
//! is no fluid: the velocity, its derivatives and gradient are zero.

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::{FlowField, FlowSample};
use crate::error::{Error, Result, require_positive};
use crate::waveform::PeriodicSpline;

/// Axial velocity profile across the lumen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// Fully developed laminar flow u = 2 U (1 - r^2 / R^2).
    #[default]
    Poiseuille,
    /// Uniform u = U across the lumen (no shear).
    Plug,
}

/// The volumetric flow rate Q(t) through the vessel (m^3/s).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FlowRate {
    /// Steady Q.
    Constant(f64),
    /// One beat of Q, a periodic cubic spline with its exact derivative.
    Periodic(PeriodicSpline),
}

impl FlowRate {
    /// (Q, dQ/dt) at time t (s), in m^3/s and m^3/s^2.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64) {
        match self {
            FlowRate::Constant(q) => (*q, 0.0),
            FlowRate::Periodic(s) => {
                let (q, dq, _) = s.eval(t);
                (q, dq)
            }
        }
    }
}

/// A straight vessel: axis, lumen radius, profile and flow rate.
///
/// The flow rate is one precomputed beat (a table) read at time t + phase, so
/// sampling the field never integrates the heart.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vessel {
    point: Vector2<f64>,
    dir: Vector2<f64>,
    normal: Vector2<f64>,
    radius: f64,
    profile: Profile,
    rate: FlowRate,
    phase: f64,
    /// Factor on Q(t) (1 unless set by [`Vessel::with_flow_scale`]).
    scale: f64,
}

impl Vessel {
    /// Builds the vessel. `point` (m) is on the axis, `direction` (any
    /// non-zero length) points downstream, `radius` R > 0 (m) is the lumen
    /// radius, `phase` (s) is the time into the beat at t = 0. Errors name the
    /// field under `prefix`.
    pub fn new(
        prefix: &str,
        point: [f64; 2],
        direction: [f64; 2],
        radius: f64,
        profile: Profile,
        rate: FlowRate,
        phase: f64,
    ) -> Result<Vessel> {
        let f = |s: &str| format!("{prefix}.{s}");
        if !(point[0].is_finite() && point[1].is_finite()) {
            return Err(Error::config(f("axis_point"), "must be finite"));
        }
        let d = Vector2::from(direction);
        let norm = d.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(Error::config(
                f("axis_direction"),
                format!("must be a finite non-zero vector, got {direction:?}"),
            ));
        }
        require_positive(&f("radius"), radius)?;
        if !phase.is_finite() {
            return Err(Error::config(f("phase"), "must be finite"));
        }
        if let FlowRate::Constant(q) = rate
            && !q.is_finite()
        {
            return Err(Error::config(f("flow_rate.value"), "must be finite"));
        }
        let dir = d / norm;
        Ok(Vessel {
            point: Vector2::from(point),
            dir,
            normal: Vector2::new(-dir.y, dir.x),
            radius,
            profile,
            rate,
            phase,
            scale: 1.0,
        })
    }

    /// The same vessel with its flow rate multiplied by `scale` (finite, >= 0):
    /// a weaker copy of a physiological beat, same waveform and phase.
    pub fn with_flow_scale(mut self, scale: f64) -> Result<Vessel> {
        crate::error::require_non_negative("flow_scale", scale)?;
        self.scale *= scale;
        Ok(self)
    }

    /// Time into the beat at t = 0 (s).
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Period of the flow rate's beat (s); None for a steady flow.
    pub fn beat_period(&self) -> Option<f64> {
        match &self.rate {
            FlowRate::Constant(_) => None,
            FlowRate::Periodic(s) => Some(s.period()),
        }
    }

    /// Lumen radius R (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The point on the axis (m).
    pub fn axis_point(&self) -> Vector2<f64> {
        self.point
    }

    /// Unit axis direction e (downstream).
    pub fn direction(&self) -> Vector2<f64> {
        self.dir
    }

    /// The velocity profile.
    pub fn profile(&self) -> Profile {
        self.profile
    }

    /// The flow rate Q (m^3/s) and dQ/dt at time t (s) (phase applied).
    #[inline]
    pub fn flow_rate(&self, t: f64) -> (f64, f64) {
        let (q, dq) = self.rate.eval(t + self.phase);
        (self.scale * q, self.scale * dq)
    }

    /// Mean velocity U = Q / (pi R^2) (m/s) and dU/dt at time t.
    #[inline]
    pub fn mean_velocity(&self, t: f64) -> (f64, f64) {
        let (q, dq) = self.flow_rate(t);
        let area = PI * self.radius * self.radius;
        (q / area, dq / area)
    }

    /// Signed distance s = (p - a) . n of p from the axis line (m).
    #[inline]
    pub fn offset(&self, p: &Vector2<f64>) -> f64 {
        (p - self.point).dot(&self.normal)
    }

    /// Axial velocity u(r, t) (m/s) at radius r (m, |r| <= R; 0 outside).
    #[inline]
    pub fn axial_velocity(&self, r: f64, t: f64) -> f64 {
        let (u, _) = self.mean_velocity(t);
        u * self.shape(r).0
    }

    /// Profile shape f(s) with u = U f(s), and df/ds, at signed offset s.
    #[inline]
    fn shape(&self, s: f64) -> (f64, f64) {
        if s.abs() > self.radius {
            return (0.0, 0.0);
        }
        match self.profile {
            Profile::Plug => (1.0, 0.0),
            Profile::Poiseuille => {
                let r2 = self.radius * self.radius;
                (2.0 * (1.0 - s * s / r2), -4.0 * s / r2)
            }
        }
    }

    /// Distance (m) from the surface of a disc of radius `r` centred at p to
    /// the wall: R - |s| - r; negative when the disc crosses the wall.
    #[inline]
    pub fn clearance(&self, p: &Vector2<f64>, r: f64) -> f64 {
        self.radius - self.offset(p).abs() - r
    }

    /// True if p is inside the lumen (|s| <= R).
    pub fn inside(&self, p: &Vector2<f64>) -> bool {
        self.clearance(p, 0.0) >= 0.0
    }

    /// Wall clearance of a chain of capsules (m): the minimum over the links of
    /// the clearance of the capsule of radius r_i around the link's segment.
    /// The distance from the axis line is affine along a segment, so its
    /// maximum is at an end point: the link ends c_i +- (l_i / 2) t_i suffice.
    /// `pose` holds (theta_i, x_i, y_i) per link (centre of mass at the
    /// link's middle), `lengths`, `radii` one value per link.
    pub fn chain_clearance(&self, pose: &[f64], lengths: &[f64], radii: &[f64]) -> f64 {
        let mut c = f64::INFINITY;
        for ((p, &l), &r) in pose.chunks_exact(3).zip(lengths).zip(radii) {
            let centre = Vector2::new(p[1], p[2]);
            let (sin, cos) = libm::sincos(p[0]);
            let half = Vector2::new(cos, sin) * (0.5 * l);
            c = c
                .min(self.clearance(&(centre + half), r))
                .min(self.clearance(&(centre - half), r));
        }
        c
    }
}

impl FlowField for Vessel {
    /// v = u(s, t) e, dv/dt = U'(t) f(s) e, grad v = U f'(s) e n^T (1/s).
    #[inline]
    fn sample(&self, p: &Vector2<f64>, t: f64) -> FlowSample {
        let (u, du) = self.mean_velocity(t);
        self.sample_at(p, u, du)
    }
}

impl Vessel {
    /// The field at `p` given the mean velocity U and dU/dt of the instant
    /// ([`Vessel::mean_velocity`], the same for every point of one instant).
    #[inline]
    pub fn sample_at(&self, p: &Vector2<f64>, u: f64, du: f64) -> FlowSample {
        let s = self.offset(p);
        let (f, df) = self.shape(s);
        let e = self.dir;
        let n = self.normal;
        let g = u * df;
        FlowSample {
            velocity: e * (u * f),
            dvdt: e * (du * f),
            gradient: Matrix2::new(g * e.x * n.x, g * e.x * n.y, g * e.y * n.x, g * e.y * n.y),
        }
    }
}

/// The first time a run's wall clearance turns negative, linearly
/// interpolated between the last sample at or above zero and the first one
/// below (the exact time if the clearance is linear between samples). `None`
/// if it never does; the first sample's time if it starts outside.
pub fn first_contact(times: &[f64], clearance: &[f64]) -> Option<f64> {
    let i = clearance.iter().position(|&c| c < 0.0)?;
    if i == 0 {
        return Some(times[0]);
    }
    let (c0, c1) = (clearance[i - 1], clearance[i]);
    let (t0, t1) = (times[i - 1], times[i]);
    Some(t0 + (t1 - t0) * c0 / (c0 - c1))
}

/// A physiological vessel and its blood (SI units; heart rate in beats/min).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Physiological {
    /// Vessel (lumen) radius R_p (m), > 0.
    pub radius: f64,
    /// Blood dynamic viscosity mu_p (Pa s), > 0. Typical 3.5e-3.
    pub viscosity: f64,
    /// Blood density rho_p (kg/m^3), > 0. Typical 1060.
    pub density: f64,
    /// Heart rate HR (beats/min), > 0; the beat period is 60 / HR s.
    pub heart_rate: f64,
}

/// Scale factors from the physiological vessel to the platform
/// (platform value = factor x physiological value).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Scales {
    /// Length: R_m / R_p.
    pub length: f64,
    /// Velocity: U_m / U_p = (nu_m / nu_p) (R_p / R_m).
    pub velocity: f64,
    /// Time: T_m / T_p = (nu_p / nu_m) (R_m / R_p)^2.
    pub time: f64,
    /// Flow rate: Q_m / Q_p = (nu_m / nu_p) (R_m / R_p).
    pub flow_rate: f64,
}

impl Physiological {
    /// Checks every field (names it under `prefix`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        require_positive(&format!("{prefix}.radius"), self.radius)?;
        require_positive(&format!("{prefix}.viscosity"), self.viscosity)?;
        require_positive(&format!("{prefix}.density"), self.density)?;
        require_positive(&format!("{prefix}.heart_rate"), self.heart_rate)
    }

    /// Beat period 60 / HR (s).
    pub fn period(&self) -> f64 {
        60.0 / self.heart_rate
    }

    /// Dynamic similarity with a platform vessel of radius `radius` (m) filled
    /// with a fluid of viscosity `viscosity` (Pa s) and density `density`.
    ///
    /// The pulsatile flow in a straight rigid tube is fixed, in dimensionless
    /// form, by two numbers: the Reynolds number Re = U D / nu (D = 2 R,
    /// nu = mu / rho) and the Womersley number Wo = R sqrt(omega / nu)
    /// (omega = 2 pi / T). The geometry fixes the length scale R_m / R_p; the
    /// two constraints then fix the two remaining scales:
    ///
    /// * Wo_m = Wo_p  =>  omega_m / omega_p = (nu_m / nu_p) (R_p / R_m)^2, so
    ///   T_m / T_p = (nu_p / nu_m) (R_m / R_p)^2;
    /// * Re_m = Re_p  =>  U_m / U_p = (nu_m / nu_p) (R_p / R_m);
    ///
    /// and the flow rate Q = U pi R^2 scales as (nu_m / nu_p) (R_m / R_p).
    /// With both numbers matched, u_m(r_m, t_m) / U_m = u_p(r_p, t_p) / U_p at
    /// corresponding points and phases.
    pub fn scales_to(&self, radius: f64, viscosity: f64, density: f64) -> Result<Scales> {
        self.validate("similarity")?;
        require_positive("fluid.radius", radius)?;
        require_positive("fluid.viscosity", viscosity)?;
        require_positive("fluid.density", density)?;
        let nu_p = self.viscosity / self.density;
        let nu_m = viscosity / density;
        let length = radius / self.radius;
        Ok(Scales {
            length,
            velocity: (nu_m / nu_p) / length,
            time: (nu_p / nu_m) * length * length,
            flow_rate: (nu_m / nu_p) * length,
        })
    }
}

/// Reynolds number U D / nu of mean velocity U (m/s) in a tube of radius R (m).
pub fn reynolds(u: f64, radius: f64, viscosity: f64, density: f64) -> f64 {
    u * 2.0 * radius * density / viscosity
}

/// Womersley number R sqrt(omega / nu) for a beat period T (s).
pub fn womersley(period: f64, radius: f64, viscosity: f64, density: f64) -> f64 {
    radius * (2.0 * PI / period * density / viscosity).sqrt()
}
