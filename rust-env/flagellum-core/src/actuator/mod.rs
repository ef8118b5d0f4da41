//! Joint actuators (MODEL.md section 4): the ideal torque source, the
//! identified first-order servo [4.34] and the DC motor with gearbox
//! (Table 5.2). An actuator turns the joint controller's command into the
//! torque on its joint; [`Actuator::Servo`] instead imposes the joint rate.

mod dc_motor;
mod ipmc;

pub use dc_motor::{DcMotor, MotorState};
pub use ipmc::{IpmcFilter, IpmcLink, crossover_and_margin};

use serde::{Deserialize, Serialize};

use crate::config::from_params as parse_params;
use crate::error::{Error, Result, require_positive};

/// First-order servo [4.34]: alphadot(s) / nu(s) = k_l / (tau_l s + 1). An
/// ideal velocity servo: the joint rate follows the command whatever the load.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Servo {
    /// Gain k_l ((rad/s) per unit command), > 0. Default 1.
    pub gain: f64,
    /// Time constant tau_l (s), > 0. Default 0.05.
    pub tau: f64,
}

impl Default for Servo {
    fn default() -> Self {
        Servo {
            gain: 1.0,
            tau: 0.05,
        }
    }
}

/// The torque actuator takes no parameters.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoParams {}

impl Servo {
    /// Checks gain and time constant are finite and > 0.
    pub fn validate(&self) -> Result<()> {
        require_positive("servo.gain", self.gain)?;
        require_positive("servo.tau", self.tau)
    }

    /// d(alphadot)/dt of the servo under command `nu` at joint rate `w`.
    #[inline]
    pub fn rate_derivative(&self, nu: f64, w: f64) -> f64 {
        (self.gain * nu - w) / self.tau
    }
}

/// Which actuator drives every actuated joint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Actuator {
    /// The command is the joint torque (N m).
    Torque,
    /// The command drives a first-order velocity servo [4.34].
    Servo(Servo),
    /// The command is the armature voltage (V) of a geared DC motor.
    DcMotor(DcMotor),
}

impl Actuator {
    /// Builds an actuator from its name (`torque`, `servo`, `dc`) with default
    /// parameters (servo: k_l = 1, tau_l = 0.05 s; DC motor: Table 5.2).
    pub fn from_name(name: &str) -> Result<Actuator> {
        match name {
            "torque" => Ok(Actuator::Torque),
            "servo" => Ok(Actuator::Servo(Servo::default())),
            "dc" | "dc_motor" => Ok(Actuator::DcMotor(DcMotor::default())),
            other => Err(Error::input(
                "actuator",
                format!("unknown actuator `{other}`; expected one of torque, servo, dc"),
            )),
        }
    }

    /// The actuator named `name` (`torque`, `servo`, `dc`) with the parameters
    /// of `params`, a JSON object (or null) whose missing or null keys take the
    /// defaults of [`Servo`] and [`DcMotor`] (Table 5.2); the torque actuator
    /// takes none. Checked ([`Actuator::validate`]); errors name `actuator` or
    /// `actuator.KEY`.
    pub fn from_params(name: &str, params: &serde_json::Value) -> Result<Actuator> {
        let a = match name {
            "torque" => {
                parse_params::<NoParams>("actuator", params)?;
                Actuator::Torque
            }
            "servo" => Actuator::Servo(parse_params("actuator", params)?),
            "dc" | "dc_motor" => Actuator::DcMotor(parse_params("actuator", params)?),
            other => return Actuator::from_name(other),
        };
        a.validate()?;
        Ok(a)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        match self {
            Actuator::Torque => Ok(()),
            Actuator::Servo(s) => s.validate(),
            Actuator::DcMotor(m) => m.validate(),
        }
    }

    /// Command saturation (symmetric bound), if any: the DC motor's supply voltage.
    pub fn command_limit(&self) -> Option<f64> {
        match self {
            Actuator::DcMotor(m) => Some(m.v_max),
            _ => None,
        }
    }
}
