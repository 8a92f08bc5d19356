# Variant of agents/configs/ppo.yml's TongueTrack-v1 entry (docs/policies.md): in training only, the
# jaw torque's reward weight 0.30 (the env's default, which evaluation keeps, is 0.01). Lost held-out
# runs press the closing jaw on the tongue at full torque and stall there; the larger weight makes that
# torque cost what it does not gain.
frogtongue/TongueTrack-v1:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.04], torque_weight: 0.30}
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
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=False, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
