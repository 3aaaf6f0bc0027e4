#!/usr/bin/env bash
# The end-to-end test of the web page: builds it (scripts/build-web.sh), serves it on
# 127.0.0.1 and drives it in Debian's headless Chromium with playwright-core, on WebGL2 and
# on WebGPU. Screenshots go to target/web-e2e/; with --screenshot, the page's screenshot also
# replaces docs/web-screenshot.png (the README's picture).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/web-deps.sh
scripts/build-web.sh target/web

e2e=crates/lut-web/e2e
if [ ! -f "$e2e/node_modules/playwright-core/package.json" ] || [ ! -f "$e2e/node_modules/pngjs/package.json" ]; then
  (cd "$e2e" && npm ci --no-audit --no-fund --silent)
fi
node "$e2e/page.test.mjs" target/web target/web-e2e
if [ "${1:-}" = "--screenshot" ]; then
  cp target/web-e2e/page.png docs/web-screenshot.png
  echo "updated docs/web-screenshot.png"
fi
