# Variant of agents/configs/ppo.yml's TongueTrack-v1 entry (docs/policies.md, "Covering the way back"):
# the reference at the lookaheads [0.01, 0.02, 0.04] s (ppo_v1_look10_20_40.yml), and training restarts
# from the policy's own failed retractions (agents/restarts.py): 10 % of training episodes start from a
# buffered state 120-210 ms into a strike where the tongue tip was 4 mm or more farther out than the
# reference's.
frogtongue/TongueTrack-v1:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {max_excitation: [0.4, 0.04], lookahead_s: [0.01, 0.02, 0.04]}
  own_state_restarts: {probability: 0.1, excess_m: 0.004, window_s: [0.12, 0.21], snapshot_probability: 0.2, buffer: 256}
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
