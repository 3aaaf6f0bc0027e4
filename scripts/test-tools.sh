#!/usr/bin/env bash
# Installs the outside programs that the tests run against (idempotent, quiet):
# - ffmpeg (Debian), whose `remap` filter must apply `lut export`'s PGM maps exactly;
# - a Python virtual environment at target/test-venv with numpy and opencv-python-headless
#   (PyPI), whose `cv2.remap` must apply `lut export`'s .npy maps.
# The tests find them through LUT_TEST_PYTHON, set by scripts/check.sh after running this.
set -euo pipefail
cd "$(dirname "$0")/.."

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

if ! command -v ffmpeg >/dev/null 2>&1; then
  echo "installing ffmpeg (Debian package)"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=600 \
    --no-install-recommends ffmpeg >/dev/null
fi

venv=target/test-venv
if ! "$venv/bin/python" -c 'import cv2, numpy' >/dev/null 2>&1; then
  echo "creating $venv with numpy and opencv-python-headless"
  if ! python3 -m venv "$venv" >/dev/null 2>&1; then
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=600 \
      python3-venv >/dev/null
    python3 -m venv "$venv"
  fi
  "$venv/bin/pip" install --quiet --disable-pip-version-check numpy opencv-python-headless
fi
