"""The stable-baselines3 VecEnv adapter over the native batch."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize  # noqa: E402

import frogtongue  # noqa: E402,F401
from frogtongue.sb3 import FrogtongueSB3VecEnv  # noqa: E402

IDS = ["frogtongue/TongueTrack-v0", "frogtongue/PreyStrike-v0"]


def same_infos(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for k in x:
            assert np.asarray(x[k]).tobytes() == np.asarray(y[k]).tobytes(), k


@pytest.mark.parametrize("env_id", IDS)
def test_adapter_equals_dummy_vec_env_of_single_envs(env_id):
    # Same-step reset with terminal_observation and TimeLimit.truncated, seeds s+i, reset_infos:
    # bit for bit what SB3's DummyVecEnv makes of the single env.
    n = 3
    kw = {"episode_duration_s": 0.05} if "Prey" in env_id else {"trials": frogtongue.load_trials()[:2]}
    a = FrogtongueSB3VecEnv(env_id, num_envs=n, **kw)
    b = DummyVecEnv([lambda: gym.make(env_id, **kw) for _ in range(n)])
    assert a.observation_space == b.observation_space and a.action_space == b.action_space
    assert a.seed(7) == b.seed(7) == [7, 8, 9]
    assert a.reset().tobytes() == b.reset().tobytes()
    same_infos(a.reset_infos, b.reset_infos)
    rng = np.random.default_rng(0)
    done_seen = trunc_seen = 0
    for k in range(300):
        act = rng.uniform(-1.2, 1.2, (n, 3)).astype(np.float32)
        oa, ra, da, ia = a.step(act)
        ob, rb, db, ib = b.step(act)
        assert oa.tobytes() == ob.tobytes() and ra.tobytes() == rb.tobytes() and (da == db).all()
        same_infos(ia, ib)
        same_infos(a.reset_infos, b.reset_infos)
        for i in np.flatnonzero(da):
            assert "terminal_observation" in ia[i]
            trunc_seen += ia[i]["TimeLimit.truncated"]
        done_seen += da.sum()
    assert done_seen >= n and trunc_seen >= 1


def test_time_limit_truncated_is_false_on_a_real_termination():
    # A contact radius wider than the gap to the nearest prey: contact (termination) on step 1.
    v = FrogtongueSB3VecEnv("frogtongue/PreyStrike-v0", num_envs=2, contact_radius_m=0.02,
                            prey_distance_range_m=(0.023, 0.024), prey_angle_range_rad=(0.0, 0.0))
    v.seed(0)
    v.reset()
    obs, r, done, info = v.step(np.array([[0.0, -1.0, -1.0]] * 2, np.float32))
    assert done.all()
    assert all(i["is_success"] and i["TimeLimit.truncated"] is False for i in info)
    assert all(i["terminal_observation"].shape == obs[0].shape for i in info)


def test_get_attr_set_attr_env_method():
    v = FrogtongueSB3VecEnv("frogtongue/TongueTrack-v0", num_envs=3, render_mode="rgb_array", render_width=64,
                            render_height=48)
    v.seed(1)
    v.reset()
    assert v.get_attr("render_mode") == ["rgb_array"] * 3 and v.render_mode == "rgb_array"
    assert v.get_attr("control_dt_s", indices=[0, 2]) == [0.001, 0.001]
    v.set_attr("tag", "x", indices=1)
    assert v.get_attr("tag", indices=1) == ["x"]
    with pytest.raises(AttributeError):
        v.get_attr("tag", indices=0)
    state = v.env_method("get_state", indices=0)[0]
    for _ in range(5):
        v.step(np.zeros((3, 3), np.float32))
    obs = v.env_method("set_state", state, indices=[0])[0]
    assert obs[v.get_attr("observation_structure")[0]["phase"]] == 0.0
    assert v.env_is_wrapped(gym.Wrapper) == [False] * 3
    frames = v.get_images()
    assert len(frames) == 3 and frames[0].shape == (48, 64, 3)
    assert v.render().shape[2] == 3  # SB3 tiles the frames
    views = v.env_method("obs_dict")
    assert len(views) == 3 and "phase" in views[0]
    assert v.get_attr("plant", indices=0)[0].n_segments == 4


def test_restart_from_continues_a_new_episode_from_a_snapshot_with_its_info():
    v = FrogtongueSB3VecEnv("frogtongue/TongueTrack-v1", num_envs=2)
    assert v.reset_generator(0) is None, "no generator before the first reset"
    v.seed(3)
    v.reset()
    assert isinstance(v.reset_generator(1), np.random.Generator)
    for _ in range(7):
        v.step(np.zeros((2, 3), np.float32))
    b = v.batch
    assert int(b.step_of_env[0]) == 7
    state, obs7, tip7 = b.get_state(0), b.obs[0].copy(), b.tip(0)
    trial = b.setup.trials[b.trial_of_env[0]].id
    v.reset()
    obs = v.restart_from(1, state)
    assert np.array_equal(obs, obs7) and np.array_equal(b.obs[1], obs7)
    assert int(b.step_of_env[1]) == 7 and b.tip(1) == tip7
    info = v.reset_infos[1]
    assert info["restarted"] is True and info["trial_id"] == trial
    ref = b.trial_of_env[1]
    assert info["sim_time_s"] == float(b.setup.reference_start_s[ref] + 7 * b.setup.control_dt_s)
    assert "restarted" not in v.reset_infos[0]


def test_works_under_vecmonitor_and_vecnormalize_with_ppo(tmp_path):
    venv = VecNormalize(VecMonitor(FrogtongueSB3VecEnv("frogtongue/TongueTrack-v0", num_envs=4)),
                        clip_obs=10.0, clip_reward=10.0, gamma=0.99)
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=128, n_epochs=1, device="cpu", seed=0, verbose=0)
    model.learn(1024)
    assert venv.obs_rms.count > 1000
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4, 3)
    # VecMonitor reports whole episodes (one reference long).
    monitor = venv.venv
    assert isinstance(monitor, VecMonitor)
    lengths = {int(np.floor((t.time_s[-1] - t.time_s[0]) / 0.001 + 1e-9)) for t in frogtongue.load_trials()}
    ep_lengths = []
    for _ in range(max(lengths) + 10):
        _, _, dones, infos = monitor.step(np.tile([[0.0, -1.0, -1.0]], (4, 1)).astype(np.float32))
        ep_lengths += [i["episode"]["l"] for i, d in zip(infos, dones) if d]
    assert ep_lengths and set(ep_lengths) <= lengths


def test_unknown_env_id_is_an_error():
    with pytest.raises(ValueError, match="env_id"):
        FrogtongueSB3VecEnv("CartPole-v1")
