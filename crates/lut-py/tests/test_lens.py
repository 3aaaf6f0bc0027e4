"""Samples from lens models and calibration files are `lut samples`'; measuring a rendered
photo of the target is `lut measure`."""

import numpy as np
import pytest

import fisheye_lut as fl
from conftest import ASSETS, lut


def csv_after_comment(path):
    """A samples file that `lut` wrote, without its first line (the comment saying how)."""
    return path.read_text().split("\n", 1)[1]


def test_samples_from_a_model_are_lut_samples(tmp_path):
    samples, agreement = fl.samples_from_model("kannala-brandt", (640, 480), focal_px=250,
                                               k=[0.01, -0.002], step=(10, 30))
    run = lut("samples", "--model", "kannala-brandt", "--focal", "250", "--k", "0.01,-0.002",
              "--size", "640x480", "--step", "10x30", "-o", "kb.csv", cwd=tmp_path)
    assert samples.to_csv() == csv_after_comment(tmp_path / "kb.csv")
    assert samples.exact and samples.image_size == (640.0, 480.0) and len(samples) > 50
    assert f"{agreement['rms_px']:.4f} px RMS, {agreement['max_px']:.4f} px max" in run.stdout
    assert f"over {agreement['rays']} rays" in run.stdout


def test_refined_samples_meet_the_fidelity_as_lut_samples_do(tmp_path):
    samples, agreement = fl.samples_from_model("equisolid", (400, 400), focal_px=120)
    lut("samples", "--model", "equisolid", "--focal", "120", "--size", "400x400", "-o", "e.csv",
        cwd=tmp_path)
    assert samples.to_csv() == csv_after_comment(tmp_path / "e.csv")
    assert agreement["meets_fidelity"] and agreement["rms_px"] <= 0.01


def test_samples_from_a_calibration_file_are_lut_samples(tmp_path):
    path = ASSETS / "calibrations" / "basalt" / "t265_kb4_calib.json"
    samples, info = fl.samples_from_calibration(path, camera="cam1", step=(5, 15))
    lut("samples", "--from", path, "--camera", "cam1", "--step", "5x15", "-o", "b.csv",
        cwd=tmp_path)
    assert samples.to_csv() == csv_after_comment(tmp_path / "b.csv")
    assert "Basalt cam1, kb4" in info["description"]
    lens = fl.Lens.from_calibration(path)
    assert lens.image_size == (848, 800)
    with pytest.raises(ValueError, match="is a calibration of 848x800 images"):
        fl.Lens.from_calibration(path, image_size=(640, 480))


def test_a_lens_model_needs_its_parameters():
    with pytest.raises(ValueError, match='model="unified" needs xi'):
        fl.Lens("unified", (100, 100), focal_px=50)
    with pytest.raises(ValueError, match='model="fisheye-ish": expected one of'):
        fl.Lens("fisheye-ish", (100, 100), focal_px=50)
    with pytest.raises(ValueError, match="k: model=\"kannala-brandt\" takes at most 4"):
        fl.Lens("kannala-brandt", (100, 100), focal_px=50, k=[0, 0, 0, 0, 0])


def test_measuring_a_rendered_target_photo_is_lut_measure(tmp_path):
    lens = fl.Lens("equidistant", (900, 900), focal_px=270)
    photo = lens.render_target(supersampling=2)
    assert photo.shape == (900, 900) and photo.dtype == np.float32
    gray = np.round(np.clip(photo, 0, 1) * 255).astype(np.uint8)
    fl.write_photo(tmp_path / "target.png", gray)
    lut("measure", "target.png", "-o", "m.csv", cwd=tmp_path)
    from_path, report = fl.measure(tmp_path / "target.png")
    from_array, _ = fl.measure(gray)
    assert from_path.to_csv() == csv_after_comment(tmp_path / "m.csv")
    assert from_array.to_csv() == from_path.to_csv()
    assert report["crossings"] == len(from_path) - 1 > 100
    # Each dot lies where the lens puts its ray: r = f phi from the centre, within a pixel.
    phi, theta, x, y = from_path.arrays()
    r = np.hypot(x - 449.5, y - 449.5)
    assert np.median(np.abs(r - 270 * np.radians(phi))) < 0.5
