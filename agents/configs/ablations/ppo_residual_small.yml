# Variant of agents/configs/ppo.yml (docs/policies.md, "PPO and the success bar"): residual PPO as
# ppo_residual.yml with residuals of 0.1 %, 0.5 % and 0.02 % of the action range
# (agents/residual.py; Silver et al. 2018, Johannink et al. 2019). Raw actions, so no max_excitation (the
# open-loop fit's excitations use the full range); the untrained policy's mean residual is 0 (action_init),
# i.e. it starts as the open-loop fit. `residual` is agents.train's key, not RL Zoo's.
frogtongue/TongueTrack-v1:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
  residual: {scale: [0.001, 0.005, 0.0002], observe_base: true}
  callback:
    - agents.callbacks.InitialAction: {action: [0.0, 0.0, 0.0]}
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
