#!/usr/bin/env bash
# lut against ffmpeg's own fisheye correction, on the same clip, encoder and machine, in the
# same run: a 1920x1080 fisheye clip of FRAMES frames (testsrc2 through ffmpeg's v360 as an
# ideal equidistant 190-degree lens) corrected to a 1920x1080 perspective view of 100 degrees,
# bilinear, H.264 (libx264, CRF 23, yuv420p), audio copied. Rounds alternate the tools;
# the figures are medians over the rounds (BENCHMARKS.md, "Video").
#
#   bench/video.sh              # ROUNDS=3 FRAMES=300
#   GPU=1 bench/video.sh        # also the moving view with --gpu (lavapipe without a card)
set -euo pipefail
cd "$(dirname "$0")/.."

ROUNDS=${ROUNDS:-3}
FRAMES=${FRAMES:-300}
cargo build --release --locked --quiet -p lut-cli --bin lut
lut=$PWD/target/release/lut
work=target/video-bench
mkdir -p "$work"
cd "$work"

# The lens: equidistant, 190 degrees across the 1920-pixel width, square pixels, centred.
# f = 960 / (95 degrees in radians).
focal=578.9814
if [ ! -s fisheye.mp4 ] || [ "$(ffprobe -v error -count_packets -select_streams v:0 \
    -show_entries stream=nb_read_packets -of csv=p=0 fisheye.mp4)" != "$FRAMES" ]; then
  echo "making the clip ($FRAMES frames)"
  ffmpeg -v error -y -f lavfi -i testsrc2=size=1920x1080:rate=30 \
    -f lavfi -i sine=frequency=440:sample_rate=48000 -frames:v "$FRAMES" \
    -vf "v360=input=flat:output=fisheye:ih_fov=120:iv_fov=90:h_fov=190:v_fov=106.875:w=1920:h=1080" \
    -c:v libx264 -crf 16 -pix_fmt yuv420p -c:a aac -shortest fisheye.mp4
fi
"$lut" samples --model equidistant --focal "$focal" --centre 959.5,539.5 --size 1920x1080 \
  --max-phi 95 -o lens.csv >/dev/null
"$lut" build lens.csv -o lens.lut >/dev/null
view=(--fov 100 --radius 960 --size 1920x1080)
"$lut" export lens.lut --for 1920x1080 --to ffmpeg -o lens "${view[@]}" >/dev/null
printf 'time,yaw,pitch,roll\n0,-40,-10,0\n%s,40,10,5\n' "$(awk -v f="$FRAMES" 'BEGIN {print f / 30}')" >pan.csv
encode=(-c:v libx264 -crf 23 -pix_fmt yuv420p -c:a copy)
# v360's flat output with the view's vertical field: 2 atan(540 tan(50 deg) / 960).
vfov=$(python3 -c 'import math; print(2 * math.degrees(math.atan(540 * math.tan(math.radians(50)) / 960)))')

declare -A runs=(
  [ffmpeg-copy]="ffmpeg -v error -y -i fisheye.mp4 ${encode[*]} out-copy.mp4"
  [ffmpeg-v360]="ffmpeg -v error -y -i fisheye.mp4 -vf v360=input=fisheye:output=flat:ih_fov=190:iv_fov=106.875:h_fov=100:v_fov=$vfov:w=1920:h=1080:interp=linear ${encode[*]} out-v360.mp4"
  [encode-corrected]="ffmpeg -v error -y -i out-v360.mp4 ${encode[*]} out-again.mp4"
  [ffmpeg-remap]="ffmpeg -v error -y -i fisheye.mp4 -i lens_xmap.pgm -i lens_ymap.pgm -lavfi [0:v][1:v][2:v]remap ${encode[*]} out-remap.mp4"
  [lut]="$lut undistort lens.lut fisheye.mp4 -o out-lut --overwrite ${view[*]}"
  [lut-path]="$lut undistort lens.lut fisheye.mp4 -o out-lut-path --overwrite ${view[*]} --path pan.csv"
)
# encode-corrected decodes v360's corrected clip and encodes it again: what decoding and
# encoding a corrected picture costs, without any correction (the floor for every tool).
order=(ffmpeg-copy ffmpeg-v360 encode-corrected ffmpeg-remap lut lut-path)
if [ "${GPU:-0}" = 1 ]; then
  runs[lut-path-gpu]="$lut undistort lens.lut fisheye.mp4 -o out-lut-path-gpu --overwrite ${view[*]} --path pan.csv --gpu"
  order+=(lut-path-gpu)
fi
rm -f times.txt
for round in $(seq "$ROUNDS"); do
  echo "round $round of $ROUNDS"
  for name in "${order[@]}"; do
    start=$(date +%s.%N)
    ${runs[$name]} 2>/dev/null
    awk -v n="$name" -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {print n, b - a}' >>times.txt
  done
done
echo
median() { awk -v n="$1" '$1 == n {print $2}' times.txt | sort -n | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
v360=$(median ffmpeg-v360)
printf '%-17s %8s %8s %8s\n' run "median s" fps "x v360"
for name in "${order[@]}"; do
  awk -v n="$name" -v m="$(median "$name")" -v f="$FRAMES" -v v="$v360" \
    'BEGIN {printf "%-17s %8.2f %8.1f %8.2f\n", n, m, f / m, v / m}'
done
