//! Issue 24: work limits on adaptive decisions and plausibility bounds of the path
//! tasks, each a named `InvalidConfig` (or, for the work limit, a decision that ends as
//! a named numerical failure instead of running for minutes).

use std::time::Instant;

use flagellum_core::config::builtin;
use flagellum_core::env::{
    ActionMode, MAX_PATH_CONTROL_DT, MAX_PATH_TORQUE, PathEnv, PathFollowingConfig,
};
use flagellum_core::error::Error;
use flagellum_core::fluid::FlowRateConfig;

fn field_of(r: Result<PathEnv, Error>) -> String {
    match r {
        Err(Error::InvalidConfig { field, reason }) => {
            assert!(reason.len() < 300, "{reason}");
            field
        }
        Err(other) => panic!("expected InvalidConfig, got {other}"),
        Ok(_) => panic!("accepted"),
    }
}

fn torque() -> PathFollowingConfig {
    PathFollowingConfig {
        action_mode: ActionMode::Torque,
        ..PathFollowingConfig::default()
    }
}

#[test]
fn torques_stiffnesses_and_decisions_beyond_the_work_bounds_are_refused() {
    for t in [100.0, 1000.0, 1.0, MAX_PATH_TORQUE * 1.01] {
        let cfg = PathFollowingConfig {
            max_torque: t,
            ..torque()
        };
        assert_eq!(field_of(PathEnv::new(cfg)), "max_torque");
    }
    let cfg = PathFollowingConfig {
        joint_limit_stiffness: Some(1e3),
        ..torque()
    };
    assert_eq!(field_of(PathEnv::new(cfg)), "joint_limit_stiffness");
    for dt in [600.0, MAX_PATH_CONTROL_DT * 1.01] {
        let cfg = PathFollowingConfig {
            control_dt: dt,
            ..torque()
        };
        assert_eq!(field_of(PathEnv::new(cfg)), "control_dt");
    }
    // The bounds themselves are accepted.
    PathEnv::new(PathFollowingConfig {
        max_torque: MAX_PATH_TORQUE,
        control_dt: MAX_PATH_CONTROL_DT,
        ..torque()
    })
    .unwrap();
}

#[test]
fn a_decision_past_the_work_limit_ends_as_a_named_failure_in_seconds() {
    // The stiffest decision the bounds allow: the largest torque and stop stiffness
    // over the longest decision (14 s without the limit; at 100 N m it was hours).
    let cfg = PathFollowingConfig {
        max_torque: MAX_PATH_TORQUE,
        joint_limit_stiffness: Some(10.0 * MAX_PATH_TORQUE),
        control_dt: MAX_PATH_CONTROL_DT,
        max_episode_steps: 2,
        ..torque()
    };
    let mut env = PathEnv::new(cfg).unwrap();
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    let t0 = Instant::now();
    let out = env.step(&vec![1.0; env.action_dim()], &mut obs).unwrap();
    let secs = t0.elapsed().as_secs_f64();
    assert!(out.terminated, "the stiff decision finished in {secs} s");
    let msg = env.failure_message().unwrap();
    assert!(msg.contains("work limit"), "{msg}");
    assert!(obs.iter().all(|v| v.is_finite()));
    // The env is usable again after a reset.
    env.reset(Some(1), &mut obs).unwrap();
}

fn vessel() -> PathFollowingConfig {
    PathFollowingConfig::vessel_navigation()
}

#[test]
fn implausible_vessels_paths_and_weights_are_refused_naming_the_field() {
    let mut thin = vessel();
    thin.vessel.as_mut().unwrap().radius = 1e-4; // thinner than the robot
    assert_eq!(field_of(PathEnv::new(thin)), "vessel.radius");
    let mut huge = vessel();
    huge.vessel.as_mut().unwrap().radius = 1e300; // it named a flow field
    assert_eq!(field_of(PathEnv::new(huge)), "vessel.radius");
    let mut flood = vessel();
    flood.vessel.as_mut().unwrap().flow_rate = FlowRateConfig::Constant { value: 1e6 };
    assert_eq!(field_of(PathEnv::new(flood)), "vessel.flow_rate.value");
    let mut steady = vessel();
    steady.vessel.as_mut().unwrap().flow_rate = FlowRateConfig::Constant { value: 1e-4 };
    PathEnv::new(steady).unwrap();

    let mut far = PathFollowingConfig::default();
    far.path.waypoints = Some(vec![[0.0, 0.0], [1e15, 0.0]]);
    assert_eq!(field_of(PathEnv::new(far)), "path.waypoints[1]");

    let huge_len = |f: fn(&mut PathFollowingConfig)| {
        let mut c = PathFollowingConfig::default();
        f(&mut c);
        field_of(PathEnv::new(c))
    };
    assert_eq!(
        huge_len(|c| c.acceptance_radius = 1e300),
        "acceptance_radius"
    );
    assert_eq!(huge_len(|c| c.corridor = 1e300), "corridor");
    assert_eq!(huge_len(|c| c.lookahead = 1e300), "lookahead");
    assert_eq!(huge_len(|c| c.progress_weight = 1e308), "progress_weight");
    assert_eq!(huge_len(|c| c.wall_penalty = 1e308), "wall_penalty");
}

#[test]
fn an_empty_lengths_list_names_body_lengths() {
    let mut robot = builtin("six_link").unwrap();
    robot.body.lengths = Some(vec![]);
    match robot.resolve() {
        Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "body.lengths"),
        other => panic!("{other:?}"),
    }
}
