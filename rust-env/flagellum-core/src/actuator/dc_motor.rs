//! Geared DC motor (Table 5.2) driving one joint.
//!
//! Motor side, with the motor speed omega_m = n_g alphadot:
//!
//! ```text
//! L_m dI/dt = V - R_m I - K_em omega_m                         (armature)
//! J domega_m/dt = K_em I - B_m omega_m - tau_load / (eta_g n_g) (rotor, J = J_m + J_g)
//! ```
//!
//! and the joint receives u = eta_g n_g (K_em I - J domega_m/dt - B_m omega_m):
//! a torque source eta_g n_g K_em I with the reflected inertia eta_g n_g^2 J and
//! damping eta_g n_g^2 B_m added to the joint. The gear efficiency is a constant
//! torque factor (it also scales back-driven torque). K_em is both the torque
//! constant (N m/A) and the back-emf constant (V s/rad), as in SI they coincide.
//!
//! The electrical time constant L_m / R_m = 3.3 us is three orders of magnitude
//! below the mechanical ones, so inside the swimmer the current is taken at its
//! quasi-steady value I = (V - K_em omega_m) / R_m; [`DcMotor::rhs`] keeps the
//! full (I, omega_m) dynamics for stand-alone use and to check that reduction.

use serde::{Deserialize, Serialize};

use crate::error::{Result, require_in_range, require_non_negative, require_positive};

/// Geared DC motor parameters; the default is Table 5.2 with a 5 V supply.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DcMotor {
    /// Armature resistance R_m (ohm).
    pub resistance: f64,
    /// Armature inductance L_m (H).
    pub inductance: f64,
    /// Back-emf / torque constant K_em (V s/rad = N m/A).
    pub k_em: f64,
    /// Rotor inertia J_m (kg m^2).
    pub rotor_inertia: f64,
    /// Gear-head inertia J_g on the motor side (kg m^2).
    pub gear_inertia: f64,
    /// Rotor viscous damping B_m (N m s/rad).
    pub damping: f64,
    /// Gear ratio n_g (motor turns per joint turn).
    pub gear_ratio: f64,
    /// Gear efficiency eta_g in (0, 1].
    pub gear_efficiency: f64,
    /// Supply voltage bound: |V| <= v_max (V).
    pub v_max: f64,
}

impl Default for DcMotor {
    fn default() -> Self {
        DcMotor {
            resistance: 12.3,
            inductance: 41.1e-6,
            k_em: 0.0034,
            rotor_inertia: 3.79e-9,
            gear_inertia: 4e-10,
            damping: 9.09e-7,
            gear_ratio: 64.0,
            gear_efficiency: 0.73,
            v_max: 5.0,
        }
    }
}

/// Electrical and mechanical quantities of one motor at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct MotorState {
    /// Applied (saturated) voltage V.
    pub voltage: f64,
    /// Armature current I (A).
    pub current: f64,
    /// Electrical power V I (W).
    pub electrical_power: f64,
    /// Copper loss R I^2 (W).
    pub copper_loss: f64,
    /// Rotor damping loss B_m omega_m^2 (W).
    pub damping_loss: f64,
    /// Torque delivered to the joint (N m).
    pub joint_torque: f64,
}

impl DcMotor {
    /// Checks every parameter (names the field on failure).
    pub fn validate(&self) -> Result<()> {
        require_positive("dc_motor.resistance", self.resistance)?;
        require_non_negative("dc_motor.inductance", self.inductance)?;
        require_positive("dc_motor.k_em", self.k_em)?;
        require_non_negative("dc_motor.rotor_inertia", self.rotor_inertia)?;
        require_non_negative("dc_motor.gear_inertia", self.gear_inertia)?;
        require_non_negative("dc_motor.damping", self.damping)?;
        require_positive("dc_motor.gear_ratio", self.gear_ratio)?;
        require_in_range("dc_motor.gear_efficiency", self.gear_efficiency, 1e-6, 1.0)?;
        require_positive("dc_motor.v_max", self.v_max)
    }

    /// Motor-side inertia J_m + J_g (kg m^2).
    pub fn motor_inertia(&self) -> f64 {
        self.rotor_inertia + self.gear_inertia
    }

    /// Joint torque per volt at zero speed, eta_g n_g K_em / R_m (N m/V).
    pub fn torque_per_volt(&self) -> f64 {
        self.gear_efficiency * self.gear_ratio * self.k_em / self.resistance
    }

    /// Reflected joint damping with quasi-steady current,
    /// eta_g n_g^2 (K_em^2 / R_m + B_m) (N m s/rad): back-emf plus rotor friction.
    pub fn joint_damping(&self) -> f64 {
        let n = self.gear_ratio;
        self.gear_efficiency * n * n * (self.k_em * self.k_em / self.resistance + self.damping)
    }

    /// Reflected joint inertia eta_g n_g^2 (J_m + J_g) (kg m^2).
    pub fn joint_inertia(&self) -> f64 {
        self.gear_efficiency * self.gear_ratio * self.gear_ratio * self.motor_inertia()
    }

    /// Clamps a voltage to the supply, [-v_max, v_max].
    #[inline]
    pub fn saturate(&self, v: f64) -> f64 {
        v.clamp(-self.v_max, self.v_max)
    }

    /// Stall torque at the joint for voltage `v` (N m).
    pub fn stall_torque(&self, v: f64) -> f64 {
        self.torque_per_volt() * v
    }

    /// No-load joint speed for voltage `v` (rad/s): K_em V / (n_g (K_em^2 + R_m B_m)).
    pub fn no_load_speed(&self, v: f64) -> f64 {
        self.k_em * v / (self.gear_ratio * (self.k_em * self.k_em + self.resistance * self.damping))
    }

    /// Quasi-steady armature current at voltage `v` and joint rate `alphadot` (A).
    #[inline]
    pub fn current(&self, v: f64, alphadot: f64) -> f64 {
        (v - self.k_em * self.gear_ratio * alphadot) / self.resistance
    }

    /// Joint torque with quasi-steady current, at joint rate `alphadot` and
    /// acceleration `alphaddot` (N m).
    #[inline]
    pub fn joint_torque(&self, v: f64, alphadot: f64, alphaddot: f64) -> f64 {
        self.torque_per_volt() * v
            - self.joint_damping() * alphadot
            - self.joint_inertia() * alphaddot
    }

    /// Electrical quantities with quasi-steady current.
    pub fn state(&self, v: f64, alphadot: f64, alphaddot: f64) -> MotorState {
        let i = self.current(v, alphadot);
        let wm = self.gear_ratio * alphadot;
        MotorState {
            voltage: v,
            current: i,
            electrical_power: v * i,
            copper_loss: self.resistance * i * i,
            damping_loss: self.damping * wm * wm,
            joint_torque: self.joint_torque(v, alphadot, alphaddot),
        }
    }

    /// Full motor dynamics (I, omega_m) under voltage `v` and a load torque at
    /// the joint `tau_load` (N m): returns (dI/dt, domega_m/dt). Needs
    /// inductance and inertia > 0.
    pub fn rhs(&self, current: f64, omega_m: f64, v: f64, tau_load: f64) -> (f64, f64) {
        let di = (v - self.resistance * current - self.k_em * omega_m) / self.inductance;
        let dw = (self.k_em * current
            - self.damping * omega_m
            - tau_load / (self.gear_efficiency * self.gear_ratio))
            / self.motor_inertia();
        (di, dw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates the full (I, omega_m) model with RK4 at 0.2 us for `t_end`
    /// under a joint load torque `load(joint_rate)`.
    fn simulate(m: &DcMotor, v: f64, t_end: f64, load: impl Fn(f64) -> f64) -> (f64, f64) {
        let h = 2e-7;
        let (mut i, mut w) = (0.0, 0.0);
        let f = |i: f64, w: f64| m.rhs(i, w, v, load(w / m.gear_ratio));
        for _ in 0..(t_end / h) as usize {
            let k1 = f(i, w);
            let k2 = f(i + 0.5 * h * k1.0, w + 0.5 * h * k1.1);
            let k3 = f(i + 0.5 * h * k2.0, w + 0.5 * h * k2.1);
            let k4 = f(i + h * k3.0, w + h * k3.1);
            i += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            w += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        (i, w)
    }

    #[test]
    fn table_5_2_defaults() {
        let m = DcMotor::default();
        assert!(m.validate().is_ok());
        // L/R = 3.34 us: the quasi-steady current is justified for ms dynamics.
        assert!((m.inductance / m.resistance - 3.34e-6).abs() < 1e-8);
        // Stall torque at 5 V: eta n K V / R = 64.6 mN m (the thesis quotes 41 mN m output).
        assert!((m.stall_torque(5.0) - 0.73 * 64.0 * 0.0034 * 5.0 / 12.3).abs() < 1e-15);
    }

    #[test]
    fn no_load_speed_matches_full_model() {
        let m = DcMotor::default();
        // Mechanical time constant J R / K^2 ~ 4.5 ms: 40 ms reaches steady state.
        let (i, w) = simulate(&m, 5.0, 0.04, |_| 0.0);
        let joint = w / m.gear_ratio;
        assert!(
            (joint / m.no_load_speed(5.0) - 1.0).abs() < 1e-6,
            "{joint} vs {}",
            m.no_load_speed(5.0)
        );
        // No-load current only overcomes the rotor damping: K I = B omega.
        assert!((m.k_em * i - m.damping * w).abs() < 1e-9);
        // A frictionless motor runs at V / K_em.
        let ideal = DcMotor { damping: 0.0, ..m };
        assert!((ideal.no_load_speed(5.0) * ideal.gear_ratio - 5.0 / ideal.k_em).abs() < 1e-9);
    }

    #[test]
    fn stall_and_viscous_load_match_quasi_steady_torque() {
        let m = DcMotor::default();
        // A joint load tau = c alphadot: the full model's steady speed is the
        // quasi-steady torque balance a V - b alphadot = c alphadot; for a
        // very stiff load the torque tends to the stall torque.
        for &c in &[0.002, 0.05, 5.0] {
            let (_, w) = simulate(&m, 4.0, 0.06, |ad| c * ad);
            let joint = w / m.gear_ratio;
            let predicted = m.torque_per_volt() * 4.0 / (m.joint_damping() + c);
            assert!(
                (joint / predicted - 1.0).abs() < 1e-5,
                "c {c}: {joint} vs {predicted}"
            );
            let torque = c * joint;
            assert!((m.joint_torque(4.0, joint, 0.0) - torque).abs() < 1e-6 * m.stall_torque(4.0));
        }
        let (_, w) = simulate(&m, 4.0, 0.01, |ad| 1.0 * ad);
        let torque = 1.0 * w / m.gear_ratio;
        assert!(
            (torque / m.stall_torque(4.0) - 1.0).abs() < 0.01,
            "{torque}"
        );
    }

    #[test]
    fn quasi_steady_power_balance() {
        // V I = R I^2 + B_m omega_m^2 + u alphadot / eta_g (no inertia term at constant speed).
        let m = DcMotor::default();
        for &(v, ad) in &[(5.0, 3.0), (-2.0, 1.0), (1.0, -4.0)] {
            let s = m.state(v, ad, 0.0);
            let mech = s.joint_torque * ad / m.gear_efficiency;
            assert!((s.electrical_power - s.copper_loss - s.damping_loss - mech).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let m = DcMotor {
            gear_efficiency: 1.5,
            ..DcMotor::default()
        };
        assert!(
            matches!(m.validate(), Err(crate::Error::InvalidConfig { field, .. }) if field == "dc_motor.gear_efficiency")
        );
        let m = DcMotor {
            resistance: 0.0,
            ..DcMotor::default()
        };
        assert!(m.validate().is_err());
    }
}
