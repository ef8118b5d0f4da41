# PPO hyperparameters for rl-baselines3-zoo (rl_zoo3), keyed by env id like the zoo's own
# hyperparams/ppo.yml; the same values as configs/agents/ppo_*.toml. Plain YAML: policy_kwargs
# is a mapping (the zoo takes it as is; no string is evaluated). Train with
#   python -m rl_zoo3.train --algo ppo --env flagellum/VesselNavigation-v1 \
#       --gym-packages flagellum.envs --conf-file configs/zoo/ppo.yml
# Plain rl_zoo3.train steps n_envs single envs in a DummyVecEnv; `python -m
# flagellum.agents.zoo` (same arguments) makes them one native batch. The path tasks use the
# pipeline tuned for the native batch (docs/agents.md, "Training throughput": 64 envs x 64
# decisions, minibatches of 1024). gamma 0.99 on the path tasks (600 decisions of 0.5 s),
# 0.9999 on Swim (a long locomotion horizon, as the zoo's Swimmer entries).
flagellum/VesselNavigation-v1:
  n_envs: 64
  n_timesteps: !!float 1.2e5
  policy: MlpPolicy
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]

flagellum/PathFollowing-v1:
  n_envs: 64
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]

flagellum/Swim-v0:
  n_envs: 16
  n_timesteps: !!float 1.5e5
  policy: MlpPolicy
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.9999
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]
