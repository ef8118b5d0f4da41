//! Time-varying elastance of the left ventricle, E(t) = delta ((E_max - E_min)
//! E_n(t_n) + E_min) [5.7], with t_n = (t mod t_c) / T_max, T_max = 0.2 + 0.15 t_c
//! and t_c = 60 / HR, and the normalized forms E_n of Stergiopulos [5.8], Atilio
//! [5.9], Sheffer [5.10] and the Mittag-Leffler form [5.11] (MODEL.md section 8).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, require_positive};
use crate::fractional::mittag_leffler;

/// Which normalized elastance E_n(t_n) drives the ventricle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ElastanceKind {
    /// Double-Hill form of Stergiopulos [5.8].
    #[default]
    Stergiopulos,
    /// Gamma-like form of Atilio [5.9].
    Atilio,
    /// Cubic of Sheffer [5.10], clamped at 0 once it turns negative.
    Sheffer,
    /// Mittag-Leffler form [5.11]; tabulated once per heart rate in a run.
    MittagLeffler,
}

impl ElastanceKind {
    /// All forms, in the thesis's order.
    pub const ALL: [ElastanceKind; 4] = [
        ElastanceKind::Stergiopulos,
        ElastanceKind::Atilio,
        ElastanceKind::Sheffer,
        ElastanceKind::MittagLeffler,
    ];

    /// Kebab-case name (as in configs and on the command line).
    pub fn name(self) -> &'static str {
        match self {
            ElastanceKind::Stergiopulos => "stergiopulos",
            ElastanceKind::Atilio => "atilio",
            ElastanceKind::Sheffer => "sheffer",
            ElastanceKind::MittagLeffler => "mittag-leffler",
        }
    }
}

/// Constants of Stergiopulos's form [5.8] (Table 5.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StergiopulosShape {
    /// Relative time of the descending limb A, > 0. Default 1.17.
    pub a: f64,
    /// Relative time of the ascending limb B, > 0. Default 0.7.
    pub b: f64,
    /// Amplitude C, > 0. Default 1.55.
    pub c: f64,
    /// Ascending slope alpha_E, > 0. Default 1.9.
    pub alpha: f64,
    /// Descending slope beta_E, > 0. Default 21.9.
    pub beta: f64,
}

impl Default for StergiopulosShape {
    fn default() -> Self {
        StergiopulosShape {
            a: 1.17,
            b: 0.7,
            c: 1.55,
            alpha: 1.9,
            beta: 21.9,
        }
    }
}

/// Constants A, B, C of a three-constant form (Atilio [5.9], Sheffer [5.10]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AbcShape {
    /// Constant A (> 0).
    pub a: f64,
    /// Constant B (> 0).
    pub b: f64,
    /// Constant C (> 0).
    pub c: f64,
}

/// Constants of the Mittag-Leffler form [5.11] (Table 5.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MittagLefflerShape {
    /// Scale A of the argument, > 0. Default 14.45.
    pub a: f64,
    /// Exponent B, > 0. Default 4.58.
    pub b: f64,
    /// Amplitude C, > 0. Default 1.11.
    pub c: f64,
    /// Order alpha_E of the Mittag-Leffler function, in (0, 1]. Default 0.24.
    pub alpha: f64,
}

impl Default for MittagLefflerShape {
    fn default() -> Self {
        MittagLefflerShape {
            a: 14.45,
            b: 4.58,
            c: 1.11,
            alpha: 0.24,
        }
    }
}

/// Shape constants of every normalized elastance (Table 5.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElastanceShapes {
    /// Stergiopulos [5.8]: A 1.17, B 0.7, C 1.55, alpha_E 1.9, beta_E 21.9.
    pub stergiopulos: StergiopulosShape,
    /// Atilio [5.9]: A 1.23, B 3.50, C 3.02.
    pub atilio: AbcShape,
    /// Sheffer [5.10]: A 1.84, B 2.68, C 0.15.
    pub sheffer: AbcShape,
    /// Mittag-Leffler [5.11]: A 14.45, B 4.58, C 1.11, alpha_E 0.24.
    pub mittag_leffler: MittagLefflerShape,
}

impl Default for ElastanceShapes {
    fn default() -> Self {
        ElastanceShapes {
            stergiopulos: StergiopulosShape::default(),
            atilio: AbcShape {
                a: 1.23,
                b: 3.50,
                c: 3.02,
            },
            sheffer: AbcShape {
                a: 1.84,
                b: 2.68,
                c: 0.15,
            },
            mittag_leffler: MittagLefflerShape::default(),
        }
    }
}

impl ElastanceShapes {
    /// Checks that every constant is finite and > 0; `prefix` starts the field path.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let s = &self.stergiopulos;
        for (k, v) in [
            ("stergiopulos.a", s.a),
            ("stergiopulos.b", s.b),
            ("stergiopulos.c", s.c),
            ("stergiopulos.alpha", s.alpha),
            ("stergiopulos.beta", s.beta),
            ("atilio.a", self.atilio.a),
            ("atilio.b", self.atilio.b),
            ("atilio.c", self.atilio.c),
            ("sheffer.a", self.sheffer.a),
            ("sheffer.b", self.sheffer.b),
            ("sheffer.c", self.sheffer.c),
            ("mittag_leffler.a", self.mittag_leffler.a),
            ("mittag_leffler.b", self.mittag_leffler.b),
            ("mittag_leffler.c", self.mittag_leffler.c),
        ] {
            require_positive(&format!("{prefix}.{k}"), v)?;
        }
        let al = self.mittag_leffler.alpha;
        if !(al.is_finite() && al > 0.0 && al <= 1.0) {
            return Err(Error::config(
                format!("{prefix}.mittag_leffler.alpha"),
                format!("must be a finite number in (0, 1], got {al}"),
            ));
        }
        Ok(())
    }

    /// The normalized elastance E_n(t_n) of form `kind` at `t_n >= 0`
    /// (dimensionless). The Mittag-Leffler form costs a Laplace-inversion
    /// evaluation (NaN if it fails); [`Elastance`] tabulates it.
    pub fn normalized(&self, kind: ElastanceKind, t_n: f64) -> f64 {
        match kind {
            ElastanceKind::Stergiopulos => {
                // [5.8]
                let s = &self.stergiopulos;
                let up = (t_n / s.b).powf(s.alpha);
                s.c * (up / (1.0 + up)) / (1.0 + (t_n / s.a).powf(s.beta))
            }
            ElastanceKind::Atilio => {
                // [5.9]
                let s = &self.atilio;
                if t_n <= 0.0 {
                    return 0.0;
                }
                s.c * t_n.powf(s.b - 1.0) * (-s.a * t_n.powf(s.b)).exp()
            }
            ElastanceKind::Sheffer => {
                // [5.10] with the square restored, clamped at 0
                let s = &self.sheffer;
                (t_n * (s.c + t_n * (s.b - s.a * t_n))).max(0.0)
            }
            ElastanceKind::MittagLeffler => {
                // [5.11]: C t_n^(B alpha) E_alpha(-t_n^(B / alpha) / A)
                let s = &self.mittag_leffler;
                if t_n <= 0.0 {
                    return 0.0;
                }
                let z = -t_n.powf(s.b / s.alpha) / s.a;
                s.c * t_n.powf(s.b * s.alpha) * mittag_leffler(s.alpha, 1.0, z)
            }
        }
    }
}

/// E(t) of one parameter set, optionally tabulated on a uniform grid of one beat.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Elastance {
    kind: ElastanceKind,
    shapes: ElastanceShapes,
    e_max: f64,
    e_min: f64,
    delta: f64,
    t_c: f64,
    t_max: f64,
    /// (grid step, E at k * step for k = 0..=n) when tabulated.
    table: Option<(f64, Vec<f64>)>,
}

impl Elastance {
    /// Elastance of form `kind` with E_max, E_min (mmHg/ml), delta in (0, 1] and heart rate `hr` (bpm).
    pub fn new(
        kind: ElastanceKind,
        shapes: ElastanceShapes,
        e_max: f64,
        e_min: f64,
        delta: f64,
        hr: f64,
    ) -> Result<Elastance> {
        require_positive("hr", hr)?;
        require_positive("e_min", e_min)?;
        require_positive("delta", delta)?;
        shapes.validate("shapes")?;
        let t_c = 60.0 / hr;
        Ok(Elastance {
            kind,
            shapes,
            e_max,
            e_min,
            delta,
            t_c,
            t_max: 0.2 + 0.15 * t_c,
            table: None,
        })
    }

    /// Tabulates E over one beat on the grid t = k `step`, k = 0..=ceil(t_c / step),
    /// and evaluates it afterwards by linear interpolation (exact on the grid).
    pub fn tabulate(mut self, step: f64) -> Result<Elastance> {
        require_positive("elastance table step", step)?;
        let n = (self.t_c / step).ceil() as usize;
        if n > 10_000_000 {
            return Err(Error::config(
                "elastance table step",
                format!("{step} s gives more than 1e7 nodes per beat"),
            ));
        }
        self.table = None;
        let values: Vec<f64> = (0..=n).map(|k| self.eval(k as f64 * step)).collect();
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "{} elastance is not finite at t = {} s",
                self.kind.name(),
                k as f64 * step
            )));
        }
        self.table = Some((step, values));
        Ok(self)
    }

    /// The form of E_n.
    pub fn kind(&self) -> ElastanceKind {
        self.kind
    }

    /// Heart period t_c (s).
    pub fn period(&self) -> f64 {
        self.t_c
    }

    /// Time of the normalized peak scale T_max = 0.2 + 0.15 t_c (s).
    pub fn t_max(&self) -> f64 {
        self.t_max
    }

    /// Normalized time t_n = (t mod t_c) / T_max.
    pub fn t_n(&self, t: f64) -> f64 {
        t.rem_euclid(self.t_c) / self.t_max
    }

    fn eval(&self, t: f64) -> f64 {
        let en = self.shapes.normalized(self.kind, self.t_n(t));
        self.delta * ((self.e_max - self.e_min) * en + self.e_min)
    }

    /// E(t) (mmHg/ml) at any time t (s).
    pub fn e(&self, t: f64) -> f64 {
        match &self.table {
            None => self.eval(t),
            Some((step, values)) => {
                let tau = t.rem_euclid(self.t_c) / step;
                let k = (tau.floor() as usize).min(values.len() - 2);
                let w = tau - k as f64;
                values[k] + w * (values[k + 1] - values[k])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Peak of E_n on a fine grid over [0, 2.5]: (t_n, value).
    fn peak(kind: ElastanceKind) -> (f64, f64) {
        let s = ElastanceShapes::default();
        (0..=25_000)
            .map(|k| {
                let t = k as f64 * 1e-4;
                (t, s.normalized(kind, t))
            })
            .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a })
    }

    #[test]
    fn each_normalized_elastance_peaks_near_one_at_tn_near_one() {
        for kind in ElastanceKind::ALL {
            let (t, v) = peak(kind);
            println!("{}: peak {v:.4} at t_n = {t:.4}", kind.name());
            assert!((v - 1.0).abs() < 0.05, "{kind:?} peak {v}");
            assert!((t - 1.0).abs() < 0.15, "{kind:?} peak time {t}");
        }
    }

    #[test]
    fn sheffer_is_the_cubic_clamped_at_zero() {
        let s = ElastanceShapes::default();
        // positive root of 1.84 t^2 - 2.68 t - 0.15
        let root = (2.68 + (2.68f64 * 2.68 + 4.0 * 1.84 * 0.15).sqrt()) / (2.0 * 1.84);
        let k = ElastanceKind::Sheffer;
        assert!(s.normalized(k, root - 1e-6) > 0.0);
        assert_eq!(s.normalized(k, root + 1e-6), 0.0);
        assert_eq!(s.normalized(k, 2.4), 0.0);
        let t: f64 = 0.5;
        assert!((s.normalized(k, t) - (-1.84 * t.powi(3) + 2.68 * t * t + 0.15 * t)).abs() < 1e-15);
    }

    #[test]
    fn elastance_spans_delta_emin_to_delta_emax_and_is_periodic() {
        let e = Elastance::new(
            ElastanceKind::Stergiopulos,
            ElastanceShapes::default(),
            2.0,
            0.06,
            0.7,
            75.0,
        )
        .unwrap();
        assert!((e.period() - 0.8).abs() < 1e-15);
        assert!((e.t_max() - 0.32).abs() < 1e-15);
        let (lo, hi) = (0..8000)
            .map(|k| e.e(k as f64 * 1e-4))
            .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
        assert!((hi - 0.7 * 2.0).abs() < 0.7 * 2.0 * 0.03, "max {hi}");
        assert!((lo - 0.7 * 0.06).abs() < 1e-3, "min {lo}");
        assert!((e.e(0.123) - e.e(0.123 + 3.0 * 0.8)).abs() < 1e-12);
    }

    /// Gamma(x) for x > 0 by the Lanczos approximation (g = 7, 9 terms), an
    /// evaluation independent of the Mittag-Leffler implementation.
    fn gamma(x: f64) -> f64 {
        const G: [f64; 9] = [
            0.999_999_999_999_809_9,
            676.520_368_121_885_1,
            -1_259.139_216_722_402_8,
            771.323_428_777_653_1,
            -176.615_029_162_140_6,
            12.507_343_278_686_905,
            -0.138_571_095_265_720_12,
            9.984_369_578_019_572e-6,
            1.505_632_735_149_311_6e-7,
        ];
        let x = x - 1.0;
        let t = x + 7.5;
        let a: f64 = G[0] + (1..9).map(|i| G[i] / (x + i as f64)).sum::<f64>();
        (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
    }

    #[test]
    fn mittag_leffler_elastance_matches_its_power_series() {
        let s = ElastanceShapes::default();
        let m = s.mittag_leffler;
        assert!(
            (gamma(5.0) - 24.0).abs() < 1e-12
                && (gamma(0.5) - std::f64::consts::PI.sqrt()).abs() < 1e-13
        );
        for k in 1..=40 {
            let t_n = k as f64 * 0.025; // |z| <= 1/A: the series converges fast, no cancellation
            let z = -t_n.powf(m.b / m.alpha) / m.a;
            let series: f64 = (0..60)
                .map(|j| z.powi(j) / gamma(m.alpha * j as f64 + 1.0))
                .sum();
            let expected = m.c * t_n.powf(m.b * m.alpha) * series;
            let got = s.normalized(ElastanceKind::MittagLeffler, t_n);
            assert!(
                (got - expected).abs() < 1e-11,
                "t_n {t_n}: {got} vs {expected}"
            );
        }
        // late in the beat the argument is large and negative: E_alpha(-x) ~ x^-1 / Gamma(1 - alpha)
        let t_n: f64 = 2.4;
        let x = t_n.powf(m.b / m.alpha) / m.a;
        let asym = m.c * t_n.powf(m.b * m.alpha) / (x * gamma(1.0 - m.alpha));
        let got = s.normalized(ElastanceKind::MittagLeffler, t_n);
        assert!((got - asym).abs() < 1e-3 * asym, "{got} vs {asym}");
    }

    #[test]
    fn tabulated_matches_analytic() {
        let e = Elastance::new(
            ElastanceKind::Atilio,
            ElastanceShapes::default(),
            2.0,
            0.06,
            1.0,
            72.0,
        )
        .unwrap();
        let tab = e.clone().tabulate(5e-5).unwrap();
        for k in 0..1000 {
            let t_node = k as f64 * 5e-5;
            assert!((tab.e(t_node) - e.e(t_node)).abs() < 1e-12);
            let t = 0.000_731 * k as f64;
            assert!((tab.e(t) - e.e(t)).abs() < 1e-5, "t {t}");
        }
    }
}
