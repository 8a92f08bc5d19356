# Ablation of agents/configs/ppo.yml (docs/policies.md): the full excitation range [0, 1] for both muscles.
frogtongue/TongueTrack-v0:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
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
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=False, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
# The same on the plant with a mouth (agents.train.TRACK).
frogtongue/TongueTrack-v1:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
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
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=False, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
