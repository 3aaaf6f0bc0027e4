#!/usr/bin/env bash
# Builds the web page into target/web (or $1): lut-web for wasm32 in release, wasm-bindgen's
# JS glue, the module shrunk by wasm-opt, and index.html. Installs the wasm32 target, the
# wasm-bindgen CLI whose version matches Cargo.lock and binaryen's wasm-opt (npm's: Debian's
# is too old and breaks the module) if they are missing; needs nothing but the package
# registries.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/web}"
BINARYEN_VERSION=132.0.0

if command -v rustup >/dev/null 2>&1; then
  rustup target add wasm32-unknown-unknown >/dev/null 2>&1
fi

# The CLI must be exactly the version of the wasm-bindgen crate in Cargo.lock.
want=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
have=$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)
if [ "$have" != "$want" ]; then
  echo "installing wasm-bindgen-cli $want (a few minutes, once)"
  # Not --locked: one of the CLI's locked dependencies is no longer served.
  cargo install --quiet wasm-bindgen-cli --version "$want"
fi

# wasm-opt from npm's binaryen, kept under target/.
binaryen=target/binaryen
wasm_opt="$binaryen/node_modules/.bin/wasm-opt"
if [ ! -x "$wasm_opt" ]; then
  echo "installing binaryen $BINARYEN_VERSION (npm) for wasm-opt"
  npm install --silent --no-save --no-audit --no-fund --prefix "$binaryen" \
    "binaryen@$BINARYEN_VERSION" >/dev/null
fi

cargo build --locked --profile web --target wasm32-unknown-unknown -p lut-web
rm -rf "$out.partial"
mkdir -p "$out.partial"
wasm-bindgen --target web --no-typescript --out-name lut_web --out-dir "$out.partial" \
  target/wasm32-unknown-unknown/web/lut-web.wasm
# Size first (the page downloads it), without the debug lines the release profile keeps; the
# module's own feature section says which features wasm-opt may use.
"$wasm_opt" -Oz --strip-debug "$out.partial/lut_web_bg.wasm" -o "$out.partial/lut_web_bg.opt.wasm"
mv "$out.partial/lut_web_bg.opt.wasm" "$out.partial/lut_web_bg.wasm"
cp crates/lut-web/index.html "$out.partial/"
rm -rf "$out"
mv "$out.partial" "$out"
size=$(stat -c %s "$out/lut_web_bg.wasm")
echo "built $out: index.html, lut_web.js, lut_web_bg.wasm ($((size / 1024)) KiB)"
