"""How a tracking episode lost the strike: the tongue flip missed, or the tongue not brought back.

    python -m agents.diagnose FOLDER [FOLDER ...] [--trials L-1_t3,L-2_t3,L-3_t3] [--json FILE]

A learned controller's run on a held-out trial of ``frogtongue/TongueTrack-v1`` either tracks the
strike (tongue-tip RMSE of about 1-4 mm) or loses it, with a return far below the tracking runs'
(:data:`LOST_RETURN`). A run can lose the strike in two phases of it, and they want different
cures, so :func:`strike_outcome` tells them apart from the episode's paths alone:

- **flip missed** (outward phase, up to the reference tongue tip's peak excursion): the tongue
  tip is on average more than :data:`FLIP_MISSED_MIN_OUTWARD_ERROR_M` from the reference's. The
  mouth does not open far or fast enough for the tongue to flip out all the way.
- **retraction failed** (return phase, after that peak): the tongue flipped out, but on the way
  back its tip is on average more than :data:`RETRACTION_FAILED_MIN_RETURN_ERROR_M` from the
  reference's. The tongue stays out while the mouth closes: the closing jaw stalls on it (gape
  held near 0.5-0.6 rad under the full closing torque) or shuts with the tongue still out.
- **tracked**: neither.

Errors are the Euclidean tongue-tip distance at the reference's frames (gaps skipped). The
peak excursion ratio (:func:`frogtongue.fit.tongue_excursion_m`, episode over reference) is
reported beside them but decides nothing: the synthetic references reach further than the plant
can (open-loop fits that flip reach 0.57-0.91 of it, docs/fitting.md), so a short reach alone
is no missed flip.
Each episode is :func:`agents.compare.rollout`'s, the comparison's env and deterministic policy.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Optional, Sequence

import numpy as np

#: A run whose return is below this has lost the strike (the other held-out runs of docs/policies.md score -5 to -96).
LOST_RETURN = -100.0
#: The flip is missed when the mean tongue-tip error up to the reference's peak excursion exceeds this (m).
FLIP_MISSED_MIN_OUTWARD_ERROR_M = 0.0035
#: The retraction failed when the mean tongue-tip error after that peak exceeds this (m).
RETRACTION_FAILED_MIN_RETURN_ERROR_M = 0.005

OUTCOMES = ("tracked", "flip missed", "retraction failed")


def strike_outcome(ro: dict, trial) -> dict:
    """The strike's outcome (:data:`OUTCOMES`) and the numbers it is decided on.

    ``ro``: an episode as :func:`agents.compare.rollout` returns it (``time_s``,
    ``tongue_tip_xy_m``, ``gape_rad``, ``return``); ``trial``: its reference. Returns
    ``excursion_ratio`` (peak tongue-tip excursion, episode / reference), ``outward_error_m`` and
    ``return_error_m`` (mean tongue-tip distance from the reference's before and after the
    reference's peak excursion, at the reference's frames inside the episode, gaps skipped),
    ``final_gape_rad`` and ``final_gape_target_rad`` (the episode's last sample and the reference
    there), ``lost`` (return below :data:`LOST_RETURN`) and ``outcome``.
    """
    from frogtongue.fit import tongue_excursion_m, tongue_excursion_series_m

    t = np.asarray(ro["time_s"], dtype=float)
    tip = np.asarray(ro["tongue_tip_xy_m"], dtype=float)
    tt = np.asarray(trial.time_s, dtype=float)
    ref = np.asarray(trial.tongue_tip_xy_m, dtype=float)
    ok = np.all(np.isfinite(ref), axis=1) & (tt >= t[0]) & (tt <= t[-1])
    if ok.sum() < 2:
        raise ValueError(f"trial {trial.id}: fewer than 2 reference frames inside the episode")
    ratio = tongue_excursion_m(tip) / tongue_excursion_m(ref)
    here = np.column_stack([np.interp(tt[ok], t, tip[:, 0]), np.interp(tt[ok], t, tip[:, 1])])
    err = np.hypot(*(here - ref[ok]).T)
    r = ref[ok]
    peak = int(np.argmax(tongue_excursion_series_m(r)))
    outward = float(np.mean(err[:peak + 1]))
    back = float(np.mean(err[peak + 1:])) if peak + 1 < len(err) else 0.0
    if outward > FLIP_MISSED_MIN_OUTWARD_ERROR_M:
        outcome = "flip missed"
    elif back > RETRACTION_FAILED_MIN_RETURN_ERROR_M:
        outcome = "retraction failed"
    else:
        outcome = "tracked"
    gape = np.asarray(trial.gape_rad, dtype=float)
    last = np.flatnonzero(np.isfinite(gape) & (tt <= t[-1]))
    return {"excursion_ratio": float(ratio), "outward_error_m": outward, "return_error_m": back,
            "final_gape_rad": float(ro["gape_rad"][-1]),
            "final_gape_target_rad": float(gape[last[-1]]) if len(last) else float("nan"),
            "lost": bool(ro["return"] < LOST_RETURN), "outcome": outcome}


def diagnose(folder, trials: Sequence[str], seed: int = 0) -> list:
    """One deterministic episode of the saved policy ``folder`` per trial: return and
    :func:`strike_outcome`, one row per trial."""
    from .compare import rollout
    from .train import LoadedPolicy, is_tracking, trials_by_id

    policy = LoadedPolicy(folder)  # reads train.json: the env id, the algorithm, residual settings
    env_id = policy.env_id
    if not env_id or not is_tracking(env_id):
        raise ValueError(f"{folder}: a policy for {env_id}, not a tracking env")
    if policy.residual:
        raise ValueError(f"{folder}: a residual policy (agents.residual); diagnose plays plain policies")
    rows = []
    for tr in trials_by_id(list(trials), env_id):
        ro = rollout(policy, tr, seed=seed, env_id=env_id)
        rows.append({"policy": str(folder), "trial": tr.id, "return": float(ro["return"]), **strike_outcome(ro, tr)})
    return rows


def main(argv: Optional[Sequence[str]] = None) -> int:
    from .train import EVAL_TRIALS

    p = argparse.ArgumentParser(prog="python -m agents.diagnose", description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", help="agents.train output folders (or their best/)")
    p.add_argument("--trials", default=",".join(EVAL_TRIALS))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", default=None, help="also write the rows here")
    a = p.parse_args(argv)
    rows = [r for f in a.folders for r in diagnose(f, a.trials.split(","), a.seed)]
    print("| policy | trial | return | excursion ratio | outward error mm | return-phase error mm "
          "| final gape (target) rad | outcome |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['policy']} | {r['trial']} | {r['return']:.1f} | {r['excursion_ratio']:.2f} | "
              f"{1e3 * r['outward_error_m']:.1f} | {1e3 * r['return_error_m']:.1f} | "
              f"{r['final_gape_rad']:.2f} ({r['final_gape_target_rad']:.2f}) | "
              f"{r['outcome']}{' (lost)' if r['lost'] else ''} |")
    lost = [r for r in rows if r["lost"]]
    counts = {k: sum(r["outcome"] == k for r in lost) for k in OUTCOMES}
    print(f"\n{len(lost)} of {len(rows)} runs lost the strike (return < {LOST_RETURN:g}): "
          + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
