//! Which joint controller drives the joints, with which parameters
//! ([`ControllerSpec`]; by name and a JSON object of parameters with the
//! documented defaults, [`ControllerSpec::from_params`]), and building the
//! control laws from it ([`JointController`], one channel per joint).

use serde::{Deserialize, Deserializer};
use serde_json::Value;

use super::{PdMu, Pfl, Pid};
use crate::config::{Model, from_params as parse_params};
use crate::error::{Error, Result};

/// Which joint controller, with its parameters (the same on every joint).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ControllerSpec {
    /// PID [4.35] with derivative filter T_f (s).
    Pid {
        /// K_p.
        kp: f64,
        /// K_i.
        ki: f64,
        /// K_d.
        kd: f64,
        /// Derivative filter time constant (s).
        tf: f64,
    },
    /// PD^mu [4.38] by Grunwald-Letnikov with a memory window of `window` samples.
    PdMuGl {
        /// K_p.
        kp: f64,
        /// K_d.
        kd: f64,
        /// mu in (0, 1].
        mu: f64,
        /// Memory window (samples).
        window: usize,
    },
    /// PD^mu [4.38] by an `n`-pair Oustaloup filter on [w_b, w_h] (Tustin).
    PdMuOustaloup {
        /// K_p.
        kp: f64,
        /// K_d.
        kd: f64,
        /// mu in (0, 1].
        mu: f64,
        /// Lower band edge (rad/s).
        w_b: f64,
        /// Upper band edge (rad/s).
        w_h: f64,
        /// Pole/zero pairs.
        n: usize,
    },
    /// Partial feedback linearization with an outer PD (torque actuator only).
    Pfl {
        /// Outer K_p.
        kp: f64,
        /// Outer K_d (medium Re).
        kd: f64,
    },
}

impl ControllerSpec {
    /// The thesis's PID tuned by ITAE (Table 6.1): K_p 466.69, K_i 25.56, K_d 3.43.
    pub fn thesis_pid() -> Self {
        PidParams::default().into()
    }

    /// The thesis's PD^mu tuned by ITAE (Table 6.1): K_p 499.68, K_d 30.31, mu 0.78,
    /// realized by a 4-pair Oustaloup filter on [0.01, 100] rad/s as in Section 6.2's setup.
    pub fn thesis_pdmu() -> Self {
        PdMuParams::default().into()
    }

    /// Short name (`pid`, `pdmu`, `pfl`).
    pub fn name(&self) -> &'static str {
        match self {
            ControllerSpec::Pid { .. } => "pid",
            ControllerSpec::PdMuGl { .. } | ControllerSpec::PdMuOustaloup { .. } => "pdmu",
            ControllerSpec::Pfl { .. } => "pfl",
        }
    }

    /// The controller named `name` (`pid`, `pdmu`, `pfl`) with the parameters of
    /// `params`, a JSON object (or null) whose missing or null keys take the
    /// defaults of [`PidParams`], [`PdMuParams`] and [`PflParams`] (the PFL's
    /// depend on the robot's `model`). Unknown names, unknown keys and wrong
    /// types are [`Error::InvalidInput`] naming `controller` or `controller.KEY`.
    pub fn from_params(name: &str, params: &Value, model: Model) -> Result<ControllerSpec> {
        match name {
            "pid" => Ok(parse_params::<PidParams>("controller", params)?.into()),
            "pdmu" => Ok(parse_params::<PdMuParams>("controller", params)?.into()),
            "pfl" => Ok(parse_params::<PflParams>("controller", params)?.spec(model)),
            other => Err(Error::input(
                "controller",
                format!("unknown controller `{other}`; expected one of pid, pdmu, pfl"),
            )),
        }
    }
}

/// PID parameters [4.35] by name; every one optional, defaulting to the
/// thesis's ITAE tuning (Table 6.1).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidParams {
    /// K_p. Default 466.69.
    pub kp: f64,
    /// K_i (1/s). Default 25.56.
    pub ki: f64,
    /// K_d (s). Default 3.43.
    pub kd: f64,
    /// Derivative filter time constant T_f (s), > 0. Default 1e-3.
    pub tf: f64,
}

impl Default for PidParams {
    fn default() -> Self {
        PidParams {
            kp: 466.69,
            ki: 25.56,
            kd: 3.43,
            tf: 1e-3,
        }
    }
}

impl From<PidParams> for ControllerSpec {
    fn from(p: PidParams) -> Self {
        ControllerSpec::Pid {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            tf: p.tf,
        }
    }
}

/// How PD^mu realizes s^mu.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PdMuMethod {
    /// An Oustaloup filter on [w_b, w_h] with `n` pole/zero pairs (Tustin). The default.
    #[default]
    Oustaloup,
    /// Grunwald-Letnikov with a memory window of `window` samples.
    Gl,
}

/// PD^mu parameters [4.38] by name; every one optional, defaulting to the
/// thesis's ITAE tuning (Table 6.1) realized as in Section 6.2's setup.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PdMuParams {
    /// K_p. Default 499.68.
    pub kp: f64,
    /// K_d. Default 30.31.
    pub kd: f64,
    /// Fractional order mu, in (0, 1]. Default 0.78.
    pub mu: f64,
    /// Realization of s^mu. Default `oustaloup`.
    pub method: PdMuMethod,
    /// Grunwald-Letnikov memory window (samples; `gl` only). Default 1000.
    #[serde(deserialize_with = "count")]
    pub window: usize,
    /// Oustaloup band's lower edge (rad/s; `oustaloup` only). Default 0.01.
    pub w_b: f64,
    /// Oustaloup band's upper edge (rad/s; `oustaloup` only). Default 100.
    pub w_h: f64,
    /// Oustaloup pole/zero pairs (`oustaloup` only). Default 4.
    #[serde(deserialize_with = "count")]
    pub n: usize,
}

impl Default for PdMuParams {
    fn default() -> Self {
        PdMuParams {
            kp: 499.68,
            kd: 30.31,
            mu: 0.78,
            method: PdMuMethod::Oustaloup,
            window: 1000,
            w_b: 0.01,
            w_h: 100.0,
            n: 4,
        }
    }
}

impl From<PdMuParams> for ControllerSpec {
    fn from(p: PdMuParams) -> Self {
        match p.method {
            PdMuMethod::Oustaloup => ControllerSpec::PdMuOustaloup {
                kp: p.kp,
                kd: p.kd,
                mu: p.mu,
                w_b: p.w_b,
                w_h: p.w_h,
                n: p.n,
            },
            PdMuMethod::Gl => ControllerSpec::PdMuGl {
                kp: p.kp,
                kd: p.kd,
                mu: p.mu,
                window: p.window,
            },
        }
    }
}

/// Partial feedback linearization's outer PD gains by name; a missing one
/// takes the default of the robot's model ([`PflParams::default_gains`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct PflParams {
    /// Outer K_p (1/s at low Re, 1/s^2 at medium Re).
    pub kp: Option<f64>,
    /// Outer K_d (1/s; medium Re).
    pub kd: Option<f64>,
}

impl PflParams {
    /// Default outer gains (K_p, K_d): (20, 0) at low Re, where the joint error
    /// obeys edot = -K_p e (time constant 50 ms); (400, 40) at medium Re, where
    /// e'' + K_d e' + K_p e = 0 is critically damped at 20 rad/s.
    pub fn default_gains(model: Model) -> (f64, f64) {
        match model {
            Model::LowRe => (20.0, 0.0),
            Model::MediumRe => (400.0, 40.0),
        }
    }

    /// The spec, the missing gains taken from `model`'s defaults.
    pub fn spec(self, model: Model) -> ControllerSpec {
        let (kp, kd) = PflParams::default_gains(model);
        ControllerSpec::Pfl {
            kp: self.kp.unwrap_or(kp),
            kd: self.kd.unwrap_or(kd),
        }
    }
}

/// A sample count given as a JSON integer or an integral, non-negative number (`4.0`).
fn count<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<usize, D::Error> {
    let v = f64::deserialize(d)?;
    if v >= 0.0 && v.fract() == 0.0 && v <= usize::MAX as f64 {
        Ok(v as usize)
    } else {
        Err(serde::de::Error::custom(format!(
            "must be a non-negative integer, got {v}"
        )))
    }
}

/// One sampled joint-controller channel, PID or PD^mu, built from a spec:
/// error in, command out. [`run_tracking`](super::run_tracking) runs one per
/// joint; alone it serves offline tuning on identified actuator models.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum JointController {
    /// A PID [4.35].
    Pid(Pid),
    /// A PD^mu [4.38].
    PdMu(PdMu),
}

impl JointController {
    /// Builds the channel at sample time `ts` (s) with output bound `limit`.
    /// PFL acts on the whole chain and needs the robot: an error here.
    pub fn new(spec: &ControllerSpec, ts: f64, limit: Option<f64>) -> Result<JointController> {
        Ok(match *spec {
            ControllerSpec::Pid { kp, ki, kd, tf } => {
                JointController::Pid(Pid::new(kp, ki, kd, tf, ts, limit)?)
            }
            ControllerSpec::PdMuGl { kp, kd, mu, window } => {
                JointController::PdMu(PdMu::with_gl(kp, kd, mu, ts, window, limit)?)
            }
            ControllerSpec::PdMuOustaloup {
                kp,
                kd,
                mu,
                w_b,
                w_h,
                n,
            } => JointController::PdMu(PdMu::with_oustaloup(kp, kd, mu, ts, w_b, w_h, n, limit)?),
            ControllerSpec::Pfl { .. } => {
                return Err(Error::input(
                    "controller",
                    "pfl needs the robot model; use run_joint_tracking",
                ));
            }
        })
    }

    /// One sample: error in, command out.
    pub fn step(&mut self, e: f64) -> f64 {
        match self {
            JointController::Pid(c) => c.step(e),
            JointController::PdMu(c) => c.step(e),
        }
    }

    /// Clears the controller's memory.
    pub fn reset(&mut self) {
        match self {
            JointController::Pid(c) => c.reset(),
            JointController::PdMu(c) => c.reset(),
        }
    }
}

/// The control law of every joint, built from a [`ControllerSpec`].
pub(crate) enum Law {
    /// One PID or PD^mu channel per joint.
    Channels(Vec<JointController>),
    /// The whole-chain partial feedback linearization.
    Pfl(Pfl),
}

/// One channel per joint (PFL: one law for the chain) at sample time `ts`,
/// output bound `limit`.
pub(crate) fn build_law(
    spec: &ControllerSpec,
    nj: usize,
    ts: f64,
    limit: Option<f64>,
) -> Result<Law> {
    Ok(match *spec {
        ControllerSpec::Pfl { kp, kd } => Law::Pfl(Pfl::new(kp, kd)?),
        _ => Law::Channels(
            (0..nj)
                .map(|_| JointController::new(spec, ts, limit))
                .collect::<Result<_>>()?,
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::{Actuator, DcMotor, Servo};
    use serde_json::json;

    fn field(e: Error) -> String {
        match e {
            Error::InvalidInput { field, .. } => field,
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn missing_and_null_parameters_take_table_6_1() {
        let pid = ControllerSpec::from_params("pid", &json!({"kd": null}), Model::LowRe);
        let want = ControllerSpec::Pid {
            kp: 466.69,
            ki: 25.56,
            kd: 3.43,
            tf: 1e-3,
        };
        assert_eq!(pid.unwrap(), want);
        let pdmu = ControllerSpec::from_params("pdmu", &Value::Null, Model::LowRe).unwrap();
        let want = ControllerSpec::PdMuOustaloup {
            kp: 499.68,
            kd: 30.31,
            mu: 0.78,
            w_b: 0.01,
            w_h: 100.0,
            n: 4,
        };
        assert_eq!(pdmu, want);
    }

    #[test]
    fn given_parameters_override_and_select_the_realization() {
        let p = json!({"kp": 10, "mu": 0.5, "method": "gl", "window": 250.0});
        let spec = ControllerSpec::from_params("pdmu", &p, Model::LowRe).unwrap();
        let want = ControllerSpec::PdMuGl {
            kp: 10.0,
            kd: 30.31,
            mu: 0.5,
            window: 250,
        };
        assert_eq!(spec, want);
    }

    #[test]
    fn pfl_defaults_depend_on_the_model() {
        let low = ControllerSpec::from_params("pfl", &json!({}), Model::LowRe).unwrap();
        assert_eq!(low, ControllerSpec::Pfl { kp: 20.0, kd: 0.0 });
        let p = json!({"kp": 100.0});
        let med = ControllerSpec::from_params("pfl", &p, Model::MediumRe).unwrap();
        assert_eq!(
            med,
            ControllerSpec::Pfl {
                kp: 100.0,
                kd: 40.0
            }
        );
    }

    #[test]
    fn bad_names_keys_and_values_are_named() {
        let bad = |name: &str, p: Value| {
            field(ControllerSpec::from_params(name, &p, Model::LowRe).unwrap_err())
        };
        assert_eq!(bad("lqr", json!({})), "controller");
        assert_eq!(bad("pid", json!({"kq": 1.0})), "controller.kq");
        assert_eq!(bad("pid", json!({"kp": "big"})), "controller.kp");
        assert_eq!(
            bad("pdmu", json!({"method": "grunwald"})),
            "controller.method"
        );
        assert_eq!(bad("pdmu", json!({"n": 4.5})), "controller.n");
        assert_eq!(bad("pdmu", json!({"window": -1})), "controller.window");
        assert_eq!(bad("pfl", json!([20.0])), "controller");
    }

    #[test]
    fn actuators_from_params() {
        let servo = Actuator::from_params("servo", &json!({"tau": 0.1})).unwrap();
        assert_eq!(
            servo,
            Actuator::Servo(Servo {
                gain: 1.0,
                tau: 0.1
            })
        );
        let dc = Actuator::from_params("dc", &Value::Null).unwrap();
        assert_eq!(dc, Actuator::DcMotor(DcMotor::default()));
        let act = |name: &str, p: Value| field(Actuator::from_params(name, &p).unwrap_err());
        assert_eq!(act("torque", json!({"gain": 1.0})), "actuator.gain");
        assert_eq!(act("servo", json!({"k": 1.0})), "actuator.k");
        assert_eq!(act("hydraulic", json!({})), "actuator");
        // Checked after parsing: a negative time constant names the servo field.
        let e = Actuator::from_params("servo", &json!({"tau": -1.0})).unwrap_err();
        assert!(e.to_string().contains("servo.tau"), "{e}");
    }

    #[test]
    fn a_channel_runs_the_law_of_its_spec() {
        // u_k = K_p e_k + K_i ts sum_{j<k} e_j + K_d (e_k - e_{k-1}) / ts (T_f = 0):
        // for e = 1, 1, 2 with (K_p, K_i, K_d) = (2, 10, 0.5), ts = 0.01: 2, 2.1, 54.2.
        let spec = ControllerSpec::Pid {
            kp: 2.0,
            ki: 10.0,
            kd: 0.5,
            tf: 0.0,
        };
        let mut ch = JointController::new(&spec, 0.01, None).unwrap();
        for (e, u) in [(1.0, 2.0), (1.0, 2.1), (2.0, 54.2)] {
            approx::assert_relative_eq!(ch.step(e), u, max_relative = 1e-12);
        }
        ch.reset();
        approx::assert_relative_eq!(ch.step(1.0), 2.0, max_relative = 1e-12);
        // PD^mu without its derivative term is the proportional law.
        let spec = ControllerSpec::PdMuGl {
            kp: 3.0,
            kd: 0.0,
            mu: 0.5,
            window: 10,
        };
        let mut ch = JointController::new(&spec, 0.01, None).unwrap();
        approx::assert_relative_eq!(ch.step(0.5), 1.5, max_relative = 1e-12);
        let pfl = ControllerSpec::Pfl { kp: 1.0, kd: 0.0 };
        assert_eq!(
            field(JointController::new(&pfl, 1e-3, None).unwrap_err()),
            "controller"
        );
    }
}
