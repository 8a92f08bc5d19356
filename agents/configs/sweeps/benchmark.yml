# The controller benchmark as a sweep, at agents.compare's default budget and beyond it: PPO
# and SAC with the shipped configs, two ablations of PPO (docs/policies.md), on the plant of
# each trial's individual and on one preset for every trial, 5 seeds:
# 4 variants x 2 plants x 5 seeds = 40 trials, about 1 min (PPO, 300k steps) to 40 s (SAC)
# each on one core; about 40 min on this 2-core machine, minutes on a cluster.
#   python -m agents.sweep agents/configs/sweeps/benchmark.yml --out out/sweep-benchmark [--address auto]
name: benchmark
env: frogtongue/TongueTrack-v0
plant: [null, L-2]
seeds: 5
max_failures: 2
cpus_per_trial: 1
variants:
  ppo:
    algo: ppo
  sac:
    algo: sac
    timesteps: 20000
  ppo_no_action_init:
    algo: ppo
    config: agents/configs/ablations/ppo_no_action_init.yml
  ppo_lr3e-4:
    algo: ppo
    overrides: {learning_rate: 0.0003}
