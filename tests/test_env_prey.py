"""PreyStrike-v0: the contract, the reachable prey region, success on contact, rewards."""

import gymnasium as gym
import numpy as np
import pytest

import frogtongue
from frogtongue.envs import PreyStrikeEnv

ENV_ID = "frogtongue/PreyStrike-v0"


def test_gymnasium_and_sb3_checkers_pass_without_warnings():
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make(ENV_ID).unwrapped)
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3.check_env(gym.make(ENV_ID).unwrapped)


def test_prey_is_drawn_inside_the_sector_and_observed():
    env = gym.make(ENV_ID).unwrapped
    s = env.observation_structure
    seen = []
    for k in range(200):
        obs, info = env.reset(seed=k)
        x, y = info["prey_x_m"], info["prey_y_m"]
        r, phi = np.hypot(x, y), np.arctan2(y, x)
        assert 0.023 - 1e-12 <= r <= 0.029 + 1e-12 and -0.7 - 1e-12 <= phi <= 1e-12
        assert obs[s["prey_x"]] == np.float32(x) and obs[s["prey_y"]] == np.float32(y)
        assert obs[s["prey_minus_tip_x"]] == pytest.approx(x - obs[s["tongue_tip_x"]], abs=1e-8)
        assert obs in env.observation_space
        seen.append((r, phi))
    seen = np.array(seen)
    assert seen[:, 0].min() < 0.0235 and seen[:, 0].max() > 0.0285
    assert seen[:, 1].min() < -0.65 and seen[:, 1].max() > -0.05


def _strike_family(n=250):
    """Open-loop strikes (pulse pairs on the 1 ms grid, constant excitations) and their tip paths."""
    plant = frogtongue.Plant.preset("mallett-2001")  # the plant of PreyStrike-v0
    rng = np.random.default_rng(12)
    out = []
    for _ in range(n):
        t_open = float(np.float32(rng.uniform(2e-5, 1e-4)))
        t_close = float(np.float32(rng.uniform(1e-5, 1e-4)))
        tc = int(rng.integers(10, 60)) * 1e-3
        gg, hg = (float(np.float32(v)) for v in (rng.uniform(0, 1), rng.uniform(0, 0.1)))
        r = plant.simulate(0.15, pulses=[{"onset_s": 0.0, "torque_n_m": -t_open, "duration_s": tc},
                                         {"onset_s": tc, "torque_n_m": t_close}],
                           excitation={"gg": gg, "hg": hg}, start_time_s=0.0, output_rate_hz=1000.0)
        out.append(((t_open, t_close, tc, gg, hg), r.tongue_tip_xy_m))
    return out


@pytest.mark.parametrize("r_mm,phi", [(23.0, 0.0), (23.0, -0.7), (29.0, 0.0), (29.0, -0.7), (26.0, -0.35)])
def test_every_corner_of_the_prey_region_is_reachable(r_mm, phi):
    # A strike of the plant's own open-loop family passes near the prey; replayed as raw actions
    # through the env, it touches it: the region is reachable, not just plausible.
    family = _family()
    prey = np.array([r_mm * 1e-3 * np.cos(phi), r_mm * 1e-3 * np.sin(phi)])
    best = min(family, key=lambda f: np.hypot(*(f[1] - prey).T).min())
    (t_open, t_close, tc, gg, hg), tip = best
    assert np.hypot(*(tip - prey).T).min() < 1e-3
    env = gym.make(ENV_ID, action_mode="raw")
    env.reset(seed=0, options={"prey_xy_m": tuple(prey)})
    for k in range(150):
        tau = -t_open if k * 1e-3 < tc - 1e-9 else t_close
        obs, r, te, tr, info = env.step(np.array([tau, gg, hg], np.float32))
        if te or tr:
            break
    assert te and info["is_success"] is True and info["distance_m"] <= 0.002
    assert info["reward_success"] == 10.0


_FAMILY = []


def _family():
    if not _FAMILY:
        _FAMILY.extend(_strike_family())
    return _FAMILY


def test_reward_terms_sum_exactly_and_success_ends_the_episode():
    env = gym.make(ENV_ID, distance_weight=2.0, success_bonus=5.0, effort_weight=0.1, torque_weight=0.2)
    terms = env.unwrapped.reward_terms
    assert terms == ("reward_distance", "reward_success", "reward_effort", "reward_torque")
    rng = np.random.default_rng(0)
    for ep in range(5):
        env.reset(seed=ep)
        while True:
            _, r, te, tr, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            assert sum(info[k] for k in terms) == r and type(r) is float
            assert info["reward_distance"] == pytest.approx(-2.0 * info["distance_m"] / 0.01, rel=1e-12)
            assert type(info["is_success"]) is bool
            assert info["is_success"] == (info["distance_m"] <= 0.002)
            assert te == info["is_success"]
            if te or tr:
                break


def test_truncation_after_the_episode_duration():
    env = gym.make(ENV_ID, episode_duration_s=0.04, prey_distance_range_m=(0.028, 0.029))
    env.reset(seed=0)
    passive = np.array([0.0, -1.0, -1.0], np.float32)
    for k in range(40):
        _, _, te, tr, info = env.step(passive)  # the resting tongue never reaches the prey
    assert tr and not te and info["sim_time_s"] == pytest.approx(0.04)


def test_prey_option_outside_the_region_is_rejected():
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match="prey"):
        env.reset(seed=0, options={"prey_xy_m": (0.1, 0.0)})
    with pytest.raises(ValueError, match="prey_distance_range_m"):
        PreyStrikeEnv(prey_distance_range_m=(0.03, 0.02))
