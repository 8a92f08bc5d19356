"""Property tests of actions: any float32 array (any shape; NaN, ±inf, subnormals, ±1e38, ±float32
max) sent to every registered frogtongue environment, single and vectorized, gives the documented
clip or ``InputError``; never a crash and never a non-finite observation.

"The documented clip" (docs/envs.md): an action outside the box acts exactly as the action clipped
to the box, so each env is stepped beside a twin (same seed) that receives ``np.clip(action, low,
high)`` and the two must agree bit for bit; a NaN in a stepped row and a wrong shape are
``InputError``. Environments come from the Gymnasium registry (every id starting with
``frogtongue/``), so new ones are covered when they are registered.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, strategies as st
from hypothesis.extra import numpy as hnp

import frogtongue  # noqa: F401  (registers the environments)
from frogtongue import InputError

ENV_IDS = sorted(i for i in gym.registry if i.startswith("frogtongue/"))
N_VEC = 3

# As the float32 values they are (1e38 and 1e-45 are not float32 numbers, so their float32 neighbours:
# hypothesis rejects an array element that changes when stored).
SPECIAL = [float(np.float32(v)) for v in (np.nan, np.inf, -np.inf, 1e38, -1e38, np.finfo(np.float32).max,
                                          -np.finfo(np.float32).max, np.finfo(np.float32).tiny, 1e-45, -1e-45,
                                          0.0, -0.0, 1.0, -1.0, 2.0, -2.0, 0.5)]
FLOATS32 = st.one_of(st.sampled_from(SPECIAL), st.floats(width=32, allow_nan=True, allow_infinity=True,
                                                         allow_subnormal=True))

_single: dict = {}
_vector: dict = {}


def single_pair(env_id):
    if env_id not in _single:
        _single[env_id] = tuple(gym.make(env_id, disable_env_checker=True) for _ in range(2))
    return _single[env_id]


def vector_pair(env_id):
    if env_id not in _vector:
        _vector[env_id] = tuple(gym.make_vec(env_id, num_envs=N_VEC) for _ in range(2))
    return _vector[env_id]


def bits_equal(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(bits_equal(a[k], b[k]) for k in a)
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def actions_of_shape(shape):
    return hnp.arrays(np.float32, shape, elements=FLOATS32)


ANY_SHAPE = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)


@pytest.mark.parametrize("env_id", ENV_IDS)
@given(seed=st.integers(0, 2**31 - 1), steps=st.lists(st.one_of(actions_of_shape((3,)), actions_of_shape(ANY_SHAPE)),
                                                        min_size=1, max_size=4))
def test_single_env_clips_any_action_or_raises_input_error(env_id, seed, steps):
    env, twin = single_pair(env_id)
    box = env.action_space
    obs, _ = env.reset(seed=seed)
    twin.reset(seed=seed)
    assert np.isfinite(obs).all()
    for a in steps:
        if a.shape != (3,) or np.isnan(a).any():
            with pytest.raises(InputError):
                env.step(a)
            continue
        out = env.step(a)
        want = twin.step(np.clip(a, box.low, box.high))
        assert all(bits_equal(x, y) for x, y in zip(out, want)), (a, out, want)
        obs, reward, terminated, truncated, info = out
        assert np.isfinite(obs).all() and np.isfinite(reward), (a, obs, reward)
        if terminated or truncated:
            env.reset(seed=seed)
            twin.reset(seed=seed)


@pytest.mark.parametrize("env_id", ENV_IDS)
@given(seed=st.integers(0, 2**31 - 1),
       steps=st.lists(st.one_of(actions_of_shape((N_VEC, 3)), actions_of_shape(ANY_SHAPE)), min_size=1, max_size=4))
def test_vector_env_clips_any_action_or_raises_input_error(env_id, seed, steps):
    envs, twin = vector_pair(env_id)
    box = envs.single_action_space
    obs, _ = envs.reset(seed=seed)
    twin.reset(seed=seed)
    assert np.isfinite(obs).all()
    done = np.zeros(N_VEC, dtype=bool)  # envs that reset (and ignore their action) at the next step
    for a in steps:
        if a.shape != (N_VEC, 3) or (np.isnan(a).any(axis=1) & ~done).any():
            with pytest.raises(InputError):
                envs.step(a)
            continue
        out = envs.step(a)
        want = twin.step(np.clip(a, box.low, box.high))
        assert all(bits_equal(x, y) for x, y in zip(out, want)), (a, out, want)
        obs, reward, terminated, truncated, _info = out
        assert np.isfinite(obs).all() and np.isfinite(reward).all(), (a, obs, reward)
        done = terminated | truncated


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_float64_actions_beyond_float32_clip_without_a_warning(env_id):
    env, twin = single_pair(env_id)
    env.reset(seed=1)
    twin.reset(seed=1)
    box = env.action_space
    out = env.step(np.array([1e39, -1e300, 1e39]))
    want = twin.step(np.array([box.high[0], box.low[1], box.high[2]], dtype=np.float32))
    assert all(bits_equal(x, y) for x, y in zip(out, want))


def test_a_nan_action_names_the_entry():
    env, _ = single_pair(ENV_IDS[0])
    env.reset(seed=0)
    with pytest.raises(InputError, match=r"action\[1\] \(GG excitation\) is NaN"):
        env.step(np.array([0.0, np.nan, 0.0], dtype=np.float32))
