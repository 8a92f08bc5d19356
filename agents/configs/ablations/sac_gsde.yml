# Ablation of agents/configs/sac.yml (docs/policies.md): generalized state-dependent exploration (gSDE,
# noise matrix resampled every 8 steps, also during the warm-up) instead of independent Gaussian noise per step.
frogtongue/TongueTrack-v1:
  n_envs: 8
  n_timesteps: 40000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.1]}
  callback:
    - agents.callbacks.InitialAction: {action: [0.0, -1.0, -1.0]}
  learning_rate: 0.001
  buffer_size: 100000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.98
  tau: 0.02
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto_0.01
  use_sde: true
  sde_sample_freq: 8
  use_sde_at_warmup: true
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64])"
