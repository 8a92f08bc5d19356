"""How much does a strike depend on a tiny change of its inputs? The plants and the fit objective.

Part 1, the plants: each plant's default strike is run twice, once as it is and once with the
hyoglossus' excitation scaled by 1 + eps (eps = 1e-7 by default: a change far below anything an
EMG scale factor is fitted to), and the largest joint-angle difference max_i |q_i - q'_i| is
printed at a few times, with the time the mouth first shuts after opening (gape <= 1 deg). A
linear response keeps the difference near eps; growth by many orders of magnitude is sensitive
dependence. ``--contact-damping 1.5,...`` adds variants of the mouth plant with the
Hunt-Crossley damping c (s/m) set to each value (not a shipped plant: what a more dissipative
contact would change).

Part 2, the fit objective (``frogtongue.fit.objective``): for each shipped trial, at the stored
scipy optimum (benchmarks/fit_scipy_reference.json), the score at ``--samples`` points whose
coordinates are each scaled by 1 + u * ``--relative`` (u uniform in [-1, 1], seeded): their
spread is the objective's roughness at a scale far below any meaningful parameter change, to be
set beside the gaps between two optimizers' scores (docs/fitting.md).

    python benchmarks/sensitivity.py [--eps 1e-7] [--contact-damping 1.5] [--samples 32]
        [--relative 1e-6] [--no-objective] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np

import frogtongue
from frogtongue import fit

TIMES_MS = (50, 100, 150, 200, 250)
REFERENCE = pathlib.Path(__file__).resolve().parent / "fit_scipy_reference.json"


def strike_divergence(plant: frogtongue.Plant, eps: float, duration_s: float = 0.26) -> dict:
    """The default strike with the HG excitation scaled by 1 and by 1 + eps: the largest
    joint-angle difference at ``TIMES_MS`` (from the strike's start) and when the mouth first shuts."""
    muscle = "hg" if "hg" in plant.muscle_names else plant.muscle_names[-1]
    a = plant.simulate(duration_s, output_rate_hz=1000.0)
    b = plant.simulate(duration_s, output_rate_hz=1000.0, excitation_scale={muscle: 1.0 + eps})
    t = np.asarray(a.time_s)
    dq = np.abs(np.asarray(a.q) - np.asarray(b.q)).max(axis=1)
    gape = np.asarray(a.gape_deg)
    peak = int(np.argmax(gape))
    shut = np.flatnonzero(gape[peak:] <= 1.0)
    out = {"eps": eps, "muscle": muscle, "shut_ms": float((t[peak + shut[0]] - t[0]) * 1e3) if len(shut) else None}
    for ms in TIMES_MS:
        i = min(int(np.searchsorted(t, t[0] + ms * 1e-3)), len(t) - 1)
        out[f"dq_{ms}ms_rad"] = float(dq[: i + 1].max())
    return out


def with_contact_damping(plant: frogtongue.Plant, c_s_per_m: float) -> frogtongue.Plant:
    """``plant`` with the mouth's Hunt-Crossley damping set to ``c_s_per_m`` (s/m); also used by
    residual_sensitivity.py."""
    d = plant.to_dict()
    if not d.get("contact"):
        raise SystemExit(f"--contact-damping: plant {plant.name!r} has no mouth contacts")
    d["contact"]["damping_s_per_m"] = float(c_s_per_m)
    d["name"] = f"{plant.name} (c = {c_s_per_m:g} s/m)"
    return frogtongue.Plant.from_dict(d)


def objective_roughness(samples: int, relative: float, seed: int = 0) -> list:
    ref = json.loads(REFERENCE.read_text(encoding="utf-8"))
    trials = {t.id: t for t in frogtongue.load_trials()}
    rng = np.random.default_rng(seed)
    rows = []
    for tid, r in ref["trials"].items():
        score, lo, hi = fit.objective(trials[tid])
        x = np.asarray(r["x"], float)
        s0 = score(x)
        near = []
        for _ in range(samples):
            y = np.clip(x * (1.0 + relative * rng.uniform(-1.0, 1.0, x.shape)), lo, hi)
            near.append(score(y))
        near = np.asarray(near)
        rows.append({"trial": tid, "score": s0, "min": float(near.min()), "max": float(near.max()),
                     "std": float(near.std(ddof=1)), "below_by_median": float(s0 - np.median(near))})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--eps", type=float, default=1e-7)
    ap.add_argument("--contact-damping", default="", help="comma-separated c (s/m) for mouth-plant variants")
    ap.add_argument("--samples", type=int, default=32)
    ap.add_argument("--relative", type=float, default=1e-6)
    ap.add_argument("--no-objective", action="store_true")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()

    plants = [frogtongue.Plant.preset("mallett-2001"), frogtongue.Plant.preset("litoria-caerulea")]
    plants += [with_contact_damping(plants[1], float(c)) for c in a.contact_damping.split(",") if c]
    print(f"Part 1: default strike, HG excitation x (1 + {a.eps:g}); max |dq| (rad) up to each time")
    print(f"{'plant':<34} {'shuts ms':>8} " + " ".join(f"{f'{ms} ms':>9}" for ms in TIMES_MS))
    part1 = []
    for p in plants:
        d = strike_divergence(p, a.eps)
        d["plant"] = p.name
        part1.append(d)
        shut = "-" if d["shut_ms"] is None else f"{d['shut_ms']:.0f}"
        print(f"{p.name:<34} {shut:>8} " + " ".join(f"{d[f'dq_{ms}ms_rad']:9.1e}" for ms in TIMES_MS))
    out = {"eps": a.eps, "strikes": part1}
    if not a.no_objective:
        print(f"\nPart 2: fit objective at scipy's stored optimum and {a.samples} points within a relative "
              f"{a.relative:g} of it")
        print(f"{'trial':<8} {'score':>8} {'min':>8} {'max':>8} {'std':>8} {'score - median':>14}")
        rows = objective_roughness(a.samples, a.relative)
        for r in rows:
            print(f"{r['trial']:<8} {r['score']:8.5f} {r['min']:8.5f} {r['max']:8.5f} {r['std']:8.5f} "
                  f"{r['below_by_median']:14.5f}")
        out["objective"] = {"samples": a.samples, "relative": a.relative, "rows": rows}
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
