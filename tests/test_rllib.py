"""RLlib PPO on a frogtongue env through Gymnasium registration (agents/rllib_ppo.py), one iteration."""

import math
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from _raycheck import no_ray_left  # noqa: E402,F401  (fixture)

from agents.rllib_ppo import train_rllib  # noqa: E402
from agents.train import TRACK  # noqa: E402  (the env id every test here uses)


def test_rllib_ppo_trains_one_iteration_on_a_registered_env(no_ray_left):
    # one remote env runner: a Ray worker process builds the env from "frogtongue:ENV_ID" alone
    result = train_rllib(TRACK, 1, seed=0, batch=500, runners=1, verbose=False)
    runners = result["env_runners"]
    assert runners["num_env_steps_sampled_lifetime"] >= 500
    assert math.isfinite(runners["episode_return_mean"]) and runners["episode_return_mean"] < 0.0
    assert runners["episode_len_mean"] == 250  # TongueTrack's 250 control steps
    assert result["training_iteration"] == 1
