#!/usr/bin/env bash
# lut against OpenCV on the same machine, in the same run: the workloads of BENCHMARKS.md
# ("Against OpenCV"), alternating lut and OpenCV round by round, medians over the rounds.
#
#   bench/compare.sh            # ROUNDS=5 RUNS=5 THREADS=2 by default
#
# OpenCV (opencv-python-headless, numpy) comes from the virtual environment that
# scripts/test-tools.sh makes under target/. Both sides get the same lens: a Kannala-Brandt
# model for OpenCV, and the samples that model gives for lut (bench/workloads.py).
set -euo pipefail
cd "$(dirname "$0")/.."

ROUNDS=${ROUNDS:-5}
RUNS=${RUNS:-5}
THREADS=${THREADS:-2}
export RAYON_NUM_THREADS=$THREADS THREADS

scripts/test-tools.sh
py=target/test-venv/bin/python
cargo build --release --locked --quiet -p lut-cli --bin lut --example compare_stages
lut=target/release/lut
stages=target/release/examples/compare_stages

work=target/compare
rm -rf "$work"
mkdir -p "$work"
echo "making the workloads in $work"
"$py" bench/workloads.py assets/samyang-12mm/street.jpg "$work"
# The ROS lens scaled to the 12 MP photo: lut samples its model on a 5 x 10 degree grid to phi 100.
"$lut" samples --from "$work/ros.yaml" --step 5x10 --max-phi 100 -o "$work/ros.csv" >/dev/null
for table in batch 12mp; do
  "$lut" build "$work/$table.csv" -o "$work/$table.lut" --keep-outliers >/dev/null
done

now() { date +%s.%N; }
for round in $(seq "$ROUNDS"); do
  echo "round $round of $ROUNDS"
  for workload in "1200 1200 1200x1200" "12mp 12mp 3000x3000" "ros 12mp 3000x3000"; do
    set -- $workload
    "$stages" "$work/$1.csv" "$work/$2.png" 120 "$3" "$RUNS" "$work/$1-lut.png" >>"$work/lut-$1.jsonl"
    "$py" bench/opencv_stages.py "$work/$1.json" "$work/$2.png" 120 "$3" "$RUNS" "$work/$1-cv.png" \
      >>"$work/cv-$1.jsonl"
  done
  rm -rf "$work/out-lut" "$work/out-cv"
  start=$(now)
  "$lut" undistort "$work/batch.lut" "$work/batch" -o "$work/out-lut" --fov 120 --radius 800 \
    --size 1600x1200 --format jpeg --quality 95 --jobs "$THREADS" 2>/dev/null
  echo "{\"batch\": $(awk "BEGIN { print $(now) - $start }")}" >>"$work/lut-batch.jsonl"
  "$py" bench/opencv_stages.py --batch "$work/batch.json" "$work/batch" 120 1600x1200 \
    "$work/out-cv" 95 >>"$work/cv-batch.jsonl"
done

# Peak memory of correcting the 12 MP photo (decode, map, remap, encode), against the bytes of
# the source and the output images.
/usr/bin/time -v "$lut" undistort "$work/12mp.lut" "$work/12mp.png" -o "$work/mem" --fov 120 \
  --radius 1500 --size 3000x3000 --max-megapixels 20 2>"$work/time.txt" >/dev/null || true
peak_kib=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$work/time.txt")
echo "{\"peak_bytes\": $((peak_kib * 1024)), \"data_bytes\": $((4000 * 3000 * 3 + 3000 * 3000 * 3))}" \
  >"$work/memory.json"

"$py" bench/summarise.py "$work"
