"""The fit's objective around a fitted point: why local searches stall on the mouth plant.

Scans ``fit.objective`` along each parameter axis through a point (default: the default fit of
``TRIAL`` at seed 0; ``--x`` gives one) and, with ``--to``, along the segment from it to
another point (e.g. scipy's best, to see whether the two lie in one basin). Prints, per axis,
the scores at ``--points`` offsets within ±``--width`` of the bound's width, and for the two
onsets the length of the plateau the point lies on (the RK4 step samples a step torque at its
stage times, so an onset matters only to half a step). docs/fitting.md quotes its output.

    python benchmarks/fit_landscape.py L-1_t3 [--x X0,..,X5] [--to Y0,..,Y5] [--width 0.003] [--points 13]
"""

from __future__ import annotations

import argparse

import numpy as np

import frogtongue
from frogtongue import fit

NAMES = ["T_o", "t_o", "T_c", "t_c", "s_gg", "s_hg"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("trial")
    ap.add_argument("--x", default=None, help="comma-separated SI parameter vector (default: the default fit's)")
    ap.add_argument("--to", default=None, help="a second SI vector: print the scores along the segment to it")
    ap.add_argument("--width", type=float, default=0.003, help="half-width of each axis scan, fraction of the bounds")
    ap.add_argument("--points", type=int, default=13)
    a = ap.parse_args()
    tr = {t.id: t for t in frogtongue.load_trials()}[a.trial]
    score, lo, hi = fit.objective(tr)
    lo, hi = np.asarray(lo), np.asarray(hi)
    if a.x:
        x = np.array([float(v) for v in a.x.split(",")])
    else:
        x = np.array(fit.fit_trial(tr, progress=False).x)
    print(f"{a.trial}: score {score(x):.4f} at " + ", ".join(f"{n} {(v - l) / (h - l):.4f}" for n, v, l, h in
                                                             zip(NAMES, x, lo, hi)) + " (fractions of the bounds)")
    offsets = np.linspace(-a.width, a.width, a.points)
    print(f"axis scans, offsets {offsets[0]:+.4f} .. {offsets[-1]:+.4f} of each bound's width:")
    for i, name in enumerate(NAMES):
        vals = []
        for e in offsets:
            y = x.copy()
            y[i] = np.clip(y[i] + e * (hi[i] - lo[i]), lo[i], hi[i])
            vals.append(score(y))
        print(f"  {name:<5} " + " ".join(f"{v:.4f}" for v in vals))
    for i in (1, 3):
        base, step = score(x), 1e-6
        ends = []
        for sign in (-1, 1):
            k = 0
            while k < 1000:
                y = x.copy()
                y[i] = x[i] + sign * (k + 1) * step
                if not lo[i] <= y[i] <= hi[i] or score(y) != base:
                    break
                k += 1
            ends.append(k * step)
        print(f"  {NAMES[i]} plateau: the score is unchanged from {-ends[0] * 1e3:.3f} to +{ends[1] * 1e3:.3f} ms "
              f"around it (1 us steps)")
    if a.to:
        y = np.array([float(v) for v in a.to.split(",")])
        vals = [score(x + s * (y - x)) for s in np.linspace(0, 1, 21)]
        print("segment to --to (21 points): " + " ".join(f"{v:.4f}" for v in vals))


if __name__ == "__main__":
    main()
