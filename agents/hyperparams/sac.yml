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
