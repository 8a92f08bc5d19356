"""How much a constant residual on the open-loop EMG fit costs, per action channel.

    python benchmarks/residual_sensitivity.py [--trials L-1_t1,L-3_t1] [--seed 0] [--fit-cache DIR]
        [--fractions 0.0025,0.005,0.01] [--contact-damping C]

For each trial: the open-loop fit (``frogtongue fit``'s default settings, fitter ``--seed``;
:func:`agents.residual.cached_fit`) replayed through TongueTrack-v1 in ``action_mode="raw"``,
then the same with a constant residual of ± each fraction of one channel's raw action range
(jaw torque ±T_max, GG and HG 0..1) added at every step (clipped to the box, as
:class:`agents.residual.ResidualPolicy` does). Prints the episode return of each. It sizes the
residual of residual PPO (docs/policies.md, "PPO and the success bar").

``--contact-damping C``: every trial's plant (:func:`frogtongue.fit.plant_for_trial`) with the
mouth's Hunt-Crossley damping set to C s/m, for the fit and the rollouts alike (fitted afresh, no
cache): whether the sensitivity comes from the tongue's rattle in the shut mouth (docs/fitting.md,
"How rough the objective is").
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


class _Const:
    env_kwargs: dict = {}

    def __init__(self, a) -> None:
        self.a = np.asarray(a, np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.a, None


def main(argv=None) -> int:
    from agents.compare import rollout
    from agents.openloop import OpenLoopEMGPolicy
    from agents.residual import ResidualPolicy, cached_fit, fit_settings
    from agents.train import trials_by_id
    from frogtongue.fit import fit_trial, plant_for_trial
    from sensitivity import with_contact_damping  # benchmarks/, the script's own folder

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--trials", default="L-1_t1,L-3_t1")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--fit-cache", default=None, help="folder of cached fits (agents.compare --fit-cache)")
    p.add_argument("--fractions", default="0.0025,0.005,0.01")
    p.add_argument("--contact-damping", type=float, default=None, metavar="C",
                   help="the plants' contact damping in s/m (default: the presets' own)")
    a = p.parse_args(argv)
    fractions = [float(f) for f in a.fractions.split(",") if f]
    print("| trial | fit return | channel | " + " | ".join(f"{s}{f * 100:g} %" for f in fractions for s in "+-")
          + " |")
    print("|---|---|---|" + "---|" * (2 * len(fractions)))
    peaks = []
    for tr in trials_by_id([t for t in a.trials.split(",") if t]):
        if a.contact_damping is None:
            base, kw = OpenLoopEMGPolicy(cached_fit(tr, a.seed, None, a.fit_cache), tr).actions, {}
        else:
            plant = with_contact_damping(plant_for_trial(tr), a.contact_damping)
            res = fit_trial(tr, plant, seed=a.seed, progress=False, **fit_settings(None))
            base, kw = OpenLoopEMGPolicy(res, tr).actions, {"plant": plant}
        peaks.append(f"{tr.id}: GG {np.max(base[:, 1]):.4f}, HG {np.max(base[:, 2]):.4f}")
        # scale 1: the residual action is the fraction of the range itself
        ret0 = rollout(ResidualPolicy(_Const([0, 0, 0]), base, 1.0, False, env_kwargs=kw), tr, 0, raw=True)["return"]
        for j, ch in enumerate(("jaw torque", "GG", "HG")):
            cells = []
            for f in fractions:
                for sign in (1.0, -1.0):
                    r = np.zeros(3)
                    r[j] = sign * f
                    cells.append(rollout(ResidualPolicy(_Const(r), base, 1.0, False, env_kwargs=kw), tr, 0,
                                         raw=True)["return"])
            print(f"| {tr.id} | {ret0:.1f} | {ch} | " + " | ".join(f"{c:.1f}" for c in cells) + " |", flush=True)
    print("\nPeak excitation of each fit (raw action, what the base sends):", "; ".join(peaks))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
