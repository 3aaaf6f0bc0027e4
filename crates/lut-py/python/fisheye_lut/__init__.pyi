from typing import Any, Dict, Optional, Tuple

from ._native import (
    Corrector as Corrector,
    Lens as Lens,
    Samples as Samples,
    Table as Table,
    View as View,
    __version__ as __version__,
    measure as measure,
    read_photo as read_photo,
    write_photo as write_photo,
)
from ._native import _Path

def samples_from_model(
    model: str,
    image_size: Tuple[int, int],
    *,
    step: Optional[Tuple[float, float]] = None,
    max_phi_deg: Optional[float] = None,
    **parameters: Any,
) -> Tuple[Samples, Dict[str, Any]]:
    """The samples of a lens model, as `lut samples --model` makes them."""

def samples_from_calibration(
    path: _Path,
    *,
    step: Optional[Tuple[float, float]] = None,
    max_phi_deg: Optional[float] = None,
    **options: Any,
) -> Tuple[Samples, Dict[str, Any]]:
    """The samples of the lens model in a calibration file, as `lut samples --from`."""
