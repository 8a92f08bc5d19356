# Variant of agents/configs/sac.yml's TongueTrack-v1 entry (docs/policies.md, "SAC: what was
# tried"): the entry before HG's range was narrowed, HG [0, 0.1] (the 2001 model's settings; the
# main job ran it for 20,000 env steps).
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
  # the entropy coefficient is learned starting from 0.01, not SB3's 1.0 (docs/policies.md)
  ent_coef: auto_0.01
  policy_kwargs: "dict(log_std_init=-2, net_arch=[64, 64])"
