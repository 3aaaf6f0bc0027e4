"""Fisheye correction with a measured ray -> pixel table, on numpy arrays.

The Python face of lut-core (the library behind the ``lut`` command): build a :class:`Table`
from samples, make the maps of a :class:`View` for ``cv2.remap``, or correct images and
frames directly (:meth:`Table.undistort`, :meth:`Table.corrector`). ``fisheye_lut.batch``
corrects a list of photos on a Dask cluster.

    >>> import fisheye_lut as fl
    >>> table = fl.Table.load("lens.lut")
    >>> view = fl.View("perspective", fov_deg=100, radius_px=600)
    >>> map_x, map_y = table.map(view, (4000, 3000))    # cv2.remap(img, map_x, map_y, ...)
    >>> corrected = table.undistort(img, view, interp="bilinear")
"""

import copyreg as _copyreg

from ._native import (
    Corrector,
    Lens,
    Samples,
    Table,
    View,
    __version__,
    measure,
    read_photo,
    write_photo,
)

__all__ = [
    "Corrector",
    "Lens",
    "Samples",
    "Table",
    "View",
    "__version__",
    "measure",
    "read_photo",
    "samples_from_calibration",
    "samples_from_model",
    "write_photo",
]


def samples_from_model(model, image_size, *, step=None, max_phi_deg=None, **parameters):
    """The samples of a lens model, as ``lut samples --model`` makes them:
    ``Lens(model, image_size, **parameters).samples(step=..., max_phi_deg=...)``, a
    (:class:`Samples`, agreement dict) pair."""
    return Lens(model, image_size, **parameters).samples(step=step, max_phi_deg=max_phi_deg)


def samples_from_calibration(path, *, step=None, max_phi_deg=None, **options):
    """The samples of the lens model in a calibration file, as ``lut samples --from`` makes
    them: ``Lens.from_calibration(path, **options).samples(...)``; the agreement dict also
    says what the file held (``description``)."""
    lens = Lens.from_calibration(path, **options)
    samples, agreement = lens.samples(step=step, max_phi_deg=max_phi_deg)
    agreement["description"] = lens.description
    return samples, agreement


def _view(settings):
    return View(**settings)


# Views, tables and samples pickle by their settings, their .lut bytes and their CSV, so that
# they travel to Dask (or Ray, Spark, multiprocessing) workers.
_copyreg.pickle(View, lambda v: (_view, (v.settings(),)))
_copyreg.pickle(Table, lambda t: (Table.from_bytes, (t.to_bytes(),)))
_copyreg.pickle(Samples, lambda s: (Samples.parse, (s.to_csv(),)))
