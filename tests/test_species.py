"""The species presets ``rana-pipiens`` and ``bufo-marinus`` (issue 11 item 3, docs/model.md §8)
from Python: ``Plant.simulate`` runs their default strike and the tongue stretches as the Rust
targets say (rust/frogtongue/tests/species.rs), the capture cycle survives small changes of the
strike's strength numbers, and every env runs them: random-action episodes without divergence,
every observation inside the space."""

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


def _perturbed(name, knob, factor):
    d = Plant.preset(name).to_dict()
    if knob == "hg_level":
        next(e for e in d["strike"]["excitation"] if e["muscle"] == "hg")["bursts"][0]["level"] *= factor
    else:
        d["strike"]["jaw"][knob] *= factor
    return Plant.from_dict(d)


#: Each species' capture cycle: how long it is simulated (s; 300 ms for the leopard frog, as
#: examples/calibrate_rana.rs measures it; 250 ms x r for the 150 g toad, r = (150/30)^(1/3) the
#: time factor of dynamic similarity, as examples/calibrate_bufo.rs) and how steeply the tip may
#: hang below the jaw tip on its way out and back (degrees; docs/model.md §8: rana's tip stays
#: about level with the jaw tip, bufo's flung tongue hangs down to about 65 degrees in front of the
#: lower jaw, not round under the head).
CYCLE = {"rana-pipiens": (0.30, 60.0), "bufo-marinus": (0.25 * 5 ** (1 / 3), 70.0)}


@pytest.mark.parametrize("factor", [0.97, 1.03])
@pytest.mark.parametrize("knob", ["opening_torque_n_m", "closing_torque_n_m", "hg_level"])
@pytest.mark.parametrize("name", SPECIES)
def test_the_species_capture_cycle_survives_three_percent_changes_of_its_strength_numbers(name, knob, factor):
    # The calibrations are not a knife's edge (examples/calibrate_rana.rs and calibrate_bufo.rs,
    # docs/model.md §8): with either jaw torque or the HG level 3 % off, the tongue still
    # stretches into its range, runs out and back once, and ends inside the shut mouth with no
    # tongue point deeper than 0.2 mm into bone.
    from test_mouth import tongue_path

    plant = _perturbed(name, knob, factor)
    fine = plant.simulate(0.25, output_rate_hz=1e4)  # every step: the peak length is brief
    rest = sum(s["length_m"] for s in plant.segments[1:])
    lo, hi = SPECIES[name]
    assert lo <= fine.soft_length_m.sum(axis=1).max() / rest <= hi
    duration, steepest_max = CYCLE[name]
    r = plant.simulate(duration, output_rate_hz=500.0)  # the path as tests/test_mouth.py samples it
    steepest, excursions = tongue_path(plant, r)
    assert steepest <= steepest_max and excursions == 1, (steepest, excursions)
    jaw_len = plant.segments[0]["length_m"]
    assert r.gape_deg[-1] <= 1.0 and np.all(r.joint_xy_m[-1, 2:, 0] < jaw_len + 1e-4)
    assert r.contact_depth_m.max() < 2e-4
