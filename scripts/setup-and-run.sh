#!/usr/bin/env bash
# Set everything up in ./.venv (Rust + Python 3.11 + pip are the only prerequisites) and run the
# main job: simulate the default strike (summary table, out/strike.png), then compare learned
# controllers (SB3 PPO, SAC) with the paper's open-loop EMG control on held-out trials and print
# the tables (python -m agents.compare: TongueTrack-v1 and a PreyCapture-v0 block; timings in
# docs/policies.md; artifacts in out/compare/).
# Extra arguments go to agents.compare (e.g. --quick for a one-minute run).
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
python -m pip install --quiet ".[agents]"
frogtongue strike --out out
python -m agents.compare --out out/compare "$@"
