# RL Zoo hyperparameters (rl_zoo3 format: one entry per env id); the same file trains with
# `python -m agents.train` and, from the repository root, `python -m rl_zoo3.train --algo ppo
# --env frogtongue/TongueTrack-v1 --gym-packages frogtongue --conf-file agents/configs/ppo.yml
# --device cpu` (docs/scaling.md). No `device:` key: RL Zoo passes --device itself (agents.train: cpu).
# Tuned for 2 CPU cores: 8 native envs, 250-step episodes, ~3,500 env steps/s with training
# (300k steps ~ 1.5 min per seed on an idle core). Two settings make the strike learnable
# (docs/policies.md):
#   env_kwargs.max_excitation: the action range of (GG, HG) is [0, 0.4] and [0, 0.1] of
#     excitation (the EMG-fitted strike uses GG ~0.3, HG ~0.03; HG is ~45x GG; on the mouth
#     plant HG's range is [0, 0.04], below);
#   the initial action (callback agents.callbacks.InitialAction, RL Zoo's callback format; our
#     name for it is action_init): the untrained policy sends [0, -1, -1] (no torque, muscles
#     silent), not SB3's mean 0 (half of each range), from which PPO never finds the tongue flip.
frogtongue/TongueTrack-v0:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.1]}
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
# PreyStrike, same two settings (their effect here: docs/policies.md, "PreyStrike").
frogtongue/PreyStrike-v0:
  n_envs: 8
  n_timesteps: 200000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.1]}
  callback:
    - agents.callbacks.InitialAction: {action: [0.0, -1.0, -1.0]}
  n_steps: 300
  batch_size: 300
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0005
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=False, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
# The main tasks on the plant with a mouth (agents.train.TRACK, PREY). TongueTrack-v1: the fitted
# strikes of the mouth plant drive HG at 0.011-0.013 at most (0.03 on the 2001 model), and a
# constant HG offset of 0.0025 already costs 100-650 of return, so HG's range is [0, 0.04] and the
# initial exploration noise log_std -1.5 (std 0.22 of the half-range), learning rate 5e-4: return
# -99 over 5 seeds (300k steps on the six training trials; agents.compare's ppo row now trains
# 1.2M steps on 24 trials chosen to cover the strikes, out and back, and keeps its best evaluation: -27.5) where the 2001 model's settings
# (ablations/ppo_v1_former.yml) gave -482 on the same machine (docs/policies.md, "PPO on the
# mouth plant: HG's range and the exploration noise"; the sweep's configs are ablations/ppo_v1_*.yml).
# PreyCapture-v0 keeps the 2001 model's settings: a similar change (ablations/ppo_prey_hg03_std15.yml)
# did no better.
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
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=False, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
frogtongue/PreyCapture-v0:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.1]}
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
