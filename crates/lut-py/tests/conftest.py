"""Shared fixtures: the `lut` binary the package is compared with, the street photo and table
(assets/samyang-12mm), and the view the export tests use."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import fisheye_lut as fl

REPO = Path(__file__).resolve().parents[3]
ASSETS = REPO / "assets"
# The export tests' view, on the street photo (722x482).
VIEW_FLAGS = ["--fov", "120", "--radius", "300", "--size", "640x480"]
PHOTO_SIZE = (722, 482)


def view():
    return fl.View("perspective", fov_deg=120, radius_px=300, size=(640, 480))


def lut_binary():
    path = Path(os.environ.get("LUT_BIN", REPO / "target" / "debug" / "lut"))
    if not path.exists():
        pytest.fail(f"{path}: no lut binary (build it with `cargo build -p lut-cli`, or set LUT_BIN)")
    return path


def lut(*args, cwd):
    """Runs `lut` in `cwd`; fails the test with its stderr if it fails."""
    run = subprocess.run([str(lut_binary()), *map(str, args)], cwd=cwd, capture_output=True,
                         text=True)
    if run.returncode != 0:
        pytest.fail(f"lut {' '.join(map(str, args))} failed:\n{run.stderr}")
    return run


def lut_error(*args, cwd):
    """Runs `lut`, which must fail; its message (after `error: `)."""
    run = subprocess.run([str(lut_binary()), *map(str, args)], cwd=cwd, capture_output=True,
                         text=True)
    assert run.returncode != 0, run.stdout
    return run.stderr.strip().removeprefix("error: ")


@pytest.fixture(scope="session")
def street(tmp_path_factory):
    """A folder with samyang.csv, street.lut (built by `lut build`) and street.png."""
    d = tmp_path_factory.mktemp("street")
    shutil.copy(ASSETS / "samyang-12mm" / "samples.csv", d / "samyang.csv")
    lut("build", "samyang.csv", "-o", "street.lut", cwd=d)
    fl.write_photo(d / "street.png", fl.read_photo(ASSETS / "samyang-12mm" / "street.jpg"))
    return d


@pytest.fixture(scope="session")
def table(street):
    return fl.Table.load(street / "street.lut")


@pytest.fixture(scope="session")
def photo(street):
    image = fl.read_photo(street / "street.png")
    assert image.shape == (482, 722, 3) and image.dtype == np.uint8
    return image
