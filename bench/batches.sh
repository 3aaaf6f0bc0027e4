#!/usr/bin/env bash
# Batches of 16, 50 and 200 JPEGs, 1600x1200 corrected to a 1200x1200 view of 120 degrees
# written at JPEG quality 92 (issue 29's workload; BENCHMARKS.md): `lut undistort` from the
# `.lut` and from the samples file against the OpenCV loop of imread, remap and imwrite, in one
# process and as two (multiprocessing.Pool(2), one thread each), round by round, medians over
# the rounds. Ratios are OpenCV's time over lut's. Run bench/compare.sh first: it makes the workloads in
# target/compare (the 50 photos, their lens for OpenCV, its samples and table for lut).
#
#   bench/batches.sh            # ROUNDS=5 THREADS=2 by default
set -euo pipefail
cd "$(dirname "$0")/.."

ROUNDS=${ROUNDS:-5}
THREADS=${THREADS:-2}
export RAYON_NUM_THREADS=$THREADS THREADS

work=target/compare
py=target/test-venv/bin/python
lut=target/release/lut
for needed in "$work/batch.lut" "$work/batch.csv" "$work/batch.json" "$py" "$lut"; do
  [ -e "$needed" ] || { echo "$needed is missing: run bench/compare.sh first" >&2; exit 1; }
done

# 16 of the photos, and the 50 four times over under other names.
batches="$work/batches"
rm -rf "$batches"
mkdir -p "$batches/16" "$batches/200"
ls "$work"/batch/*.jpg | head -16 | xargs -I{} cp {} "$batches/16/"
for k in 0 1 2 3; do
  for f in "$work"/batch/*.jpg; do cp "$f" "$batches/200/r$k-$(basename "$f")"; done
done
ln -sfn "$(pwd)/$work/batch" "$batches/50"

now() { date +%s.%N; }
median() { sort -n "$1" | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
echo "| photos | OpenCV loop | OpenCV, 2 processes | lut from the .lut | ratio | ratio, 2 processes | lut from the samples | ratio | ratio, 2 processes |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for n in 16 50 200; do
  for side in lut csv cv cv2; do : >"$batches/$n-$side.txt"; done
  for _ in $(seq "$ROUNDS"); do
    for table in lut csv; do
      rm -rf "$batches/out"
      start=$(now)
      "$lut" undistort "$work/batch.$table" "$batches/$n" -o "$batches/out" --fov 120 --radius 600 \
        --size 1200x1200 --format jpeg --quality 92 --jobs "$THREADS" >/dev/null 2>&1
      awk "BEGIN { print $(now) - $start }" >>"$batches/$n-$table.txt"
    done
    for loop in batch:cv batch2:cv2; do
      rm -rf "$batches/out"
      "$py" bench/opencv_stages.py "--${loop%%:*}" "$work/batch.json" "$batches/$n" 120 1200x1200 \
        "$batches/out" 92 | sed 's/.*: *\([0-9.]*\)}/\1/' >>"$batches/$n-${loop##*:}.txt"
    done
  done
  cv=$(median "$batches/$n-cv.txt")
  cv2=$(median "$batches/$n-cv2.txt")
  from_lut=$(median "$batches/$n-lut.txt")
  from_csv=$(median "$batches/$n-csv.txt")
  awk -v n="$n" -v cv="$cv" -v cv2="$cv2" -v l="$from_lut" -v c="$from_csv" \
    'BEGIN { printf "| %d | %.2f s | %.2f s | %.2f s | %.2f | %.2f | %.2f s | %.2f | %.2f |\n",
             n, cv, cv2, l, cv / l, cv2 / l, c, cv / c, cv2 / c }'
done
rm -rf "$batches/out"
