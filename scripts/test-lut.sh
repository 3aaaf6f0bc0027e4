# Sourced by the checks that run `lut` against other tools (opencv_check.sh, lensfun_check.sh,
# python-test.sh): sets LUT_BIN to the `lut` they test. scripts/check.sh passes the one
# `cargo test` built; alone, one is built here with the test profile, optimised like it. Never
# the dev profile: its build would also replace cargo test's target/debug/lut with one ten
# times slower, which the lensfun check runs 251 times.
if [ -z "${LUT_BIN:-}" ]; then
  cargo build --locked --quiet --profile test -p lut-cli --bin lut
  LUT_BIN=target/debug/lut
fi
