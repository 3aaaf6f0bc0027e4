#!/usr/bin/env bash
# Fuzzing, longer than CI's two seconds a reader (README.md, "Fuzzing"):
#   1. the stable fuzzer (crates/lut-cli/src/fuzz/): every reader of untrusted input (samples,
#      rays, control points, grid files, .lut tables, calibration files, photos) on mutated real
#      inputs, SECONDS each;
#   2. with --libfuzzer, also cargo-fuzz's coverage-guided targets for lut-core's parsers and
#      loader (fuzz/), SECONDS each; this installs a nightly toolchain and cargo-fuzz if missing.
# Usage: scripts/fuzz.sh [SECONDS] [--libfuzzer]    (SECONDS defaults to 120)
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=120
libfuzzer=0
for arg in "$@"; do
  case "$arg" in
    --libfuzzer) libfuzzer=1 ;;
    *[!0-9]*) echo "usage: scripts/fuzz.sh [SECONDS] [--libfuzzer]" >&2; exit 2 ;;
    *) seconds="$arg" ;;
  esac
done

echo "==> the stable fuzzer, ${seconds} s a reader"
LUT_FUZZ_SECONDS="$seconds" cargo test --locked -p lut-cli --bin lut fuzz_ \
  -- --test-threads 1 --nocapture 2>&1 | grep -E '^fuzz |panicked|FAILED|test result'

if [ "$libfuzzer" = 1 ]; then
  echo "==> cargo-fuzz (libFuzzer, coverage-guided), ${seconds} s a target"
  rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
  command -v cargo-fuzz >/dev/null || cargo install --locked cargo-fuzz
  cd fuzz
  for target in samples_parse table_from_bytes degree_grid_parse control_points_parse; do
    seeds=()
    [ -d "seeds/$target" ] && seeds=("seeds/$target")
    mkdir -p "corpus/$target"
    cargo +nightly fuzz run "$target" "corpus/$target" "${seeds[@]}" -- \
      -max_total_time="$seconds" -print_final_stats=1 2>&1 |
      grep -E '^stat::number_of_executed_units|^Done|ERROR|panicked' | sed "s/^/$target: /"
  done
fi
