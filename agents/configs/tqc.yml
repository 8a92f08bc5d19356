# RL Zoo hyperparameters for sb3-contrib's TQC (truncated quantile critics; rl_zoo3 format, as
# sac.yml): sac.yml's settings plus TQC's quantile critics (25 quantiles x 2 critics, the top 2 of
# each dropped). An ablation row of docs/policies.md (`--controllers zero,sac,tqc`), not in the
# default table.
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
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64], n_quantiles=25, n_critics=2)"
frogtongue/PreyCapture-v0:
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
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64], n_quantiles=25, n_critics=2)"
