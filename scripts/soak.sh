#!/usr/bin/env bash
# The soak test at full size (tests/soak.rs; CI runs 300 photos and 8 stops): a batch of 2,000
# small photos with damaged ones among them, stopped 40 times at random points (SIGKILL, SIGINT,
# SIGTERM) and restarted until it completes; then every good photo must be corrected exactly
# once, every damaged one reported, no temporary file left, and the peak memory flat.
# Usage: scripts/soak.sh [PHOTOS] [STOPS] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
LUT_SOAK_PHOTOS="${1:-2000}" LUT_SOAK_KILLS="${2:-40}" LUT_SOAK_SEED="${3:-$RANDOM}" \
  cargo test --locked -p lut-cli --test workspace soak -- --nocapture 2>&1 |
  grep -E '^soak:|panicked|FAILED|test result|assert'
