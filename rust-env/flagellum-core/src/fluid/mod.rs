//! Fluid velocity fields (MODEL.md section 7).
//!
//! A field answers, at a point `p` and time `t`, the fluid velocity `v_f`, its
//! partial time derivative at the fixed point, and its spatial gradient
//! `grad[(a, b)] = d v_a / d x_b`. The swimmer uses the gradient for the
//! shear-induced rotation `Omega_f = n . (grad v_f t)` and, with the velocity of
//! the link, for the derivative of `v_f` along the link's path in the
//! added-mass terms.

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt::Debug;
use std::sync::Arc;

use crate::error::{Error, Result, require_positive};

mod vessel;

pub use vessel::{
    FlowRate, Physiological, Profile, Scales, Vessel, first_contact, reynolds, womersley,
};

/// Fluid velocity, its time derivative and gradient at one point and time.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlowSample {
    /// Fluid velocity v_f (m/s).
    pub velocity: Vector2<f64>,
    /// Partial time derivative dv_f/dt at the fixed point (m/s^2).
    pub dvdt: Vector2<f64>,
    /// Velocity gradient, `gradient[(a, b)] = d v_a / d x_b` (1/s).
    pub gradient: Matrix2<f64>,
}

impl FlowSample {
    /// Fluid at rest.
    pub const REST: FlowSample = FlowSample {
        velocity: Vector2::new(0.0, 0.0),
        dvdt: Vector2::new(0.0, 0.0),
        gradient: Matrix2::new(0.0, 0.0, 0.0, 0.0),
    };
}

/// A fluid velocity field. Implementations must be cheap to sample: the
/// swimmer samples it once per link per right-hand-side evaluation.
pub trait FlowField: Send + Sync + Debug {
    /// The field at point `p` (m) and time `t` (s).
    fn sample(&self, p: &Vector2<f64>, t: f64) -> FlowSample;
    /// True if the field is identically zero (lets the swimmer skip sampling).
    fn is_rest(&self) -> bool {
        false
    }
}

/// The fluid velocity fields the engine knows, selected in config by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FlowConfig {
    /// Fluid at rest everywhere.
    #[default]
    Rest,
    /// Uniform, constant velocity `velocity` (m/s).
    Uniform {
        /// Velocity [v_x, v_y] in m/s.
        velocity: [f64; 2],
    },
    /// Uniform, time-varying velocity
    /// `v(t) = mean + amplitude * sin(2 pi frequency t + phase)` per component.
    Oscillating {
        /// Mean velocity [v_x, v_y] in m/s.
        mean: [f64; 2],
        /// Oscillation amplitude [a_x, a_y] in m/s.
        amplitude: [f64; 2],
        /// Frequency in Hz, >= 0.
        frequency: f64,
        /// Phase in rad.
        #[serde(default)]
        phase: f64,
    },
    /// Simple shear `v = (shear_rate * y, 0)` (tests the shear-induced rotation).
    Shear {
        /// Shear rate dv_x/dy in 1/s.
        shear_rate: f64,
    },
    /// A straight vessel with plug or Poiseuille flow and a wall (see [`Vessel`]).
    Vessel {
        /// Lumen radius R (m), > 0.
        radius: f64,
        /// A point on the axis (m). Default the origin.
        #[serde(default)]
        axis_point: [f64; 2],
        /// Downstream axis direction (non-zero). Default [1, 0].
        #[serde(default = "x_axis")]
        axis_direction: [f64; 2],
        /// Velocity profile. Default Poiseuille.
        #[serde(default)]
        profile: Profile,
        /// Time into the beat at t = 0 (s). Default 0.
        #[serde(default)]
        phase: f64,
        /// The flow rate Q(t).
        flow_rate: FlowRateConfig,
    },
}

fn x_axis() -> [f64; 2] {
    [1.0, 0.0]
}

/// The flow rate Q(t) of a vessel, selected by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FlowRateConfig {
    /// Steady flow rate `value` (m^3/s).
    Constant {
        /// Q in m^3/s.
        value: f64,
    },
    /// One beat of Q in platform units: `samples` (m^3/s, >= 3) at equally
    /// spaced times i period / n over `period` (s); periodic cubic spline.
    Table {
        /// Q samples in m^3/s (the last is not a repeat of the first).
        samples: Vec<f64>,
        /// Beat period in s, > 0.
        period: f64,
    },
    /// One physiological beat (e.g. the cardiovascular model's descending
    /// aorta or carotid flow) in ml/s at equally spaced times over 60 / HR s,
    /// mapped to the platform (the vessel's `radius` and the robot's fluid)
    /// keeping the Reynolds and Womersley numbers ([`Physiological::scales_to`]).
    Physiological {
        /// Q samples in ml/s over one physiological beat (>= 3).
        samples_ml_s: Vec<f64>,
        /// The physiological vessel, blood and heart rate.
        similarity: Physiological,
    },
    /// The cardiovascular model's settled beat (MODEL.md section 8) at `site`,
    /// computed once when the flow is built, so a swimmer step never
    /// integrates the heart, and mapped to the platform like `physiological`
    /// (the heart rate is the model's `hr`).
    Cardio {
        /// Cardiovascular parameters; Table 5.5 defaults.
        #[serde(default)]
        model: Box<crate::cardio::CvsParams>,
        /// Where the flow is taken: `descending-aorta` (x5, default) or
        /// `carotid` (x7).
        #[serde(default = "descending_aorta")]
        site: crate::cardio::FlowSite,
        /// The physiological vessel and blood of that site.
        vessel: PhysiologicalVessel,
    },
}

fn descending_aorta() -> crate::cardio::FlowSite {
    crate::cardio::FlowSite::DescendingAorta
}

/// Samples per beat kept from the cardiovascular model's settled beat (it is
/// integrated at <= 0.1 ms; 500 samples resolve the valve events to ~2 ms at
/// 75 bpm and keep one flow table small enough to copy per environment).
const CARDIO_SAMPLES_PER_BEAT: usize = 500;

/// A physiological vessel and its blood, without the heart rate (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysiologicalVessel {
    /// Vessel (lumen) radius R_p (m), > 0; e.g. 0.01 for the descending aorta.
    pub radius: f64,
    /// Blood dynamic viscosity mu_p (Pa s), > 0. Default 3.5e-3.
    #[serde(default = "blood_viscosity")]
    pub viscosity: f64,
    /// Blood density rho_p (kg/m^3), > 0. Default 1060.
    #[serde(default = "blood_density")]
    pub density: f64,
}

fn blood_viscosity() -> f64 {
    3.5e-3
}

fn blood_density() -> f64 {
    1060.0
}

/// One physiological beat of flow-rate samples (ml/s, equally spaced over
/// 60 / HR s) mapped to the platform, keeping Re and Wo.
fn physiological_rate(
    prefix: &str,
    samples_ml_s: &[f64],
    similarity: &Physiological,
    radius: f64,
    fluid: Option<(f64, f64)>,
) -> Result<FlowRate> {
    similarity.validate(&format!("{prefix}.similarity"))?;
    let Some((mu, rho)) = fluid else {
        return Err(Error::config(
            prefix,
            "a physiological flow rate needs the platform fluid (FlowConfig::build_in)",
        ));
    };
    let sc = similarity.scales_to(radius, mu, rho)?;
    let q: Vec<f64> = samples_ml_s
        .iter()
        .map(|v| v * 1e-6 * sc.flow_rate)
        .collect();
    let spline = crate::waveform::PeriodicSpline::uniform(
        &format!("{prefix}.samples_ml_s"),
        &q,
        similarity.period() * sc.time,
    )?;
    Ok(FlowRate::Periodic(spline))
}

impl FlowRateConfig {
    fn build(&self, prefix: &str, radius: f64, fluid: Option<(f64, f64)>) -> Result<FlowRate> {
        match self {
            FlowRateConfig::Constant { value } => {
                if value.is_finite() {
                    Ok(FlowRate::Constant(*value))
                } else {
                    Err(Error::config(
                        format!("{prefix}.value"),
                        format!("must be finite, got {value}"),
                    ))
                }
            }
            FlowRateConfig::Table { samples, period } => Ok(FlowRate::Periodic({
                require_positive(&format!("{prefix}.period"), *period)?;
                crate::waveform::PeriodicSpline::uniform(
                    &format!("{prefix}.samples"),
                    samples,
                    *period,
                )?
            })),
            FlowRateConfig::Physiological {
                samples_ml_s,
                similarity,
            } => physiological_rate(prefix, samples_ml_s, similarity, radius, fluid),
            FlowRateConfig::Cardio {
                model,
                site,
                vessel,
            } => {
                let beat = crate::cardio::settled_beat(model, &Default::default()).map_err(
                    |e| match e {
                        Error::InvalidConfig { field, reason } => {
                            Error::config(format!("{prefix}.model.{field}"), reason)
                        }
                        other => other,
                    },
                )?;
                // Resample the fine (<= 0.1 ms) beat on an even grid of one beat.
                let t_c = beat.period();
                let m = CARDIO_SAMPLES_PER_BEAT;
                let samples: Vec<f64> = (0..m)
                    .map(|k| beat.flow_at(*site, k as f64 * t_c / m as f64))
                    .collect();
                let similarity = Physiological {
                    radius: vessel.radius,
                    viscosity: vessel.viscosity,
                    density: vessel.density,
                    heart_rate: model.hr,
                };
                physiological_rate(
                    &format!("{prefix}.vessel"),
                    &samples,
                    &similarity,
                    radius,
                    fluid,
                )
            }
        }
    }
}

impl FlowConfig {
    /// Checks every value (names the field on error).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let finite = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(Error::config(
                    format!("{prefix}.{name}"),
                    format!("must be finite, got {v}"),
                ))
            }
        };
        match self {
            FlowConfig::Rest => Ok(()),
            FlowConfig::Uniform { velocity } => {
                finite("velocity[0]", velocity[0])?;
                finite("velocity[1]", velocity[1])
            }
            FlowConfig::Oscillating {
                mean,
                amplitude,
                frequency,
                phase,
            } => {
                finite("mean[0]", mean[0])?;
                finite("mean[1]", mean[1])?;
                finite("amplitude[0]", amplitude[0])?;
                finite("amplitude[1]", amplitude[1])?;
                crate::error::require_non_negative(&format!("{prefix}.frequency"), *frequency)?;
                finite("phase", *phase)
            }
            FlowConfig::Shear { shear_rate } => finite("shear_rate", *shear_rate),
            FlowConfig::Vessel { .. } => self.build_vessel(prefix, Some((1.0, 1.0))).map(|_| ()),
        }
    }

    fn build_vessel(&self, prefix: &str, fluid: Option<(f64, f64)>) -> Result<Vessel> {
        let FlowConfig::Vessel {
            radius,
            axis_point,
            axis_direction,
            profile,
            phase,
            flow_rate,
        } = self
        else {
            unreachable!("build_vessel on a non-vessel flow")
        };
        require_positive(&format!("{prefix}.radius"), *radius)?;
        let rate = flow_rate.build(&format!("{prefix}.flow_rate"), *radius, fluid)?;
        Vessel::new(
            prefix,
            *axis_point,
            *axis_direction,
            *radius,
            *profile,
            rate,
            *phase,
        )
    }

    /// Builds the field for a robot in a fluid of viscosity `viscosity` (Pa s)
    /// and density `density` (kg/m^3), which the physiological flow rate's
    /// scaling needs. Validates first (errors name `fluid.flow.*`).
    pub fn build_in(&self, viscosity: f64, density: f64) -> Result<Flow> {
        self.validate("fluid.flow")?;
        match self {
            FlowConfig::Vessel { .. } => Ok(Flow::Vessel(Arc::new(
                self.build_vessel("fluid.flow", Some((viscosity, density)))?,
            ))),
            _ => self.build(),
        }
    }

    /// Builds the field (validated first). A physiological vessel flow rate
    /// needs the fluid: use [`FlowConfig::build_in`].
    pub fn build(&self) -> Result<Flow> {
        self.validate("fluid.flow")?;
        Ok(match self {
            FlowConfig::Vessel { .. } => {
                Flow::Vessel(Arc::new(self.build_vessel("fluid.flow", None)?))
            }
            _ => self.build_simple(),
        })
    }

    fn build_simple(&self) -> Flow {
        match *self {
            FlowConfig::Rest => Flow::Rest,
            FlowConfig::Uniform { velocity } => Flow::Uniform(Vector2::from(velocity)),
            FlowConfig::Oscillating {
                mean,
                amplitude,
                frequency,
                phase,
            } => Flow::Oscillating {
                mean: Vector2::from(mean),
                amplitude: Vector2::from(amplitude),
                omega: 2.0 * PI * frequency,
                phase,
            },
            FlowConfig::Shear { shear_rate } => Flow::Shear(shear_rate),
            FlowConfig::Vessel { .. } => unreachable!("vessels are built by build_vessel"),
        }
    }
}

/// A built field: the closed set of built-in fields (dispatched without a
/// virtual call) plus any [`FlowField`] behind an `Arc`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum Flow {
    /// At rest.
    Rest,
    /// Uniform constant velocity.
    Uniform(Vector2<f64>),
    /// Uniform sinusoidal velocity (see [`FlowConfig::Oscillating`]).
    Oscillating {
        /// Mean velocity (m/s).
        mean: Vector2<f64>,
        /// Amplitude (m/s).
        amplitude: Vector2<f64>,
        /// Angular frequency (rad/s).
        omega: f64,
        /// Phase (rad).
        phase: f64,
    },
    /// Simple shear v = (rate * y, 0).
    Shear(f64),
    /// A straight vessel with a wall (its flow table stored once per
    /// snapshot, shared by every environment of a batch).
    Vessel(#[serde(with = "crate::shared_table")] Arc<Vessel>),
    /// Any other field (a Rust caller's own; an environment snapshot
    /// refuses it, as a trait object has no serialized form).
    #[serde(skip)]
    Custom(Arc<dyn FlowField>),
}

impl Flow {
    /// True if the fluid is at rest everywhere.
    pub fn is_rest(&self) -> bool {
        match self {
            Flow::Rest => true,
            Flow::Custom(f) => f.is_rest(),
            _ => false,
        }
    }

    /// The field at every point of `pos` at time `t` into `out` (a vessel's
    /// flow rate, a spline lookup, is evaluated once for all of them).
    #[inline]
    pub fn sample_points(&self, pos: &[Vector2<f64>], t: f64, out: &mut [FlowSample]) {
        match self {
            Flow::Vessel(v) => {
                let (u, du) = v.mean_velocity(t);
                for (p, o) in pos.iter().zip(out.iter_mut()) {
                    *o = v.sample_at(p, u, du);
                }
            }
            _ => {
                for (p, o) in pos.iter().zip(out.iter_mut()) {
                    *o = self.sample(p, t);
                }
            }
        }
    }

    /// The field at point `p` and time `t`.
    #[inline]
    pub fn sample(&self, p: &Vector2<f64>, t: f64) -> FlowSample {
        match self {
            Flow::Rest => FlowSample::REST,
            Flow::Uniform(v) => FlowSample {
                velocity: *v,
                ..FlowSample::REST
            },
            Flow::Oscillating {
                mean,
                amplitude,
                omega,
                phase,
            } => {
                let arg = omega * t + phase;
                FlowSample {
                    velocity: mean + amplitude * arg.sin(),
                    dvdt: amplitude * (omega * arg.cos()),
                    gradient: Matrix2::zeros(),
                }
            }
            Flow::Shear(rate) => FlowSample {
                velocity: Vector2::new(rate * p.y, 0.0),
                dvdt: Vector2::zeros(),
                gradient: Matrix2::new(0.0, *rate, 0.0, 0.0),
            },
            Flow::Vessel(v) => v.sample(p, t),
            Flow::Custom(f) => f.sample(p, t),
        }
    }

    /// The vessel, if the field is one (its wall bounds the swimmer).
    pub fn vessel(&self) -> Option<&Vessel> {
        match self {
            Flow::Vessel(v) => Some(v),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oscillating_derivative_matches_finite_difference() {
        let f = FlowConfig::Oscillating {
            mean: [0.1, -0.2],
            amplitude: [0.3, 0.05],
            frequency: 1.25,
            phase: 0.4,
        }
        .build()
        .unwrap();
        let p = Vector2::new(0.3, -1.0);
        let (t, h) = (0.37, 1e-6);
        let fd = (f.sample(&p, t + h).velocity - f.sample(&p, t - h).velocity) / (2.0 * h);
        let s = f.sample(&p, t);
        assert!((fd - s.dvdt).norm() < 1e-7);
    }

    #[test]
    fn shear_gradient_matches_finite_difference() {
        let f = Flow::Shear(2.5);
        let p = Vector2::new(0.1, 0.2);
        let h = 1e-6;
        let s = f.sample(&p, 0.0);
        for b in 0..2 {
            let mut dp = Vector2::zeros();
            dp[b] = h;
            let fd =
                (f.sample(&(p + dp), 0.0).velocity - f.sample(&(p - dp), 0.0).velocity) / (2.0 * h);
            for a in 0..2 {
                assert!((fd[a] - s.gradient[(a, b)]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn bad_frequency_is_named() {
        let e = FlowConfig::Oscillating {
            mean: [0.0; 2],
            amplitude: [0.0; 2],
            frequency: -1.0,
            phase: 0.0,
        }
        .validate("fluid.flow")
        .unwrap_err();
        assert!(e.to_string().contains("fluid.flow.frequency"));
    }
}
