"""Export a run's trained policies as small shipped policies (agents/pretrained).

    python -m agents.export RUN/policies [--out agents/pretrained]

Every ``{algo}_s{seed}`` and ``prey_{algo}_s{seed}`` folder of ``RUN/policies`` (an
``agents.compare`` run) becomes ``OUT/<same name>/`` with the acting network alone
(``policy.pt``: no optimizer state, no critic, no replay buffer), the observation statistics
(``obs_norm.npz``) and ``train.json`` (:func:`agents.train.export_small`). They act as the
full policies do, bit for bit, so ``python -m agents.compare --load pretrained`` rebuilds the
run's learned rows and ``python -m agents.evaluate --pretrained NAME`` scores one, with no training.
"""

from __future__ import annotations

import argparse
import pathlib
import re
import sys

from .train import export_small

NAME = re.compile(r"^(prey_)?(ppo|sac|tqc|crossq)_s\d+$")


def export_all(src, out) -> dict:
    """{name: {file: bytes}} for every policy folder of ``src`` exported to ``out``."""
    src, out = pathlib.Path(src), pathlib.Path(out)
    sizes = {}
    for folder in sorted(p for p in src.iterdir() if p.is_dir() and NAME.match(p.name)):
        sizes[folder.name] = export_small(folder, out / folder.name)
    if not sizes:
        raise FileNotFoundError(f"no {{algo}}_s{{seed}} policy folders in {src}")
    return sizes


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.export", description=__doc__.split("\n")[0])
    p.add_argument("policies", help="a run's policies folder (agents.compare --out DIR: DIR/policies)")
    p.add_argument("--out", default=str(pathlib.Path(__file__).resolve().parent / "pretrained"))
    a = p.parse_args(argv)
    for name, files in export_all(a.policies, a.out).items():
        print(f"{name}: " + ", ".join(f"{f} {n / 1024:.1f} kB" for f, n in files.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
