"""Fit metrics between a simulated strike and an observed trial (DESIGN §3).

The paper's fit metric is the Pearson product-moment r² between simulated and observed series
sampled at the film rate (120 fields/s): gape angle, jaw tip x, y, tongue tip x, y. r² is blind to
offset and scale, so RMSE (in SI units) is reported beside it.

``r2`` and ``rmse`` take plain 1-D arrays of equal length and skip every position where either
value is NaN (a digitizing gap). They never return NaN: fewer than :data:`MIN_PAIRS` valid pairs,
an infinite value, or (for r²) a constant series raise :class:`frogtongue.InputError`.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from . import _checks
from .errors import InputError

__all__ = ["r2", "rmse", "compare", "SERIES", "MIN_PAIRS"]

#: Fewest (simulated, observed) pairs either metric accepts.
MIN_PAIRS = 3
#: The compared series, in DESIGN §3 order.
SERIES = ("gape", "jaw_x", "jaw_y", "tongue_x", "tongue_y")


def _pairs(simulated: Any, observed: Any) -> tuple:
    s, o = (_checks.array(name, value, ndim=1, allow_nan=True, allow_empty=True)
            for name, value in (("simulated", simulated), ("observed", observed)))
    if s.size != o.size:
        raise InputError(f"observed: length {o.size} differs from simulated's {s.size}")
    keep = ~(np.isnan(s) | np.isnan(o))
    n = int(keep.sum())
    if n < MIN_PAIRS:
        raise InputError(f"observed: only {n} valid (non-NaN) pairs, need at least {MIN_PAIRS}")
    return s[keep], o[keep]


def r2(simulated: Any, observed: Any) -> float:
    """Pearson product-moment r² between two series, skipping positions where either is NaN.

    r² = cov(s, o)² / (var(s) var(o)), in [0, 1]. Raises :class:`frogtongue.InputError` when
    either series is constant over the valid pairs (r is undefined) or there are fewer than
    :data:`MIN_PAIRS` valid pairs.
    """
    s, o = _pairs(simulated, observed)
    for name, x in (("simulated", s), ("observed", o)):
        if np.ptp(x) == 0.0:
            raise InputError(f"{name}: constant series over the valid pairs (value {_checks.plain(x[0])}); "
                             "r² is undefined for zero variance")
    ds, do = s - s.mean(), o - o.mean()
    sso, sss, soo = float(ds @ do), float(ds @ ds), float(do @ do)
    if sss == 0.0 or soo == 0.0:  # variance lost to rounding (values equal to ~1 ulp)
        name = "simulated" if sss == 0.0 else "observed"
        raise InputError(f"{name}: zero variance over the valid pairs; r² is undefined")
    return float(min(1.0, sso * sso / (sss * soo)))


def rmse(simulated: Any, observed: Any) -> float:
    """Root-mean-square difference, in the series' unit, skipping positions where either is NaN.

    Raises :class:`frogtongue.InputError` for fewer than :data:`MIN_PAIRS` valid pairs.
    """
    s, o = _pairs(simulated, observed)
    return float(np.sqrt(np.mean((s - o) ** 2)))


def _series(source: Any, name: str) -> np.ndarray:
    try:
        return np.asarray(source[name] if isinstance(source, Mapping) else getattr(source, name), dtype=np.float64)
    except (KeyError, AttributeError):
        raise InputError(f"result: has no {name!r} series") from None


def compare(result: Any, trial: Any) -> dict:
    """r², RMSE and the number of frames used, per series, of a simulation against a trial.

    ``result`` is a :class:`frogtongue.SimulationResult` (or any mapping / object with
    ``time_s``, ``gape_rad``, ``jaw_tip_xy_m``, ``tongue_tip_xy_m``); ``trial`` a
    :class:`frogtongue.Trial`. The simulation is evaluated at the trial's frame times by linear
    interpolation of its ``time_s`` series. Frames outside the simulated time span
    ``[result.time_s[0], result.time_s[-1]]`` and frames where the observed value is a gap (NaN)
    are skipped, per series; ``n_frames`` counts the frames each series used.

    Returns ``{"r2": {gape, jaw_x, jaw_y, tongue_x, tongue_y}, "rmse": {...}, "n_frames": {...}}``
    with RMSE in SI units (rad for the gape, m otherwise). Raises :class:`frogtongue.InputError`
    (naming the series) when a series has fewer than :data:`MIN_PAIRS` usable frames or is constant.
    """
    t_sim = _series(result, "time_s")
    if t_sim.ndim != 1 or t_sim.size < 2 or not np.all(np.diff(t_sim) > 0):
        raise InputError("result: time_s must be 1-D, strictly increasing, with at least 2 samples")
    sim = {"gape": _series(result, "gape_rad")}
    for prefix, key in (("jaw", "jaw_tip_xy_m"), ("tongue", "tongue_tip_xy_m")):
        xy = _series(result, key)
        if xy.shape != (t_sim.size, 2):
            raise InputError(f"result: {key} has shape {xy.shape}, expected ({t_sim.size}, 2)")
        sim[f"{prefix}_x"], sim[f"{prefix}_y"] = xy[:, 0], xy[:, 1]
    if sim["gape"].shape != t_sim.shape:
        raise InputError(f"result: gape_rad has shape {sim['gape'].shape}, expected ({t_sim.size},)")

    t_obs = np.asarray(trial.time_s, dtype=np.float64)
    inside = (t_obs >= t_sim[0]) & (t_obs <= t_sim[-1])
    observed = trial.kinematic_series()
    out: dict = {"r2": {}, "rmse": {}, "n_frames": {}}
    for name in SERIES:
        at_frames = np.where(inside, np.interp(t_obs, t_sim, sim[name]), np.nan)
        obs = np.asarray(observed[name], dtype=np.float64)
        try:
            out["rmse"][name] = rmse(at_frames, obs)
            out["r2"][name] = r2(at_frames, obs)
        except InputError as exc:
            raise InputError(f"compare: series {name!r} of trial {trial.id!r}: {exc}", argument=name) from None
        out["n_frames"][name] = int(np.count_nonzero(~np.isnan(at_frames) & ~np.isnan(obs)))
    return out
