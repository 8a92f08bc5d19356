# The scaling measurement of docs/scaling.md: four equal PPO trials (seeds 0-3, 30,000 env
# steps each); run with one and with two CPUs for Ray (benchmarks/bench_sweep.py).
name: scaling
seeds: 4
max_failures: 0
variants:
  ppo:
    algo: ppo
    timesteps: 30000
    overrides: {n_steps: 250, batch_size: 250, n_epochs: 2}
    eval_freq: 0
