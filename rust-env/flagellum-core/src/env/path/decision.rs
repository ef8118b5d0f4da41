//! One decision of a path task: the drive each action mode builds, how an
//! action becomes the drive's command, and the decision's sub-steps (where
//! the waypoints, the wall and the heading loop are sampled).

use super::*;
use crate::drive::ActionScale;

/// The heading loop's config in the heading mode.
pub(super) fn heading_controller(cfg: &PathFollowingConfig) -> ControllerConfig {
    ControllerConfig {
        control_dt: cfg.sub_dt(),
        acceptance_radius: cfg.acceptance_radius,
        half_plane: cfg.half_plane,
        heading: HeadingConfig {
            lookahead: cfg.lookahead,
            k_ph: cfg.k_ph,
            phi_max: cfg.phi_max,
        },
        speed: cfg.speed.clone(),
    }
}

/// The joint level of `cfg`'s action mode, with its integration rule.
pub(super) fn build_drive(cfg: &PathFollowingConfig, swimmer: Swimmer) -> Result<Drive> {
    let motor = match cfg.actuation {
        Actuation::Ideal => None,
        Actuation::Motor => Some(MotorJoints::new(&swimmer, &cfg.motor)?),
    };
    let mut drive = match cfg.action_mode {
        ActionMode::Waveform | ActionMode::Heading => {
            let mut g = PrescribedLoop::with_swimmer(swimmer, &cfg.robot)?;
            g.tabulate();
            Drive::Gait(Box::new(g))
        }
        ActionMode::Joint => Drive::Joint(JointServo::new(swimmer, &cfg.robot)?),
        ActionMode::Torque => {
            let k = cfg.joint_limit_stiffness.unwrap_or(10.0 * cfg.max_torque);
            Drive::Torque(TorqueDrive::new(swimmer, &cfg.robot, cfg.joint_limit, k)?)
        }
    };
    // The mode's step rule, on the state the drive integrates, and its actuation.
    let ode = drive.level_mut().ode_mut();
    ode.set_stepper(integration::stepper(cfg, ode.dim())?);
    ode.set_motor(motor);
    Ok(drive)
}

impl PathEnv {
    /// Starts the decision: the drive reads the action as its mode does
    /// ([`crate::drive::JointLevel::begin_decision`]); in the heading mode the heading loop
    /// reads it at every sub-step instead.
    pub(super) fn command(&mut self, action: &[f32]) -> Result<()> {
        let heading = self.ep.as_ref().is_some_and(|ep| ep.controller.is_some());
        if heading {
            return Ok(());
        }
        let scale = ActionScale {
            phi_max: self.cfg.phi_max,
            joint_max: self.cfg.joint_max,
            max_torque: self.cfg.max_torque,
        };
        self.drive
            .level_mut()
            .begin_decision(action, &scale, self.cfg.control_dt)
    }

    /// Runs one decision's sub-steps; returns (along-track progress on the
    /// starting segment (m), waypoints reached, wall touched).
    pub(super) fn decide(&mut self, action: &[f32]) -> Result<(f64, usize, bool)> {
        self.command(action)?;
        let n = self.n_sub;
        let h = self.cfg.control_dt / n as f64;
        let p0 = self.drive.level().head_pose();
        let (w0, w1) = self.ep.as_ref().expect("checked by step").wm.segment();
        let f0 = path_frame(w0, w1, [p0[1], p0[2]]);
        let mut switched = 0;
        let mut wall = false;
        for _ in 0..n {
            let ep = self.ep.as_mut().expect("checked by step");
            match ep.controller.as_mut() {
                // Heading mode: the loops re-command the gait every sub-step.
                Some(ctrl) => {
                    let pose = self.drive.level().head_pose();
                    let beta = ep.wm.frame([pose[1], pose[2]]).beta;
                    let a0 = f64::from(action[0].clamp(-1.0, 1.0));
                    let out = ctrl.step_heading(pose, beta + a0 * self.cfg.heading_max)?;
                    let gait = self.drive.gait_mut().ok_or_else(|| {
                        Error::Numerical("the heading loop found no gait drive".into())
                    })?;
                    gait.advance(out.command, h)?;
                }
                None => self.drive.level_mut().sub_step(h)?,
            }
            ep.sub_steps += 1;
            self.drive
                .level_mut()
                .snap_time(ep.t_start + ep.sub_steps as f64 * h);
            let p = self.drive.level().head_pose();
            if ep.wm.update([p[1], p[2]]) {
                switched += 1;
            }
            if self.vessel.is_some() && self.wall_clearance()? < 0.0 {
                wall = true;
            }
            let ep = self.ep.as_ref().expect("checked by step");
            if wall || ep.wm.done() {
                break;
            }
        }
        let p1 = self.drive.level().head_pose();
        let f1 = path_frame(w0, w1, [p1[1], p1[2]]);
        let ep = self.ep.as_mut().expect("checked by step");
        ep.prev_pose = p0;
        ep.push_angle(p1[0]);
        Ok((f1.along - f0.along, switched, wall))
    }
}
