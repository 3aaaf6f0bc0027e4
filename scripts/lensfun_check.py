"""Checks `lut samples --lensfun` against lensfun itself (lensfunpy, which wraps liblensfun
0.3.4), both reading the same database files.

For every lens chosen (every fisheye, and every rectilinear lens shorter than 20 mm on a
36 x 24 mm frame; or those of a file of MODEL|CROP lines), on a camera of its mount and crop factor, at
its shortest and longest focal lengths and one between two calibrations:
- `lut samples --lensfun` picks the lens and camera lensfun's own search picks;
- every sample ray lands where lensfun puts it, within 0.01 px: lensfun maps the ray's pixel
  in an ideal image (equidistant fisheye for rectilinear lenses, equirectangular for
  fisheyes) through its geometry conversion and distortion to the photo, using its own focal
  length and centre, so a wrong focal length or centre in lut shows as a disagreement;
- the table the samples make is within 0.01 px RMS and 0.05 px max of the model (as `lut
  samples` reports it, over every ray in the frame, corners included).

Prints one line per lens and focal length and a summary; exits 1 on any failure.

Usage: python lensfun_check.py LUT_BINARY DB_DIR WORK_DIR [--lenses FILE]
"""

import argparse
import concurrent.futures
import csv
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import lensfunpy
import numpy as np

TOLERANCE_PX = 0.01
# lensfun converts a fisheye's geometry through equirectangular coordinates kept in single
# precision, from an ideal pixel it takes as a single-precision float (lensfunpy's arguments
# are C floats). Near the back pole a ray's direction in the fisheye's plane comes from a vector
# of length sin(phi), so an error e in that vector's components moves lensfun's answer by
# about f * pi * e / sin(phi): e is lensfun's own rounding, about F32_ROUNDING, plus the input's
# rounding, half a float ulp of each coordinate over f. Where that bound exceeds 0.01 px (from
# about 170 degrees on) it is the tolerance, and the report counts those rays apart.
F32_ROUNDING = 4 * 2.0 ** -24
TABLE_RMS_PX, TABLE_MAX_PX = 0.01, 0.05
WIDTH, HEIGHT = 3000, 2000
FISHEYES = {
    lensfunpy.LensType.FISHEYE,
    lensfunpy.LensType.FISHEYE_EQUISOLID,
    lensfunpy.LensType.FISHEYE_STEREOGRAPHIC,
    lensfunpy.LensType.FISHEYE_ORTHOGRAPHIC,
    lensfunpy.LensType.FISHEYE_THOBY,
}
DESCRIPTION = re.compile(
    r"lensfun lens '(?P<lens>.*)' \(.*calibrated at crop factor (?P<lcrop>[0-9.e+-]+)\) at "
    r"(?P<focal>[0-9.e+-]+) mm on (?:the camera '(?P<camera>.*)' \(.*crop factor "
    r"(?P<ccrop>[0-9.e+-]+)\)|a frame of crop factor (?P<fcrop>[0-9.e+-]+) .*), \d+x\d+: real "
    r"focal length .* mm, f = (?P<f>[0-9.e+-]+) px, centre \((?P<cx>[0-9.e+-]+), "
    r"(?P<cy>[0-9.e+-]+)\) px.*; the table they make is within (?P<rms>[0-9.]+) px RMS, "
    r"(?P<max>[0-9.]+) px max"
)


def chosen_lenses(db, subset):
    """The lenses to check: the names of `subset` (with their crop factor), or every fisheye
    and every rectilinear lens under 20 mm equivalent."""
    if subset is not None:
        wanted = {tuple(line.rsplit("|", 1)) for line in subset}
        lenses = [l for l in db.lenses if (l.model, f"{l.crop_factor:g}") in wanted]
        found = {(l.model, f"{l.crop_factor:g}") for l in lenses}
        missing = sorted(wanted - found)
        if missing:
            sys.exit(f"the subset names lenses the database lacks: {missing}")
        return lenses
    return [
        l for l in db.lenses
        if l.type in FISHEYES
        or (l.type == lensfunpy.LensType.RECTILINEAR and l.min_focal * l.crop_factor < 20)
    ]


def camera_for(db, lens):
    """A camera of the lens' mount whose crop factor is closest to the lens' (and not below
    0.96 of it, which lensfun refuses), or None."""
    mounts = set(lens.mounts)
    cams = [c for c in db.cameras
            if c.mount in mounts and c.crop_factor >= 0.96 * lens.crop_factor]
    if not cams:
        return None
    return min(cams, key=lambda c: abs(c.crop_factor - lens.crop_factor))


def focal_lengths(lens):
    """The shortest and longest focal lengths, and one between the first two calibrations."""
    out = [lens.min_focal]
    if lens.max_focal > lens.min_focal:
        out.append(lens.max_focal)
    calibrated = sorted({c.focal for c in lens.calib_distortion})
    if len(calibrated) >= 2:
        out.append(round((calibrated[0] + calibrated[1]) / 2 + 0.37, 3))
    return out


def ray_target(lens, phi_deg, theta_deg, f_px, cx, cy):
    """The ray's pixel in the ideal image lensfun converts from: equidistant fisheye for a
    rectilinear lens, equirectangular for a fisheye."""
    p, t = math.radians(phi_deg), math.radians(theta_deg)
    dx, dy, dz = math.sin(p) * math.cos(t), -math.sin(p) * math.sin(t), math.cos(p)
    if lens.type == lensfunpy.LensType.RECTILINEAR:
        r = math.hypot(dx, dy)
        if r == 0:
            return cx, cy
        return cx + f_px * p * dx / r, cy + f_px * p * dy / r
    lon, lat = math.atan2(dx, dz), math.asin(max(-1.0, min(1.0, dy)))
    return cx + f_px * lon, cy + f_px * lat


def f32_ulp(x):
    """The spacing of single-precision floats at x."""
    return float(np.spacing(np.float32(abs(x))))


# The lensfunpy database, for the lenses lensfun's search picks.
db_of = []


def check(job):
    lut, db_dir, work, lens, camera, focal, index = job
    out = Path(work) / f"{index}.csv"
    cmd = [lut, "samples", "--lensfun", lens.model, "--focal", repr(focal),
           "--size", f"{WIDTH}x{HEIGHT}", "--lensfun-db", db_dir, "-o", str(out)]
    if camera is not None:
        cmd += ["--camera", f"{camera.maker} {camera.model}"]
    name = f"{lens.model} (crop {lens.crop_factor:g}) at {focal} mm"
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        return name, [f"lut failed: {run.stderr.strip()}"], 0, 0.0, None
    lines = out.read_text().splitlines()
    m = DESCRIPTION.search(lines[0])
    if not m:
        return name, [f"unexpected header: {lines[0]}"], 0, 0.0, None
    problems = []
    # The lens lensfun's own search picks for that name on that camera (another calibration of
    # the same name, on another crop factor, may score better): lut must pick the same.
    # lensfunpy searches only on a camera; without one, lut takes the lens by its name alone.
    picks = db_of[0].find_lenses(camera, None, lens.model) if camera is not None else []
    if picks:
        lens = picks[0]
    if m["lens"] != lens.model or abs(float(m["lcrop"]) - lens.crop_factor) > 1e-6:
        problems.append(f"lut took the lens '{m['lens']}' (crop {m['lcrop']}), lensfun "
                        f"'{lens.model}' (crop {lens.crop_factor:g})")
    if camera is not None:
        ccrop = float(m["ccrop"] or "nan")
        if not abs(ccrop - camera.crop_factor) < 1e-6:
            problems.append(f"lut took the camera '{m['camera']}' (crop {m['ccrop']})")
    crop = camera.crop_factor if camera is not None else lens.crop_factor
    f_px, cx, cy = float(m["f"]), float(m["cx"]), float(m["cy"])
    targeom = (lensfunpy.LensType.FISHEYE if lens.type == lensfunpy.LensType.RECTILINEAR
               else lensfunpy.LensType.EQUIRECTANGULAR)
    mod = lensfunpy.Modifier(lens, crop, WIDTH, HEIGHT)
    mod.initialize(focal, lens.min_aperture or 8.0, 1000.0, scale=1.0, targeom=targeom,
                   flags=lensfunpy.ModifyFlags.DISTORTION | lensfunpy.ModifyFlags.GEOMETRY)
    worst, count, past, worst_past = 0.0, 0, 0, 0.0
    rows = csv.DictReader(l for l in lines if not l.startswith("#"))
    for r in rows:
        phi, theta, x, y = (float(r[k]) for k in ("phi_deg", "theta_deg", "x", "y"))
        tx, ty = ray_target(lens, phi, theta, f_px, cx, cy)
        lx, ly = mod.apply_geometry_distortion(tx, ty, 1, 1)[0, 0]
        d = math.hypot(lx - x, ly - y)
        count += 1
        tolerance = TOLERANCE_PX
        if lens.type != lensfunpy.LensType.RECTILINEAR:
            sin_phi = max(math.sin(math.radians(phi)), 1e-6)
            rounding = F32_ROUNDING + (f32_ulp(tx) + f32_ulp(ty)) / (2 * f_px)
            tolerance = max(tolerance, rounding * f_px * math.pi / sin_phi)
        if tolerance > TOLERANCE_PX:
            past += 1
            worst_past = max(worst_past, d)
        elif d > worst:
            worst = d
        if d > tolerance and len(problems) < 5:
            problems.append(f"ray ({phi}, {theta}): lut ({x:.4f}, {y:.4f}), "
                            f"lensfun ({lx:.4f}, {ly:.4f}), {d:.4f} px apart")
    rms, mx = float(m["rms"]), float(m["max"])
    if rms > TABLE_RMS_PX or mx > TABLE_MAX_PX:
        problems.append(f"the table is {rms} px RMS, {mx} px max from the model")
    return name, problems, count, worst, (rms, mx, past, worst_past)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("lut")
    ap.add_argument("db")
    ap.add_argument("work")
    ap.add_argument("--lenses", help="a file of MODEL|CROP lines: only those lenses")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    files = sorted(str(p) for p in Path(a.db).glob("*.xml"))
    db = lensfunpy.Database(paths=files, load_common=False, load_bundled=False)
    db_of.append(db)
    subset = None
    if a.lenses:
        subset = [l.strip() for l in Path(a.lenses).read_text().splitlines()
                  if l.strip() and not l.startswith("#")]
    lenses = chosen_lenses(db, subset)
    jobs = []
    for lens in lenses:
        camera = camera_for(db, lens)
        for focal in focal_lengths(lens):
            jobs.append((a.lut, a.db, a.work, lens, camera, focal, len(jobs)))
    start = time.monotonic()
    failures, rays, worst, table_worst = 0, 0, 0.0, (0.0, 0.0)
    past, worst_past = 0, 0.0
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for name, problems, count, w, table in pool.map(check, jobs):
            rays += count
            worst = max(worst, w)
            if table:
                table_worst = (max(table_worst[0], table[0]), max(table_worst[1], table[1]))
                past += table[2]
                worst_past = max(worst_past, table[3])
            status = "FAIL" if problems else "ok"
            tail = f", table {table[0]}/{table[1]} px" if table else ""
            if table and table[2]:
                tail += f"; {table[2]} rays near the back pole within {table[3]:.5f} px"
            print(f"{status} {name}: {count} rays, max {w:.5f} px{tail}")
            for p in problems:
                print(f"    {p}")
            failures += bool(problems)
    print(f"{len(lenses)} lenses, {len(jobs)} focal lengths, {rays} rays in "
          f"{time.monotonic() - start:.0f} s: samples within {worst:.5f} px of lensfun "
          f"({past} rays near the back pole, where lensfun's single precision allows more, within "
          f"{worst_past:.5f} px), tables "
          f"within {table_worst[0]} px RMS, {table_worst[1]} px max of the model; "
          f"{len(jobs) - failures} passed, {failures} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
