"""Residual policy learning on the open-loop EMG fit (Silver et al. 2018; Johannink et al. 2019).

The learned policy does not send the plant's inputs itself: its action ``a`` in [−1, 1]³ is a
*residual* added to a base action sequence — the open-loop EMG fit of the episode's own trial
(:func:`frogtongue.fit.fit_trial`, replayed as :class:`agents.openloop.OpenLoopEMGPolicy` sends
it, the ``openloop`` row of :mod:`agents.compare`) — in the env's raw action space:

    raw_k = clip(base_k + a · scale · (high − low), low, high)

per channel (jaw torque, GG, HG excitation), ``scale`` a fraction of the channel's raw action
range, one number or one per channel (``(low, high)`` of ``action_mode="raw"``: ±T_max N·m,
excitations 0..e_max). Where the residual is 0 the base action passes unchanged, so a zero
residual replays the open-loop fit to the bit. With ``observe_base`` the observation gets three
more entries: the base action about to be applied, mapped linearly from the raw box to [−1, 1].

Pieces: :class:`ResidualMap` (the arithmetic, per trial id), :class:`ResidualVecEnv` (an SB3
``VecEnvWrapper`` over :class:`frogtongue.sb3.FrogtongueSB3VecEnv` made with ``action_mode="raw"``,
what :mod:`agents.train` trains on), :class:`ResidualEnv` (the same as a Gymnasium wrapper of one
env) and :class:`ResidualPolicy` (a trained residual policy plus one trial's base as a raw-action
policy for :mod:`agents.compare`'s rollouts). The step index is counted by the wrappers from the
reset and read by :class:`ResidualPolicy` from the observation's ``phase`` entry (as
:class:`~agents.openloop.OpenLoopEMGPolicy` does).

The bases come from :func:`base_actions`: one fit per trial and fitter seed, at the fit settings
given (``frogtongue.fit.DEFAULT_*`` unless told), cached as JSON in a folder when one is given (the
fit is deterministic for its settings and seed, so a cached fit replays the same actions to the bit;
the cache key holds the trial's data and a digest of the fitter's code, so a changed fit is refitted).
"""

from __future__ import annotations

import functools
import hashlib
import json
import pathlib
from typing import Mapping, Optional, Sequence

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnvWrapper

__all__ = ["RESIDUAL_KEY", "BASES_FILE", "parse_spec", "fit_settings", "cached_fit", "base_actions",
           "ResidualMap", "ResidualVecEnv", "ResidualEnv", "ResidualPolicy", "raw_bounds"]

#: The key of an RL-Zoo config entry (or an override) that makes agents.train train a residual policy:
#: ``residual: {scale: [0.0025, 0.01, 0.0005], observe_base: true}`` (one fraction, or one per channel;
#: optionally ``fit: {population: ..., ...}``).
RESIDUAL_KEY = "residual"
#: File of the bases beside a trained policy (one array per trial id, raw actions, float32).
BASES_FILE = "residual_bases.npz"


def fit_settings(fit: Optional[Mapping] = None) -> dict:
    """The fit settings of the bases: ``population``, ``generations``, ``restarts``, ``polish_evaluations``
    (``frogtongue.fit.DEFAULT_*`` for those not given)."""
    from frogtongue.fit import DEFAULT_GENERATIONS, DEFAULT_POLISH_EVALUATIONS, DEFAULT_POPULATION, DEFAULT_RESTARTS

    out = {"population": DEFAULT_POPULATION, "generations": DEFAULT_GENERATIONS, "restarts": DEFAULT_RESTARTS,
           "polish_evaluations": DEFAULT_POLISH_EVALUATIONS}
    for k, v in dict(fit or {}).items():
        if k not in out:
            raise ValueError(f"residual.fit: unknown setting {k!r}; expected one of {sorted(out)}")
        out[k] = int(v)
    return out


def parse_spec(spec) -> Optional[dict]:
    """Check a ``residual`` config entry: ``{"scale": fraction(s) of the action range, "observe_base": bool,
    "fit": {...}}``; returns it with ``scale`` as three fractions (jaw torque, GG, HG) and the fit settings."""
    if spec is None or spec is False:
        return None
    if not isinstance(spec, Mapping):
        raise ValueError(f"residual: a mapping with scale, observe_base (and fit), got {spec!r}")
    bad = set(spec) - {"scale", "observe_base", "fit"}
    if bad:
        raise ValueError(f"residual: unknown key(s) {sorted(bad)}; expected scale, observe_base, fit")
    raw = spec.get("scale", 0.01)
    try:
        scale = [float(raw)] * 3 if np.ndim(raw) == 0 else [float(v) for v in raw]
    except (TypeError, ValueError):
        scale = []
    if len(scale) != 3 or not all(np.isfinite(v) and 0.0 <= v <= 1.0 for v in scale) or max(scale) <= 0.0:
        raise ValueError("residual.scale: the residual's fraction of each channel's action range (jaw torque, GG, "
                         f"HG), a number or three, each in [0, 1] and not all 0; got {raw!r}")
    return {"scale": scale, "observe_base": bool(spec.get("observe_base", False)),
            "fit": fit_settings(spec.get("fit"))}


@functools.lru_cache(maxsize=1)
def _fitter_digest() -> str:
    """A digest of the fitter's code (``frogtongue/fit.py`` and the native extension), so a cached fit
    is never reused after either changes."""
    import frogtongue._native as native
    import frogtongue.fit as fit_mod

    h = hashlib.sha256()
    for path in (fit_mod.__file__, native.__file__):
        h.update(pathlib.Path(path).read_bytes())
    return h.hexdigest()


def _fit_key(trial, seed: int, fit: Mapping) -> str:
    data = hashlib.sha256()
    for k in ("time_s", "gape_rad", "jaw_tip_xy_m", "tongue_tip_xy_m", "emg_time_s"):
        data.update(np.asarray(getattr(trial, k) if getattr(trial, k) is not None else [], float).tobytes())
    for m in sorted(trial.emg):
        data.update(m.encode() + np.asarray(trial.emg[m], float).tobytes())
    data.update(repr((trial.body_mass_g, trial.emg_rate_hz)).encode())
    blob = json.dumps({"trial": trial.id, "seed": int(seed), "fit": dict(sorted(fit.items())),
                       "data": data.hexdigest(),
                       "fitter": _fitter_digest()}, sort_keys=True)
    return f"{trial.id}_s{int(seed)}_{hashlib.sha256(blob.encode()).hexdigest()[:12]}"


def cached_fit(trial, seed: int, fit: Optional[Mapping] = None, cache_dir=None):
    """The open-loop EMG fit of ``trial`` with fitter seed ``seed`` (:func:`frogtongue.fit.fit_trial`),
    read from / written to ``cache_dir`` (a JSON file per trial, seed and settings) when given."""
    from frogtongue.fit import FitResult, fit_trial

    fit = fit_settings(fit)
    path = pathlib.Path(cache_dir) / f"{_fit_key(trial, seed, fit)}.json" if cache_dir else None
    if path is not None and path.exists():
        d = json.loads(path.read_text(encoding="utf-8"))
        return FitResult(**d)
    res = fit_trial(trial, seed=int(seed), progress=False, **fit)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(res.__dict__, default=_plain) + "\n", encoding="utf-8")
        tmp.replace(path)
    return res


def _plain(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(type(v))


def base_actions(trials: Sequence, seed: int, fit: Optional[Mapping] = None, cache_dir=None) -> dict:
    """``{trial id: (n_steps, 3) float32}``: the raw actions the open-loop fit of each trial (fitter
    seed ``seed``) sends, exactly those of :class:`agents.openloop.OpenLoopEMGPolicy`."""
    from .openloop import OpenLoopEMGPolicy

    return {tr.id: OpenLoopEMGPolicy(cached_fit(tr, seed, fit, cache_dir), tr).actions for tr in trials}


def raw_bounds(env_kwargs: Optional[Mapping] = None) -> tuple:
    """``(low, high)`` float32 of TongueTrack's raw action box for ``env_kwargs`` (T_max, e_max)."""
    from frogtongue.envs._core import excitation_bounds

    kw = dict(env_kwargs or {})
    t_max = float(kw.get("max_jaw_torque_n_m", 1e-4))
    e_gg, e_hg = excitation_bounds(kw.get("max_excitation", (1.0, 1.0)))
    return (np.array([-t_max, 0.0, 0.0], np.float32), np.array([t_max, e_gg, e_hg], np.float32))


class ResidualMap:
    """The residual arithmetic: per trial id a base action sequence (raw, ``(n, 3)``), the raw box
    ``low``/``high`` and the residual ``scale`` (fraction of ``high − low`` at action ±1)."""

    def __init__(self, bases: Mapping[str, np.ndarray], low, high, scale, observe_base: bool) -> None:
        self.bases = {k: np.asarray(v, np.float32) for k, v in bases.items()}
        if not self.bases or any(b.ndim != 2 or b.shape[1] != 3 or len(b) == 0 for b in self.bases.values()):
            raise ValueError("residual: every base must be a non-empty (n_steps, 3) action sequence")
        self.low, self.high = np.asarray(low, np.float32), np.asarray(high, np.float32)
        self.width = (self.high - self.low).astype(np.float32)
        self.scale = np.broadcast_to(np.asarray(scale, np.float32), (3,)).copy()
        self.observe_base = bool(observe_base)

    def base(self, trial_id: str, k: int) -> np.ndarray:
        try:
            b = self.bases[trial_id]
        except KeyError:
            raise KeyError(f"residual: no base action sequence for trial {trial_id!r}; have {sorted(self.bases)}") \
                from None
        return b[min(max(int(k), 0), len(b) - 1)]

    def action(self, trial_id: str, k: int, a) -> np.ndarray:
        """The raw action of step ``k``: the base plus the residual ``a`` (clipped to [−1, 1]), clipped to the box."""
        r = np.clip(np.asarray(a, np.float32).reshape(3), -1.0, 1.0) * self.scale * self.width
        return np.clip(self.base(trial_id, k) + r, self.low, self.high).astype(np.float32)

    def extra_obs(self, trial_id: str, k: int) -> np.ndarray:
        """The entries appended to the observation (``observe_base``: the base action of step ``k``
        in [−1, 1]; else none)."""
        if not self.observe_base:
            return np.zeros(0, np.float32)
        b = self.base(trial_id, k)
        return np.clip(2.0 * (b - self.low) / self.width - 1.0, -1.0, 1.0).astype(np.float32)

    def observation_space(self, space: gym.spaces.Box) -> gym.spaces.Box:
        if not self.observe_base:
            return space
        low = np.concatenate([space.low, -np.ones(3, np.float32)]).astype(np.float32)
        high = np.concatenate([space.high, np.ones(3, np.float32)]).astype(np.float32)
        return gym.spaces.Box(low, high, dtype=np.float32)

    def augment(self, obs, trial_id: str, k: int) -> np.ndarray:
        obs = np.asarray(obs, np.float32)
        return np.concatenate([obs, self.extra_obs(trial_id, k)]) if self.observe_base else obs


def _residual_space() -> gym.spaces.Box:
    return gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)




class ResidualVecEnv(VecEnvWrapper):
    """Residual actions over a raw-action :class:`frogtongue.sb3.FrogtongueSB3VecEnv` (SB3 ``VecEnv``).

    Each env's trial is read from its reset info (``trial_id``), the step index counted from its
    reset (SB3's same-step reset included); ``infos[i]["terminal_observation"]`` is augmented like
    the observations. Deterministic: the wrapper draws nothing.
    """

    def __init__(self, venv, rmap: ResidualMap) -> None:
        self.rmap = rmap
        super().__init__(venv, observation_space=rmap.observation_space(venv.observation_space),
                         action_space=_residual_space())
        self._k = np.zeros(self.num_envs, dtype=np.int64)
        self._trial: list = [None] * self.num_envs
        self._raw = np.zeros((self.num_envs, 3), np.float32)

    def _aug(self, obs: np.ndarray) -> np.ndarray:
        if not self.rmap.observe_base:
            return obs
        return np.stack([self.rmap.augment(obs[i], self._trial[i], int(self._k[i])) for i in range(self.num_envs)])

    def reset(self):
        obs = self.venv.reset()
        self._k[:] = 0
        self._trial = [self.venv.reset_infos[i]["trial_id"] for i in range(self.num_envs)]
        return self._aug(obs)

    def step_async(self, actions) -> None:
        a = np.asarray(actions, np.float32).reshape(self.num_envs, 3)
        for i in range(self.num_envs):
            self._raw[i] = self.rmap.action(self._trial[i], int(self._k[i]), a[i])
        self.venv.step_async(self._raw.copy())

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        self._k += 1
        for i in np.flatnonzero(dones):
            if "terminal_observation" in infos[i]:
                infos[i]["terminal_observation"] = self.rmap.augment(infos[i]["terminal_observation"],
                                                                     self._trial[i], int(self._k[i]))
            self._k[i] = 0
            self._trial[i] = self.venv.reset_infos[i]["trial_id"]
        return self._aug(obs), rewards, dones, infos


class ResidualEnv(gym.Wrapper):
    """Residual actions over one raw-action TongueTrack env (``gymnasium.make(id, action_mode="raw")``)."""

    def __init__(self, env: gym.Env, rmap: ResidualMap) -> None:
        super().__init__(env)
        self.rmap = rmap
        self.observation_space = rmap.observation_space(env.observation_space)
        self.action_space = _residual_space()
        self._k, self._trial = 0, None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._k, self._trial = 0, info["trial_id"]
        return self.rmap.augment(obs, self._trial, 0), info

    def step(self, action):
        raw = self.rmap.action(self._trial, self._k, action)
        obs, r, term, trunc, info = self.env.step(raw)
        self._k += 1
        return self.rmap.augment(obs, self._trial, self._k), r, term, trunc, info


class ResidualPolicy:
    """A trained residual policy on one trial's base, as a raw-action policy (SB3's ``predict``).

    ``policy`` predicts residuals from the (augmented) observation; ``base`` is the trial's base
    action sequence (raw, ``(n_steps, 3)``). The step index is ``round(phase · n_steps)`` from the
    observation's ``phase`` entry (``phase_index``). Replayed in ``action_mode="raw"``.
    """

    action_mode = "raw"

    def __init__(self, policy, base: np.ndarray, scale, observe_base: bool, *,
                 env_kwargs: Optional[Mapping] = None, phase_index: int = -1) -> None:
        self.policy = policy
        self.env_kwargs = dict(env_kwargs if env_kwargs is not None else getattr(policy, "env_kwargs", {}) or {})
        low, high = raw_bounds(self.env_kwargs)
        self.rmap = ResidualMap({"_": base}, low, high, scale, observe_base)
        self.n_steps = len(self.rmap.bases["_"])
        self.phase_index = int(phase_index)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, np.float32)
        k = int(round(float(obs[self.phase_index]) * self.n_steps))
        a, _ = self.policy.predict(self.rmap.augment(obs, "_", k), deterministic=deterministic)
        return self.rmap.action("_", k, a), None
