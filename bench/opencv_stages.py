"""OpenCV's side of bench/compare.sh: the same stages as lut's compare_stages example, with
cv2.fisheye on the Kannala-Brandt lens the samples came from. Prints medians as JSON.

    python opencv_stages.py LENS.json PHOTO FOV WxH RUNS OUT.png
    python opencv_stages.py --batch LENS.json FOLDER FOV WxH OUT_DIR QUALITY
    python opencv_stages.py --batch2 ...    # the same loop as two processes (Pool(2))
"""
import json
import math
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np


def median_time(runs, f):
    times, result = [], None
    for _ in range(runs):
        start = time.perf_counter()
        result = f()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def view_matrix(fov, w, h):
    # lut's Perspective: radius W = w / 2, f = W / tan(FOV / 2), centre ((w - 1) / 2, (h - 1) / 2).
    f = (w / 2) / math.tan(math.radians(fov) / 2)
    return np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1.0]])


def stages(lens, photo_path, fov, w, h, runs, out):
    k, d = np.array(lens["K"]), np.array(lens["D"])
    photo = cv2.imread(photo_path, cv2.IMREAD_COLOR)
    p = view_matrix(fov, w, h)
    eye = np.eye(3)
    init = lambda: cv2.fisheye.initUndistortRectifyMap(k, d, eye, p, (w, h), cv2.CV_32FC1)
    init_s, (mx, my) = median_time(runs, init)
    fixed_s, (m1, m2) = median_time(runs, lambda: cv2.convertMaps(mx, my, cv2.CV_16SC2))
    remap = lambda a, b, i: cv2.remap(photo, a, b, i, borderMode=cv2.BORDER_CONSTANT)
    float_s, result = median_time(runs, lambda: remap(mx, my, cv2.INTER_LINEAR))
    cv2.imwrite(out, result)
    fixed_remap_s, _ = median_time(runs, lambda: remap(m1, m2, cv2.INTER_LINEAR))
    nearest_s, _ = median_time(runs, lambda: remap(mx, my, cv2.INTER_NEAREST))
    undistort_s, _ = median_time(
        runs, lambda: cv2.fisheye.undistortImage(photo, k, d, Knew=p, new_size=(w, h))
    )
    print(json.dumps({
        "init_map": init_s, "convert_maps": fixed_s, "remap_float": float_s,
        "remap_fixed": fixed_remap_s, "remap_nearest": nearest_s, "undistort_image": undistort_s,
    }))


# A batch worker's state: the maps (built once in each process), the output folder, the quality.
WORKER = {}


def start_worker(lens, fov, w, h, out, quality, threads):
    cv2.setNumThreads(threads)
    k, d = np.array(lens["K"]), np.array(lens["D"])
    WORKER["maps"] = cv2.fisheye.initUndistortRectifyMap(
        k, d, np.eye(3), view_matrix(fov, w, h), (w, h), cv2.CV_32FC1
    )
    WORKER.update(out=out, quality=quality)


def correct_one(path):
    (mx, my), out, quality = WORKER["maps"], WORKER["out"], WORKER["quality"]
    photo = cv2.imread(str(path), cv2.IMREAD_COLOR)
    result = cv2.remap(photo, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    cv2.imwrite(str(out / path.name), result, [cv2.IMWRITE_JPEG_QUALITY, quality])


def batch(lens, folder, fov, w, h, out_dir, quality, processes=1):
    """The loop of imread, remap and imwrite with a map built once; with `processes` > 1 the
    same loop over a multiprocessing.Pool (each process builds the map once and has its share
    of the threads), what a user with that many cores writes next."""
    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = sorted(Path(folder).glob("*.jpg"))
    threads = int(__import__("os").environ.get("THREADS", "2"))
    setup = (lens, fov, w, h, out, quality)
    if processes == 1:
        start_worker(*setup, threads)
        for path in paths:
            correct_one(path)
    else:
        import multiprocessing

        share = max(1, threads // processes)
        with multiprocessing.Pool(processes, start_worker, setup + (share,)) as pool:
            pool.map(correct_one, paths, chunksize=1)
    print(json.dumps({"batch": time.perf_counter() - start}))


def main():
    cv2.setNumThreads(int(__import__("os").environ.get("THREADS", "2")))
    if sys.argv[1] in ("--batch", "--batch2"):
        lens_path, folder, fov, size, out_dir, quality = sys.argv[2:]
        w, h = map(int, size.split("x"))
        batch(json.loads(Path(lens_path).read_text()), folder, float(fov), w, h, out_dir,
              int(quality), processes=2 if sys.argv[1] == "--batch2" else 1)
    else:
        lens_path, photo, fov, size, runs, out = sys.argv[1:]
        w, h = map(int, size.split("x"))
        stages(json.loads(Path(lens_path).read_text()), photo, float(fov), w, h, int(runs), out)


if __name__ == "__main__":
    main()
