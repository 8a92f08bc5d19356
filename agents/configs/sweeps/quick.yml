# A tiny sweep (python -m agents.sweep agents/configs/sweeps/quick.yml --out out/sweep-quick):
# two trials, PPO at agents.compare --quick's budget and settings (4,000 env steps, its PPO
# overrides) for seeds 0 and 1, so its rows equal `python -m agents.compare --quick --seeds 2
# --controllers ppo --ppo-eval-freq 0 --train-trials L-1_t1,L-1_t2,L-2_t1,L-2_t2,L-3_t1,L-3_t2`
# (the ppo row's former protocol: the split's six training trials, the final policy;
# tests/test_sweep.py checks that). env and plant are left at their defaults: agents.train.TRACK
# and each trial's own individual preset.
name: quick
seeds: [0, 1]
max_failures: 1
variants:
  ppo:
    algo: ppo
    timesteps: 4000
    overrides: {n_steps: 250, batch_size: 250, n_epochs: 2}
