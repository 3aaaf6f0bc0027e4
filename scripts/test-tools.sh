#!/usr/bin/env bash
# Installs the outside programs that the tests run against (idempotent, quiet):
# - ffmpeg (Debian), whose `remap` filter must apply `lut export`'s PGM maps exactly;
# - a Python virtual environment at target/test-venv with numpy and OpenCV (PyPI, the versions
#   pinned in scripts/opencv-requirements.txt), whose `cv2.remap` must apply `lut export`'s .npy
#   maps and whose projections the lens models must match (scripts/opencv_check.sh).
# - lensfun's database (Debian's liblensfun-data-v1, /usr/share/lensfun/version_1), which
#   `lut samples --lensfun` reads, and lensfunpy (PyPI, pinned in the same requirements file),
#   which wraps liblensfun itself (scripts/lensfun_check.sh compares the two).
# The export tests look for target/test-venv/bin/python (or $LUT_TEST_PYTHON).
set -euo pipefail
cd "$(dirname "$0")/.."

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

if ! command -v ffmpeg >/dev/null 2>&1; then
  echo "installing ffmpeg (Debian package)"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=600 \
    --no-install-recommends ffmpeg >/dev/null
fi

if [ ! -f /usr/share/lensfun/version_1/slr-nikon.xml ]; then
  echo "installing lensfun's database (Debian package liblensfun-data-v1)"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=600 \
    --no-install-recommends liblensfun-data-v1 >/dev/null
fi

venv=target/test-venv
if ! "$venv/bin/python" -c 'import cv2, numpy, lensfunpy; cv2.omnidir' >/dev/null 2>&1; then
  echo "creating $venv with scripts/opencv-requirements.txt"
  rm -rf "$venv"
  if ! python3 -m venv "$venv" >/dev/null 2>&1; then
    # Debian keeps venv's pip bootstrap in its own package.
    rm -rf "$venv"
    as_root apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=600 \
      python3-venv >/dev/null
    python3 -m venv "$venv"
  fi
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r scripts/opencv-requirements.txt
fi
