"""Does the default open-loop fit find the strike? Every shipped trial, side by side with scipy.

For each trial of a shipped reference set (default: the mouth plant's, ``data/trials``) this
runs :func:`frogtongue.fit.fit_trial` at its default settings (restarts included), checks the
tongue flip (:func:`frogtongue.fit.flip_check`), and runs ``scipy.optimize.differential_evolution``
on the same objective and bounds at ``--scipy-factor`` (default 4) times the fit's rollout
budget (no polish, tolerances off so it spends its budget). Prints one row per trial and the
totals; ``--json FILE`` keeps them. docs/fitting.md quotes its output.

``--write-scipy-reference FILE`` also stores scipy's result per trial (score, x, rollouts, the
scipy version, the plant's digest): the reference tests/test_fit.py compares the default fit
with on the trials where it does not run scipy live. ``--scipy-reference FILE`` reads scipy's
results from such a file instead of running it (refused unless its budget is the one asked for).

    python benchmarks/fit_restarts.py [--family mallett-2001] [--trials L-1_t1,...] [--no-scipy] [--json FILE]
        [--seeds 0,1,2] [--population N --generations N --restarts N --polish N]  (default: the fit's defaults)
        [--write-scipy-reference FILE | --scipy-reference FILE] [--scipy-seed S] [--scipy-popsize N]

``--scipy-seed S`` compares every fit seed with scipy's run of seed S (default: scipy runs with each
fit's own seed), e.g. ``--seeds 0,1,2,3 --scipy-seed 0 --scipy-reference FILE``: how often fits of
other seeds reach the stored seed-0 result. ``--scipy-popsize N`` runs scipy live with population
N × 6 instead of the comparison's 8 × 6 (scipy's own default is 15).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import platform
import time

import frogtongue
from frogtongue import fit


#: scipy's ``popsize`` of the comparison: its population is popsize × d = 48 members (scipy's own
#: default is 15, 90 members; ``--scipy-popsize``).
SCIPY_POPSIZE = 8


def scipy_fit(tr, budget: int, seed: int, popsize: int = SCIPY_POPSIZE) -> dict:
    from scipy.optimize import differential_evolution

    score, lo, hi = fit.objective(tr)
    d = len(lo)
    members = popsize * d
    maxiter = max(1, math.ceil(budget / members) - 1)
    t0 = time.perf_counter()
    res = differential_evolution(lambda x: -score(x), list(zip(lo, hi)), popsize=popsize, maxiter=maxiter, seed=seed,
                                 polish=False, tol=0.0, atol=0.0, mutation=(0.5, 1.0), recombination=0.7)
    return {"score": float(-res.fun), "evaluations": int(res.nfev), "elapsed_s": time.perf_counter() - t0,
            "x": [float(v) for v in res.x]}


#: The command that regenerates the stored scipy reference (tests/test_fit.py).
REFERENCE_COMMAND = "python benchmarks/fit_restarts.py --write-scipy-reference benchmarks/fit_scipy_reference.json"


def plant_digest(tr) -> str:
    """sha256 of the plant a trial is fitted with (its parameters as sorted JSON)."""
    d = fit.plant_for_trial(tr).to_dict()
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--family", default=None, help="reference set (default: the mouth plant's; or mallett-2001)")
    ap.add_argument("--trials", default=None, help="comma-separated trial ids (default: all)")
    ap.add_argument("--seeds", default="0", help="comma-separated fit seeds (default 0)")
    ap.add_argument("--population", type=int, default=fit.DEFAULT_POPULATION)
    ap.add_argument("--generations", type=int, default=fit.DEFAULT_GENERATIONS)
    ap.add_argument("--restarts", type=int, default=fit.DEFAULT_RESTARTS)
    ap.add_argument("--polish", type=int, default=fit.DEFAULT_POLISH_EVALUATIONS)
    ap.add_argument("--race-generations", type=int, default=fit.DEFAULT_RACE_GENERATIONS,
                    help="race the restarts: each run's generations before the cut (default 0: no race)")
    ap.add_argument("--race-keep", type=int, default=fit.DEFAULT_RACE_KEEP, help="runs that go on after the cut")
    ap.add_argument("--latin-hypercube", action="store_true", help="Latin-hypercube initial populations")
    ap.add_argument("--scipy-factor", type=float, default=4.0)
    ap.add_argument("--no-scipy", action="store_true")
    ap.add_argument("--json", default=None)
    ap.add_argument("--write-scipy-reference", default=None, metavar="FILE")
    ap.add_argument("--scipy-reference", default=None, metavar="FILE")
    ap.add_argument("--scipy-seed", type=int, default=None, help="scipy's seed for every fit (default: the fit's)")
    ap.add_argument("--scipy-popsize", type=int, default=SCIPY_POPSIZE,
                    help=f"scipy's popsize (population popsize x 6; default {SCIPY_POPSIZE}, scipy's own default 15); "
                         "the stored reference is at the default")
    a = ap.parse_args()
    if a.scipy_popsize < 1:
        ap.error(f"--scipy-popsize must be at least 1, got {a.scipy_popsize}")
    if a.scipy_popsize != SCIPY_POPSIZE and (a.scipy_reference or a.write_scipy_reference):
        ap.error(f"the stored scipy reference is at popsize {SCIPY_POPSIZE}; --scipy-popsize runs scipy live")
    stored = None
    if a.scipy_reference:
        with open(a.scipy_reference, encoding="utf-8") as fh:
            stored = json.load(fh)
    trials = frogtongue.load_trials() if a.family is None else frogtongue.load_trials(family=a.family)
    if a.trials:
        keep = a.trials.split(",")
        trials = [t for t in trials if t.id in keep]
    seeds = [int(v) for v in a.seeds.split(",")]
    race = f" (race: {a.race_keep} go on after {a.race_generations})" if a.race_generations else ""
    lhs = ", Latin-hypercube starts" if a.latin_hypercube else ""
    print(f"fit: {a.restarts} restarts x pop {a.population} x {a.generations} generations{race} + {a.polish} polish "
          f"rollouts{lhs}, seeds {seeds}; {platform.processor() or platform.machine()}, {platform.python_version()}")
    head = (f"{'trial':<8} {'seed':>4} {'plant':<6} {'score':>7} {'restarts':<26} {'r2 tng x':>8} {'r2 tng y':>8} {'excursion':>9} "
            f"{'flip':>5} {'fit s':>6}" + ("" if a.no_scipy else f" {'scipy':>7} {'rollouts':>8} {'scipy s':>7} {'>= scipy':>8}"))
    print(head)
    rows = []
    scipy_runs: dict = {}  # (trial, budget, scipy seed) -> result: with --scipy-seed, one run serves every fit seed
    for tr, seed in [(tr, s) for tr in trials for s in seeds]:
        r = fit.fit_trial(tr, population=a.population, generations=a.generations, restarts=a.restarts,
                          polish_evaluations=a.polish, seed=seed, progress=False, race_generations=a.race_generations,
                          race_keep=a.race_keep, latin_hypercube=a.latin_hypercube or fit.DEFAULT_LATIN_HYPERCUBE)
        c = fit.flip_check(r, tr)
        row = {"trial": tr.id, "seed": seed, "plant": r.settings["plant"], "score": r.score,
               "restart_scores": [x["score"] for x in r.restarts], "evaluations": r.evaluations,
               "elapsed_s": r.elapsed_s, **c}
        line = (f"{tr.id:<8} {seed:4d} {row['plant']:<6} {r.score:7.4f} {' '.join(f'{v:.4f}' for v in row['restart_scores']):<26} "
                f"{c['r2_tongue_x']:8.3f} {c['r2_tongue_y']:8.3f} {c['excursion_ratio']:9.3f} {'yes' if c['found'] else 'NO':>5} "
                f"{r.elapsed_s:6.1f}")
        if not a.no_scipy:
            budget = int(a.scipy_factor * r.evaluations)
            scipy_seed = seed if a.scipy_seed is None else a.scipy_seed
            if stored is not None:
                ref = stored["trials"].get(tr.id)
                if ref is None or stored["budget"] != budget or scipy_seed != stored["seed"]:
                    raise SystemExit(f"{a.scipy_reference}: no result for {tr.id} at budget {budget}, seed {scipy_seed} "
                                     f"(it has budget {stored['budget']}, seed {stored['seed']}); regenerate: "
                                     f"{REFERENCE_COMMAND}")
                s = dict(ref, elapsed_s=float("nan"))
            else:
                key = (tr.id, budget, scipy_seed)
                if key not in scipy_runs:
                    scipy_runs[key] = dict(scipy_fit(tr, budget, scipy_seed, a.scipy_popsize),
                                           plant_digest=plant_digest(tr))
                s = scipy_runs[key]
            row["scipy"] = s
            line += f" {s['score']:7.4f} {s['evaluations']:8d} {s['elapsed_s']:7.1f} {'yes' if r.score >= s['score'] else 'NO':>8}"
        print(line, flush=True)
        rows.append(row)
    found = sum(r["found"] for r in rows)
    print(f"flip found on {found}/{len(rows)} fits", end="")
    if not a.no_scipy:
        print(f"; fit >= scipy on {sum(r['score'] >= r['scipy']['score'] for r in rows)}/{len(rows)}", end="")
    print()
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=2)
            fh.write("\n")
    if a.write_scipy_reference and not a.no_scipy:
        import scipy

        budgets = {int(a.scipy_factor * r["evaluations"]) for r in rows}
        if len(budgets) != 1 or (len(seeds) != 1 and a.scipy_seed is None):
            raise SystemExit("--write-scipy-reference needs one scipy seed and one fit budget")
        ref = {"command": REFERENCE_COMMAND, "scipy": scipy.__version__, "budget": budgets.pop(),
               "seed": seeds[0] if a.scipy_seed is None else a.scipy_seed,
               "settings": f"differential_evolution(popsize={SCIPY_POPSIZE}, maxiter=ceil(budget / {6 * SCIPY_POPSIZE}) - 1, "
                           "polish=False, tol=0, "
                           "atol=0, mutation=(0.5, 1.0), recombination=0.7) on fit.objective, paper bounds",
               "trials": {r["trial"]: {k: r["scipy"][k] for k in ("score", "x", "evaluations", "plant_digest")}
                          for r in rows}}
        with open(a.write_scipy_reference, "w", encoding="utf-8") as fh:
            json.dump(ref, fh, indent=1)
            fh.write("\n")


if __name__ == "__main__":
    main()
