"""Native vector environments: N plants in one Rust batch, stepped in parallel (rayon, GIL released).

``gymnasium.make_vec("frogtongue/TongueTrack-v0", num_envs=N)`` builds a
:class:`TongueTrackVectorEnv` (the registered ``vector_entry_point``); the keyword arguments are
those of the single env. Semantics are Gymnasium 1.x's:

* ``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP``: the step after an env terminates or
  truncates resets it (its action is ignored; reward 0, both flags False, its info the reset
  info), exactly as ``SyncVectorEnv`` does.
* ``reset(seed=s)`` seeds env i with ``s + i`` (or a list of seeds); each env has its own RNG, so
  env i reproduces, bit for bit, a single env reset with seed ``s + i`` and given the same actions.
* ``reset(options={"reset_mask": m})`` resets only the envs where the boolean mask ``m`` is set.
* ``infos`` is a dict of arrays, each with its ``_key`` mask.

The native batch writes into preallocated numpy buffers; with ``copy=False`` the arrays returned
by ``step``/``reset`` are those buffers themselves (zero copy, overwritten by the next call).
"""

from __future__ import annotations

import inspect
from typing import Any, Optional

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import _checks
from ..errors import InputError
from ._core import BatchDriver, EnvSetup, add_info, capture_setup, check_action, prey_setup, serialized, track_setup

__all__ = ["FrogtongueVectorEnv", "TongueTrackVectorEnv", "PreyStrikeVectorEnv"]


class FrogtongueVectorEnv(VectorEnv):
    """A Gymnasium ``VectorEnv`` over a native batch (see the module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"], "render_fps": 1000}

    def __init__(self, setup: EnvSetup, init_kwargs: dict, num_envs: int, *, copy: bool = True,
                 num_threads: Optional[int] = None, render_mode: Optional[str] = None,
                 render_width: int = 480, render_height: int = 360) -> None:
        num_envs = _checks.integer("num_envs", num_envs, minimum=1)
        if num_threads is not None:
            num_threads = _checks.integer("num_threads", num_threads, minimum=1)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"render_mode: must be None or 'rgb_array', got {_checks.plain(render_mode)}")
        self._init_kwargs = dict(init_kwargs)
        self._num_threads = None if num_threads is None else int(num_threads)
        self._setup = setup
        self._driver = BatchDriver(setup, int(num_envs), None if num_threads is None else int(num_threads))
        self._driver.record_trails = render_mode is not None
        self.num_envs = int(num_envs)
        self.copy = bool(copy)
        self.render_mode = render_mode
        self.render_width, self.render_height = int(render_width), int(render_height)
        self.metadata = dict(type(self).metadata, render_fps=int(round(1.0 / setup.control_dt_s)))
        self.single_observation_space = self._driver.observation_space
        self.single_action_space = self._driver.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._act = self._driver.actions
        self._active = self._driver.active

    # -- the Gymnasium VectorEnv API ---------------------------------------------------------
    @serialized
    def reset(self, *, seed: Any = None, options: Optional[dict] = None):
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"If seeds are passed as a list the length must match num_envs={n} but got length={len(seeds)}.")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            if not isinstance(mask, np.ndarray):
                raise TypeError(f"`options['reset_mask']` must be a numpy array, got {type(mask)}")
            if mask.shape != (n,):
                raise ValueError(f"`options['reset_mask']` must have shape `({n},)`, got {mask.shape}")
            if mask.dtype != np.bool_:
                raise TypeError(f"`options['reset_mask']` must have `dtype=np.bool_`, got {mask.dtype}")
            if not mask.any():
                raise ValueError("`options['reset_mask']` must contain a boolean array with at least one True value")
        infos: dict = {}
        for i in np.flatnonzero(mask):
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
            infos = add_info(infos, self._driver.reset_env(int(i), self._rngs[i], options), int(i), n)
        self._autoreset[mask] = False
        return self._out(self._driver.obs), infos

    @serialized
    def step(self, actions):
        d = self._driver
        a = check_action(actions, (self.num_envs, 3), "actions")
        if not d.was_reset.all():
            raise RuntimeError("reset() must be called before step()")
        self._act[...] = a
        resetting = self._autoreset
        if resetting.any():
            stepped = ~resetting
            reset_infos: dict = {}
            for i in np.flatnonzero(resetting):
                reset_infos = add_info(reset_infos, d.reset_env(int(i), self._rngs[i], None), int(i), self.num_envs)
            if stepped.any():
                self._active[...] = stepped
                d.native.step(True)
                d.after_step(stepped)
            d.reward[resetting] = 0.0
            d.terminated[resetting] = False
            d.truncated[resetting] = False
            infos = d.vector_step_info(stepped)
            for k, v in reset_infos.items():
                if k.startswith("_"):
                    continue
                if k in infos:
                    infos[k] = infos[k].copy()
                    infos[k][resetting] = v[resetting]
                    infos[f"_{k}"] = infos[f"_{k}"] | reset_infos[f"_{k}"]
                else:
                    infos[k], infos[f"_{k}"] = v, reset_infos[f"_{k}"]
        else:
            d.native.step(False)
            d.after_step()
            infos = d.vector_step_info()
        self._autoreset = d.terminated | d.truncated
        return (self._out(d.obs), d.reward.copy(), d.terminated.copy(), d.truncated.copy(), infos)

    @serialized
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._driver.render(i, self.render_width, self.render_height) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        pass

    # -- extras ------------------------------------------------------------------------------
    def _out(self, buf: np.ndarray) -> np.ndarray:
        return buf.copy() if self.copy else buf

    @property
    def observation_structure(self) -> dict:
        return self._driver.observation_structure

    @property
    def reward_terms(self) -> tuple:
        return self._driver.reward_terms

    @serialized
    def get_state(self, i: int) -> dict:
        """A snapshot of env ``i``'s episode (as the single env's ``get_state``)."""
        return self._driver.get_state(int(i))

    @serialized
    def set_state(self, i: int, state: dict) -> np.ndarray:
        """Restore env ``i`` from a snapshot; returns its observation."""
        self._driver.set_state(int(i), state)
        self._autoreset[int(i)] = False
        return self._driver.obs[int(i)].copy()

    def __getstate__(self) -> dict:
        return {
            "init": self._init_kwargs,
            "ctor": dict(num_envs=self.num_envs, copy=self.copy, num_threads=self._num_threads, render_mode=self.render_mode,
                         render_width=self.render_width, render_height=self.render_height),
            "rngs": [None if r is None else r.bit_generator.state for r in self._rngs],
            "episodes": [self.get_state(i) if self._driver.was_reset[i] else None for i in range(self.num_envs)],
            "autoreset": self._autoreset.copy(),
            "spec": getattr(self, "spec", None),
        }

    def __setstate__(self, state: dict) -> None:
        type(self).__init__(self, **state["ctor"], **state["init"])
        for i, (r, ep) in enumerate(zip(state["rngs"], state["episodes"])):
            if r is not None:
                self._rngs[i] = np.random.Generator(np.random.PCG64())
                self._rngs[i].bit_generator.state = r
            if ep is not None:
                self._driver.set_state(i, ep)
        self._autoreset = state["autoreset"].copy()
        self.spec = state["spec"]


def _bind(single_cls, kwargs: dict) -> dict:
    """The single env's keyword arguments with its defaults filled in (one source of defaults)."""
    sig = inspect.signature(single_cls.__init__)
    names = [p for p in sig.parameters if p not in ("self", "render_mode", "render_width", "render_height")]
    unknown = set(kwargs) - set(names)
    if unknown:
        raise TypeError(f"{single_cls.__name__}: unexpected keyword argument(s) {sorted(unknown)}")
    out = {k: sig.parameters[k].default for k in names}
    out.update(kwargs)
    if "lookahead_s" in out:
        out["lookahead_s"] = tuple(out["lookahead_s"])
    return out


class TongueTrackVectorEnv(FrogtongueVectorEnv):
    """N ``TongueTrack-v0`` plants in one native batch; keyword arguments as :class:`TongueTrackEnv`."""

    def __init__(self, num_envs: int = 1, *, copy: bool = True, num_threads: Optional[int] = None,
                 render_mode: Optional[str] = None, render_width: int = 480, render_height: int = 360,
                 **kwargs: Any) -> None:
        from .tongue_track import TongueTrackEnv

        kw = _bind(TongueTrackEnv, kwargs)
        super().__init__(track_setup(kw), kw, num_envs, copy=copy, num_threads=num_threads,
                         render_mode=render_mode, render_width=render_width, render_height=render_height)

    @property
    def trial_ids(self) -> list:
        return self._setup.trial_ids


class PreyStrikeVectorEnv(FrogtongueVectorEnv):
    """N ``PreyStrike-v0`` plants in one native batch; keyword arguments as :class:`PreyStrikeEnv`."""

    def __init__(self, num_envs: int = 1, *, copy: bool = True, num_threads: Optional[int] = None,
                 render_mode: Optional[str] = None, render_width: int = 480, render_height: int = 360,
                 **kwargs: Any) -> None:
        from .prey_strike import PreyStrikeEnv

        kw = _bind(PreyStrikeEnv, kwargs)
        super().__init__(prey_setup(kw), kw, num_envs, copy=copy, num_threads=num_threads,
                         render_mode=render_mode, render_width=render_width, render_height=render_height)


class PreyCaptureVectorEnv(FrogtongueVectorEnv):
    """N ``PreyCapture-v0`` plants in one native batch; keyword arguments as :class:`PreyCaptureEnv`."""

    def __init__(self, num_envs: int = 1, *, copy: bool = True, num_threads: Optional[int] = None,
                 render_mode: Optional[str] = None, render_width: int = 480, render_height: int = 360,
                 **kwargs: Any) -> None:
        from .prey_capture import PreyCaptureEnv

        kw = _bind(PreyCaptureEnv, kwargs)
        super().__init__(capture_setup(kw), kw, num_envs, copy=copy, num_threads=num_threads,
                         render_mode=render_mode, render_width=render_width, render_height=render_height)
