//! Unit tests of the path environment: Send, the observation bounds.

use super::*;

fn assert_send<T: Send>() {}

#[test]
fn env_is_send() {
    assert_send::<PathEnv>();
}

#[test]
fn bounds_match_the_observation_length() {
    for vessel in [false, true] {
        let mut cfg = if vessel {
            PathFollowingConfig::vessel_navigation()
        } else {
            PathFollowingConfig::default()
        };
        cfg.vessel
            .iter_mut()
            .for_each(|v| v.flow_rate = crate::fluid::FlowRateConfig::Constant { value: 1e-4 });
        let mut env = PathEnv::new(cfg).unwrap();
        let (lo, hi) = path_obs_bounds(6, vessel);
        assert_eq!(lo.len(), env.obs_dim());
        assert_eq!(path_obs_names(6, vessel).len(), env.obs_dim());
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Some(3), &mut obs).unwrap();
        for _ in 0..4 {
            env.step(&[0.0, 0.3], &mut obs).unwrap();
            for (k, v) in obs.iter().enumerate() {
                assert!(lo[k] <= *v && *v <= hi[k], "obs {k} = {v}");
            }
        }
    }
}
