#!/usr/bin/env bash
# Set everything up in ./.venv and run every test and check: formatting and lints (cargo fmt,
# clippy with warnings as errors, for the core and the binding), the Rust core (cargo test: unit,
# property and doc tests, and a build of the criterion benches so they cannot rot), the Python
# suite (pytest, property tests included) and the native module's stub against the built binding
# (mypy.stubtest).
#
# Property-test budgets: CI runs the defaults (proptest: 64 cases per property; hypothesis: the
# "ci" profile). For a long local run:
#   PROPTEST_CASES=2000 FROGTONGUE_HYPOTHESIS_PROFILE=long bash scripts/setup-and-test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
step() { echo "== [${SECONDS} s] $*"; }
trap 'echo "== [${SECONDS} s] end (exit $?)"' EXIT
step "cargo fmt --check"
cargo fmt --all --check
step "cargo clippy (core and binding, all targets, warnings are errors)"
cargo clippy --locked --workspace --all-targets -- -D warnings
step "cargo test (pure Rust core; no Python needed)"
cargo test --locked
cargo bench --locked --no-run -p frogtongue
step "Python environment"
python3 -m venv .venv
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
# test: the suite's own needs; scale: Ray Tune/RLlib, RL Zoo and Optuna (tests/test_sweep.py, test_zoo.py,
# test_rllib.py run on a local Ray with 2 CPUs)
python -m pip install --quiet -e '.[test,scale]'
step "pytest"
python -m pytest -q -p no:cacheprovider "$@"
step "mypy.stubtest frogtongue._native (the .pyi matches the binding)"
python -m mypy.stubtest frogtongue._native
