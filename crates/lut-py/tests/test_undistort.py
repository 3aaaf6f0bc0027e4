"""`undistort` and the corrector: equal to `lut undistort`, to `cv2.remap` with the package's
maps within a grey level, for every dtype and channel count, from several threads at once."""

import threading

import numpy as np
import pytest

import fisheye_lut as fl
from conftest import PHOTO_SIZE, VIEW_FLAGS, lut, view


@pytest.mark.parametrize("interp", ["nearest", "bilinear", "bicubic", "area"])
def test_undistort_equals_lut_undistort(street, table, photo, interp):
    lut("undistort", "street.lut", "street.png", "-o", f"lut-{interp}", "--interp", interp,
        *VIEW_FLAGS, cwd=street)
    theirs = fl.read_photo(street / f"lut-{interp}" / "street.png")
    ours = table.undistort(photo, view(), interp=interp)
    assert ours.shape == theirs.shape == (480, 640, 3) and ours.dtype == np.uint8
    assert np.array_equal(ours, theirs)


def test_undistort_of_a_16_bit_gray_photo_equals_lut_undistort(street, table, photo, tmp_path):
    gray = photo[..., 1].astype(np.uint16) * 250 + np.arange(722, dtype=np.uint16) % 97
    fl.write_photo(street / "gray16.png", gray)
    lut("undistort", "street.lut", "gray16.png", "-o", "lut-gray16", *VIEW_FLAGS, cwd=street)
    theirs = fl.read_photo(street / "lut-gray16" / "gray16.png")
    assert theirs.dtype == np.uint16 and theirs.shape == (480, 640)
    assert np.array_equal(table.undistort(gray, view()), theirs)


def test_cv2_remap_with_the_maps_is_undistort_within_one_grey_level(table, photo):
    cv2 = pytest.importorskip("cv2")
    map_x, map_y = table.map(view(), PHOTO_SIZE)
    theirs = cv2.remap(photo, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                       borderValue=0)
    ours = table.undistort(photo, view(), interp="bilinear")
    difference = np.abs(ours.astype(int) - theirs.astype(int))
    assert difference.max() <= 1
    # Not trivially: most of the picture is there.
    assert (ours > 0).mean() > 0.5


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32])
@pytest.mark.parametrize("channels", [0, 1, 2, 3, 4])
def test_every_dtype_and_channel_count_is_each_channel_corrected(table, photo, dtype, channels):
    """An image of `channels` channels (0: a 2-D gray array) corrects as each of its channels
    alone; uint16 and float32 images of the uint8 photo's values give its values back under
    nearest sampling."""
    rng = np.random.default_rng(channels)
    planes = [photo[..., i % 3] for i in range(max(channels, 1))]
    base = np.stack(planes, axis=-1) if channels else planes[0]
    if channels in (2, 4):
        base = base.copy()
        base[..., -1] = rng.integers(0, 256, base.shape[:2])
    scale = {np.uint8: 1, np.uint16: 257, np.float32: 1 / 255}[dtype]
    image = (base.astype(np.float64) * scale).astype(dtype)
    out = table.undistort(image, view(), interp="nearest")
    assert out.dtype == dtype and out.shape == (480, 640) + ((channels,) if channels else ())
    reference = table.undistort(base, view(), interp="nearest").astype(np.float64) * scale
    covered = table.map(view(), PHOTO_SIZE)[0] >= 0
    if channels:
        np.testing.assert_allclose(out[covered], reference[covered].astype(dtype), rtol=1e-6)
        together = table.undistort(image, view(), interp="bilinear")
        for c in range(channels):
            alone = table.undistort(np.ascontiguousarray(image[..., c]), view(), interp="bilinear")
            # (Where the lens sees nothing, alpha is filled opaque, a gray image black.)
            assert np.array_equal(together[..., c][covered], alone[covered])
    else:
        np.testing.assert_allclose(out[covered], reference[covered].astype(dtype), rtol=1e-6)
    # Outside the lens' view: black, and opaque where there is alpha.
    outside = out[~covered]
    if channels in (2, 4):
        assert np.all(outside[:, :-1] == 0)
        assert np.all(outside[:, -1] == {np.uint8: 255, np.uint16: 65535, np.float32: 1.0}[dtype])
    else:
        assert np.all(outside == 0)


def test_a_strided_view_corrects_as_its_copy(table, photo):
    bgr = photo[:, :, ::-1]
    assert not bgr.flags["C_CONTIGUOUS"]
    assert np.array_equal(table.undistort(bgr, view()),
                          table.undistort(np.ascontiguousarray(bgr), view()))


def test_fill_and_out(table, photo):
    covered = table.map(view(), PHOTO_SIZE)[0] >= 0
    out = np.zeros((480, 640, 3), np.uint8)
    result = table.undistort(photo, view(), fill=[10, 20, 30], out=out)
    assert result is out
    assert np.all(out[~covered] == [10, 20, 30])
    assert np.array_equal(out[covered], table.undistort(photo, view())[covered])


def test_frames_from_several_threads_at_once(table, photo):
    corrector = table.corrector(view(), PHOTO_SIZE, interp="bicubic")
    assert corrector.photo_size == PHOTO_SIZE and corrector.size == (640, 480)
    frames = [np.roll(photo, 7 * i, axis=1) for i in range(8)]
    expected = [table.undistort(f, view(), interp="bicubic") for f in frames]
    results = [None] * len(frames)

    def work(i):
        for _ in range(3):
            results[i] = corrector(frames[i])

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(frames))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for got, want in zip(results, expected):
        assert np.array_equal(got, want)
    # The corrector's maps are the table's.
    assert np.array_equal(corrector.maps()[0], table.map(view(), PHOTO_SIZE)[0])


def test_the_gil_is_released_while_a_frame_is_corrected(table, photo):
    """Another Python thread runs while correct() works: it stamps the clock during the call,
    which it could not if the call held the GIL."""
    import time

    big = fl.View("perspective", fov_deg=120, radius_px=1500, size=(3000, 2400))
    corrector = table.corrector(big, PHOTO_SIZE, interp="bicubic")
    stamps = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.0002)

    t = threading.Thread(target=tick)
    t.start()
    time.sleep(0.01)
    start = time.perf_counter()
    corrector(photo)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [s for s in stamps if start < s < end]
    assert len(during) >= 3, (len(during), end - start)
