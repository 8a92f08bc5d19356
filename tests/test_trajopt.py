"""Trajectory optimization (frogtongue.trajopt): the optimized return is the env's own, seeded,
and the result replays as a policy; the trajopt row of agents.compare."""

import gymnasium as gym
import numpy as np
import pytest

import frogtongue as ft
from frogtongue import trajopt

TRACK0 = "frogtongue/TongueTrack-v0"


@pytest.fixture(scope="module")
def trial():
    return {t.id: t for t in ft.load_trials(family="mallett-2001")}["L-1_t3"]


def _env(trial, **kw):
    return gym.make(TRACK0, trials=[trial], **kw)


def _episode_return(env, policy):
    obs, _ = env.reset(seed=0)
    ret, done = 0.0, False
    while not done:
        a, _ = policy.predict(obs)
        obs, r, term, trunc, _ = env.step(a)
        ret += float(r)
        done = term or trunc
    return ret


@pytest.fixture(scope="module")
def small(trial):
    return trajopt.optimize(_env(trial), knots=2, population=6, generations=3, restarts=2, seed=1)


def test_optimized_return_is_the_env_return_of_its_replay_to_the_bit(trial, small):
    assert small.actions.shape == (250, 3) and small.actions.dtype == np.float32
    assert np.all(np.abs(small.actions) <= 1.0)
    assert _episode_return(_env(trial), small.policy()) == small.episode_return
    assert small.episode_return == max(small.restart_returns)
    assert small.evaluations == 2 * 6 * 4
    assert all(b >= a for a, b in zip(small.history, small.history[1:]))


def test_trajopt_is_deterministic_for_a_seed(trial, small):
    again = trajopt.optimize(_env(trial), knots=2, population=6, generations=3, restarts=2, seed=1)
    other = trajopt.optimize(_env(trial), knots=2, population=6, generations=3, restarts=2, seed=2)
    assert again.x == small.x and np.array_equal(again.actions, small.actions)
    assert other.x != small.x


def test_trajopt_keeps_the_action_mapping_it_optimized_under(trial):
    env = _env(trial, max_excitation=(0.4, 0.1))
    res = trajopt.optimize(env, knots=1, population=4, generations=1, restarts=1, seed=0)
    pol = res.policy()
    assert pol.env_kwargs == {"max_excitation": (0.4, 0.1)}
    assert _episode_return(_env(trial, max_excitation=(0.4, 0.1)), pol) == res.episode_return


def test_trajopt_beats_the_zero_controller(trial):
    res = trajopt.optimize(_env(trial), knots=3, population=12, generations=6, restarts=1, seed=0)
    zero = _episode_return(_env(trial), type("Z", (), {"predict": lambda self, o: (np.array([0, -1, -1], np.float32), None)})())
    assert res.episode_return > zero + 50.0, (res.episode_return, zero)


def test_trajopt_refuses_bad_arguments(trial):
    env = _env(trial)
    with pytest.raises(ft.InputError, match="knots"):
        trajopt.optimize(env, knots=0)
    with pytest.raises(ft.InputError, match="bounds"):
        trajopt.optimize(env, knots=1, population=4, generations=0, lower=(-2.0, -1.0, -1.0))
    with pytest.raises(ft.InputError, match="trial"):
        trajopt.optimize(env, trial="nope")
    with pytest.raises(ft.InputError, match="normalized"):
        trajopt.optimize(_env(trial, action_mode="raw"), knots=1, population=4, generations=0)
    with pytest.raises(ft.InputError, match="TongueTrack"):
        trajopt.optimize(gym.make("frogtongue/PreyStrike-v0"))
