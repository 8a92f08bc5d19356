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


# Residual mode on TongueTrack-v1 (the comparison's trajopt row): the knot profiles are added to
# the open-loop EMG fit's inputs, so the optimized return is never below that replay's.
TRACK1 = "frogtongue/TongueTrack-v1"


@pytest.fixture(scope="module")
def v1_base():
    """A deliberately poor open-loop fit (tiny budget) of a held-out mouth-plant trial, and the raw
    actions its policy sends with their env return."""
    from agents.compare import sent_actions
    from agents.openloop import OpenLoopEMGPolicy
    from agents.train import trials_by_id
    from frogtongue.fit import fit_trial

    tr = trials_by_id(["L-2_t3"])[0]
    fit = fit_trial(tr, population=8, generations=2, restarts=1, polish_evaluations=0, seed=0, progress=False)
    acts, ret = sent_actions(OpenLoopEMGPolicy(fit, tr), tr, TRACK1)
    return tr, acts, ret


def _raw1(tr):
    return gym.make(TRACK1, trials=[tr], action_mode="raw")


def test_residual_trajopt_never_returns_less_than_the_open_loop_replay_and_replays_to_the_bit(v1_base):
    tr, acts, openloop_return = v1_base
    res = trajopt.optimize(_raw1(tr), knots=4, population=8, generations=6, restarts=2, seed=3,
                           lower=(-0.05,) * 3, upper=(0.05,) * 3, base=acts, init_spread=1.0)
    # The zero residual is the open-loop replay to the bit; every restart keeps at least it.
    assert res.base_return == openloop_return
    assert all(r >= openloop_return for r in res.restart_returns), (res.restart_returns, openloop_return)
    assert res.history[0] >= openloop_return
    # A poor fit leaves room: the residual improves it (this is what can fail if the search is broken).
    assert res.episode_return > openloop_return + 1.0, (res.episode_return, openloop_return)
    assert res.evaluations == 1 + 2 * 8 * 7
    pol = res.policy()
    assert pol.action_mode == "raw" and res.settings["residual"]
    assert _episode_return(_raw1(tr), pol) == res.episode_return
    # The actions stay inside the raw box and differ from the base only by the residual's bounds.
    assert np.all(np.abs(res.actions[:, 0]) <= 1e-4) and np.all(res.actions[:, 1:] >= 0.0)
    assert np.all(res.actions[:, 1:] <= 1.0)
    assert np.all(np.abs(res.actions[:, 1:] - np.clip(acts[:, 1:], 0.0, 1.0)) <= 0.05 + 1e-6)
    again = trajopt.optimize(_raw1(tr), knots=4, population=8, generations=6, restarts=2, seed=3,
                             lower=(-0.05,) * 3, upper=(0.05,) * 3, base=acts, init_spread=1.0)
    assert again.x == res.x and again.episode_return == res.episode_return


def test_residual_trajopt_with_no_generations_is_the_base(v1_base):
    # Residuals as wide as the action box score far below the fit, so with no generations each
    # restart keeps its zero-residual member: the base to the bit.
    tr, acts, openloop_return = v1_base
    res = trajopt.optimize(_raw1(tr), knots=3, population=6, generations=0, restarts=3, seed=0, base=acts)
    assert res.restart_returns == [openloop_return] * 3
    assert np.array_equal(res.actions, acts)


def test_residual_trajopt_refuses_bad_bases(v1_base):
    tr, acts, _ = v1_base
    env = _raw1(tr)
    with pytest.raises(ft.InputError, match="base"):
        trajopt.optimize(env, knots=1, population=4, generations=0, base=acts[:-1])
    with pytest.raises(ft.InputError, match="base"):
        trajopt.optimize(env, knots=1, population=4, generations=0, base=acts[:, :2])
    with pytest.raises(ft.InputError, match="init_spread"):
        trajopt.optimize(env, knots=1, population=4, generations=0, base=acts, init_spread=0.0)
    with pytest.raises(ft.InputError, match="contain 0"):
        trajopt.optimize(env, knots=1, population=4, generations=0, base=acts, lower=(0.1, -1.0, -1.0))
    with pytest.raises(ft.InputError, match="normalized"):
        trajopt.optimize(env, knots=1, population=4, generations=0)
