"""The Python package against lut-core and the `lut` command, in one run (BENCHMARKS.md,
"Python"): `Corrector` on a 12.5 MP photo against lut-core's own remap of the same map size
(`compare_stages`' `remap_bilinear`), and a batch of photos on a Dask LocalCluster of 2 worker
processes against `lut undistort` of the same photos. Medians over ROUNDS rounds; the ratios
are what to read (the machine may be busy).

    python bench/python.py LUT COMPARE_STAGES WORKDIR [ROUNDS] [PHOTOS]
"""

import json
import os
import shutil
import statistics
import subprocess
import sys
import time

import numpy as np

import fisheye_lut as fl
from fisheye_lut.batch import correct_files

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SAMPLES = os.path.join(REPO, "assets", "samyang-12mm", "samples.csv")
STREET = os.path.join(REPO, "assets", "samyang-12mm", "street.jpg")


def median_time(rounds, f):
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def upscaled(factor):
    """The street photo `factor` times larger each way (nearest: the bench needs pixels, not
    beauty), as a contiguous uint8 RGB array."""
    photo = fl.read_photo(STREET)
    return np.ascontiguousarray(np.repeat(np.repeat(photo, factor, axis=0), factor, axis=1))


def remap_12mp(lut_stages, work, rounds):
    photo = upscaled(6)  # 4332x2892, 12.5 MP
    h, w = photo.shape[:2]
    path = os.path.join(work, "big.png")
    fl.write_photo(path, photo)
    run = subprocess.run([lut_stages, SAMPLES, path, "120", f"{w}x{h}", str(rounds),
                          os.path.join(work, "big-out.png")], capture_output=True, text=True,
                         check=True)
    core = json.loads(run.stdout)["remap_bilinear"]
    table = fl.Table.build(SAMPLES, keep_outliers=True)
    view = fl.View("perspective", fov_deg=120, radius_px=w / 2, size=(w, h))
    corrector = table.corrector(view, (w, h), interp="bilinear")
    corrector(photo)  # warm
    new = median_time(rounds, lambda: corrector(photo))
    out = np.empty_like(corrector(photo))
    into = median_time(rounds, lambda: corrector(photo, out=out))
    return w, h, core, new, into


def batch(lut, work, rounds, count):
    from distributed import Client, LocalCluster

    photos = os.path.join(work, "photos")
    os.makedirs(photos, exist_ok=True)
    base = upscaled(2)  # 1444x964
    paths = []
    for i in range(count):
        path = os.path.join(photos, f"p{i:03}.png")
        if not os.path.exists(path):
            fl.write_photo(path, np.roll(base, 5 * i, axis=1))
        paths.append(path)
    table_path = os.path.join(work, "street.lut")
    subprocess.run([lut, "build", SAMPLES, "-o", table_path], check=True, capture_output=True)
    flags = ["--fov", "120", "--radius", "700", "--size", "1400x950"]
    view = fl.View("perspective", fov_deg=120, radius_px=700, size=(1400, 950))
    out_lut, out_dask = os.path.join(work, "out-lut"), os.path.join(work, "out-dask")

    def run_lut():
        shutil.rmtree(out_lut, ignore_errors=True)
        subprocess.run([lut, "undistort", table_path, photos, "-o", out_lut, *flags], check=True,
                       capture_output=True)

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        def run_dask():
            shutil.rmtree(out_dask, ignore_errors=True)
            correct_files(client, table_path, paths, out_dask, view)

        run_dask()  # warm: workers import the package and load the table
        times_lut, times_dask = [], []
        for _ in range(rounds):
            times_lut.append(median_time(1, run_lut))
            times_dask.append(median_time(1, run_dask))
    same = all(
        open(os.path.join(out_lut, os.path.basename(p)), "rb").read()
        == open(os.path.join(out_dask, os.path.basename(p)), "rb").read()
        for p in paths
    )
    return count, statistics.median(times_lut), statistics.median(times_dask), same


def main():
    lut, stages, work = sys.argv[1:4]
    rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 5
    count = int(sys.argv[5]) if len(sys.argv) > 5 else 200
    os.makedirs(work, exist_ok=True)
    w, h, core, new, into = remap_12mp(stages, work, rounds)
    print(f"| remap, {w}x{h} ({w * h / 1e6:.1f} MP) bilinear | lut-core {core * 1e3:.0f} ms "
          f"| Corrector {new * 1e3:.0f} ms ({new / core:.2f}x) "
          f"| Corrector, out= {into * 1e3:.0f} ms ({into / core:.2f}x) |")
    n, t_lut, t_dask, same = batch(lut, work, rounds, count)
    print(f"| batch of {n} PNGs, 1444x964 -> 1400x950 | lut undistort {t_lut:.2f} s "
          f"| Dask, 2 workers {t_dask:.2f} s ({t_dask / t_lut:.2f}x) "
          f"| outputs {'the same bytes' if same else 'DIFFERENT'} |")


if __name__ == "__main__":
    main()
