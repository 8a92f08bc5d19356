"""RLlib PPO on a frogtongue env through Gymnasium registration, with no adapter.

    python -m agents.rllib_ppo [--env ENV_ID] [--iterations N] [--seed S] [--batch N] [--runners N]

RLlib builds the env itself from its registered id: ``"frogtongue:ENV_ID"`` makes
``gymnasium.make`` import ``frogtongue`` first, which registers the ids, in whichever Ray worker
process builds it; ``env_config`` is passed to the env's constructor as kwargs (here the
action mapping of ``agents/configs/ppo.yml``). Nothing in frogtongue knows about RLlib. Prints
one line per training iteration (env steps sampled, mean episode return) and returns the last
result. Needs ``pip install -e '.[scale]'`` (``ray[rllib]``); CPU only. Used by
``tests/test_rllib.py`` for one small iteration.
"""

from __future__ import annotations

import argparse
import sys
from typing import Optional

from .train import TRACK


def build_config(env_id: str = TRACK, *, seed: int = 0, batch: int = 500, runners: int = 0,
                 env_config: Optional[dict] = None):
    """A PPOConfig for ``env_id`` (new API stack): ``batch`` env steps per iteration, minibatches
    of ``batch // 2``, ``runners`` remote env runners (0: sample in this process)."""
    from ray.rllib.algorithms.ppo import PPOConfig

    return (PPOConfig()
            .environment(f"frogtongue:{env_id}",
                         env_config={"max_excitation": (0.4, 0.1)} if env_config is None else env_config)
            .env_runners(num_env_runners=runners, num_envs_per_env_runner=1, rollout_fragment_length="auto")
            .learners(num_learners=0)
            .training(train_batch_size_per_learner=batch, minibatch_size=max(batch // 2, 1), num_epochs=2, lr=1e-3,
                      gamma=0.99)
            .debugging(seed=seed))


def train_rllib(env_id: str = TRACK, iterations: int = 1, *, seed: int = 0, batch: int = 500, runners: int = 0,
                verbose: bool = True) -> dict:
    """Train ``iterations`` RLlib PPO iterations on ``env_id`` (starting a local Ray if none is
    running, and shutting down what it started); returns the last iteration's result dict."""
    import ray

    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=max(1, runners + 1), include_dashboard=False, logging_level="WARNING")
    algo = build_config(env_id, seed=seed, batch=batch, runners=runners).build_algo()
    try:
        result = {}
        for i in range(iterations):
            result = algo.train()
            steps = result.get("env_runners", {}).get("num_env_steps_sampled_lifetime")
            ret = result.get("env_runners", {}).get("episode_return_mean")
            if verbose:
                print(f"iteration {i + 1}: env steps sampled {steps}, mean episode return {ret}")
        return result
    finally:
        algo.stop()
        if started:
            ray.shutdown()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.rllib_ppo", description=__doc__.split("\n")[0])
    p.add_argument("--env", default=TRACK)
    p.add_argument("--iterations", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--batch", type=int, default=500, help="env steps per iteration")
    p.add_argument("--runners", type=int, default=0, help="remote env runners (0: sample in this process)")
    a = p.parse_args(argv)
    if a.iterations < 1 or a.batch < 2 or a.runners < 0:
        p.error("--iterations >= 1, --batch >= 2, --runners >= 0")
    train_rllib(a.env, a.iterations, seed=a.seed, batch=a.batch, runners=a.runners)
    return 0


if __name__ == "__main__":
    sys.exit(main())
