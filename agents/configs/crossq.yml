# RL Zoo hyperparameters for sb3-contrib's CrossQ (batch-renormalized critics, no target networks;
# rl_zoo3 format, as sac.yml): sac.yml's action mapping and passive start, 4 gradient steps per
# vector step of 8 envs (update-to-data 0.5; CrossQ's own 1 doubles the cost on 2 CPUs), the actor
# updated every 3rd step (CrossQ's default), critics wider than the actor (CrossQ's 1024-unit
# default is too slow here). An ablation row of docs/policies.md (`--controllers zero,sac,crossq`).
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
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto_0.01
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], qf=[256, 256]))"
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
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto_0.01
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], qf=[256, 256]))"
