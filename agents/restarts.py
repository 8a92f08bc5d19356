"""Training restarts from the policy's own failed retractions (Go-Explore style).

A PPO policy that loses a held-out strike on TongueTrack-v1 does it one way (docs/policies.md,
"Covering the way back"): the jaw closes on a tongue that is still out and stalls half open, and
the policy never lets go. It rarely visits such states on its training trials, so it has no
practice at getting out of them.

:class:`OwnStateRestarts` makes training visit them. It watches the training envs and keeps a FIFO
buffer of snapshots (``get_state``) of the states it is after; when an env's episode ends, the
next one restarts, with some probability, from a buffered snapshot instead of at rest. This is the
"return, then explore" of Go-Explore (Ecoffet et al. 2021, Nature 590:580), with the cells
replaced by one kind of state named in advance.

The states: at a control step inside ``window_s`` (seconds after the reference's start), the
tongue tip is farther from the reference's starting tip than the reference's own tip is, by more
than ``excess_m``: the tongue is still out where the reference has pulled it back.

It is the ``own_state_restarts`` key of an RL-Zoo config entry (:func:`agents.train.train`)::

    own_state_restarts: {probability: 0.1, excess_m: 0.004, window_s: [0.12, 0.21],
               snapshot_probability: 0.2, buffer: 256}

Only the training envs restart; evaluation (and so the choice of the best policy) plays every
episode from rest. Deterministic: the snapshot draws come from a generator seeded with the run's
seed (+ :data:`SNAPSHOT_STREAM`), the restart draws from each env's own reset generator, taken
only when the buffer holds a snapshot and the probability is above 0 (so at 0 the episodes are the
unwrapped env's, bit for bit).
"""

from __future__ import annotations

import collections
import math
from typing import Mapping, Optional

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

__all__ = ["RESTARTS_KEY", "SNAPSHOT_STREAM", "DEFAULTS", "parse_spec", "OwnStateRestarts"]

#: The key of an RL-Zoo config entry (or an override) that turns the restarts on (``restarts`` alone
#: would read as the fitter's).
RESTARTS_KEY = "own_state_restarts"
#: Added to the run's seed to seed the snapshot draws.
SNAPSHOT_STREAM = 12345
#: The settings an ``own_state_restarts`` entry may give, with their defaults.
DEFAULTS = {"probability": 0.1, "excess_m": 0.004, "window_s": [0.12, 0.21], "snapshot_probability": 0.2,
            "buffer": 256}


def _fraction(name: str, v) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        x = math.nan
    if not (isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 <= x <= 1.0):
        raise ValueError(f"own_state_restarts.{name}: a probability in [0, 1], got {v!r}")
    return x


def parse_spec(spec) -> Optional[dict]:
    """Check an ``own_state_restarts`` config entry (a mapping of :data:`DEFAULTS` keys, or true for
    the defaults); returns the full settings, or None for none/false."""
    if spec is None or spec is False:
        return None
    if spec is True:
        spec = {}
    if not isinstance(spec, Mapping):
        raise ValueError(f"own_state_restarts: a mapping with some of {sorted(DEFAULTS)}, or true, got {spec!r}")
    bad = set(spec) - set(DEFAULTS)
    if bad:
        raise ValueError(f"own_state_restarts: unknown key(s) {sorted(bad)}; expected some of {sorted(DEFAULTS)}")
    out = dict(DEFAULTS, **spec)
    out["probability"] = _fraction("probability", out["probability"])
    out["snapshot_probability"] = _fraction("snapshot_probability", out["snapshot_probability"])
    e = out["excess_m"]
    if isinstance(e, bool) or not isinstance(e, (int, float)) or not (math.isfinite(e) and e >= 0.0):
        raise ValueError(f"own_state_restarts.excess_m: a distance in metres, finite and >= 0, got {e!r}")
    out["excess_m"] = float(e)
    w = out["window_s"]
    try:
        lo, hi = (float(w[0]), float(w[1])) if len(w) == 2 else (math.nan, math.nan)
    except (TypeError, ValueError, IndexError):
        lo = hi = math.nan
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
        raise ValueError(f"own_state_restarts.window_s: [start, end] in seconds after the reference's start, "
                         f"0 <= start <= end, got {w!r}")
    out["window_s"] = [lo, hi]
    b = out["buffer"]
    if isinstance(b, bool) or not isinstance(b, int) or b < 1:
        raise ValueError(f"own_state_restarts.buffer: the number of snapshots kept, an integer >= 1, got {b!r}")
    return out


class OwnStateRestarts(VecEnvWrapper):
    """Restarts from buffered failed retractions over a tracking
    :class:`frogtongue.sb3.FrogtongueSB3VecEnv` (see the module docstring).

    ``settings``: :func:`parse_spec`'s settings; ``seed``: the run's seed. ``snapshots`` and
    ``restarts`` count what it did (``agents.train`` records them in ``train.json``).

    It reads the adapter's batch (``FrogtongueSB3VecEnv.batch``: steps, trials, tips, states),
    draws from its per-env reset generators (``reset_generator``) and restarts through
    ``restart_from``, so it wraps a ``FrogtongueSB3VecEnv`` directly and nothing else.
    """

    def __init__(self, venv, settings: Mapping, seed: int) -> None:
        driver = getattr(venv, "batch", None)
        if driver is None or driver.setup.task != "track":
            raise ValueError("own_state_restarts: needs a tracking env (TongueTrack) as a FrogtongueSB3VecEnv")
        super().__init__(venv)
        self.settings = dict(settings)
        self._driver = driver
        dt = float(driver.setup.control_dt_s)
        lo, hi = self.settings["window_s"]
        self._k0, self._k1 = int(round(lo / dt)), int(round(hi / dt))
        self._excess_mm = self.settings["excess_m"] * 1e3
        self._buffer: collections.deque = collections.deque(maxlen=int(self.settings["buffer"]))
        self._rng = np.random.default_rng(int(seed) + SNAPSHOT_STREAM)
        self.snapshots = 0
        self.restarts = 0

    def _snapshot(self, skip: np.ndarray) -> None:
        d = self._driver
        targets = d.setup.reference_targets
        for i in range(self.num_envs):
            k = int(d.step_of_env[i])
            ref = d.trial_of_env[i]
            if skip[i] or ref is None or not self._k0 <= k <= self._k1:
                continue
            tg = targets[ref]
            if k >= len(tg):
                continue
            x, y = d.tip(i)
            # in mm; these float operations decide which states are kept (changing them moves a run's bits)
            out = np.hypot(x - tg[0, 3], y - tg[0, 4]) * 1e3
            want = np.hypot(tg[k, 3] - tg[0, 3], tg[k, 4] - tg[0, 4]) * 1e3
            if out > want + self._excess_mm and self._rng.uniform() < self.settings["snapshot_probability"]:
                state = d.get_state(i)
                if not state.get("diverged"):
                    self._buffer.append(state)
                    self.snapshots += 1

    def _maybe_restart(self, i: int, obs: np.ndarray) -> None:
        if not self._buffer or self.settings["probability"] <= 0.0:
            return  # (at probability 0 the env's own draws stay untouched: the unwrapped episodes)
        v = self.venv
        rng = v.reset_generator(i)
        if rng.uniform() >= self.settings["probability"]:
            return
        state = self._buffer[int(rng.integers(len(self._buffer)))]
        obs[i] = v.restart_from(i, state)
        self.restarts += 1

    def reset(self):
        obs = self.venv.reset()
        for i in range(self.num_envs):
            self._maybe_restart(i, obs)
        return obs

    def step_wait(self):
        # Snapshot first (the envs that did not just end), then restart the ended ones: a restart
        # may draw a snapshot of this very step.
        obs, rewards, dones, infos = self.venv.step_wait()
        self._snapshot(np.asarray(dones, dtype=bool))
        for i in np.flatnonzero(dones):
            self._maybe_restart(int(i), obs)
        return obs, rewards, dones, infos
