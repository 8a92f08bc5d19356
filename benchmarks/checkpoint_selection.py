"""Would picking a PPO checkpoint by its return on the training trials help on the held-out ones?

    python benchmarks/checkpoint_selection.py RUN/policies [--seeds 5] [--algo ppo]

For each seed's policy folder of an ``agents.compare`` run (``RUN/policies/{algo}_s{seed}``, trained
with checkpoints: ``checkpoints/{algo}_{steps}_steps.zip`` and their VecNormalize statistics) this
scores every checkpoint and the final ``model.zip`` on the training trials
(``agents.train.TRAIN_TRIALS``) and on the held-out trials (``EVAL_TRIALS``), each with
:func:`agents.compare.rollout` (the table's env: default reward, no randomization, the seed as
the reset seed), picks the one with the best mean training-trial return, and prints a row per
candidate and the held-out mean return and tongue-tip RMSE of the picked and of the final
policies. Model selection that looks only at training trials is fair; the held-out columns are
there to judge it. docs/policies.md ("PPO on the mouth plant") quotes it.
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def candidates(folder: pathlib.Path, algo: str) -> list:
    """``(steps, model.zip, vecnormalize.pkl)`` of each checkpoint (by steps), then the final policy (steps -1)."""
    out = []
    for p in (folder / "checkpoints").glob(f"{algo}_*_steps.zip"):
        steps = int(p.stem.split("_")[-2])
        out.append((steps, p, folder / "checkpoints" / f"{algo}_vecnormalize_{steps}_steps.pkl"))
    return sorted(out) + [(-1, folder / "model.zip", folder / "vecnormalize.pkl")]


def main(argv=None) -> int:
    from agents.compare import rollout, score
    from agents.train import EVAL_TRIALS, TRAIN_TRIALS, LoadedPolicy, trials_by_id

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("policies", help="an agents.compare run's policies folder")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--algo", default="ppo")
    a = ap.parse_args(argv)
    root = pathlib.Path(a.policies)
    train, held = trials_by_id(list(TRAIN_TRIALS)), trials_by_id(list(EVAL_TRIALS))
    picked, final = [], []
    print(f"{'seed':>4} {'steps':>7} {'train return':>12} {'held-out return':>15} {'held-out mm':>11}")
    with tempfile.TemporaryDirectory() as tmp:
        for s in range(a.seeds):
            folder = root / f"{a.algo}_s{s}"
            rows = []
            for steps, model, norm in candidates(folder, a.algo):
                d = pathlib.Path(tmp) / f"s{s}_{steps}"
                d.mkdir()
                shutil.copy(model, d / "model.zip")
                shutil.copy(norm, d / "vecnormalize.pkl")
                shutil.copy(folder / "train.json", d / "train.json")
                pol = LoadedPolicy(d, a.algo)
                tr_ret = float(np.mean([rollout(pol, t, seed=s)["return"] for t in train]))
                ho = [(rollout(pol, t, seed=s), t) for t in held]
                ho_ret = float(np.mean([ro["return"] for ro, _ in ho]))
                ho_mm = float(np.mean([score(ro, t)["rmse_tongue_mm"] for ro, t in ho]))
                rows.append((steps, tr_ret, ho_ret, ho_mm))
                label = "final" if steps < 0 else str(steps)
                print(f"{s:>4} {label:>7} {tr_ret:>12.1f} {ho_ret:>15.1f} {ho_mm:>11.2f}", flush=True)
            picked.append(max(rows, key=lambda r: r[1]))
            final.append(rows[-1])
    for name, rs in (("picked on the training trials", picked), ("final", final)):
        steps = ", ".join("final" if r[0] < 0 else str(r[0]) for r in rs)
        print(f"{name}: held-out return {np.mean([r[2] for r in rs]):.1f}, tongue RMSE "
              f"{np.mean([r[3] for r in rs]):.2f} mm (mean over seeds; steps {steps})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
