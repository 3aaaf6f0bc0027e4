#!/usr/bin/env bash
# Everything CI checks, in one script (run it before you push): formatting, lints, the whole
# test suite (the web app's egui_kittest tests render with wgpu on Mesa's lavapipe), the Python
# package's pytest suite, the lens models against OpenCV, lensfun's lenses against lensfunpy, the
# docs, a wasm32 build of lut-core without its default features, the fuzz targets' lints, and
# the web page built and tested end to end in headless Chromium.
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

step "test tools (ffmpeg, Python with OpenCV)"
scripts/test-tools.sh
export LUT_REQUIRE_TEST_TOOLS=1

step "cargo test"
cargo test --locked --workspace

# One release build of the extension (pip install ./crates/lut-py, incremental in target/), then
# its pytest suite against the target/debug/lut that `cargo test` built.
step "the Python package (scripts/python-test.sh)"
LUT_BIN=target/debug/lut scripts/python-test.sh

step "lens models against OpenCV (scripts/opencv_check.sh)"
LUT_BIN=target/debug/lut scripts/opencv_check.sh

step "lensfun's lenses against lensfun itself (scripts/lensfun_check.sh, the whole database)"
LUT_BIN=target/debug/lut scripts/lensfun_check.sh

step "cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --locked --workspace --no-deps

step "lut-core for wasm32 (no default features)"
cargo check --locked -p lut-core --no-default-features --target wasm32-unknown-unknown

# The stable fuzzer of every reader runs in `cargo test` (2 s a reader; scripts/fuzz.sh runs it
# longer). The cargo-fuzz targets need nightly and cargo-fuzz (minutes to install and build with
# sanitizers), so CI only lints them on stable; `scripts/fuzz.sh --libfuzzer` runs them.
step "fuzz targets (lint only)"
rustfmt --check --edition 2024 fuzz/fuzz_targets/*.rs
cargo clippy --locked --manifest-path fuzz/Cargo.toml -- -D warnings

step "cargo clippy for wasm32 (lut-web's browser code)"
cargo clippy --locked -p lut-web --target wasm32-unknown-unknown -- -D warnings

step "the web page end to end (build, serve, headless Chromium)"
scripts/web-test.sh

step "all checks passed"
