# SAC hyperparameters for fpb_env (rl-baselines3-zoo keys); motions as in ppo.yml.
fpb_env/FPBBridge-v0:
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_wrapper:
    - agents.rl.MixedGroundMotions:
        suite: farfield-train
        p_suite: 0.4

# v1 (benchmark reward: the undiscounted return is minus the score), native vector env of 16
# sub-envs; motions as in ppo.yml's v1 entry. A starting point, not tuned.
fpb_env/FPBBridge-v1: &sac_v1
  # the env settings and the log-level map of ppo.yml's v1 key (see its comments); 300k steps
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  n_envs: 16
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 3e-4
  buffer_size: 500000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1                # every vector step: 16 transitions
  gradient_steps: 2            # <= n_envs / 8 updates per vector step
  ent_coef: auto
  # gSDE with a small initial std: low, state-dependent exploration
  use_sde: True
  policy_kwargs: "dict(log_std_init=-3, net_arch=[64, 64])"
  env_wrapper:
    - agents.action_maps.LogLevelAction:
        center: 0.11
        decades: 1.0
  env_kwargs:
    ground_motions:
      mix: [farfield-train, synthetic]
      p: [0.5, 0.5]
    control_dt: 0.1
    tail_duration: 2.0
    displacement_capacity: .inf

fpb_env/FPBBridgeFriction-v1:
  <<: *sac_v1
  env_wrapper: null            # the log-level anchor is the abutment device's

fpb_env/FPBBridgeCombined-v1:
  <<: *sac_v1
  env_wrapper: null
