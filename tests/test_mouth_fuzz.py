"""Penetration fuzzing for CI (the full count is benchmarks/penetration.py, docs/benchmarks.md):
seeded random-action episodes of the mouth envs keep every tongue point within 0.2 mm of bone, and
the contact stays stable at the envs' RK4 step (0.1 ms, 10 substeps per 1 ms control step) under
the hardest actions: full HG (and GG) excitation with the jaw torque at its bound."""

import importlib.util
import itertools
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

LIMIT_M = 2e-4


def _penetration():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "penetration.py"
    spec = importlib.util.spec_from_file_location("penetration", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("penetration", mod)
    spec.loader.exec_module(mod)
    return mod


pen = _penetration()


def _make(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, disable_env_checker=True)


def test_the_fuzzer_finds_the_mouth_envs():
    ids = pen.mouth_env_ids()
    assert "frogtongue/TongueTrack-v1" in ids and "frogtongue/PreyStrike-v1" in ids
    assert not any(i.endswith("-v0") and ("TongueTrack" in i or "PreyStrike" in i) for i in ids), ids


def test_the_geometric_check_sees_a_capsule_in_bone():
    # The rest posture touches the floor (depth 0); pushing the tongue 1 mm into the floor must
    # read about 1 mm deep, independently of the contact model.
    from frogtongue import Plant

    plant = Plant.preset()
    geom = pen.Geometry(plant, 1e-4)
    r = plant.simulate(0.002, output_rate_hz=1000.0)
    base = geom.deepest(r.joint_xy_m, r.theta_rad)
    assert np.all(base < 1e-5), base
    sunk = r.joint_xy_m.copy()
    sunk[:, 2:, 1] -= 1e-3  # joints of tongue segments 2 and 3 (and the tip) 1 mm lower
    assert np.all(np.abs(geom.deepest(sunk, r.theta_rad) - 1e-3) < 2e-4)


@pytest.mark.parametrize("env_id", ["frogtongue/TongueTrack-v1", "frogtongue/PreyStrike-v1"])
def test_random_actions_keep_the_tongue_out_of_bone(env_id):
    env = _make(env_id)
    rows = [pen.run_episode(env, seed, 2.5e-4) for seed in range(12)]
    env.close()
    assert not any(r["diverged"] for r in rows)
    assert max(r["model_depth_m"] for r in rows) < LIMIT_M, rows
    assert max(r["geometric_depth_m"] for r in rows) < LIMIT_M, rows
    # The replay is the env's own trajectory (up to the last bits of the substep times).
    assert max(r["replay_error"] for r in rows) < 1e-5, rows
    assert sum(r["steps"] for r in rows) > 1000


# Corners of the action box [jaw torque, GG, HG] with HG at full excitation, held throughout.
HARD = [np.array(c, dtype=np.float32) for c in itertools.product((-1.0, 1.0), (-1.0, 1.0), (1.0,))]


@pytest.mark.parametrize("held", HARD, ids=lambda a: "jaw{:+.0f}_gg{:+.0f}_hg{:+.0f}".format(*a))
def test_contact_is_stable_under_full_hg_and_max_jaw_torque(held):
    env = _make("frogtongue/TongueTrack-v1")
    env.reset(seed=0)
    plant = env.unwrapped.plant
    assert plant.to_dict().get("bone")
    assert env.unwrapped._setup.physics_dt_s == pytest.approx(1e-4)
    assert round(env.unwrapped.control_dt_s / env.unwrapped._setup.physics_dt_s) == 10
    geom = pen.Geometry(plant, 2.5e-4)
    steps = 0
    while True:
        obs, rew, term, trunc, info = env.step(held)
        steps += 1
        assert not info["diverged"] and np.all(np.isfinite(obs)) and np.isfinite(rew)
        assert np.all(np.abs(obs[4:8]) < 1e3), obs[4:8]  # joint rates stay physical (rad/s)
        if term or trunc:
            break
    env.close()
    assert steps >= 100
    # Also at every substep, replaying the run in one call (the inputs are held throughout).
    dt = 1e-4
    assert info["excitation_hg"] == pytest.approx(1.0) and abs(info["jaw_torque_n_m"]) > 0.0
    duration = steps * env.unwrapped.control_dt_s
    r = plant.simulate(
        duration, pulses=[], jaw_torque=[info["jaw_torque_n_m"]], jaw_torque_rate_hz=1.0,
        excitation={"gg": info["excitation_gg"], "hg": info["excitation_hg"]},
        start_time_s=info["sim_time_s"] - duration, dt_s=dt, output_rate_hz=1.0 / dt)
    assert np.all(np.isfinite(r.u)) and np.abs(r.u).max() < 1e3
    assert r.contact_depth_m.max() < LIMIT_M
    assert geom.deepest(r.joint_xy_m, r.theta_rad).max() < LIMIT_M
