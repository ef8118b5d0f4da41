//! Robot, fluid and simulation configuration (serde), its validation and the
//! built-in configs.
//!
//! Every struct rejects unknown fields, and [`RobotConfig::resolve`] (in
//! `swimmer/params.rs`, next to the physics it produces) checks every value,
//! naming the offending field (dotted path) and its allowed range. Defaults are
//! the thesis's 6-link robot (Tables 4.1, 5.1).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fluid::FlowConfig;
use crate::waveform::WaveParams;

// The physics these configs resolve to lives next to the swimmer; re-exported
// here so `config::{LinkParams, JointParams, rft_c_par, MAX_LINKS}` keep working.
pub use crate::swimmer::params::{JointParams, LinkParams, MAX_LINKS, rft_c_par};

/// Which dynamics the robot obeys (MODEL.md section 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// Stokes flow, no inertia: first order in z, state (z).
    #[default]
    LowRe,
    /// Inertia and added mass: second order, state (z, zdot).
    MediumRe,
}

/// A value given once for every link (or joint) or as one value per item.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerItem {
    /// The same value for every item.
    Same(f64),
    /// One value per item, in the robot's order (index 0 = tail tip).
    Each(Vec<f64>),
}

impl PerItem {
    pub(crate) fn expand(&self, field: &str, n: usize) -> Result<Vec<f64>> {
        match self {
            PerItem::Same(v) => Ok(vec![*v; n]),
            PerItem::Each(v) if v.len() == n => Ok(v.clone()),
            PerItem::Each(v) => Err(Error::config(
                field,
                format!(
                    "expected one value or a list of {n}, got a list of {}",
                    v.len()
                ),
            )),
        }
    }
}

/// Fluid properties and velocity field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FluidConfig {
    /// Dynamic viscosity mu (Pa s), > 0. Default 0.1 (the test-platform fluid, Table 4.1).
    pub viscosity: f64,
    /// Density rho (kg/m^3), > 0. Default 964 (Table 4.1).
    pub density: f64,
    /// The velocity field the robot swims in. Default at rest.
    pub flow: FlowConfig,
}

impl Default for FluidConfig {
    fn default() -> Self {
        FluidConfig {
            viscosity: 0.1,
            density: 964.0,
            flow: FlowConfig::Rest,
        }
    }
}

/// The chain of links. Scalars give every link (head included, unless a
/// `head_*` value is set) the same value; the optional lists give one value per
/// link in the robot's order, index 0 the tail tip and index `n_links - 1` the
/// head, and override the scalars.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyConfig {
    /// Number of links N including the head, >= 2. Default 7 (6 tail links and the head).
    pub n_links: usize,
    /// Tail link length l_i (m), > 0. Default 0.1.
    pub length: f64,
    /// Tail link radius r_i (m), > 0. Default 0.0125.
    pub radius: f64,
    /// Tail link mass m_i (kg), >= 0. Default 0.0687.
    pub mass: f64,
    /// Head length (m); default: `length`.
    pub head_length: Option<f64>,
    /// Head radius (m); default: `radius`.
    pub head_radius: Option<f64>,
    /// Head mass (kg); default: `mass`.
    pub head_mass: Option<f64>,
    /// Per-link lengths (m), overriding `length`/`head_length`.
    pub lengths: Option<Vec<f64>>,
    /// Per-link radii (m).
    pub radii: Option<Vec<f64>>,
    /// Per-link masses (kg).
    pub masses: Option<Vec<f64>>,
    /// Link moments of inertia j_i (kg m^2), >= 0; default m_i l_i^2 / 12.
    pub inertia: Option<PerItem>,
    /// Tangential drag c_par (N s/m), > 0; default 2 pi mu l / (ln(2 l / r) - 1/2).
    pub c_par: Option<PerItem>,
    /// Normal drag c_perp (N s/m), > 0; default 2 c_par.
    pub c_perp: Option<PerItem>,
    /// Rotational drag c_rot (N m s), >= 0; default c_perp l^2 / 12.
    pub c_rot: Option<PerItem>,
    /// Tangential added mass ca_par (kg), >= 0; default 0.
    pub ca_par: Option<PerItem>,
    /// Normal added mass ca_perp (kg), >= 0; default rho pi r^2 l.
    pub ca_perp: Option<PerItem>,
    /// Rotational added inertia ca_rot (kg m^2), >= 0; default ca_perp l^2 / 12.
    pub ca_rot: Option<PerItem>,
}

impl Default for BodyConfig {
    fn default() -> Self {
        BodyConfig {
            n_links: 7,
            length: 0.1,
            radius: 0.0125,
            mass: 0.0687,
            head_length: None,
            head_radius: None,
            head_mass: Some(0.0229),
            lengths: None,
            radii: None,
            masses: None,
            inertia: None,
            c_par: None,
            c_perp: None,
            c_rot: None,
            ca_par: None,
            ca_perp: None,
            ca_rot: None,
        }
    }
}

/// The joints: joint k (0-based) joins link k and link k+1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct JointsConfig {
    /// Which joints take a torque (one bool per joint); default all actuated.
    pub actuated: Option<Vec<bool>>,
    /// Torsional spring stiffness K_k (N m/rad), >= 0, rest angle 0; default 0.
    pub stiffness: Option<PerItem>,
    /// Joint damping B_k (N m s/rad), >= 0; default 0.
    pub damping: Option<PerItem>,
}

/// Time stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Physics step of fixed-step RK4 (s), in (0, 1]. Default 1e-3.
    pub dt: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig { dt: 1e-3 }
    }
}

/// A whole robot: body, joints, fluid, dynamics model, default waveform, stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// A name for reports.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Low-Re or medium-Re dynamics.
    pub model: Model,
    /// The fluid.
    pub fluid: FluidConfig,
    /// The links.
    pub body: BodyConfig,
    /// The joints.
    pub joints: JointsConfig,
    /// The default beating waveform.
    pub waveform: WaveParams,
    /// Time stepping.
    pub sim: SimConfig,
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            name: "custom".into(),
            description: String::new(),
            model: Model::LowRe,
            fluid: FluidConfig::default(),
            body: BodyConfig::default(),
            joints: JointsConfig::default(),
            waveform: WaveParams::default(),
            sim: SimConfig::default(),
        }
    }
}

/// Plausibility bounds of a robot config (the thesis's robots are 10-100 mm links of
/// 0.1-12.5 mm radius; these bounds leave three or more decades around them). A value
/// outside is refused with [`Error::InvalidConfig`] naming the field and the bound.
pub mod bounds {
    /// Link length (m): [1e-6, 10].
    pub const LENGTH: (f64, f64) = (1e-6, 10.0);
    /// Link radius (m): [1e-7, 1], and below the link's length.
    pub const RADIUS: (f64, f64) = (1e-7, 1.0);
    /// Link mass (kg): [0, 1e3].
    pub const MASS: (f64, f64) = (0.0, 1e3);
    /// Fluid viscosity (Pa s): [1e-6, 1e4] (air to bitumen).
    pub const VISCOSITY: (f64, f64) = (1e-6, 1e4);
    /// Fluid density (kg/m^3): [0.1, 2e4].
    pub const DENSITY: (f64, f64) = (0.1, 2e4);
    /// Waveform amplitude c0' relative to the body length: at most 1.
    pub const AMPLITUDE_PER_BODY: f64 = 1.0;
    /// Waveform wavelength (m): at most 100 body lengths.
    pub const WAVELENGTH_PER_BODY: f64 = 100.0;
    /// Beat frequency (Hz): [1e-4, 1e3].
    pub const FREQUENCY: (f64, f64) = (1e-4, 1e3);
}

impl RobotConfig {
    /// The plausibility bounds of [`bounds`] on the scalar and per-link fields.
    pub(crate) fn check_plausible(&self) -> Result<()> {
        use crate::error::{fmt_num, require_in_range};
        let b = &self.body;
        require_in_range(
            "fluid.viscosity",
            self.fluid.viscosity,
            bounds::VISCOSITY.0,
            bounds::VISCOSITY.1,
        )?;
        require_in_range(
            "fluid.density",
            self.fluid.density,
            bounds::DENSITY.0,
            bounds::DENSITY.1,
        )?;
        let (l, r, m) = (bounds::LENGTH, bounds::RADIUS, bounds::MASS);
        require_in_range("body.length", b.length, l.0, l.1)?;
        require_in_range("body.radius", b.radius, r.0, r.1)?;
        require_in_range("body.mass", b.mass, m.0, m.1)?;
        for (f, v, (lo, hi)) in [
            ("body.head_length", b.head_length, l),
            ("body.head_radius", b.head_radius, r),
            ("body.head_mass", b.head_mass, m),
        ] {
            if let Some(v) = v {
                require_in_range(f, v, lo, hi)?;
            }
        }
        for (f, v, (lo, hi)) in [
            ("body.lengths", &b.lengths, l),
            ("body.radii", &b.radii, r),
            ("body.masses", &b.masses, m),
        ] {
            for (i, x) in v.iter().flatten().enumerate() {
                require_in_range(&format!("{f}[{i}]"), *x, lo, hi)?;
            }
        }
        let n = b.n_links.clamp(2, MAX_LINKS);
        let body_length = match &b.lengths {
            Some(v) => v.iter().sum::<f64>(),
            None => (n - 1) as f64 * b.length + b.head_length.unwrap_or(b.length),
        };
        let w = &self.waveform;
        let amp_max = bounds::AMPLITUDE_PER_BODY * body_length;
        if w.amplitude.is_finite() && w.amplitude > amp_max {
            return Err(Error::config(
                "waveform.amplitude",
                format!(
                    "must be at most {} x the body length = {} m, got {}",
                    bounds::AMPLITUDE_PER_BODY,
                    fmt_num(amp_max),
                    fmt_num(w.amplitude)
                ),
            ));
        }
        let wl_max = bounds::WAVELENGTH_PER_BODY * body_length;
        if w.wavelength.is_finite() && w.wavelength > wl_max {
            return Err(Error::config(
                "waveform.wavelength",
                format!(
                    "must be at most {} body lengths = {} m, got {}",
                    bounds::WAVELENGTH_PER_BODY,
                    fmt_num(wl_max),
                    fmt_num(w.wavelength)
                ),
            ));
        }
        require_in_range(
            "waveform.frequency",
            w.frequency,
            bounds::FREQUENCY.0,
            bounds::FREQUENCY.1,
        )?;
        Ok(())
    }
}

impl RobotConfig {
    /// Parses a config from TOML text; errors name the field's dotted path.
    pub fn from_toml(text: &str) -> Result<RobotConfig> {
        let de = toml::Deserializer::parse(text)
            .map_err(|e| Error::config("<toml>", e.message().to_string()))?;
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            Error::config(path, e.into_inner().message().to_string())
        })
    }

    /// Parses a config from JSON text; errors name the field's dotted path.
    pub fn from_json(text: &str) -> Result<RobotConfig> {
        from_json_text(text)
    }
}

/// Names of the built-in robot configs.
pub const BUILTIN_NAMES: [&str; 3] = ["six_link", "ipmc_3link", "purcell"];

/// The TOML text of a built-in config (`configs/robots/NAME.toml`, compiled in).
pub fn builtin_toml(name: &str) -> Result<&'static str> {
    match name {
        "six_link" => Ok(include_str!("../../../configs/robots/six_link.toml")),
        "ipmc_3link" => Ok(include_str!("../../../configs/robots/ipmc_3link.toml")),
        "purcell" => Ok(include_str!("../../../configs/robots/purcell.toml")),
        other => Err(Error::config(
            "robot",
            format!(
                "unknown built-in config `{other}`; known: {}",
                BUILTIN_NAMES.join(", ")
            ),
        )),
    }
}

/// A built-in config, parsed.
pub fn builtin(name: &str) -> Result<RobotConfig> {
    RobotConfig::from_toml(builtin_toml(name)?)
}

/// A JSON deserialization error as [`Error::InvalidConfig`] naming the field's dotted path.
fn json_path_error(e: serde_path_to_error::Error<serde_json::Error>) -> Error {
    let path = e.path().to_string();
    // serde_json appends "at line L column C"; keep only the message.
    let msg = e.into_inner().to_string();
    let msg = msg.split(" at line ").next().unwrap_or(&msg).to_string();
    Error::config(path, msg)
}

/// Deserializes any config from JSON text; errors name the field's dotted path.
pub fn from_json_text<T: serde::de::DeserializeOwned>(text: &str) -> Result<T> {
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(json_path_error)
}

/// Deserializes any config from a JSON value; errors name the field's dotted path.
pub fn from_json_value<T: serde::de::DeserializeOwned>(value: serde_json::Value) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(json_path_error)
}

/// Deserializes a parameter object given by name (a controller's, an
/// actuator's): `params` null is empty and a null value is an absent key (its
/// default); errors are [`Error::InvalidInput`] naming `what.KEY`.
pub fn from_params<T: serde::de::DeserializeOwned>(
    what: &str,
    params: &serde_json::Value,
) -> Result<T> {
    let obj: serde_json::Map<String, serde_json::Value> = match params {
        serde_json::Value::Null => serde_json::Map::new(),
        serde_json::Value::Object(m) => m
            .iter()
            .filter(|(_, v)| !v.is_null())
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect(),
        _ => return Err(Error::input(what, "must be a JSON object")),
    };
    serde_path_to_error::deserialize(serde_json::Value::Object(obj)).map_err(|e| {
        let path = e.path().to_string();
        let msg = e.into_inner().to_string();
        // An unknown key fails at the object itself: name the key from serde's message.
        let key = match path.as_str() {
            "." => msg
                .strip_prefix("unknown field `")
                .and_then(|rest| rest.split('`').next())
                .map(str::to_string),
            p => Some(p.to_string()),
        };
        match key {
            Some(k) => Error::input(format!("{what}.{k}"), msg),
            None => Error::input(what, msg),
        }
    })
}
