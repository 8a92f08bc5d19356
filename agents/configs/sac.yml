# RL Zoo hyperparameters (rl_zoo3 format; runs in rl_zoo3.train too, as ppo.yml). Two gradient steps per
# vector step of 8 envs. env_kwargs and the initial action (callback) as in ppo.yml (the passive
# start: tanh(mean) = [0, -0.95, -0.95]).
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
  # the entropy coefficient is learned starting from 0.01, not SB3's 1.0 (docs/policies.md)
  ent_coef: auto_0.01
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64])"
frogtongue/PreyStrike-v0:
  n_envs: 8
  n_timesteps: 40000
  policy: MlpPolicy
  normalize: true
  learning_rate: 0.001
  buffer_size: 100000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.99
  tau: 0.02
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64])"
# The main tasks on the plant with a mouth (agents.train.TRACK, PREY): TongueTrack-v0's settings,
# but for TongueTrack-v1's HG range [0, 0.04] (as PPO's; the fitted strikes keep HG below 0.015)
# and its budget of 100,000 env steps (agents.compare's default). With them SAC flips the tongue;
# with the former entry (ablations/sac_v1_former.yml) at 20,000 steps it tracked only the jaw
# (docs/policies.md, "SAC: what was tried").
frogtongue/TongueTrack-v1:
  n_envs: 8
  n_timesteps: 100000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.04]}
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
  # the entropy coefficient is learned starting from 0.01, not SB3's 1.0 (docs/policies.md)
  ent_coef: auto_0.01
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64])"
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
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64])"
