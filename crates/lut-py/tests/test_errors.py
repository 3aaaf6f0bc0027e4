"""Bad input raises a Python exception with lut-core's message (ValueError for values,
OSError for files, TypeError for arrays of the wrong kind); nothing ends the interpreter."""

import subprocess
import sys

import numpy as np
import pytest

import fisheye_lut as fl
from conftest import ASSETS, PHOTO_SIZE, lut_error, view


def test_files_that_cannot_be_read_raise_oserror(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing.lut"):
        fl.Table.load(tmp_path / "nothing.lut")
    with pytest.raises(OSError, match="nothing.csv"):
        fl.Samples.load(tmp_path / "nothing.csv")
    with pytest.raises(OSError):
        fl.read_photo(tmp_path)


def test_a_damaged_table_says_so(tmp_path, table):
    data = bytearray(table.to_bytes())
    (tmp_path / "cut.lut").write_bytes(bytes(data[: len(data) // 2]))
    with pytest.raises(ValueError, match=r"cut.lut: not a valid \.lut table"):
        fl.Table.load(tmp_path / "cut.lut")
    with pytest.raises(ValueError, match="not a valid .lut table"):
        fl.Table.from_bytes(b"LUT but not really")


def test_bad_samples_name_the_line_as_lut_does(tmp_path):
    text = "phi_deg,theta_deg,x,y\n10,0,100,100\n20,abc,200,100\n"
    (tmp_path / "bad.csv").write_text(text)
    with pytest.raises(ValueError) as raised:
        fl.Samples.load(tmp_path / "bad.csv")
    message = str(raised.value)
    assert "line 3" in message and "abc" in message
    theirs = lut_error("check", "bad.csv", cwd=tmp_path)
    assert theirs.endswith(message.removeprefix(f"{tmp_path / 'bad.csv'}: ")), theirs
    with pytest.raises(ValueError, match=r"theta_deg has shape \[4\], phi_deg \[3\]"):
        fl.Samples.from_arrays(np.zeros(3), np.zeros(4), np.zeros(4), np.zeros(4))


def test_bad_view_settings_give_lut_cores_message(tmp_path, table):
    with pytest.raises(ValueError) as raised:
        fl.View("perspective", fov_deg=200, radius_px=300)
    theirs = lut_error("export", "t.lut", "--for", "10x10", "--fov", "200", "--radius", "300",
                       "-o", "m", cwd=tmp_path)
    # The command names its flag first; the message is lut-core's.
    assert theirs == f"--fov 200: {raised.value}"
    with pytest.raises(ValueError, match='kind="sphere": expected one of "perspective"'):
        fl.View("sphere", fov_deg=90, radius_px=100)
    with pytest.raises(ValueError, match="mask"):
        fl.View("perspective", fov_deg=90, radius_px=100, mask="square")
    with pytest.raises(ValueError, match='interp="cubic"'):
        table.undistort(np.zeros((482, 722), np.uint8), view(), interp="cubic")


def test_arrays_of_the_wrong_kind_raise(table):
    corrector = table.corrector(view(), PHOTO_SIZE)
    with pytest.raises(TypeError, match="dtype int64"):
        corrector(np.zeros((482, 722), np.int64))
    with pytest.raises(ValueError, match="5 channels"):
        corrector(np.zeros((482, 722, 5), np.uint8))
    with pytest.raises(ValueError, match="shape"):
        corrector(np.zeros((482,), np.uint8))
    with pytest.raises(ValueError, match="722x482"):
        corrector(np.zeros((480, 640, 3), np.uint8))
    with pytest.raises(TypeError, match="numpy array"):
        corrector([[1, 2], [3, 4]])
    with pytest.raises(ValueError, match="out has shape"):
        corrector(np.zeros((482, 722), np.uint8), out=np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="fill"):
        table.undistort(np.zeros((482, 722, 3), np.uint8), view(), fill=[1, 2])
    with pytest.raises(ValueError, match="fill: 300"):
        table.undistort(np.zeros((482, 722), np.uint8), view(), fill=[300])


def test_a_calibration_file_error_is_lut_samples_message(tmp_path):
    bad = tmp_path / "cam.yaml"
    bad.write_text("camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                   "  data: [1, 0, 2, 0, 1, 2, 0, 0, 1]\ndistortion_coefficients: [0.1, x]\n")
    with pytest.raises(ValueError) as raised:
        fl.Lens.from_calibration(bad, image_size=(100, 100))
    theirs = lut_error("samples", "--from", "cam.yaml", "--size", "100x100", "-o", "s.csv",
                       cwd=tmp_path)
    ours = str(raised.value)
    assert ours.startswith(f"{bad}: ") and "distortion_coefficients" in ours
    assert theirs == "cam.yaml: " + ours.removeprefix(f"{bad}: ")


def test_nothing_ends_the_interpreter():
    """A run of bad calls in a fresh interpreter ends normally."""
    code = """
import numpy as np, fisheye_lut as fl
v = fl.View("perspective", fov_deg=90, radius_px=10)
bad = [
    lambda: fl.View("perspective", fov_deg=float("nan"), radius_px=10),
    lambda: fl.View("perspective", fov_deg=90, radius_px=-1),
    lambda: fl.Table.from_bytes(bytes(range(256)) * 64),
    lambda: fl.Samples.parse("\\x00" * 1000),
    lambda: fl.Table.from_arrays(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)),
    lambda: fl.Table.from_arrays(np.array([1e308, -5, 400.0]), np.zeros(3), np.zeros(3), np.zeros(3)),
    lambda: fl.Lens("unified", (100, 100), focal_px=50),
    lambda: fl.Lens("ocam", (100, 100), poly=[]),
    lambda: fl.measure(np.zeros((50, 50), np.uint8)),
    lambda: fl.View("cylindrical", fov_deg=400, size=(10, 10)),
]
for call in bad:
    try:
        call()
    except (ValueError, TypeError, OSError):
        pass
    else:
        raise SystemExit(f"no error from {call}")
print("survived")
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "survived"
