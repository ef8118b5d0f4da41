//! The swimmer's physical parameters after defaults (MODEL.md section 2):
//! per-link geometry, mass and drag ([`LinkParams`]), per-joint actuation,
//! springs and dampers ([`JointParams`]), and [`RobotConfig::resolve`], which
//! validates a config and applies the defaults (resistive-force-theory drag,
//! added mass, inertia).

use std::f64::consts::PI;

use crate::config::{Model, PerItem, RobotConfig};
use crate::error::{Error, Result, require_non_negative, require_positive};

/// Per-link physical parameters after defaults are applied (SoA, index 0 = tail tip).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinkParams {
    /// Lengths l_i (m).
    pub length: Vec<f64>,
    /// Radii r_i (m).
    pub radius: Vec<f64>,
    /// Masses m_i (kg).
    pub mass: Vec<f64>,
    /// Moments of inertia j_i about the centre of mass (kg m^2).
    pub inertia: Vec<f64>,
    /// Tangential drag c_par (N s/m).
    pub c_par: Vec<f64>,
    /// Normal drag c_perp (N s/m).
    pub c_perp: Vec<f64>,
    /// Rotational drag c_rot (N m s).
    pub c_rot: Vec<f64>,
    /// Tangential added mass (kg).
    pub ca_par: Vec<f64>,
    /// Normal added mass (kg).
    pub ca_perp: Vec<f64>,
    /// Rotational added inertia (kg m^2).
    pub ca_rot: Vec<f64>,
}

/// Per-joint parameters after defaults are applied (index k joins links k and k+1).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointParams {
    /// True where the joint takes a torque.
    pub actuated: Vec<bool>,
    /// Spring stiffness K_k (N m/rad).
    pub stiffness: Vec<f64>,
    /// Damping B_k (N m s/rad).
    pub damping: Vec<f64>,
}

/// Default whole-link tangential drag of a slender rod by resistive force
/// theory, c_par = 2 pi mu l / (ln(2 l / r) - 1/2) (MODEL.md section 2).
pub fn rft_c_par(mu: f64, l: f64, r: f64) -> f64 {
    2.0 * PI * mu * l / ((2.0 * l / r).ln() - 0.5)
}

fn each_positive(field: &str, v: &[f64]) -> Result<()> {
    for (i, x) in v.iter().enumerate() {
        require_positive(&format!("{field}[{i}]"), *x)?;
    }
    Ok(())
}

fn each_non_negative(field: &str, v: &[f64]) -> Result<()> {
    for (i, x) in v.iter().enumerate() {
        require_non_negative(&format!("{field}[{i}]"), *x)?;
    }
    Ok(())
}

fn list_or(
    field: &str,
    list: &Option<Vec<f64>>,
    n: usize,
    tail: f64,
    head: f64,
) -> Result<Vec<f64>> {
    match list {
        Some(v) if v.len() == n => Ok(v.clone()),
        Some(v) => Err(Error::config(
            field,
            format!("expected a list of n_links = {n} values, got {}", v.len()),
        )),
        None => {
            let mut v = vec![tail; n];
            v[n - 1] = head;
            Ok(v)
        }
    }
}

/// Largest number of links accepted (keeps dense solves reasonable).
pub const MAX_LINKS: usize = 256;

impl RobotConfig {
    /// Validates the config and applies the defaults of MODEL.md section 2.
    pub fn resolve(&self) -> Result<(LinkParams, JointParams)> {
        let b = &self.body;
        let n = b.n_links;
        if !(2..=MAX_LINKS).contains(&n) {
            return Err(Error::config(
                "body.n_links",
                format!("must be an integer in [2, {MAX_LINKS}], got {n}"),
            ));
        }
        // The per-link lists first: an empty `body.lengths` was reported as the
        // waveform's amplitude exceeding a zero body length (issue 24).
        for (field, list) in [
            ("body.lengths", &b.lengths),
            ("body.radii", &b.radii),
            ("body.masses", &b.masses),
        ] {
            list_or(field, list, n, 0.0, 0.0)?;
        }
        let mu = self.fluid.viscosity;
        let rho = self.fluid.density;
        require_positive("fluid.viscosity", mu)?;
        require_positive("fluid.density", rho)?;
        self.fluid.flow.validate("fluid.flow")?;
        crate::error::require_in_range("sim.dt", self.sim.dt, 1e-9, 1.0)?;
        if self.sim.dt.is_nan() || self.sim.dt <= 0.0 {
            return Err(Error::config("sim.dt", "must be > 0"));
        }
        self.waveform.validate("waveform")?;
        self.check_plausible()?;

        require_positive("body.length", b.length)?;
        require_positive("body.radius", b.radius)?;
        require_non_negative("body.mass", b.mass)?;
        let hl = b.head_length.unwrap_or(b.length);
        let hr = b.head_radius.unwrap_or(b.radius);
        let hm = b.head_mass.unwrap_or(b.mass);
        require_positive("body.head_length", hl)?;
        require_positive("body.head_radius", hr)?;
        require_non_negative("body.head_mass", hm)?;
        let length = list_or("body.lengths", &b.lengths, n, b.length, hl)?;
        let radius = list_or("body.radii", &b.radii, n, b.radius, hr)?;
        let mass = list_or("body.masses", &b.masses, n, b.mass, hm)?;
        each_positive("body.lengths", &length)?;
        each_positive("body.radii", &radius)?;
        each_non_negative("body.masses", &mass)?;

        let opt = |field: &str, p: &Option<PerItem>| -> Result<Option<Vec<f64>>> {
            p.as_ref().map(|p| p.expand(field, n)).transpose()
        };
        let inertia = match opt("body.inertia", &b.inertia)? {
            Some(v) => v,
            None => (0..n).map(|i| mass[i] * length[i].powi(2) / 12.0).collect(),
        };
        each_non_negative("body.inertia", &inertia)?;
        let c_par = match opt("body.c_par", &b.c_par)? {
            Some(v) => v,
            None => {
                let mut v = Vec::with_capacity(n);
                for i in 0..n {
                    if 2.0 * length[i] / radius[i] <= 1.0f64.exp().sqrt() * 1.0001 {
                        return Err(Error::config(
                            "body.c_par",
                            format!(
                                "link {i} is too stubby for the slender-rod default (needs l/r > 0.83, got {:.3}); give c_par explicitly",
                                length[i] / radius[i]
                            ),
                        ));
                    }
                    v.push(rft_c_par(mu, length[i], radius[i]));
                }
                v
            }
        };
        each_positive("body.c_par", &c_par)?;
        let c_perp = match opt("body.c_perp", &b.c_perp)? {
            Some(v) => v,
            None => c_par.iter().map(|c| 2.0 * c).collect(),
        };
        each_positive("body.c_perp", &c_perp)?;
        let c_rot = match opt("body.c_rot", &b.c_rot)? {
            Some(v) => v,
            None => (0..n)
                .map(|i| c_perp[i] * length[i].powi(2) / 12.0)
                .collect(),
        };
        each_non_negative("body.c_rot", &c_rot)?;
        let ca_par = opt("body.ca_par", &b.ca_par)?.unwrap_or_else(|| vec![0.0; n]);
        each_non_negative("body.ca_par", &ca_par)?;
        let ca_perp = match opt("body.ca_perp", &b.ca_perp)? {
            Some(v) => v,
            None => (0..n)
                .map(|i| rho * PI * radius[i].powi(2) * length[i])
                .collect(),
        };
        each_non_negative("body.ca_perp", &ca_perp)?;
        let ca_rot = match opt("body.ca_rot", &b.ca_rot)? {
            Some(v) => v,
            None => (0..n)
                .map(|i| ca_perp[i] * length[i].powi(2) / 12.0)
                .collect(),
        };
        each_non_negative("body.ca_rot", &ca_rot)?;

        let nj = n - 1;
        let j = &self.joints;
        let actuated = match &j.actuated {
            Some(v) if v.len() == nj => v.clone(),
            Some(v) => {
                return Err(Error::config(
                    "joints.actuated",
                    format!("expected n_links - 1 = {nj} booleans, got {}", v.len()),
                ));
            }
            None => vec![true; nj],
        };
        let stiffness = match &j.stiffness {
            Some(p) => p.expand("joints.stiffness", nj)?,
            None => vec![0.0; nj],
        };
        each_non_negative("joints.stiffness", &stiffness)?;
        let damping = match &j.damping {
            Some(p) => p.expand("joints.damping", nj)?,
            None => vec![0.0; nj],
        };
        each_non_negative("joints.damping", &damping)?;

        if self.model == Model::MediumRe {
            for i in 0..n {
                if mass[i] + ca_par[i].min(ca_perp[i]) <= 0.0 || inertia[i] + ca_rot[i] <= 0.0 {
                    return Err(Error::config(
                        format!("body.masses[{i}]"),
                        "the medium-Re model needs every link to have positive mass or added mass and inertia",
                    ));
                }
            }
        }

        Ok((
            LinkParams {
                length,
                radius,
                mass,
                inertia,
                c_par,
                c_perp,
                c_rot,
                ca_par,
                ca_perp,
                ca_rot,
            },
            JointParams {
                actuated,
                stiffness,
                damping,
            },
        ))
    }
}
