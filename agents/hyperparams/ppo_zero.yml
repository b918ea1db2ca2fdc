# PPO started exactly at the tuned passive (issue 22, section 3): ppo.yml's v1 settings (see the
# reasons there: undiscounted Monte-Carlo advantages, low exploration, a small learning rate) on
# the bearing-friction task, with the policy output on a log scale around the friction level
# tuned on the training records (0.4: agents.learn's passive grid on the task's training split)
# and the action head zeroed (`zero_action_head`), so that the untrained deterministic policy is
# ConstantFriction(0.4) action for action (tests/test_train_zero_head.py). The env keeps the
# registered id's control step, so that identity holds on the evaluation's episodes too.
#   fpb-env train --algo ppo --env fpb_env/FPBBridgeFriction-v1 --conf-file agents/hyperparams/ppo_zero.yml
fpb_env/FPBBridgeFriction-v1:
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_envs: 64
  normalize: "dict(norm_obs=True, norm_reward=False)"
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
  zero_action_head: true
  env_wrapper:
    - agents.action_maps.LogLevelAction:
        center: 0.4
        decades: 0.5
  env_kwargs:
    ground_motions:
      mix: [farfield-train, synthetic]
      p: [0.5, 0.5]
    tail_duration: 2.0
    displacement_capacity: .inf
