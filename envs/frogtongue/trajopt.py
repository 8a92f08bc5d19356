"""The best open-loop control of a tracking episode (trajectory optimization, in Rust).

:func:`optimize` searches free-form open-loop inputs — jaw torque, GG and HG excitation, each a
profile through ``knots`` free knots (a time in [0, 1] of the episode and a value within the
action bounds; linear between them in time order, the end values held outside, so two knots
close in time make a step) — for the largest episode return of a TongueTrack env on one trial. Every candidate is rolled out by
the env's own native step (``frogtongue::trajopt``: the same reward, action mapping and plant
the learned controllers meet), a whole differential-evolution population as one batch of envs
stepped in parallel with the GIL released; ``restarts`` independent seeded runs, best kept. The
same seed gives the same controls on any thread count.

With ``base`` (an action sequence in the env's action space, normalized or raw: e.g. the
open-loop EMG fit's inputs as :class:`agents.openloop.OpenLoopEMGPolicy` sends them) the knot
profiles are **residuals** added to it (knot values are fractions of each channel's action-box
width, the sum clipped to the box; where the residual is zero the base action passes unchanged):
every restart starts from the zero residual (the base to the bit) and members within
``init_spread`` of the bounds around it, and DE keeps the best member, so the result never
returns less than the base (:attr:`TrajoptResult.base_return`).

The result replays as a policy (:meth:`TrajoptResult.policy`): stepped through an env made with
the same arguments, its return equals :attr:`TrajoptResult.episode_return` to the bit.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Optional, Sequence

import numpy as np

from . import _checks
from .errors import InputError

__all__ = ["TrajoptResult", "TrajoptPolicy", "optimize", "DEFAULTS"]

#: Default budget: 8 free knots per channel, 2 restarts of a 32 × 60 differential evolution
#: (3,904 rollouts). The trajopt row of agents.compare sets its own (``BUDGETS``: a residual on
#: the open-loop fit, 2 restarts × 16 × 121).
DEFAULTS = {"knots": 8, "population": 32, "generations": 60, "restarts": 2}


class TrajoptPolicy:
    """An action sequence as a stateless policy with SB3's ``predict`` signature: the step index
    is ``round(phase · n_steps)``, read from the observation's ``phase`` entry."""

    def __init__(self, actions: np.ndarray, phase_index: int, env_kwargs: Optional[dict] = None,
                 action_mode: str = "normalized") -> None:
        self.actions = np.asarray(actions, dtype=np.float32)
        self.n_steps = len(self.actions)
        self.phase_index = int(phase_index)
        #: Env arguments the actions were optimized under (e.g. ``max_excitation``).
        self.env_kwargs = dict(env_kwargs or {})
        #: The action space of :attr:`actions` (``"normalized"`` or ``"raw"``): replay through an env of that mode.
        self.action_mode = action_mode

    def action_at(self, k: int) -> np.ndarray:
        return self.actions[min(max(int(k), 0), self.n_steps - 1)]

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float32)
        if obs.ndim == 1:
            return self.action_at(round(float(obs[self.phase_index]) * self.n_steps)), None
        return np.stack([self.action_at(round(float(o[self.phase_index]) * self.n_steps)) for o in obs]), None


@dataclasses.dataclass
class TrajoptResult:
    """Optimized open-loop controls of one trial: per-step normalized actions and their return."""

    trial_id: str
    actions: np.ndarray
    episode_return: float
    x: list
    history: list
    restart_returns: list
    evaluations: int
    elapsed_s: float
    phase_index: int
    settings: dict
    #: With ``base``: the base's own return (the zero residual); else None.
    base_return: Optional[float] = None

    def policy(self) -> TrajoptPolicy:
        return TrajoptPolicy(self.actions, self.phase_index, self.settings.get("env_kwargs"),
                             self.settings.get("action_mode", "normalized"))

    def to_dict(self) -> dict:
        return {"trial": self.trial_id, "return": self.episode_return, "base_return": self.base_return,
                "actions": self.actions.tolist(), "x": self.x, "history": self.history,
                "restart_returns": self.restart_returns, "evaluations": self.evaluations, "elapsed_s": self.elapsed_s,
                "settings": self.settings}


class _Progress:
    def __init__(self, label: str, enabled: bool) -> None:
        self.label, self.enabled, self.t0 = label, enabled, time.perf_counter()

    def __call__(self, generation: int, total: int, best: float) -> None:
        if not self.enabled:
            return
        import sys

        sys.stderr.write(f"\r{self.label} {generation}/{total} best return {best:.2f} "
                         f"{time.perf_counter() - self.t0:5.1f} s")
        if generation >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def optimize(env: Any, trial: Any = None, *, knots: int = DEFAULTS["knots"],
             population: int = DEFAULTS["population"], generations: int = DEFAULTS["generations"],
             restarts: int = DEFAULTS["restarts"], seed: int = 0, mutation: float = 0.7, crossover: float = 0.9,
             lower: Sequence[float] = (-1.0, -1.0, -1.0), upper: Sequence[float] = (1.0, 1.0, 1.0),
             base: Optional[np.ndarray] = None, init_spread: float = 1.0,
             progress: bool = False) -> TrajoptResult:
    """Optimize open-loop controls for ``trial`` (an id or index among ``env``'s trials; default:
    its only trial) of a TongueTrack ``env`` (normalized actions; with ``base``, normalized or raw).
    ``lower``/``upper``: per-channel bounds ``[torque, GG, HG]`` of the knot values, within [-1, 1]
    (with ``base``: of the residual, as fractions of the channel's action-box width; they must
    contain 0). ``base``: ``(n_steps, 3)`` actions of the trial's episode in the env's action
    space. ``init_spread`` in (0, 1]: with ``base``, the initial members' residuals lie within
    ``init_spread`` × the bounds."""
    inner = getattr(env, "unwrapped", env)
    driver = getattr(inner, "_driver", None)
    setup = getattr(inner, "_setup", None)
    if driver is None or setup is None or setup.task != "track":
        raise InputError("env: expected a frogtongue TongueTrack environment")
    ids = setup.trial_ids
    if trial is None:
        if len(ids) != 1:
            raise InputError(f"trial: the env tracks {len(ids)} trials; name one of {ids}")
        ref = 0
    elif isinstance(trial, (int, np.integer)) and not isinstance(trial, bool):
        if not 0 <= int(trial) < len(ids):
            raise InputError(f"trial: index {trial} out of range ({len(ids)} trials)")
        ref = int(trial)
    else:
        tid = getattr(trial, "id", trial)
        if tid not in ids:
            raise InputError(f"trial: unknown trial {_checks.plain(tid)}; trials: {ids}")
        ref = ids.index(tid)
    lo = [_checks.number(f"lower[{j}]", v) for j, v in enumerate(lower)]
    hi = [_checks.number(f"upper[{j}]", v) for j, v in enumerate(upper)]
    if len(lo) != 3 or len(hi) != 3:
        raise InputError("lower, upper: expected 3 values each ([torque, GG, HG])")
    kw = dict(knots=_checks.integer("knots", knots, minimum=1),
              population=_checks.integer("population", population, minimum=4),
              generations=_checks.integer("generations", generations, minimum=0),
              restarts=_checks.integer("restarts", restarts, minimum=1),
              seed=_checks.integer("seed", seed, minimum=0))
    spread = _checks.number("init_spread", init_spread)
    if not 0.0 < spread <= 1.0:
        raise InputError(f"init_spread: must be in (0, 1], got {_checks.plain(init_spread)}")
    base_actions = None
    if base is not None:
        base_actions = np.ascontiguousarray(np.asarray(base, dtype=np.float32))
        if base_actions.ndim != 2 or base_actions.shape[1] != 3:
            raise InputError(f"base: expected an (n_steps, 3) action array, got shape {base_actions.shape}")
    t0 = time.perf_counter()
    with driver.lock:
        out = driver.native.trajopt(ref, kw["knots"], lo, hi, kw["population"], kw["generations"], kw["seed"],
                                    float(mutation), float(crossover), kw["restarts"],
                                    _Progress(f"trajopt {ids[ref]}", progress), base_actions, spread)
    elapsed = time.perf_counter() - t0
    own = getattr(inner, "_init_kwargs", None) or {}
    env_kwargs = {k: own[k] for k in ("max_excitation",) if k in own and tuple(own[k]) != (1.0, 1.0)}
    profile = "piecewise linear through free knots (time, value), normalized actions" if base_actions is None else \
        (f"base actions ({setup.action_mode}) + piecewise-linear residual through free knots (time, fraction of "
         "the channel's action-box width), clipped to the box")
    settings = dict(kw, mutation=mutation, crossover=crossover, lower=lo, upper=hi, env_kwargs=env_kwargs,
                    action_mode=setup.action_mode, init_spread=spread, residual=base_actions is not None,
                    profile=profile,
                    optimizer="differential evolution rand/1/bin, independent seeded restarts, best by return")
    base_return = out.get("base_return")
    return TrajoptResult(trial_id=ids[ref], actions=np.asarray(out["actions"], dtype=np.float32),
                         episode_return=float(out["return"]), x=list(out["x"]), history=list(out["history"]),
                         restart_returns=list(out["restart_returns"]), evaluations=int(out["evaluations"]),
                         elapsed_s=elapsed, phase_index=int(inner.observation_structure["phase"]), settings=settings,
                         base_return=None if base_return is None else float(base_return))
