"""agents.restarts: training restarts from the policy's own failed retractions."""

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents.restarts import DEFAULTS, OwnStateRestarts, parse_spec  # noqa: E402
from agents.train import trials_by_id  # noqa: E402

TRACK = "frogtongue/TongueTrack-v1"
#: Jaw fully open, GG at its maximum, HG off: the tongue goes out and stays out.
STAY_OUT = [-1.0, 1.0, -1.0]
#: No torque, no excitation: the tongue never leaves the mouth.
AT_REST = [0.0, -1.0, -1.0]


def _venv(spec: dict, seed: int = 0, n: int = 2):
    from frogtongue.sb3 import FrogtongueSB3VecEnv

    inner = FrogtongueSB3VecEnv(TRACK, num_envs=n, trials=trials_by_id(["L-1_t1", "L-2_t1"], TRACK),
                                max_excitation=[0.4, 0.04])
    v = OwnStateRestarts(inner, parse_spec(spec), seed)
    v.seed(seed)
    return v


def _play(v, action, steps: int):
    obs = [v.reset()]
    a = np.tile(np.asarray(action, np.float32), (v.num_envs, 1))
    for _ in range(steps):
        o, r, d, infos = v.step(a)
        obs.append(o)
    return np.stack(obs)


def test_spec_defaults_and_refusals_name_the_field():
    assert parse_spec(None) is None and parse_spec(False) is None
    assert parse_spec(True) == DEFAULTS
    assert parse_spec({"probability": 0.5})["probability"] == 0.5
    for bad, field in [({"probability": 1.5}, "own_state_restarts.probability"),
                       ({"snapshot_probability": "x"}, "snapshot"),
                       ({"excess_m": -0.001}, "own_state_restarts.excess_m"), ({"excess_m": float("nan")}, "excess_m"),
                       ({"window_s": [0.2, 0.1]}, "own_state_restarts.window_s"), ({"window_s": 0.1}, "window_s"),
                       ({"buffer": 0}, "own_state_restarts.buffer"), ({"buffer": 2.5}, "buffer"),
                       ({"nope": 1}, "unknown key"), ([0.1], "a mapping")]:
        with pytest.raises(ValueError, match=field):
            parse_spec(bad)


def test_a_tongue_left_out_is_snapshotted_in_the_window_and_the_next_episode_restarts_there():
    v = _venv({"probability": 1.0, "snapshot_probability": 1.0})
    d = v._driver
    _play(v, STAY_OUT, 249)  # the last step of the first episodes: snapshots, no restart yet
    lo, hi = (round(t / d.setup.control_dt_s) for t in DEFAULTS["window_s"])
    assert v.snapshots == v.num_envs * (hi - lo + 1)  # every step of the window, in both envs
    assert v.restarts == 0 and all(k == 249 for k in d.step_of_env)
    buffered = list(v._buffer)
    obs, _, dones, infos = v.step(np.tile(np.asarray(STAY_OUT, np.float32), (v.num_envs, 1)))
    assert dones.all() and v.restarts == v.num_envs
    for i in range(v.num_envs):
        k = int(d.step_of_env[i])
        assert lo <= k <= hi
        info = v.venv.reset_infos[i]
        assert info["restarted"] is True
        ref = d.trial_of_env[i]
        assert info["sim_time_s"] == pytest.approx(d.setup.reference_start_s[ref] + k * d.setup.control_dt_s)
        # the episode's state is one of the buffered snapshots, and the observation is its own
        state = d.get_state(i)
        assert any(json.dumps(state) == json.dumps(b) for b in buffered)
        assert np.array_equal(obs[i], d.obs[i])
        assert "terminal_observation" in infos[i]


def test_a_tongue_kept_in_gives_no_snapshot_and_no_restart():
    v = _venv({"probability": 1.0, "snapshot_probability": 1.0})
    _play(v, AT_REST, 600)
    assert v.snapshots == 0 and v.restarts == 0
    assert all(not v.venv.reset_infos[i].get("restarted") for i in range(v.num_envs))


def test_no_restart_at_probability_zero_and_the_episodes_are_the_unwrapped_ones():
    from frogtongue.sb3 import FrogtongueSB3VecEnv

    v = _venv({"probability": 0.0, "snapshot_probability": 1.0})
    wrapped = _play(v, STAY_OUT, 600)
    assert v.snapshots > 0 and v.restarts == 0
    inner = FrogtongueSB3VecEnv(TRACK, num_envs=2, trials=trials_by_id(["L-1_t1", "L-2_t1"], TRACK),
                                max_excitation=[0.4, 0.04])
    inner.seed(0)
    obs = [inner.reset()]
    for _ in range(600):
        obs.append(inner.step(np.tile(np.asarray(STAY_OUT, np.float32), (2, 1)))[0])
    assert np.array_equal(wrapped, np.stack(obs))


def test_the_same_seed_gives_the_same_restarts_bit_for_bit():
    spec = {"probability": 0.5, "snapshot_probability": 0.3, "buffer": 8}
    a, b = _venv(spec, seed=3), _venv(spec, seed=3)
    oa, ob = _play(a, STAY_OUT, 1500), _play(b, STAY_OUT, 1500)
    assert a.restarts > 0 and (a.snapshots, a.restarts) == (b.snapshots, b.restarts)
    assert np.array_equal(oa, ob)
    assert not np.array_equal(oa, _play(_venv(spec, seed=4), STAY_OUT, 1500))


def test_the_buffer_keeps_the_latest_snapshots():
    v = _venv({"probability": 0.0, "snapshot_probability": 1.0, "buffer": 5})
    _play(v, STAY_OUT, 300)
    assert len(v._buffer) == 5 and v.snapshots > 5


def test_restarts_need_a_tracking_env():
    from frogtongue.sb3 import FrogtongueSB3VecEnv

    with pytest.raises(ValueError, match="tracking env"):
        OwnStateRestarts(FrogtongueSB3VecEnv("frogtongue/PreyCapture-v0", num_envs=1), DEFAULTS, 0)


def test_train_records_the_restarts_and_refuses_them_where_they_cannot_apply(tmp_path):
    from agents.train import train

    info = train("ppo", TRACK, timesteps=1000, seed=0, out=str(tmp_path / "r"), train_trials=["L-1_t1"],
                 eval_trials=["L-1_t1"], eval_freq=500, checkpoints=False, progress_bar=False,
                 overrides={"own_state_restarts": {"probability": 0.5}, "n_steps": 125, "batch_size": 125,
                            "n_epochs": 1})
    saved = json.loads((tmp_path / "r" / "train.json").read_text())
    assert saved["own_state_restarts"] == dict(DEFAULTS, probability=0.5) == info["own_state_restarts"]
    assert set(saved["own_state_restart_counts"]) == {"snapshots", "restarts"}
    # the evaluations (and so the best policy) ran from rest, through the same wrapper switched off
    assert (tmp_path / "r" / "evaluations.npz").exists()
    with pytest.raises(ValueError, match="own_state_restarts: a tracking env"):
        train("ppo", "frogtongue/PreyCapture-v0", timesteps=1000, out=str(tmp_path / "p"),
              overrides={"own_state_restarts": True}, progress_bar=False)
    with pytest.raises(ValueError, match="with a residual"):
        train("ppo", TRACK, timesteps=1000, out=str(tmp_path / "q"), train_trials=["L-1_t1"],
              eval_trials=["L-1_t1"], progress_bar=False,
              overrides={"own_state_restarts": True, "residual": {"scale": 0.01}})
    with pytest.raises(ValueError, match="own_state_restarts.probability"):
        train("ppo", TRACK, timesteps=1000, out=str(tmp_path / "b"), progress_bar=False,
              overrides={"own_state_restarts": {"probability": 2}})
