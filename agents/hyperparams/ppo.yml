# PPO hyperparameters for fpb_env, keyed by env id, with rl-baselines3-zoo keys.
# Episodes: 20 s synthetic record + 10 s tail at control_dt 0.02 s = 1500 steps (far-field
# records 20-100 s + tail: 1500-5500 steps). gamma 0.99 = a 100-step (2 s) horizon, about
# one isolated period. Training motions: MixedGroundMotions, 40 % of the episodes a far-field
# training record (longer, so about half the steps), the rest the env's synthetic motions;
# PGA uniform in the env's pga_range_g (0.1-0.8 g) for both.
fpb_env/FPBBridge-v0: &ppo_default
  n_timesteps: !!float 5e5      # the kept models (models/README.md); 1e6 was not better on validation
  policy: MlpPolicy
  n_envs: 4
  normalize: true              # VecNormalize: observations and rewards (gamma below)
  n_steps: 1024                # 4 x 1024 = 4096 steps per rollout
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - agents.rl.MixedGroundMotions:
        suite: farfield-train
        p_suite: 0.4

fpb_env/FPBBridgeFriction-v0:
  <<: *ppo_default

fpb_env/FPBBridgeCombined-v0:
  <<: *ppo_default

# v1 (reward="benchmark", observe_peaks, actuator_tau 0.02 s): the undiscounted return is minus
# the evaluation score, so gamma is (nearly) 1. Trained through the native vector env (the
# default of `fpb-env train` for fpb_env ids); the zoo (`python -m rl_zoo3.train ... --gym-packages
# fpb_env --conf-file agents/hyperparams/ppo.yml`) reads the same keys. Training motions: the
# mixed source, half far-field training records, half synthetic (each episode draws one; the
# PGA from the env's pga_range_g for both); the far-field validation split is for EvalCallback.
# A starting point, not tuned.
fpb_env/FPBBridge-v1: &ppo_v1
  # The kept v1 models (models/ppo_FPBBridge-v1_seed<k>/, models/README.md). Prototype runs on
  # this machine (issue 11 closing note): with gamma 0.999 / lambda 0.95 / log_std_init -2 the
  # deterministic policy drifted to fluctuating levels and its validation score rose from the
  # constant's 0.40 to 0.45-0.50; the device's peak force follows the largest level an episode
  # reaches, so every excursion of the level costs. Hence: undiscounted Monte-Carlo advantages
  # (gamma = lambda = 1, the return is -score), low exploration (log_std_init -4: a 4 % level
  # ratio), a small learning rate, and the policy output on a log scale around the best
  # constant level of the far-field training records (0.11 at control_dt 0.1 s: a zero output
  # is that constant, so training starts from it). Validation (EvalCallback, the far-field
  # validation records) picks the kept checkpoint.
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  n_envs: 64
  # observations only: the v1 rewards are small increments summing to -score (order 1)
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 128                 # 64 x 128 = 8192 steps per rollout
  batch_size: 1024
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 1.0
  learning_rate: !!float 1e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-4, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - agents.action_maps.LogLevelAction:
        center: 0.11
        decades: 1.0
  env_kwargs:
    ground_motions:
      mix: [farfield-train, synthetic]
      p: [0.5, 0.5]
    control_dt: 0.1            # 5 substeps per decision: 5x the episodes per step budget
    tail_duration: 2.0
    displacement_capacity: .inf  # as the evaluation: the return is exactly -score

fpb_env/FPBBridgeFriction-v1: &ppo_v1_friction
  # a starting point (not tuned on this machine): the friction level has no log-scale anchor yet
  n_timesteps: !!float 5e6
  policy: MlpPolicy
  n_envs: 64
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 256
  batch_size: 2048
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_kwargs:
    ground_motions:
      mix: [farfield-train, synthetic]
      p: [0.5, 0.5]

fpb_env/FPBBridgeCombined-v1:
  <<: *ppo_v1_friction
