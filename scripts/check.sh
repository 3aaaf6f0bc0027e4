#!/usr/bin/env bash
# Everything CI checks, in one script (run it before you push): formatting, lints, the whole
# test suite (the web app's egui_kittest tests render with wgpu on Mesa's lavapipe), the docs,
# a wasm32 build of lut-core without its default features, and the web page built and tested
# end to end in headless Chromium (scripts/web-test.sh).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

if command -v rustup >/dev/null 2>&1; then
  step "toolchain components"
  rustup component add rustfmt clippy >/dev/null
  rustup target add wasm32-unknown-unknown >/dev/null
fi

step "packages the web tests need (apt, once)"
scripts/web-deps.sh

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy"
cargo clippy --locked --workspace --all-targets -- -D warnings

step "cargo test"
cargo test --locked --workspace

step "cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --locked --workspace --no-deps

step "lut-core for wasm32 (no default features)"
cargo check --locked -p lut-core --no-default-features --target wasm32-unknown-unknown

step "cargo clippy for wasm32 (lut-web's browser code)"
cargo clippy --locked -p lut-web --target wasm32-unknown-unknown -- -D warnings

step "the web page end to end (build, serve, headless Chromium)"
scripts/web-test.sh

step "all checks passed"
