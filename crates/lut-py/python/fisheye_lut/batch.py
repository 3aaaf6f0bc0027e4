"""Correcting a list of photos on a Dask cluster (``dask.distributed``), or on anything that
maps a function over a list.

:func:`correct_file` is a plain, picklable callable: one photo in, one corrected PNG (or TIFF)
out, with the bytes ``lut undistort`` writes. Each worker process loads the table once (it is
cached by path) and keeps one map per photo size, so a batch costs what the corrections cost.
:func:`correct_files` submits a list to a ``distributed.Client``; Ray (``ray.remote``), Spark
(``sc.parallelize(paths).map``) or ``concurrent.futures`` can map :func:`correct_file` the same
way.

    >>> from dask.distributed import Client
    >>> from fisheye_lut import View
    >>> from fisheye_lut.batch import correct_files
    >>> client = Client("tcp://scheduler:8786")
    >>> view = View("perspective", fov_deg=100, radius_px=600)
    >>> outputs = correct_files(client, "lens.lut", paths, "corrected/", view)
"""

import os
import threading

from . import Table, View, read_photo, write_photo

_lock = threading.Lock()
_tables = {}
_correctors = {}


def _table(table_path):
    """The table at ``table_path``, loaded once per process (and again if the file changes)."""
    stat = os.stat(table_path)
    key = (os.path.abspath(table_path), stat.st_mtime_ns, stat.st_size)
    with _lock:
        table = _tables.get(key)
        if table is None:
            table = Table.load(table_path) if table_path.endswith(".lut") else Table.build(table_path)
            _tables[key] = table
        return key, table


def _corrector(table_path, view, photo_size, interp):
    key, table = _table(table_path)
    settings = tuple(sorted(view.settings().items()))
    ckey = (key, settings, photo_size, interp)
    with _lock:
        corrector = _correctors.get(ckey)
    if corrector is None:
        corrector = table.corrector(view, photo_size, interp=interp)
        with _lock:
            _correctors[ckey] = corrector
    return corrector


def output_path(photo_path, output_dir, suffix="", extension=".png"):
    """Where :func:`correct_file` writes ``photo_path``'s correction: its name (plus
    ``suffix``) in ``output_dir``, with ``extension``, as ``lut undistort -o`` names a photo
    given by path."""
    stem = os.path.splitext(os.path.basename(photo_path))[0]
    return os.path.join(output_dir, stem + suffix + extension)


def correct_file(photo_path, table_path, output_dir, view, interp="bilinear", suffix="",
                 extension=".png", overwrite=False):
    """Corrects one photo file into ``output_dir`` and returns the output's path.

    ``table_path`` is a ``.lut`` file (or a samples CSV, built once per worker); ``view`` a
    :class:`fisheye_lut.View` (or a dict of its settings). An output that exists is kept unless
    ``overwrite``, as with ``lut undistort``.
    """
    if isinstance(view, dict):
        view = View(**view)
    out = output_path(photo_path, output_dir, suffix, extension)
    if os.path.exists(out) and not overwrite:
        return out
    image = read_photo(photo_path)
    try:
        corrector = _corrector(os.fspath(table_path), view, (image.shape[1], image.shape[0]),
                               interp)
        corrected = corrector.correct(image)
    except ValueError as e:
        raise ValueError(f"{photo_path}: {e}") from e
    os.makedirs(output_dir, exist_ok=True)
    # Written beside the output and renamed into place: an output appears whole or not at all.
    partial = out + ".part" + extension
    write_photo(partial, corrected)
    os.replace(partial, out)
    return out


def correct_files(client, table_path, photo_paths, output_dir, view, interp="bilinear",
                  suffix="", extension=".png", overwrite=False):
    """Corrects ``photo_paths`` on the Dask cluster of ``client`` (a ``distributed.Client``)
    and returns the outputs' paths, in order. The first failure is raised (its photo named)."""
    futures = client.map(correct_file, list(photo_paths), table_path=os.fspath(table_path),
                         output_dir=os.fspath(output_dir), view=view, interp=interp,
                         suffix=suffix, extension=extension, overwrite=overwrite,
                         pure=False)
    return client.gather(futures)
