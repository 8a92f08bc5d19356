"""The species presets ``rana-pipiens`` and ``bufo-marinus`` (issue 11 item 3, docs/model.md §8)
from Python: ``Plant.simulate`` runs their default strike and the tongue stretches as the Rust
targets say (rust/frogtongue/tests/species.rs), and every env runs them: random-action episodes
without divergence, every observation inside the space."""

import gymnasium as gym
import numpy as np
import pytest

from frogtongue import Plant

#: Peak tongue length over rest length in the default strike (Noel et al. 2017: ~130 %, ~180 %).
SPECIES = {"rana-pipiens": (1.20, 1.40), "bufo-marinus": (1.60, 2.00)}
IDS = ["frogtongue/TongueTrack-v1", "frogtongue/PreyStrike-v1", "frogtongue/PreyCapture-v0"]


@pytest.mark.parametrize("name", SPECIES)
def test_the_default_strike_stretches_the_tongue_into_its_target_range(name):
    plant = Plant.preset(name)
    assert plant.n_soft == 3
    r = plant.simulate(0.25, output_rate_hz=1e4)
    rest = sum(s["length_m"] for s in plant.segments[1:])  # no rest_length_m: the rest is length_m
    lengths = r.soft_length_m.sum(axis=1) / rest
    lo, hi = SPECIES[name]
    assert np.all(np.isfinite(r.soft_length_m)) and lo <= lengths.max() <= hi
    assert lengths.min() < 1.0  # the genioglossus shortens it first


@pytest.mark.parametrize("name", SPECIES)
@pytest.mark.parametrize("env_id", IDS)
def test_every_env_runs_the_species_under_random_actions(env_id, name):
    env = gym.make(env_id, plant=name)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    rng = np.random.default_rng(0)
    for _ in range(300):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        assert not info["diverged"] and np.isfinite(reward) and env.observation_space.contains(obs)
        if term or trunc:
            obs, _ = env.reset()
