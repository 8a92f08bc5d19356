# Variant of agents/configs/ppo.yml's TongueTrack-v1 entry (docs/policies.md, "PPO on the mouth plant:
# HG's range and the exploration noise"): HG range [0, 0.02], log_std_init -2, learning rate 1e-3.
frogtongue/TongueTrack-v1:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.02]}
  callback:
    - agents.callbacks.InitialAction: {action: [0.0, -1.0, -1.0]}
  n_steps: 500
  batch_size: 250
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.001
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, ortho_init=False, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
