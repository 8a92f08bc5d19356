# Ablation of agents/configs/sac.yml (docs/policies.md): SB3's default ent_coef ("auto", learned from 1.0).
frogtongue/TongueTrack-v0:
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
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64])"
# The same on the plant with a mouth (agents.train.TRACK).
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
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64])"
