#!/usr/bin/env bash
# Compares `lut samples` for OpenCV's lens models with OpenCV's own projections, in the Python
# virtual environment of scripts/test-tools.sh. Called by scripts/check.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/test-tools.sh
venv=target/test-venv
# The `lut` that `cargo test` built (scripts/check.sh), or one built here with the test profile.
# Not the dev profile: its build would replace cargo test's optimised target/debug/lut with one
# ten times slower, which the lensfun check after this runs 251 times.
lut=${LUT_BIN:-}
if [ -z "$lut" ]; then
  cargo build --locked --quiet --profile test -p lut-cli --bin lut
  lut=target/debug/lut
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$venv/bin/python" scripts/opencv_check.py "$lut" "$work"
