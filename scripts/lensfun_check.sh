#!/usr/bin/env bash
# Compares `lut samples --lensfun` with lensfun itself (lensfunpy, which wraps liblensfun 0.3.4)
# on the same database files, in the Python virtual environment of scripts/test-tools.sh: every
# fisheye and every rectilinear lens under 20 mm equivalent of the database (BENCHMARKS.md,
# "lensfun"; about 4 minutes on 2 cores), as scripts/check.sh runs it. Arguments go to
# scripts/lensfun_check.py (`--lenses FILE` checks only the MODEL|CROP FACTOR lines of FILE).
# LUT_LENSFUN_DB names another database folder.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/test-tools.sh
venv=target/test-venv
db=${LUT_LENSFUN_DB:-/usr/share/lensfun/version_1}
. scripts/test-lut.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$venv/bin/python" scripts/lensfun_check.py "$LUT_BIN" "$db" "$work" "$@"
