#!/usr/bin/env bash
# Builds the Python package `fisheye_lut` (crates/lut-py) into target/test-venv and runs its
# pytest suite (crates/lut-py/tests), which compares it with the `lut` binary ($LUT_BIN, or
# target/debug/lut as `cargo test` builds it). Called by scripts/check.sh after `cargo test`.
#
# One release build of the extension: `pip install ./crates/lut-py` runs maturin (pinned in
# scripts/python-requirements.txt, no build isolation) with the workspace's target/ folder, so
# a second run only relinks what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/test-tools.sh
venv=target/test-venv
# pip leaves pinned requirements that are installed alone (no download).
"$venv/bin/pip" install --quiet --disable-pip-version-check -r scripts/python-requirements.txt

. scripts/test-lut.sh
LUT_BIN=$(realpath "$LUT_BIN")
export LUT_BIN

# The backend runs the venv's maturin; maturin finds the workspace's target/ through cargo, and
# CARGO_TARGET_DIR makes it explicit.
PATH="$(pwd)/$venv/bin:$PATH" CARGO_TARGET_DIR=$(pwd)/target "$venv/bin/pip" install --quiet --disable-pip-version-check \
  --no-build-isolation --force-reinstall --no-deps ./crates/lut-py

cd crates/lut-py/tests
exec "../../../$venv/bin/python" -m pytest -q -p no:cacheprovider "$@"
