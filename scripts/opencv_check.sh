#!/usr/bin/env bash
# Compares `lut samples` for OpenCV's lens models with OpenCV's own projections, in the Python
# virtual environment of scripts/test-tools.sh. Called by scripts/check.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/test-tools.sh
venv=target/test-venv
. scripts/test-lut.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$venv/bin/python" scripts/opencv_check.py "$LUT_BIN" "$work"
