"""Export a run's trained policies as small shipped policies (agents/pretrained).

    python -m agents.export RUN/policies [--out agents/pretrained] [--results RUN]

Every ``{algo}_s{seed}``, ``prey_{algo}_s{seed}`` and ``ppo_trial_{trial}_s{seed}`` folder of
``RUN/policies`` (an ``agents.compare`` run; of a ``ppo_trial`` run or the ``ppo`` row's, the kept policy in its
``best/``, agents.compare.kept_policy_source)
becomes ``OUT/<same name>/`` with the acting network alone
(``policy.pt``: no optimizer state, no critic, no replay buffer), the observation statistics
(``obs_norm.npz``) and ``train.json`` (:func:`agents.train.export_small`). They act as the
full policies do, bit for bit, so ``python -m agents.compare --load pretrained`` rebuilds the
run's learned rows and ``python -m agents.evaluate --pretrained NAME`` scores one, with no training.
With ``--results RUN``, ``OUT/expected.json`` records the run's return of each seed-0 policy on
the episode ``agents.evaluate --pretrained NAME --episodes 1`` plays (TongueTrack: the first of
the policy's default trials, agents.evaluate.default_trials, reset seed 0 -- the first held-out
trial, or a ``ppo_trial`` policy's own; PreyCapture: prey 0 of seed 0), which tests/test_agents.py
checks.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import re
import sys

from .compare import kept_policy_source
from .train import export_small

NAME = re.compile(r"^(prey_)?(ppo|sac|tqc|crossq)_s\d+$")
#: A ``ppo_trial`` policy (PPO trained on one held-out trial, agents.compare.PER_TRIAL). Its run, like the
#: ``ppo`` row's, keeps the policy that is evaluated in ``best/``, and that is what is exported.
TRIAL_NAME = re.compile(r"^ppo_trial_(?P<trial>.+)_s(?P<seed>\d+)$")


def export_all(src, out) -> dict:
    """{name: {file: bytes}} for every policy folder of ``src`` exported to ``out``."""
    src, out = pathlib.Path(src), pathlib.Path(out)
    sizes = {}
    for folder in sorted(p for p in src.iterdir() if p.is_dir() and (NAME.match(p.name) or TRIAL_NAME.match(p.name))):
        sizes[folder.name] = export_small(kept_policy_source(folder), out / folder.name)
    if not sizes:
        raise FileNotFoundError(f"no {{algo}}_s{{seed}} policy folders in {src}")
    return sizes


def expected_returns(run, names) -> dict:
    """{name: return} of the seed-0 policies among ``names`` from a run's results.csv / prey_results.csv."""
    from .train import EVAL_TRIALS

    run = pathlib.Path(run)
    out = {}
    for fname, trial in (("results.csv", EVAL_TRIALS[0]), ("prey_results.csv", "prey_0")):
        with open(run / fname, newline="", encoding="utf-8") as fh:
            for r in csv.DictReader(fh):
                name = ("prey_" if fname.startswith("prey") else "") + f"{r['controller']}_s{r['seed']}"
                if name in names and r["seed"] == "0" and r["trial"] == trial:
                    out[name] = float(r["return"])
                own = f"{r['controller']}_{r['trial']}_s{r['seed']}"  # a ppo_trial policy on its own trial
                if own in names and r["seed"] == "0" and TRIAL_NAME.match(own):
                    out[own] = float(r["return"])
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.export", description=__doc__.split("\n")[0])
    p.add_argument("policies", help="a run's policies folder (agents.compare --out DIR: DIR/policies)")
    p.add_argument("--out", default=str(pathlib.Path(__file__).resolve().parent / "pretrained"))
    p.add_argument("--results", default=None, help="the run folder: write OUT/expected.json from its results")
    a = p.parse_args(argv)
    sizes = export_all(a.policies, a.out)
    for name, files in sizes.items():
        print(f"{name}: " + ", ".join(f"{f} {n / 1024:.1f} kB" for f, n in files.items()))
    if a.results:
        exp = expected_returns(a.results, set(sizes))
        (pathlib.Path(a.out) / "expected.json").write_text(json.dumps(exp, indent=2) + "\n", encoding="utf-8")
        print(f"expected.json: {exp}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
