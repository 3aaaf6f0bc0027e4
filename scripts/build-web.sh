#!/usr/bin/env bash
# Builds the web page into target/web (or $1): lut-web for wasm32 in release, wasm-bindgen's
# JS glue, and index.html. Installs the wasm32 target and the wasm-bindgen CLI whose version
# matches Cargo.lock if they are missing; needs nothing but the package registries.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/web}"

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

cargo build --locked --release --target wasm32-unknown-unknown -p lut-web
rm -rf "$out.partial"
mkdir -p "$out.partial"
wasm-bindgen --target web --no-typescript --out-name lut_web --out-dir "$out.partial" \
  target/wasm32-unknown-unknown/release/lut-web.wasm
cp crates/lut-web/index.html "$out.partial/"
rm -rf "$out"
mv "$out.partial" "$out"
size=$(stat -c %s "$out/lut_web_bg.wasm")
echo "built $out: index.html, lut_web.js, lut_web_bg.wasm ($((size / 1024)) KiB)"
