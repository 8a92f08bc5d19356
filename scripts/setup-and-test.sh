#!/usr/bin/env bash
# Set everything up in ./.venv and run every test: the Rust core (cargo test, doc tests, and a
# build of the criterion benches so they cannot rot) and the Python suite (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== cargo test (pure Rust core; no Python needed)"
cargo test --locked
cargo bench --locked --no-run -p frogtongue
echo "== Python environment"
python3 -m venv .venv
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
# test: the suite's own needs; scale: Ray Tune/RLlib, RL Zoo and Optuna (tests/test_sweep.py, test_zoo.py,
# test_rllib.py run on a local Ray with 2 CPUs)
python -m pip install --quiet -e '.[test,scale]'
echo "== pytest"
python -m pytest -q -p no:cacheprovider "$@"
