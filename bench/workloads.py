"""Makes the workloads of bench/compare.sh in a folder: photos made from the shipped street
photo, a Kannala-Brandt lens for each photo size (K, D as JSON, for OpenCV) and the samples that
lens gives (for lut), so that both compute the same correction. The "ros" workload is the ROS
`camera_info` lens of tests/models.rs scaled to the 12 MP photo, written as that file
(ros.yaml) for `lut samples --from` to sample (bench/compare.sh does: a 5 x 10 degree grid to
phi 100).

    python workloads.py STREET.jpg OUT_DIR
"""
import json
import math
import sys
from pathlib import Path

import cv2
import numpy as np

# (name, photo width, height, focal length px); the lens: KB with these k1..k4, axis at the centre.
SIZES = [("1200", 1200, 1200, 380.0), ("12mp", 4000, 3000, 1150.0), ("batch", 1600, 1200, 480.0)]
D = np.array([0.02, -0.01, 0.003, -0.0005])
BATCH = 50
# The ROS camera_info lens of tests/models.rs (1280x720, fx 410, fy 412, centre (640, 360), KB4),
# scaled by 4000 / 1280 to the 12 MP photo, its axis at the photo's centre.
ROS_SCALE = 4000 / 1280
ROS_K = np.array([[410.0 * ROS_SCALE, 0, 1999.5], [0, 412.0 * ROS_SCALE, 1499.5], [0, 0, 1.0]])
ROS_D = np.array([0.012, -0.003, 0.0004, -0.00005])


def lens(width, height, focal):
    k = np.array([[focal, 0, (width - 1) / 2], [0, focal, (height - 1) / 2], [0, 0, 1.0]])
    return k, D.copy()


def samples(k, d, width, height):
    """Rays every 2.5 degrees of phi up to 90 and every 10 of theta that land in the photo.

    No further: cv2.fisheye.projectPoints divides by z, so a ray behind the camera (phi > 90)
    comes out where its mirror image in front of it lands (95 degrees at theta 0 where 85 at
    theta 180 does), and a table built through such samples would bend to meet both.
    """
    rays = [(0.0, 0.0)] + [
        (p * 2.5, t * 10.0) for p in range(1, 37) for t in range(36)
    ]
    dirs = []
    for phi, theta in rays:
        p, t = math.radians(phi), math.radians(theta)
        # The project's convention: theta counter-clockwise from +x with y up; camera y down.
        dirs.append([math.sin(p) * math.cos(t), -math.sin(p) * math.sin(t), math.cos(p)])
    pts, _ = cv2.fisheye.projectPoints(
        np.array(dirs).reshape(-1, 1, 3), np.zeros(3), np.zeros(3), k, d
    )
    lines = [f"# Kannala-Brandt lens for bench/compare.sh, K={k.tolist()}, D={d.tolist()}",
             f"# image: {width}x{height}", "phi_deg,theta_deg,x,y"]
    for (phi, theta), (x, y) in zip(rays, pts.reshape(-1, 2)):
        if -0.5 <= x <= width - 0.5 and -0.5 <= y <= height - 0.5:
            lines.append(f"{phi},{theta},{x:.6f},{y:.6f}")
    return "\n".join(lines) + "\n"


def ros_yaml(k, d, width, height):
    """The lens as ROS writes it (camera_info YAML, `equidistant` is ROS' name for KB4)."""
    data = ", ".join(repr(float(v)) for v in k.reshape(-1))
    coefficients = ", ".join(repr(float(v)) for v in d)
    return (f"image_width: {width}\nimage_height: {height}\ncamera_name: fisheye\n"
            f"camera_matrix:\n  rows: 3\n  cols: 3\n  data: [{data}]\n"
            f"distortion_model: equidistant\ndistortion_coefficients:\n  rows: 1\n  cols: 4\n"
            f"  data: [{coefficients}]\n")


def main():
    street, out = cv2.imread(sys.argv[1], cv2.IMREAD_COLOR), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    (out / "ros.json").write_text(json.dumps({"K": ROS_K.tolist(), "D": ROS_D.tolist()}))
    (out / "ros.yaml").write_text(ros_yaml(ROS_K, ROS_D, 4000, 3000))
    for name, w, h, f in SIZES:
        k, d = lens(w, h, f)
        (out / f"{name}.json").write_text(json.dumps({"K": k.tolist(), "D": d.tolist()}))
        (out / f"{name}.csv").write_text(samples(k, d, w, h))
        photo = cv2.resize(street, (w, h), interpolation=cv2.INTER_CUBIC)
        if name == "batch":
            folder = out / "batch"
            folder.mkdir(exist_ok=True)
            for i in range(BATCH):
                # Each photo a little different, so that no encoder sees the same input twice.
                shifted = np.roll(photo, i * 7, axis=1)
                cv2.imwrite(str(folder / f"p{i:02}.jpg"), shifted, [cv2.IMWRITE_JPEG_QUALITY, 95])
        else:
            cv2.imwrite(str(out / f"{name}.png"), photo)


if __name__ == "__main__":
    main()
