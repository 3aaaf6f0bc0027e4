"""Summarises bench/compare.sh's measurements: medians over the rounds, ratios (OpenCV time /
lut time, so above 1 means lut is faster), the agreement of the outputs, peak memory.

    python summarise.py WORK_DIR
"""
import json
import statistics
import sys
from pathlib import Path

import cv2
import numpy as np


def medians(path):
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {key: statistics.median(r[key] for r in rows) for key in rows[0]}, len(rows)


def main():
    work = Path(sys.argv[1])
    print("| workload | stage | lut | OpenCV | OpenCV / lut |")
    print("| --- | --- | --- | --- | --- |")
    for name, label in [("1200", "1200x1200 -> 1200x1200"), ("12mp", "4000x3000 -> 3000x3000"),
                        ("ros", "ROS lens, 4000x3000 -> 3000x3000")]:
        lut, n = medians(work / f"lut-{name}.jsonl")
        cv, _ = medians(work / f"cv-{name}.jsonl")
        pairs = [
            ("map", lut["map"], "initUndistortRectifyMap", cv["init_map"]),
            ("remap bilinear", lut["remap_bilinear"], "remap, float maps", cv["remap_float"]),
            ("remap bilinear", lut["remap_bilinear"], "remap, CV_16SC2 maps", cv["remap_fixed"]),
            ("remap nearest", lut["remap_nearest"], "remap nearest, float maps", cv["remap_nearest"]),
            ("map + remap", lut["whole"], "fisheye.undistortImage", cv["undistort_image"]),
        ]
        for ours, t_lut, theirs, t_cv in pairs:
            print(f"| {label} | {ours} vs {theirs} | {t_lut * 1e3:.1f} ms | {t_cv * 1e3:.1f} ms "
                  f"| {t_cv / t_lut:.2f} |")
        a = cv2.imread(str(work / f"{name}-lut.png")).astype(np.int16)
        b = cv2.imread(str(work / f"{name}-cv.png")).astype(np.int16)
        diff = np.abs(a - b)
        print(f"| {label} | agreement (bilinear outputs) | mean abs diff {diff.mean():.3f}, "
              f"99.9th percentile {np.percentile(diff, 99.9):.0f} grey levels | | |")
    lut, n = medians(work / "lut-batch.jsonl")
    cv, _ = medians(work / "cv-batch.jsonl")
    print(f"| 50 JPEGs 1600x1200 | `lut undistort` vs Python loop | {lut['batch']:.2f} s "
          f"| {cv['batch']:.2f} s | {cv['batch'] / lut['batch']:.2f} |")
    memory = json.loads((work / "memory.json").read_text())
    print(f"\nrounds: {n}; peak memory of `lut undistort` on the 12 MP photo: "
          f"{memory['peak_bytes'] / 2**20:.0f} MiB = {memory['peak_bytes'] / memory['data_bytes']:.2f}x "
          f"the source + output bytes ({memory['data_bytes'] / 2**20:.0f} MiB)")


if __name__ == "__main__":
    main()
