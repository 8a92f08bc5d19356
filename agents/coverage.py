"""Training trials that cover the strikes an individual makes: farthest-point selection.

The reference set's generator (``frogtongue.synth``) draws each trial's drive with jitter, so the
strikes of one individual vary: how far the mouth opens, how far out and how deep the tongue tip
goes, and when. A training set of the next few draws (``agents.train.AUGMENTED_TRAIN_TRIALS``:
trials 4-9) samples that spread at random and can miss its edges; a held-out trial beyond them
must then be extrapolated. :func:`coverage_trials` picks, per individual, the draws of a pool that
spread over the strike space instead: starting from the split's training trials, it adds the pool
trial farthest (Euclidean, in z-scored :func:`strike_features`) from every trial already chosen,
until the set has ``per_individual`` trials (greedy farthest-point sampling, Gonzalez 1985,
Theor. Comput. Sci. 38). The held-out trials are never in the pool. ``agents.train.COVERAGE_TRAIN_TRIALS``
is its result at the defaults (docs/policies.md, "Training trials that cover the strikes").
:func:`whole_strike_features` adds the way back (when the tongue is back and the mouth closing), where
the runs that lose a held-out strike lose it (:mod:`agents.diagnose`);
``agents.train.WHOLE_STRIKE_TRAIN_TRIALS`` is the selection on them (docs/policies.md, "Covering the way back").
"""

from __future__ import annotations

from typing import Callable, Iterable, Sequence

import numpy as np
from frogtongue.fit import tongue_excursion_series_m

#: What :func:`strike_features` returns, in order.
FEATURES = ("peak_gape_rad", "tongue_tip_max_x_m", "tongue_tip_min_y_m", "time_of_tongue_tip_max_x_s")
#: What :func:`whole_strike_features` adds to them, in order.
RETURN_FEATURES = ("time_tongue_back_s", "time_mouth_closed_s")


def strike_features(trial) -> np.ndarray:
    """The strike's shape in four numbers (:data:`FEATURES`): peak gape, the tongue tip's farthest
    reach forward and deepest point, and when it reaches farthest (frames with gaps skipped)."""
    gape = np.asarray(trial.gape_rad, dtype=float)
    tip = np.asarray(trial.tongue_tip_xy_m, dtype=float)
    t = np.asarray(trial.time_s, dtype=float)
    k = int(np.nanargmax(tip[:, 0]))
    return np.array([np.nanmax(gape), tip[k, 0], np.nanmin(tip[:, 1]), t[k]])


def whole_strike_features(trial) -> np.ndarray:
    """:func:`strike_features` and the way back (:data:`RETURN_FEATURES`): the first frame, after
    the tongue tip's peak excursion from where it starts, at which it is back within half of it,
    and the first, after the peak gape, at which the gape is below half of it (frames with gaps
    skipped; the trial's end when it never is)."""
    t = np.asarray(trial.time_s, dtype=float)
    gape = np.asarray(trial.gape_rad, dtype=float)
    tip = np.asarray(trial.tongue_tip_xy_m, dtype=float)
    ok = np.isfinite(gape) & np.all(np.isfinite(tip), axis=1)
    t, gape, tip = t[ok], gape[ok], tip[ok]
    exc = tongue_excursion_series_m(tip)

    def first_below_half(v):
        k = int(np.argmax(v))
        below = np.flatnonzero(v[k:] < 0.5 * v[k])
        return t[k + below[0]] if len(below) else t[-1]

    return np.concatenate([strike_features(trial), [first_below_half(exc), first_below_half(gape)]])


def farthest_point_order(features: np.ndarray, start: Sequence[int], n: int) -> list:
    """Indices of ``n`` rows of ``features``: ``start`` first, then each time the row farthest from
    all chosen so far (columns z-scored over all rows; ties to the lowest index)."""
    f = np.asarray(features, dtype=float)
    if f.ndim != 2 or not np.all(np.isfinite(f)):
        raise ValueError(f"features: a finite 2-D array, got shape {f.shape}")
    if not 0 < n <= len(f):
        raise ValueError(f"n: 1..{len(f)} (the rows), got {n}")
    start = [int(i) for i in start]
    if len(set(start)) != len(start) or any(not 0 <= i < len(f) for i in start) or len(start) > n:
        raise ValueError(f"start: at most n distinct row indices in 0..{len(f) - 1}, got {start}")
    sd = f.std(axis=0)
    z = (f - f.mean(axis=0)) / np.where(sd > 0, sd, 1.0)
    chosen = list(start)
    if not chosen:
        chosen.append(0)
    d = np.min(((z[:, None, :] - z[None, chosen, :]) ** 2).sum(axis=-1), axis=1)
    while len(chosen) < n:
        d[chosen] = -1.0
        k = int(np.argmax(d))
        chosen.append(k)
        d = np.minimum(d, ((z - z[k]) ** 2).sum(axis=-1))
    return chosen


#: The trial numbers of each individual that training sets are chosen from (t4-t60, made by the
#: reference set's generator; t1-t3 ship). Later numbers are never chosen: agents.compare's fresh-draw
#: block evaluates on them (:data:`agents.compare.FRESH_FIRST`).
DEFAULT_POOL = range(4, 61)


def coverage_trials(start: Sequence[str], pool: Iterable[int] = DEFAULT_POOL, per_individual: int = 8,
                    env_id: str = "frogtongue/TongueTrack-v1", features: Callable = strike_features) -> tuple:
    """Per individual of ``start``'s trials, ``per_individual`` trial ids: its trials in ``start``,
    then the trials ``{individual}_t{j}`` (j in ``pool``, made by the set's generator,
    :func:`agents.train.trials_by_id`) by :func:`farthest_point_order` on ``features`` (a trial's
    feature vector: :func:`strike_features`, or :func:`whole_strike_features` to cover the way
    back too). Ordered trial by trial as the row's sets are: ``start`` as given, then the k-th pick
    of each individual in turn."""
    from .train import EVAL_TRIALS, trials_by_id

    inds: dict = {}
    for tid in start:
        ind, sep, _k = tid.rpartition("_t")
        if not sep:
            raise ValueError(f"start: trial ids like 'L-1_t1', got {tid!r}")
        inds.setdefault(ind, []).append(tid)
    pool = list(pool)
    picks = {}
    for ind, own in inds.items():
        ids = own + [f"{ind}_t{j}" for j in pool if f"{ind}_t{j}" not in own]
        held = sorted(set(ids) & set(EVAL_TRIALS))
        if held:
            raise ValueError(f"pool/start: {held} are held out (agents.train.EVAL_TRIALS) and may not train")
        feats = np.array([features(t) for t in trials_by_id(ids, env_id)])
        order = farthest_point_order(feats, range(len(own)), per_individual)
        picks[ind] = [ids[i] for i in order[len(own):]]
    rounds = max(len(p) for p in picks.values())
    return tuple(start) + tuple(p[k] for k in range(rounds) for p in picks.values() if k < len(p))
