"""A stable-baselines3 ``VecEnv`` over the native batch (``pip install frogtongue[sb3]``).

:class:`FrogtongueSB3VecEnv` steps N plants in one Rust batch (parallel, GIL released) and speaks
SB3's protocol, which differs from Gymnasium's vector API:

* same-step reset: when env i terminates or truncates, ``step_wait`` returns the first observation
  of its next episode, with ``infos[i]["terminal_observation"]`` (the last one) and
  ``infos[i]["TimeLimit.truncated"] = truncated and not terminated`` (set on every step, as
  ``DummyVecEnv`` does, so PPO/SAC bootstrap at the reference's end, not at a real
  termination); the reset info lands in ``reset_infos[i]``;
* ``seed(s)`` makes env i use ``s + i`` at the next ``reset()``; ``set_options`` likewise;
* ``get_attr``/``set_attr``/``env_method`` act on per-env views (:class:`EnvView`) that offer
  the single env's extras: ``get_state``/``set_state``, ``render``, ``obs_dict``, ``plant``,
  ``observation_structure``, ``reward_terms``, ``control_dt_s``, ``render_mode`` ... ``set_attr``
  sets an attribute on the view (the env configuration is fixed at construction).

It composes with ``VecMonitor`` and ``VecNormalize``::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    from frogtongue.sb3 import FrogtongueSB3VecEnv

    venv = VecNormalize(VecMonitor(FrogtongueSB3VecEnv("frogtongue/TongueTrack-v0", num_envs=8)))
    PPO("MlpPolicy", venv, device="cpu").learn(100_000)

Env i of the adapter seeded with ``s`` gives, bit for bit, what a ``DummyVecEnv`` of single
``gymnasium.make(id)`` envs seeded with ``s`` gives.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from . import _checks
from .envs._core import BatchDriver, capture_setup, check_action, prey_setup, track_setup
from .errors import InputError

__all__ = ["FrogtongueSB3VecEnv", "EnvView"]


def _setup_for(env_id: str, kwargs: dict):
    from .envs.prey_strike import PreyStrikeEnv
    from .envs.tongue_track import TongueTrackEnv
    from .envs.vector import _bind

    import gymnasium

    name = env_id.split(":")[-1]
    from .envs import ENV_IDS

    if name not in ENV_IDS:
        raise InputError(f"env_id: expected one of {', '.join(repr(i) for i in ENV_IDS)}, got {env_id!r}")
    # The registered kwargs (the version's plant family) first, then the caller's.
    kwargs = {**gymnasium.spec(name).kwargs, **kwargs}
    if "TongueTrack" in name:
        kw = _bind(TongueTrackEnv, kwargs)
        return track_setup(kw), kw
    if "PreyCapture" in name:
        from .envs.prey_capture import PreyCaptureEnv

        kw = _bind(PreyCaptureEnv, kwargs)
        return capture_setup(kw), kw
    kw = _bind(PreyStrikeEnv, kwargs)
    return prey_setup(kw), kw


class EnvView:
    """Env ``index`` of a :class:`FrogtongueSB3VecEnv`, as ``get_attr``/``env_method`` see it."""

    def __init__(self, venv: "FrogtongueSB3VecEnv", index: int) -> None:
        self._venv = venv
        self.index = index

    @property
    def render_mode(self) -> Optional[str]:
        return self._venv._render_mode

    @property
    def observation_space(self):
        return self._venv.observation_space

    @property
    def action_space(self):
        return self._venv.action_space

    @property
    def observation_structure(self) -> dict:
        return self._venv._driver.observation_structure

    @property
    def reward_terms(self) -> tuple:
        return self._venv._driver.reward_terms

    @property
    def control_dt_s(self) -> float:
        return self._venv._driver.setup.control_dt_s

    @property
    def plant(self):
        from .plant import Plant

        return Plant(self._venv._driver.native.episode_plant(self.index))

    def obs_dict(self) -> dict:
        return dict(zip(self.observation_structure, self._venv._driver.obs[self.index].tolist()))

    def get_state(self) -> dict:
        return self._venv._driver.get_state(self.index)

    def set_state(self, state: dict) -> np.ndarray:
        self._venv._driver.set_state(self.index, state)
        return self._venv._driver.obs[self.index].copy()

    def render(self) -> Optional[np.ndarray]:
        v = self._venv
        if v._render_mode != "rgb_array":
            return None
        return v._driver.render(self.index, v._render_width, v._render_height)


class FrogtongueSB3VecEnv(VecEnv):
    """N frogtongue envs in one native batch, as an SB3 ``VecEnv`` (see the module docstring).

    ``env_id`` is any registered ``frogtongue/`` id (``frogtongue.envs.ENV_IDS``); the keyword
    arguments are the single env's.
    """

    def __init__(self, env_id: str = "frogtongue/TongueTrack-v0", num_envs: int = 1, *,
                 num_threads: Optional[int] = None, render_mode: Optional[str] = None,
                 render_width: int = 480, render_height: int = 360, **kwargs: Any) -> None:
        num_envs = _checks.integer("num_envs", num_envs, minimum=1)
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"render_mode: must be None or 'rgb_array', got {_checks.plain(render_mode)}")
        setup, self._init_kwargs = _setup_for(env_id, kwargs)
        self.env_id = env_id
        self._driver = BatchDriver(setup, int(num_envs), num_threads)
        self._driver.record_trails = render_mode is not None
        self._render_mode = render_mode
        self._render_width, self._render_height = int(render_width), int(render_height)
        self._views = [EnvView(self, i) for i in range(int(num_envs))]
        self._rngs: list = [None] * int(num_envs)
        self._actions = self._driver.actions
        super().__init__(int(num_envs), self._driver.observation_space, self._driver.action_space)

    # -- VecEnv ------------------------------------------------------------------------------
    def reset(self):
        d = self._driver
        for i in range(self.num_envs):
            seed = self._seeds[i]
            if seed is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seed)
            self.reset_infos[i] = d.reset_env(i, self._rngs[i], self._options[i] or None)
        self._reset_seeds()
        self._reset_options()
        return d.obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions[...] = check_action(actions, (self.num_envs, 3), "actions")

    def step_wait(self):
        d = self._driver
        if not d.was_reset.all():
            raise RuntimeError("reset() must be called before step()")
        d.native.step(False)
        d.after_step()
        term, trunc = d.terminated, d.truncated
        dones = term | trunc
        infos = [d.step_info(i) for i in range(self.num_envs)]
        time_limit = (trunc & ~term).tolist()
        for i in range(self.num_envs):
            # Set on every step, as DummyVecEnv does (True only at a time limit).
            infos[i]["TimeLimit.truncated"] = time_limit[i]
        rewards = d.reward.astype(np.float32)
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = d.obs[i].copy()
            self.reset_infos[i] = d.reset_env(int(i), self._rngs[i], None)
        return d.obs.copy(), rewards, dones, infos

    # -- For wrappers that steer episodes (agents.restarts) ------------------------------------
    @property
    def batch(self) -> BatchDriver:
        """The native batch behind the adapter: per env, its control step since the reset
        (``step_of_env``), its reference trial's index (``trial_of_env``; ``setup.trials`` and
        ``setup.reference_targets`` by that index), its tongue tip (``tip(i)``), ``get_state(i)``
        and the observations (``obs``). Read it; step and reset through the VecEnv."""
        return self._driver

    def reset_generator(self, i: int) -> Optional[np.random.Generator]:
        """Env ``i``'s own reset generator (None before its first reset): a wrapper's draws about
        env i's episodes come from it, so they follow the env's seed."""
        return self._rngs[i]

    def restart_from(self, i: int, state: dict) -> np.ndarray:
        """Continue env ``i``'s new episode from ``state`` (a ``get_state`` snapshot of a tracking
        env) instead of where its reset put it. Call it right after the reset (SB3's reset in
        ``step_wait``, or ``reset()``). Its reset info gets the snapshot's ``trial_id`` and
        ``sim_time_s`` and ``restarted: True``. Returns its observation."""
        d = self._driver
        d.set_state(i, state)
        ref = d.trial_of_env[i]
        s = d.setup
        info = dict(self.reset_infos[i])
        info["trial_id"] = s.trials[ref].id
        info["sim_time_s"] = float(s.reference_start_s[ref] + int(state["step"]) * s.control_dt_s)
        info["restarted"] = True
        self.reset_infos[i] = info
        return d.obs[i].copy()

    def close(self) -> None:
        pass

    def get_images(self) -> Sequence[Optional[np.ndarray]]:
        return [v.render() for v in self._views]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list:
        return [getattr(self._views[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            setattr(self._views[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list:
        return [getattr(self._views[i], method_name)(*method_args, **method_kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices: VecEnvIndices = None) -> list:
        return [False for _ in self._get_indices(indices)]
