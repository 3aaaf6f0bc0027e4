"""The package's maps are `lut export`'s, bit for bit; its lookups are the table's."""

import numpy as np
import pytest

import fisheye_lut as fl
from conftest import PHOTO_SIZE, VIEW_FLAGS, lut, view


def exported(street, table_file, *extra):
    (street / "maps").mkdir(exist_ok=True)
    lut("export", table_file, "--for", "722x482", "--to", "opencv", "-o", "maps/m",
        *VIEW_FLAGS, *extra, cwd=street)
    mx, my = np.load(street / "maps" / "m_map_x.npy"), np.load(street / "maps" / "m_map_y.npy")
    (street / "maps" / "m_map_x.npy").unlink()
    (street / "maps" / "m_map_y.npy").unlink()
    return mx, my


def same_bits(a, b):
    assert a.dtype == b.dtype == np.float32 and a.shape == b.shape
    return np.array_equal(a.view(np.uint32), b.view(np.uint32))


def test_maps_equal_lut_export_bit_for_bit(street, table):
    theirs = exported(street, "street.lut")
    ours = table.map(view(), PHOTO_SIZE)
    assert ours[0].shape == (480, 640)
    assert same_bits(ours[0], theirs[0]) and same_bits(ours[1], theirs[1])
    # cv2.remap's convention: -1 where the view shows nothing, in the photo elsewhere.
    inside = ours[0] >= 0
    assert 0.5 < inside.mean() < 1.0
    assert ours[0][inside].max() <= 721 and ours[1][inside].max() <= 481
    assert np.all(ours[1][~inside] == -1)


def test_reverse_maps_equal_lut_export_redistort(street, table):
    theirs = exported(street, "street.lut", "--redistort")
    ours = table.reverse_map(view(), PHOTO_SIZE)
    assert ours[0].shape == (482, 722)
    assert same_bits(ours[0], theirs[0]) and same_bits(ours[1], theirs[1])


def test_a_table_built_from_the_samples_file_maps_as_lut_export_of_it(street):
    table = fl.Table.build(street / "samyang.csv")
    theirs = exported(street, "samyang.csv")
    ours = table.map(view(), PHOTO_SIZE)
    assert same_bits(ours[0], theirs[0]) and same_bits(ours[1], theirs[1])


def test_a_saved_table_is_the_loaded_one(street, table, tmp_path):
    table.save(tmp_path / "copy.lut")
    assert (tmp_path / "copy.lut").read_bytes() == (street / "street.lut").read_bytes()
    again = fl.Table.from_bytes(table.to_bytes())
    assert same_bits(again.map(view(), PHOTO_SIZE)[0], table.map(view(), PHOTO_SIZE)[0])


def test_lookup_puts_the_samples_rays_near_their_pixels(street, table):
    samples = fl.Samples.load(street / "samyang.csv")
    phi, theta, x, y = samples.arrays()
    px, py = table.lookup(phi, theta)
    error = np.hypot(px - x, py - y)
    # The table smooths the samples' noise a little; none is more than a pixel away.
    assert np.sqrt(np.mean(error**2)) < 0.2 and error.max() < 1.0
    # Any shape; NaN beyond what the table covers.
    grid_x, grid_y = table.lookup(np.full((2, 3), 30.0), np.array([[0, 90, 180], [270, 45, 10.0]]))
    assert grid_x.shape == (2, 3) and np.all(np.isfinite(grid_x))
    far_x, far_y = table.lookup(np.array([table.max_phi_deg + 5]), np.array([0.0]))
    assert np.isnan(far_x[0]) and np.isnan(far_y[0])


def test_a_table_from_arrays_is_the_table_of_those_samples(street):
    samples = fl.Samples.load(street / "samyang.csv")
    phi, theta, x, y = samples.arrays()
    from_arrays = fl.Table.from_arrays(phi, theta, x, y, image_size=(722, 482))
    of_samples = fl.Table.build(fl.Samples.from_arrays(phi, theta, x, y, image_size=(722, 482)))
    a, b = from_arrays.map(view(), PHOTO_SIZE), of_samples.map(view(), PHOTO_SIZE)
    assert same_bits(a[0], b[0]) and same_bits(a[1], b[1])
    # The file's table: its rays are the text's degrees, the arrays' the same rays back from
    # radians (a last bit apart), so the tables agree to a small fraction of a pixel.
    c = fl.Table.build(samples).map(view(), PHOTO_SIZE)
    covered = c[0] >= 0
    assert np.array_equal(covered, a[0] >= 0)
    assert np.abs(a[0] - c[0])[covered].max() < 0.01 and np.abs(a[1] - c[1])[covered].max() < 0.01


def test_the_check_report_is_lut_check_json(street):
    import json

    theirs = json.loads(lut("check", "samyang.csv", "--json", cwd=street).stdout)
    ours = fl.Samples.load(street / "samyang.csv").check()
    assert ours["summary"] == theirs["summary"]
    assert ours["baseline"] == theirs["baseline"]
    assert len(ours["samples"]) == len(theirs["samples"]) > 100
    assert ours["samples"] == theirs["samples"]


def test_views_pickle_by_their_settings():
    import pickle

    v = fl.View("cylindrical", fov_deg=200, vfov_deg=80, size=(800, 320), yaw_deg=10)
    again = pickle.loads(pickle.dumps(v))
    assert again.settings() == v.settings() and again.size == (800, 320)
    t = fl.View("fisheye", fov_deg=180, radius_px=200, projection="equisolid", mask="circle")
    assert pickle.loads(pickle.dumps(t)).settings()["projection"] == "equisolid"


@pytest.mark.parametrize("kind", ["perspective", "cylindrical", "equirectangular", "fisheye"])
def test_every_view_kind_maps_as_lut_export(street, table, kind):
    flags = ["--view", kind, "--fov", "150", "--size", "400x300", "--radius", "150"]
    settings = dict(fov_deg=150, size=(400, 300), radius_px=150)
    (street / "k").mkdir(exist_ok=True)
    lut("export", "street.lut", "--for", "722x482", "--to", "opencv", "-o", f"k/{kind}", *flags,
        cwd=street)
    ours = table.map(fl.View(kind, **settings), PHOTO_SIZE)
    assert same_bits(ours[0], np.load(street / "k" / f"{kind}_map_x.npy"))
    assert same_bits(ours[1], np.load(street / "k" / f"{kind}_map_y.npy"))
