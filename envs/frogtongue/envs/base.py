"""The single-environment base class: a Gymnasium ``Env`` over a native batch of one."""

from __future__ import annotations

import copy
from typing import Optional

import gymnasium as gym
import numpy as np

from .. import _checks
from ..errors import InputError
from ._core import BatchDriver, EnvSetup, check_action, serialized


class FrogtongueEnv(gym.Env):
    """Common machinery of ``TongueTrackEnv`` and ``PreyStrikeEnv`` (see their docstrings).

    The environment is a native batch of one plant: stepping, observation, reward and
    termination run in Rust (the GIL released), so a vector env of N plants gives, bit for bit,
    what N of these seeded alike give.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1000}

    def __init__(self, setup: EnvSetup, init_kwargs: dict, render_mode: Optional[str],
                 render_width: int, render_height: int) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"render_mode: must be None or one of {self.metadata['render_modes']}, got {_checks.plain(render_mode)} "
                             "(human rendering: gymnasium.make(..., render_mode='human') wraps rgb_array frames)")
        for name, v in (("render_width", render_width), ("render_height", render_height)):
            if _checks.integer(name, v, minimum=16) > 4096:
                raise InputError(f"{name}: expected an integer in [16, 4096], got {v}")
        self._init_kwargs = dict(init_kwargs, render_mode=render_mode, render_width=render_width,
                                 render_height=render_height)
        self._setup = setup
        self._driver = BatchDriver(setup, 1)
        self.observation_space = self._driver.observation_space
        self.action_space = self._driver.action_space
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.render_height = int(render_height)
        self.metadata = dict(type(self).metadata, render_fps=int(round(1.0 / setup.control_dt_s)))
        self._obs = self._driver.obs
        self._actions = self._driver.actions
        self._info = self._driver.info
        self._driver.record_trails = render_mode is not None

    # -- the Gymnasium API -------------------------------------------------------------------
    @serialized
    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        info = self._driver.reset_env(0, self.np_random, options)
        return self._obs[0].copy(), info

    @serialized
    def step(self, action):
        if not self._driver.was_reset[0]:
            raise gym.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
        self._actions[0] = check_action(action, (3,))
        self._driver.native.step()
        self._driver.after_step()
        info = self._driver.step_info(0)
        return (self._obs[0].copy(), float(self._driver.reward[0]), bool(self._driver.terminated[0]),
                bool(self._driver.truncated[0]), info)

    @serialized
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if not self._driver.was_reset[0]:
            raise gym.error.ResetNeeded("Cannot call env.render() before calling env.reset()")
        return self._driver.render(0, self.render_width, self.render_height)

    def close(self) -> None:
        pass

    # -- extras ------------------------------------------------------------------------------
    @property
    def observation_structure(self) -> dict:
        """Name -> index of every observation entry (the docstring's table, by name)."""
        return self._driver.observation_structure

    def obs_dict(self) -> dict:
        """The current observation by name (floats)."""
        return dict(zip(self.observation_structure, self._obs[0].tolist()))

    @property
    def reward_terms(self) -> tuple:
        """The ``info`` keys of the weighted reward terms; the reward is their sum."""
        return self._driver.reward_terms

    @property
    def control_dt_s(self) -> float:
        return self._setup.control_dt_s

    @property
    def plant(self):
        """The :class:`~frogtongue.Plant` of the current episode (domain-randomized if so)."""
        from ..plant import Plant

        if not self._driver.was_reset[0]:
            raise gym.error.ResetNeeded("the plant of an episode exists after env.reset()")
        return Plant(self._driver.native.episode_plant(0))

    @serialized
    def get_state(self) -> dict:
        """A snapshot of the episode (plant state, step, what was drawn at reset) as plain data.

        ``set_state`` of it continues the episode exactly; the RNG is not part of it (nothing is
        random between resets). Pickling the env also keeps the RNG.
        """
        if not self._driver.was_reset[0]:
            raise gym.error.ResetNeeded("get_state() needs a reset environment")
        return self._driver.get_state(0)

    @serialized
    def set_state(self, state: dict) -> np.ndarray:
        """Restore a :meth:`get_state` snapshot; returns the observation there."""
        self._driver.set_state(0, state)
        return self._obs[0].copy()

    # -- pickling ----------------------------------------------------------------------------
    def __getstate__(self) -> dict:
        rng = self._np_random
        return {
            "init": self._init_kwargs,
            "rng": None if rng is None else copy.deepcopy(rng.bit_generator.state),
            "rng_seed": self._np_random_seed,
            "episode": self.get_state() if self._driver.was_reset[0] else None,
            "trail": list(self._driver.trails[0]),
            "spec": self.spec,
        }

    def __setstate__(self, state: dict) -> None:
        type(self).__init__(self, **state["init"])
        if state["rng"] is not None:
            self._np_random = np.random.Generator(np.random.PCG64())
            self._np_random.bit_generator.state = state["rng"]
            self._np_random_seed = state["rng_seed"]
        if state["episode"] is not None:
            self.set_state(state["episode"])
            self._driver.trails[0] = list(state["trail"])
        self.spec = state["spec"]
