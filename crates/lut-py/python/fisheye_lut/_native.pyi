"""Type stubs of the extension module fisheye_lut._native (re-exported by fisheye_lut)."""

from os import PathLike
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "PathLike[str]"]
_Floats = npt.ArrayLike
_Image = npt.NDArray[Any]
_Maps = Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]

class Samples:
    """Rays (phi_deg, theta_deg) and the pixels (x, y) where they land in the photo."""

    @staticmethod
    def load(path: _Path) -> "Samples":
        """Reads a samples file (CSV phi_deg,theta_deg,x,y, or the report's appendix form)."""
    @staticmethod
    def parse(text: str) -> "Samples":
        """Parses a samples file's text."""
    @staticmethod
    def from_arrays(
        phi_deg: _Floats,
        theta_deg: _Floats,
        x: _Floats,
        y: _Floats,
        *,
        image_size: Optional[Tuple[int, int]] = None,
        exact: bool = False,
    ) -> "Samples":
        """Samples from four arrays of one shape (degrees and pixels)."""
    def arrays(
        self,
    ) -> Tuple[
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
    ]:
        """(phi_deg, theta_deg, x, y) as 1-D float64 arrays."""
    def to_csv(self) -> str:
        """The samples file's text."""
    def save(self, path: _Path) -> None:
        """Writes the samples file (CSV)."""
    @property
    def image_size(self) -> Optional[Tuple[float, float]]:
        """(width, height) of the photos the samples are of, if they say."""
    @property
    def exact(self) -> bool:
        """Whether the samples are a lens model's exact projections."""
    def check(self, *, smoothing: Optional[float] = None) -> Dict[str, Any]:
        """The leave-one-out accuracy report, as `lut check --json` writes it."""
    def __len__(self) -> int: ...

class View:
    """The corrected image's geometry, with `lut undistort`'s view settings."""

    def __init__(
        self,
        kind: str = "perspective",
        *,
        fov_deg: float,
        radius_px: Optional[float] = None,
        size: Optional[Tuple[int, int]] = None,
        vfov_deg: Optional[float] = None,
        projection: Optional[str] = None,
        mask: str = "none",
        yaw_deg: float = 0.0,
        pitch_deg: float = 0.0,
        roll_deg: float = 0.0,
    ) -> None:
        """kind: perspective, cylindrical, equirectangular, fisheye; mask: none, circle."""
    @property
    def size(self) -> Tuple[int, int]:
        """The corrected image's (width, height)."""
    def settings(self) -> Dict[str, Any]:
        """The keyword arguments that make the same view."""

class Corrector:
    """Corrects frames of one size through one view with a map built once."""

    def correct(self, frame: _Image, *, out: Optional[_Image] = None) -> _Image:
        """Corrects one frame (uint8, uint16 or float32; 1 to 4 channels)."""
    def __call__(self, frame: _Image, *, out: Optional[_Image] = None) -> _Image:
        """Same as correct."""
    @property
    def photo_size(self) -> Tuple[int, int]:
        """(width, height) of the frames it corrects."""
    @property
    def size(self) -> Tuple[int, int]:
        """(width, height) of the corrected frames."""
    def maps(self) -> _Maps:
        """Its map as cv2.remap's (map_x, map_y)."""

class Table:
    """The ray -> pixel table of one lens."""

    @staticmethod
    def build(
        samples: Union[Samples, _Path],
        *,
        exact: bool = False,
        keep_outliers: bool = False,
        smoothing: Optional[float] = None,
        max_phi_deg: Optional[float] = None,
    ) -> "Table":
        """Builds the table of samples with `lut build`'s options."""
    @staticmethod
    def from_arrays(
        phi_deg: _Floats,
        theta_deg: _Floats,
        x: _Floats,
        y: _Floats,
        *,
        image_size: Optional[Tuple[int, int]] = None,
        exact: bool = False,
        keep_outliers: bool = False,
        smoothing: Optional[float] = None,
        max_phi_deg: Optional[float] = None,
    ) -> "Table":
        """Builds the table of samples given as four arrays."""
    @staticmethod
    def load(path: _Path) -> "Table":
        """Loads a .lut file."""
    @staticmethod
    def from_bytes(data: bytes) -> "Table":
        """A table from a .lut file's bytes."""
    def save(self, path: _Path) -> None:
        """Writes the table as a .lut file."""
    def to_bytes(self) -> bytes:
        """The .lut file's bytes."""
    @property
    def image_size(self) -> Optional[Tuple[float, float]]:
        """(width, height) of the photos the table is of, if its samples said."""
    @property
    def max_phi_deg(self) -> float:
        """The largest phi the table covers, degrees."""
    def samples(self) -> Samples:
        """The samples the table was built of."""
    def lookup(
        self, phi_deg: _Floats, theta_deg: _Floats
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Where rays land: (x, y) arrays, NaN where the table does not cover the ray."""
    def map(self, view: View, photo_size: Tuple[int, int]) -> _Maps:
        """cv2.remap's (map_x, map_y) for photos of (width, height); -1 where nothing shows."""
    def reverse_map(self, view: View, photo_size: Tuple[int, int]) -> _Maps:
        """The maps from a corrected image back to the photo (`lut export --redistort`)."""
    def undistort(
        self,
        image: _Image,
        view: View,
        *,
        interp: str = "bilinear",
        fill: Optional[Sequence[float]] = None,
        out: Optional[_Image] = None,
    ) -> _Image:
        """Corrects one photo; interp: nearest, bilinear, bicubic, area."""
    def corrector(
        self,
        view: View,
        photo_size: Tuple[int, int],
        *,
        interp: str = "bilinear",
        fill: Optional[Sequence[float]] = None,
    ) -> Corrector:
        """A Corrector for frames of photo_size (width, height)."""

class Lens:
    """A lens model for photos of image_size (width, height)."""

    def __init__(
        self,
        model: str,
        image_size: Tuple[int, int],
        *,
        focal_px: Optional[Union[float, Tuple[float, float]]] = None,
        centre: Optional[Tuple[float, float]] = None,
        skew: float = 0.0,
        circle_px: Optional[float] = None,
        fov_deg: Optional[float] = None,
        k: Sequence[float] = (),
        p: Sequence[float] = (),
        xi: Optional[float] = None,
        alpha: Optional[float] = None,
        beta: Optional[float] = None,
        poly: Optional[Sequence[float]] = None,
        affine: Tuple[float, float, float] = (1.0, 0.0, 0.0),
    ) -> None:
        """model: equidistant, equisolid, stereographic, orthographic, kannala-brandt, opencv,
        unified, double-sphere, eucm, ocam."""
    @staticmethod
    def from_calibration(
        path: _Path,
        *,
        format: Optional[str] = None,
        model: Optional[str] = None,
        camera: Optional[str] = None,
        image_size: Optional[Tuple[int, int]] = None,
    ) -> "Lens":
        """The lens model of a calibration file, as `lut samples --from` reads it."""
    @property
    def image_size(self) -> Tuple[int, int]:
        """(width, height) of its photos."""
    @property
    def description(self) -> str:
        """What the lens is."""
    def samples(
        self,
        *,
        step: Optional[Tuple[float, float]] = None,
        max_phi_deg: Optional[float] = None,
    ) -> Tuple[Samples, Dict[str, Any]]:
        """Its samples, as `lut samples` makes them, and how their table agrees with it."""
    def render_target(
        self,
        *,
        phi_step_deg: float = 10.0,
        theta_step_deg: float = 15.0,
        phi_max_deg: float = 90.0,
        supersampling: int = 2,
    ) -> npt.NDArray[np.float32]:
        """A rendered photo of the target in its tube through this lens (float32 gray)."""

def measure(
    photo: Union[_Path, _Image],
    *,
    phi_step_deg: float = 10.0,
    theta_step_deg: float = 15.0,
    phi_max_deg: float = 90.0,
    trust_phi_step: bool = False,
    max_megapixels: float = 250.0,
) -> Tuple[Samples, Dict[str, Any]]:
    """Measures a photo of the target into samples and a report, as `lut measure`."""

def read_photo(path: _Path, *, max_megapixels: float = 250.0) -> _Image:
    """Reads a photo into an array (RGB order, uint8 or uint16)."""

def write_photo(path: _Path, image: _Image) -> None:
    """Writes a uint8 or uint16 array as PNG or TIFF, as `lut undistort` writes it."""
