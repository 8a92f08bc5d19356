"""Controllers for the frogtongue environments: SB3 training (:mod:`agents.train`), the paper's
open-loop EMG controller as a policy (:mod:`agents.openloop`), the comparison benchmark
(:mod:`agents.compare`), the benchmark as a Ray Tune sweep (:mod:`agents.sweep`), the initial
action as an RL Zoo callback (:mod:`agents.callbacks`) and RLlib PPO on a registered env
(:mod:`agents.rllib_ppo`). Run from the repository root: ``python -m agents.compare``."""
