"""fisheye_lut.batch on a Dask LocalCluster of 2 worker processes: 20 photos, each output
byte for byte the PNG that `lut undistort` writes."""

import os

import numpy as np
import pytest

import fisheye_lut as fl
from conftest import VIEW_FLAGS, lut, view

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def photos(street):
    """20 photos: the street photo shifted and with varied brightness."""
    folder = street / "batch"
    folder.mkdir()
    base = fl.read_photo(street / "street.png")
    paths = []
    for i in range(20):
        image = np.clip(np.roll(base, 11 * i, axis=1).astype(int) + 3 * i - 30, 0, 255)
        path = folder / f"p{i:02}.png"
        fl.write_photo(path, image.astype(np.uint8))
        paths.append(path)
    return paths


def test_twenty_photos_on_a_local_cluster_equal_lut_undistort(street, photos, tmp_path):
    from fisheye_lut.batch import correct_files

    lut("undistort", "street.lut", *photos, "-o", tmp_path / "lut", *VIEW_FLAGS, cwd=street)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        outputs = correct_files(client, street / "street.lut", [str(p) for p in photos],
                                tmp_path / "dask", view())
        workers = client.run(os.getpid)
    assert len(workers) == 2
    assert [os.path.basename(o) for o in outputs] == [p.name for p in photos]
    for photo in photos:
        ours = (tmp_path / "dask" / photo.name).read_bytes()
        theirs = (tmp_path / "lut" / photo.name).read_bytes()
        assert ours == theirs, photo.name
    assert not [n for n in os.listdir(tmp_path / "dask") if ".part" in n]


def test_correct_file_is_a_plain_callable(street, photos, tmp_path):
    from fisheye_lut.batch import correct_file

    out = correct_file(str(photos[0]), str(street / "street.lut"), str(tmp_path),
                       view().settings(), interp="nearest")
    corrected = fl.read_photo(out)
    table = fl.Table.load(street / "street.lut")
    assert np.array_equal(corrected,
                          table.undistort(fl.read_photo(photos[0]), view(), interp="nearest"))
    with pytest.raises(ValueError, match="write_photo writes .png"):
        correct_file(str(photos[0]), str(street / "street.lut"), str(tmp_path / "x"),
                     fl.View(fov_deg=120, radius_px=300), overwrite=True, extension=".jpg")
