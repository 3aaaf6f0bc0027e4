#!/usr/bin/env bash
# Serves the built page (scripts/build-web.sh) on http://127.0.0.1:${PORT:-8080}/.
set -euo pipefail
cd "$(dirname "$0")/.."
dir="${1:-target/web}"
if [ ! -f "$dir/index.html" ]; then
  echo "error: $dir/index.html is missing: run scripts/build-web.sh first" >&2
  exit 1
fi
port="${PORT:-8080}"
echo "serving $dir on http://127.0.0.1:$port/ (Ctrl-C stops)"
exec python3 -m http.server "$port" --bind 127.0.0.1 --directory "$dir"
