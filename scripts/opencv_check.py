"""Checks `lut samples` against OpenCV's own projections (opencv-contrib-python-headless).

For OpenCV's fisheye model (cv2.fisheye.projectPoints), its pinhole model with rational,
tangential and thin-prism terms (cv2.projectPoints) and the unified model (cv2.omnidir):
every ray `lut samples` writes must be where OpenCV projects it (to 1e-6 px), and every ray
of the grid that it leaves out (in front of the camera) must land outside the image in
OpenCV's projection too. Prints the largest difference per model; exits 1 on any failure.

Usage: python opencv_check.py LUT_BINARY WORK_DIR
"""

import csv
import math
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

TOLERANCE_PX = 1e-6
WIDTH, HEIGHT = 1280, 960
STEP_PHI, STEP_THETA = 2.0, 5.0


def directions(rays):
    """Unit directions (x right, y down, z forward) of (phi_deg, theta_deg) rays."""
    out = []
    for phi, theta in rays:
        p, t = math.radians(phi), math.radians(theta)
        out.append((math.sin(p) * math.cos(t), -math.sin(p) * math.sin(t), math.cos(p)))
    return np.array(out, dtype=np.float64)


def grid(max_phi):
    rays = [(0.0, 0.0)]
    k = 1
    while k * STEP_PHI <= max_phi:
        for j in range(int(round(360 / STEP_THETA))):
            rays.append((k * STEP_PHI, j * STEP_THETA))
        k += 1
    return rays


def inside(x, y):
    return -0.5 <= x <= WIDTH - 0.5 and -0.5 <= y <= HEIGHT - 0.5


def run_lut(lut, work, name, args):
    out = work / f"{name}.csv"
    cmd = [lut, "samples", *args, "--size", f"{WIDTH}x{HEIGHT}",
           "--step", f"{STEP_PHI}x{STEP_THETA}", "-o", str(out)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    rows = {}
    with out.open() as f:
        lines = [l for l in f if not l.startswith("#")]
    for r in csv.DictReader(lines):
        rows[(round(float(r["phi_deg"]), 6), round(float(r["theta_deg"]), 6))] = (
            float(r["x"]), float(r["y"]))
    return rows


def check(name, rows, project, max_phi):
    """`project` maps an (N, 3) array of directions to (N, 2) pixels."""
    rays = grid(max_phi)
    pixels = project(directions(rays))
    worst = 0.0
    failures = []
    for (phi, theta), (u, v) in zip(rays, pixels):
        key = (round(phi, 6), round(theta, 6))
        if key in rows:
            x, y = rows[key]
            err = math.hypot(x - u, y - v)
            worst = max(worst, err)
            if err > TOLERANCE_PX:
                failures.append(f"{name}: ray ({phi}, {theta}): lut {x}, {y}, OpenCV {u}, {v}")
        elif inside(u, v):
            failures.append(f"{name}: ray ({phi}, {theta}) lands in the image at {u}, {v} in "
                            "OpenCV but lut left it out")
    extra = [k for k in rows if k[0] > max_phi]
    print(f"{name}: {len(rows)} rays, {len(extra)} beyond {max_phi} deg not compared, "
          f"largest difference from OpenCV {worst:.2e} px")
    return failures


def main():
    lut, work = sys.argv[1], Path(sys.argv[2])
    work.mkdir(parents=True, exist_ok=True)
    failures = []
    zero = np.zeros(3)

    # OpenCV fisheye (Kannala-Brandt), with its skew alpha. OpenCV takes phi = atan(r), the
    # same as the ray's angle in front of the camera, so rays up to 88 degrees are compared.
    fx, fy, cx, cy, alpha = 330.0, 335.0, 641.3, 478.9, 0.002
    d = [0.05, -0.01, 0.004, -0.0008]
    rows = run_lut(lut, work, "kannala-brandt", [
        "--model", "kannala-brandt", "--focal", f"{fx},{fy}", "--centre", f"{cx},{cy}",
        "--skew", str(alpha * fx), "--k", ",".join(map(str, d))])
    k = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]])

    def fisheye(pts):
        p, _ = cv2.fisheye.projectPoints(pts.reshape(-1, 1, 3), zero, zero, k, np.array(d),
                                         alpha=alpha)
        return p.reshape(-1, 2)
    failures += check("kannala-brandt", rows, fisheye, 88.0)

    # OpenCV pinhole with rational (k1..k6) and tangential (p1, p2) terms.
    fx, fy, cx, cy = 900.0, 905.0, 630.2, 470.7
    dist = [-0.12, 0.03, 0.0012, -0.0007, -0.002, 0.08, 0.004, 0.001]
    rows = run_lut(lut, work, "opencv", [
        "--model", "opencv", "--focal", f"{fx},{fy}", "--centre", f"{cx},{cy}",
        "--k", ",".join(map(str, [dist[0], dist[1], dist[4], dist[5], dist[6], dist[7]])),
        "--p", f"{dist[2]},{dist[3]}"])
    k = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]])

    def pinhole(pts):
        p, _ = cv2.projectPoints(pts.reshape(-1, 1, 3), zero, zero, k, np.array(dist))
        return p.reshape(-1, 2)
    failures += check("opencv", rows, pinhole, 60.0)

    # The unified (Mei) model of cv2.omnidir, with skew s.
    fx, fy, s, cx, cy, xi = 380.0, 384.0, 0.7, 645.0, 482.0, 0.95
    d = [-0.21, 0.045, 0.0009, -0.0011]
    rows = run_lut(lut, work, "unified", [
        "--model", "unified", "--focal", f"{fx},{fy}", "--centre", f"{cx},{cy}",
        "--skew", str(s), "--xi", str(xi), "--k", f"{d[0]},{d[1]}", "--p", f"{d[2]},{d[3]}"])
    k = np.array([[fx, s, cx], [0, fy, cy], [0, 0, 1]])

    def omnidir(pts):
        p, _ = cv2.omnidir.projectPoints(pts.reshape(1, -1, 3), zero, zero, k, xi,
                                         np.array([d]))
        return p.reshape(-1, 2)
    failures += check("unified", rows, omnidir, 88.0)

    for f in failures[:20]:
        print(f)
    if failures:
        print(f"{len(failures)} failure(s)")
        sys.exit(1)
    print("OpenCV check passed")


main()
