//! The seven-state electrical model of the left heart, aorta and left common
//! carotid (MODEL.md section 8, thesis [5.5] and Appendix B), integrated with
//! the left-ventricular volume as the first state.
//!
//! Integrated state `y = [LVV, x2, x3, x4, x5, x6, x7]`: LVV (ml), LAP x2, AP x3
//! (descending aorta), AoP x4 (ascending aorta), LCP x6 (mmHg), aortic flow x5
//! and carotid flow x7 (ml/s). The ventricular pressure is x1 = E(t) (LVV - V_0)
//! (Frank-Starling [5.6]); the ventricle obeys dLVV/dt = Q_M - Q_A, so the total
//! stressed volume V_tot = (LVV - V_0) + C_R x2 + C_S x3 + C_A x4 + C_LC x6 is an
//! exact linear invariant of the right-hand side, which every Runge-Kutta method
//! preserves to round-off. This replaces the thesis's dx1 = (-Cdot x1 + ...) / C.

use super::elastance::Elastance;
use super::params::CvsParams;
use crate::error::Result;
use crate::integrate::OdeSystem;

/// Ideal diode d(x) = max(x, 0) (a valve).
#[inline]
pub fn diode(x: f64) -> f64 {
    x.max(0.0)
}

/// The flows of the circuit at one instant (ml/s).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Flows {
    /// Mitral-valve flow Q_M = d(x2 - x1) / R_M.
    pub mitral: f64,
    /// Aortic-valve flow Q_A = d(x1 - x4) / R_A.
    pub aortic_valve: f64,
    /// Systemic return (x3 - x2) / R_S.
    pub systemic_return: f64,
    /// Carotid return (x6 - x2) / R_SLC (0 without the carotid branch).
    pub carotid_return: f64,
}

/// The model as an ODE system for the engine's integrators.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CvsModel {
    p: CvsParams,
    elastance: Elastance,
}

impl CvsModel {
    /// Model of validated parameters `p` driven by `elastance`.
    pub fn new(p: &CvsParams, elastance: Elastance) -> Result<CvsModel> {
        p.validate()?;
        Ok(CvsModel {
            p: p.clone(),
            elastance,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &CvsParams {
        &self.p
    }

    /// The elastance E(t).
    pub fn elastance(&self) -> &Elastance {
        &self.elastance
    }

    /// Initial integrated state from `p.initial` (carotid states zeroed without the branch).
    pub fn initial_state(&self) -> [f64; 7] {
        let s = &self.p.initial;
        let (lcp, lcf) = if self.p.carotid {
            (s.lcp, s.lcf)
        } else {
            (0.0, 0.0)
        };
        [s.lvv, s.lap, s.ap, s.aop, s.f, lcp, lcf]
    }

    /// Left-ventricular pressure x1 = E(t) (LVV - V_0) (mmHg).
    pub fn lvp(&self, t: f64, y: &[f64]) -> f64 {
        self.elastance.e(t) * (y[0] - self.p.v0)
    }

    /// Total stressed blood volume (ml) of an integrated state.
    pub fn stressed_volume(&self, y: &[f64]) -> f64 {
        let p = &self.p;
        let carotid = if p.carotid { p.c_lc * y[5] } else { 0.0 };
        (y[0] - p.v0) + p.c_r * y[1] + p.c_s * y[2] + p.c_a * y[3] + carotid
    }

    /// Valve and return flows at time t for integrated state y.
    pub fn flows(&self, t: f64, y: &[f64]) -> Flows {
        let p = &self.p;
        let x1 = self.lvp(t, y);
        Flows {
            mitral: diode(y[1] - x1) / p.r_m,
            aortic_valve: diode(x1 - y[3]) / p.r_a,
            systemic_return: (y[2] - y[1]) / p.r_s,
            carotid_return: if p.carotid {
                (y[5] - y[1]) / p.r_slc
            } else {
                0.0
            },
        }
    }
}

impl OdeSystem for CvsModel {
    fn dim(&self) -> usize {
        7
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        let p = &self.p;
        let q = self.flows(t, y);
        let (x3, x4, x5, x6, x7) = (y[2], y[3], y[4], y[5], y[6]);
        let x7 = if p.carotid { x7 } else { 0.0 };
        // ventricle: dLVV = Q_M - Q_A (equivalent to the dx1 line of [5.5])
        dydt[0] = q.mitral - q.aortic_valve;
        // atrium (C_R): systemic and carotid returns in, mitral flow out
        dydt[1] = (q.systemic_return + q.carotid_return - q.mitral) / p.c_r;
        // descending aorta (C_S): aortic flow in, carotid and systemic flows out
        dydt[2] = (x5 - x7 - q.systemic_return) / p.c_s;
        // ascending aorta (C_A): aortic-valve flow in, aortic flow out
        dydt[3] = (q.aortic_valve - x5) / p.c_a;
        // aortic inertance L and characteristic resistance R_C
        dydt[4] = (x4 - x3 - p.r_c * x5) / p.l;
        if p.carotid {
            // carotid compliance C_LC and the carotid line L_LC, R_LC
            dydt[5] = (x7 - q.carotid_return) / p.c_lc;
            dydt[6] = (x3 - x6 - p.r_lc * x7) / p.l_lc;
        } else {
            dydt[5] = 0.0;
            dydt[6] = 0.0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cardio::elastance::ElastanceKind;

    fn model(carotid: bool) -> CvsModel {
        let p = CvsParams {
            carotid,
            ..Default::default()
        };
        let e = Elastance::new(
            ElastanceKind::Stergiopulos,
            p.shapes,
            p.e_max,
            p.e_min,
            p.delta,
            p.hr,
        )
        .unwrap();
        CvsModel::new(&p, e).unwrap()
    }

    /// d V_tot / dt = dLVV + C_R dx2 + C_S dx3 + C_A dx4 + C_LC dx6 vanishes for any state.
    #[test]
    fn stressed_volume_rate_vanishes_for_arbitrary_states() {
        for carotid in [true, false] {
            let mut m = model(carotid);
            let p = m.params().clone();
            let mut d = [0.0; 7];
            for k in 0..50 {
                let s = k as f64;
                let y = [
                    60.0 + 3.0 * s,
                    4.0 + 0.3 * s,
                    80.0 + (s * 0.7).sin() * 30.0,
                    70.0 + s,
                    100.0 - 9.0 * s,
                    85.0 - s,
                    5.0 - s,
                ];
                m.rhs(0.017 * s, &y, &mut d).unwrap();
                let c6 = if carotid { p.c_lc } else { 0.0 };
                let rate = d[0] + p.c_r * d[1] + p.c_s * d[2] + p.c_a * d[3] + c6 * d[5];
                let scale =
                    d[0].abs() + p.c_r * d[1].abs() + p.c_s * d[2].abs() + p.c_a * d[3].abs();
                assert!(
                    rate.abs() <= 1e-13 * scale.max(1.0),
                    "rate {rate}, scale {scale}"
                );
            }
        }
    }

    /// The thesis's pressure form: dx1/dt = E (dLVV) + Edot (LVV - V_0), i.e.
    /// dx1 = (-Cdot x1 + Q_M - Q_A) / C with C = 1/E, checked with a central difference of E.
    #[test]
    fn volume_state_matches_the_pressure_equation() {
        let mut m = model(true);
        let y = [120.0, 8.0, 95.0, 96.0, 30.0, 94.0, 2.0];
        let mut d = [0.0; 7];
        for &t in &[0.05, 0.2, 0.3, 0.35] {
            m.rhs(t, &y, &mut d).unwrap();
            let e = m.elastance().e(t);
            let h = 1e-6;
            let edot = (m.elastance().e(t + h) - m.elastance().e(t - h)) / (2.0 * h);
            let x1 = m.lvp(t, &y);
            let c = 1.0 / e;
            let cdot = -edot / (e * e);
            let q = m.flows(t, &y);
            let dx1_thesis = (-cdot * x1 + q.mitral - q.aortic_valve) / c;
            let dx1_ours = e * d[0] + edot * (y[0] - 10.0);
            assert!((dx1_thesis - dx1_ours).abs() < 1e-6 * dx1_thesis.abs().max(1.0));
        }
    }
}
