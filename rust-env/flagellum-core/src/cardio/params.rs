//! Parameters of the electrical cardiovascular model (MODEL.md section 8,
//! thesis Table 5.5) and of its numerics, with validation.
//!
//! Units are the clinical ones of the thesis: pressure mmHg, volume ml, time s,
//! resistance mmHg s/ml, compliance ml/mmHg, inertance mmHg s^2/ml, elastance
//! mmHg/ml. Every field has a default (Table 5.5) and can be set from JSON/TOML;
//! unknown fields are rejected. The thesis's symbols (`R_S`, `C_R`, `E_max`, ...)
//! are accepted as aliases of the snake-case names.

use serde::{Deserialize, Serialize};

use super::elastance::{ElastanceKind, ElastanceShapes};
use crate::error::{Error, Result, require_in_range, require_positive};

/// Initial state of a run (MODEL.md section 8, "Default initial state"). It
/// fixes the total stressed volume, which the equations conserve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialState {
    /// Left-ventricular volume LVV (ml), in (V_0, 1000]. Default 140.
    pub lvv: f64,
    /// Left atrial pressure LAP, x2 (mmHg), in [0, 1000] like every initial pressure. Default 5.
    pub lap: f64,
    /// Descending-aorta pressure AP, x3 (mmHg). Default 90.
    pub ap: f64,
    /// Ascending-aorta pressure AoP, x4 (mmHg). Default 90.
    pub aop: f64,
    /// Carotid pressure LCP, x6 (mmHg). Default 90.
    pub lcp: f64,
    /// Aortic flow F, x5 (ml/s). Default 0.
    pub f: f64,
    /// Carotid flow LCF, x7 (ml/s). Default 0.
    pub lcf: f64,
}

impl Default for InitialState {
    fn default() -> Self {
        InitialState {
            lvv: 140.0,
            lap: 5.0,
            ap: 90.0,
            aop: 90.0,
            lcp: 90.0,
            f: 0.0,
            lcf: 0.0,
        }
    }
}

/// The circuit, the ventricle and the elastance (Table 5.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CvsParams {
    /// Total peripheral resistance R_S (mmHg s/ml), > 0. Default 1.
    #[serde(alias = "R_S")]
    pub r_s: f64,
    /// Carotid peripheral resistance R_SLC (mmHg s/ml), > 0. Default 10.
    #[serde(alias = "R_SLC")]
    pub r_slc: f64,
    /// Mitral valve resistance R_M (mmHg s/ml), > 0. Default 0.005.
    #[serde(alias = "R_M")]
    pub r_m: f64,
    /// Aortic valve resistance R_A (mmHg s/ml), > 0. Default 0.001.
    #[serde(alias = "R_A")]
    pub r_a: f64,
    /// Characteristic (aortic) resistance R_C (mmHg s/ml), > 0. Default 0.0398.
    #[serde(alias = "R_C")]
    pub r_c: f64,
    /// Carotid resistance R_LC (mmHg s/ml), > 0. Default 0.2.
    #[serde(alias = "R_LC")]
    pub r_lc: f64,
    /// Left atrial compliance C_R (ml/mmHg), > 0. Default 8.8.
    #[serde(alias = "C_R")]
    pub c_r: f64,
    /// Systemic compliance C_S (ml/mmHg), > 0. Default 1.33.
    #[serde(alias = "C_S")]
    pub c_s: f64,
    /// Aortic compliance C_A (ml/mmHg), > 0. Default 0.08.
    #[serde(alias = "C_A")]
    pub c_a: f64,
    /// Carotid compliance C_LC (ml/mmHg), > 0. Default 0.09.
    #[serde(alias = "C_LC")]
    pub c_lc: f64,
    /// Aortic blood inertance L (mmHg s^2/ml), > 0. Default 0.0005.
    #[serde(alias = "L")]
    pub l: f64,
    /// Carotid blood inertance L_LC (mmHg s^2/ml), > 0. Default 0.03.
    #[serde(alias = "L_LC")]
    pub l_lc: f64,
    /// Maximum (end-systolic) elastance E_max (mmHg/ml), > E_min. Default 2.
    #[serde(alias = "E_max")]
    pub e_max: f64,
    /// Minimum (diastolic) elastance E_min (mmHg/ml), > 0. Default 0.06.
    #[serde(alias = "E_min")]
    pub e_min: f64,
    /// Unstressed LV volume V_0 (ml), in [0, 500] and below `initial.lvv`. Default 10.
    #[serde(alias = "V_0", alias = "V0")]
    pub v0: f64,
    /// Heart rate HR (beats per minute), in [20, 250]. Default 75.
    #[serde(alias = "HR")]
    pub hr: f64,
    /// Disease factor delta of E(t) = delta E_H(t) [5.7], in (0, 1]; 1 is healthy. Default 1.
    pub delta: f64,
    /// Whether the left common carotid branch (x6, x7) is present. `false`
    /// leaves the classical Windkessel model it extends. Default true.
    pub carotid: bool,
    /// Normalized elastance form [5.8]-[5.11]. Default Stergiopulos.
    pub elastance: ElastanceKind,
    /// Shape constants of the four normalized elastances (Table 5.5).
    pub shapes: ElastanceShapes,
    /// Initial state of the run.
    pub initial: InitialState,
}

impl Default for CvsParams {
    fn default() -> Self {
        CvsParams {
            r_s: 1.0,
            r_slc: 10.0,
            r_m: 0.005,
            r_a: 0.001,
            r_c: 0.0398,
            r_lc: 0.2,
            c_r: 8.8,
            c_s: 1.33,
            c_a: 0.08,
            c_lc: 0.09,
            l: 0.0005,
            l_lc: 0.03,
            e_max: 2.0,
            e_min: 0.06,
            v0: 10.0,
            hr: 75.0,
            delta: 1.0,
            carotid: true,
            elastance: ElastanceKind::Stergiopulos,
            shapes: ElastanceShapes::default(),
            initial: InitialState::default(),
        }
    }
}

impl CvsParams {
    /// Parses parameters from JSON (missing fields take their defaults) and validates them.
    pub fn from_json(text: &str) -> Result<CvsParams> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let p: CvsParams = serde_path_to_error::deserialize(de).map_err(|e| path_error(e, ""))?;
        p.validate()?;
        Ok(p)
    }

    /// Checks every value, naming the offending field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("r_s", self.r_s),
            ("r_slc", self.r_slc),
            ("r_m", self.r_m),
            ("r_a", self.r_a),
            ("r_c", self.r_c),
            ("r_lc", self.r_lc),
            ("c_r", self.c_r),
            ("c_s", self.c_s),
            ("c_a", self.c_a),
            ("c_lc", self.c_lc),
            ("l", self.l),
            ("l_lc", self.l_lc),
            ("e_min", self.e_min),
        ] {
            require_positive(name, v)?;
            // Plausibility: Table 5.5's values are 1e-3..10; 1e3 leaves room for sweeps.
            require_in_range(name, v, 0.0, PARAM_MAX)?;
        }
        if !(self.e_max.is_finite() && self.e_max > self.e_min) {
            return Err(Error::config(
                "e_max",
                format!(
                    "must be a finite number > e_min = {}, got {}",
                    self.e_min, self.e_max
                ),
            ));
        }
        require_in_range("v0", self.v0, 0.0, V0_MAX)?;
        require_in_range("hr", self.hr, 20.0, 250.0)?;
        if !(self.delta.is_finite() && self.delta > 0.0 && self.delta <= 1.0) {
            return Err(Error::config(
                "delta",
                format!("must be a finite number in (0, 1], got {}", self.delta),
            ));
        }
        self.shapes.validate("shapes")?;
        let s = &self.initial;
        for (name, v) in [("initial.f", s.f), ("initial.lcf", s.lcf)] {
            require_in_range(name, v, -1e4, 1e4)?;
        }
        // Volumes and pressures of a physical state are not negative.
        for (name, v) in [
            ("initial.lap", s.lap),
            ("initial.ap", s.ap),
            ("initial.aop", s.aop),
            ("initial.lcp", s.lcp),
        ] {
            require_in_range(name, v, 0.0, 1e3)?;
        }
        if !(s.lvv.is_finite() && s.lvv > self.v0 && s.lvv <= 1e3) {
            return Err(Error::config(
                "initial.lvv",
                format!(
                    "must be a finite volume in (v0 = {}, 1000] ml (a negative LV pressure otherwise), got {}",
                    crate::error::fmt_num(self.v0),
                    crate::error::fmt_num(s.lvv)
                ),
            ));
        }
        Ok(())
    }

    /// Heart period t_c = 60 / HR (s).
    pub fn period(&self) -> f64 {
        60.0 / self.hr
    }
}

/// A deserialization error as [`Error::InvalidConfig`] naming the field path.
fn path_error(e: serde_path_to_error::Error<serde_json::Error>, prefix: &str) -> Error {
    let path = e.path().to_string();
    let field = if path != "." {
        format!("{prefix}{path}")
    } else if prefix.is_empty() {
        "cvs".to_string()
    } else {
        prefix.trim_end_matches('.').to_string()
    };
    Error::config(field, e.inner().to_string())
}

/// Time integration scheme of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Classical fixed-step RK4 with `dt = t_c / ceil(t_c / dt_max)` (the beat is
    /// a whole number of steps). Stable for the stiff ejection phase when
    /// `dt_max <= 1e-4` s (eigenvalue about -1.4e4 1/s; RK4 needs |lambda h| < 2.78).
    #[default]
    Rk4,
    /// The engine's adaptive Dormand-Prince 5(4) with tolerances `rtol`, `atol`
    /// and step cap `dt_max`, sampled on the same grid.
    DormandPrince,
}

/// Largest resistance, compliance, inertance or E_min accepted (plausibility:
/// Table 5.5's values lie in 1e-3..10 in the thesis's mmHg/ml/s units).
pub const PARAM_MAX: f64 = 1e3;

/// Largest unstressed LV volume V_0 (ml) accepted (an adult LV holds about 150 ml).
pub const V0_MAX: f64 = 500.0;

/// Smallest `dt_max` (s): a beat of at most 3 s (HR >= 20) is then at most 3e6
/// steps and samples (the step size floor relative to the period).
pub const DT_MAX_FLOOR: f64 = 1e-6;

/// Numerics of a run: integrator, step, number of beats.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CvsNumerics {
    /// Integrator. Default RK4.
    pub method: Method,
    /// Largest step (s), in [1e-6, 1.5e-4] for RK4 (stability of the ejection
    /// phase), in [1e-6, 0.01] for Dormand-Prince (step cap and sampling interval). Default 1e-4.
    pub dt_max: f64,
    /// Relative tolerance of Dormand-Prince, in (0, 1e-2]. Default 1e-9.
    pub rtol: f64,
    /// Absolute tolerance of Dormand-Prince, in (0, 1]. Default 1e-9.
    pub atol: f64,
    /// Beats simulated; the last one is the settled beat. In [2, 1000]. Default 20.
    pub beats: usize,
}

impl Default for CvsNumerics {
    fn default() -> Self {
        CvsNumerics {
            method: Method::Rk4,
            dt_max: 1e-4,
            rtol: 1e-9,
            atol: 1e-9,
            beats: 20,
        }
    }
}

impl CvsNumerics {
    /// Parses numerics from JSON (missing fields take their defaults) and validates them.
    pub fn from_json(text: &str) -> Result<CvsNumerics> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let n: CvsNumerics =
            serde_path_to_error::deserialize(de).map_err(|e| path_error(e, "numerics."))?;
        n.validate()?;
        Ok(n)
    }

    /// Checks every value, naming the offending field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        let cap = match self.method {
            Method::Rk4 => 1.5e-4,
            Method::DormandPrince => 0.01,
        };
        if !(self.dt_max.is_finite() && self.dt_max >= DT_MAX_FLOOR && self.dt_max <= cap) {
            return Err(Error::config(
                "numerics.dt_max",
                format!(
                    "must be a finite number in [{DT_MAX_FLOOR:e}, {cap}] for {:?}, got {}",
                    self.method,
                    crate::error::fmt_num(self.dt_max)
                ),
            ));
        }
        require_in_range("numerics.rtol", self.rtol, 1e-14, 1e-2)?;
        require_in_range("numerics.atol", self.atol, 1e-14, 1.0)?;
        if !(2..=1000).contains(&self.beats) {
            return Err(Error::config(
                "numerics.beats",
                format!("must be an integer in [2, 1000], got {}", self.beats),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_5_5_and_valid() {
        let p = CvsParams::default();
        p.validate().unwrap();
        assert_eq!(
            (p.r_s, p.r_m, p.c_s, p.e_max, p.hr),
            (1.0, 0.005, 1.33, 2.0, 75.0)
        );
        CvsNumerics::default().validate().unwrap();
    }

    #[test]
    fn aliases_and_errors_name_the_field() {
        let p = CvsParams::from_json(r#"{"R_S": 1.5, "carotid": false}"#).unwrap();
        assert_eq!(p.r_s, 1.5);
        assert!(!p.carotid);
        for (json, field) in [
            (r#"{"r_s": 0}"#, "r_s"),
            (r#"{"C_A": -1}"#, "c_a"),
            (r#"{"hr": 0}"#, "hr"),
            (r#"{"delta": 1.2}"#, "delta"),
            (r#"{"delta": 0}"#, "delta"),
            (r#"{"e_max": 0.01}"#, "e_max"),
            (r#"{"elastance": "nope"}"#, "elastance"),
            (r#"{"bogus": 1}"#, "bogus"),
        ] {
            match CvsParams::from_json(json) {
                Err(Error::InvalidConfig { field: f, .. }) => assert_eq!(f, field, "{json}"),
                other => panic!("{json}: expected an error naming {field}, got {other:?}"),
            }
        }
        let n = CvsNumerics {
            dt_max: 1e-3,
            ..Default::default()
        };
        assert!(
            matches!(n.validate(), Err(Error::InvalidConfig { field, .. }) if field == "numerics.dt_max")
        );
    }
}
