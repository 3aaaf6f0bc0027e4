#!/usr/bin/env bash
# The Python package against lut-core and `lut` (BENCHMARKS.md, "Python"): release builds of
# `lut` and `compare_stages`, the package installed into target/test-venv as
# scripts/python-test.sh does, then bench/python.py.
#
#   bench/python.sh            # ROUNDS=5 PHOTOS=200 by default
set -euo pipefail
cd "$(dirname "$0")/.."

ROUNDS=${ROUNDS:-5}
PHOTOS=${PHOTOS:-200}
venv=target/test-venv
scripts/test-tools.sh
"$venv/bin/pip" install --quiet --disable-pip-version-check -r scripts/python-requirements.txt
cargo build --release --locked --quiet -p lut-cli --bin lut --example compare_stages
PATH="$(pwd)/$venv/bin:$PATH" CARGO_TARGET_DIR=$(pwd)/target "$venv/bin/pip" install --quiet --disable-pip-version-check \
  --no-build-isolation --force-reinstall --no-deps ./crates/lut-py
"$venv/bin/python" bench/python.py target/release/lut target/release/examples/compare_stages \
  target/bench-python "$ROUNDS" "$PHOTOS"
