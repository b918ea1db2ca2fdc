# Frame-stacked PPO for the v1 ids: ppo.yml's v1 entry with the last 4 observations stacked
# (VecFrameStack over VecNormalize, as the zoo's `frame_stack` key builds it), so that the policy
# sees the recent history of the ground motion and the response.
#   fpb-env train --algo ppo --env fpb_env/FPBBridge-v1 --conf-file agents/hyperparams/ppo_fs.yml
#   python -m rl_zoo3.train --algo ppo --env fpb_env/FPBBridge-v1 --gym-packages fpb_env \
#       --conf-file agents/hyperparams/ppo_fs.yml
fpb_env/FPBBridge-v1: &ppo_fs_v1
  # ppo.yml's FPBBridge-v1 settings (see the reasons there) with 4 frames
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  n_envs: 64
  normalize: "dict(norm_obs=True, norm_reward=False)"
  frame_stack: 4
  n_steps: 128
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
    control_dt: 0.1
    tail_duration: 2.0
    displacement_capacity: .inf

fpb_env/FPBBridgeFriction-v1:
  <<: *ppo_fs_v1
  env_wrapper: null            # the log-level anchor is the abutment device's

fpb_env/FPBBridgeCombined-v1:
  <<: *ppo_fs_v1
  env_wrapper: null
