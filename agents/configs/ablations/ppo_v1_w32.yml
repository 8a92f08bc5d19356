# Variant of agents/configs/ppo.yml's TongueTrack-v1 entry (docs/policies.md): 32-unit layers for the
# policy and the value function instead of 64; measured with agents.train --timesteps 600000 on the ppo row's 24 trials,
# best kept (docs/policies.md, "Narrower or wider networks").
frogtongue/TongueTrack-v1:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.04]}
  callback:
    - agents.callbacks.InitialAction: {action: [0.0, -1.0, -1.0]}
  n_steps: 500
  batch_size: 250
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0005
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=False, net_arch=dict(pi=[32, 32], vf=[32, 32]))"
