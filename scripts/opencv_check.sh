#!/usr/bin/env bash
# Compares `lut samples` for OpenCV's lens models with OpenCV's own projections, in a Python
# virtual environment kept under target/ (made once, then reused). Called by scripts/check.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

venv=target/opencv-venv
if ! "$venv/bin/python" -c 'import cv2, numpy' >/dev/null 2>&1; then
  if ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
    # Debian keeps venv's pip bootstrap in its own package.
    if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
      apt-get install -y -qq python3-venv >/dev/null 2>&1 ||
        { apt-get update -qq >/dev/null && apt-get install -y -qq python3-venv >/dev/null; }
    else
      echo "python3 with venv is needed (Debian: apt-get install python3-venv)" >&2
      exit 1
    fi
  fi
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r scripts/opencv-requirements.txt
fi

cargo build --locked --quiet -p lut-cli
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$venv/bin/python" scripts/opencv_check.py target/debug/lut "$work"
