//! `Table`: the ray -> pixel table, built from samples, loaded and saved as `.lut`, looked up,
//! and turned into maps for a view.

use lut_core::{Map, OutlierPolicy, Ray, Smoothing, TableOptions};
use numpy::ndarray::{Array2, ArrayD};
use numpy::{IntoPyArray, PyArray2, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;
use std::sync::Arc;

use crate::errors::{detached, file_value_error, read_bytes, value_error, write_bytes};
use crate::remap::{Corrector, Filling, interpolation};
use crate::samples::Samples;
use crate::view::View;

/// The smoothing a table is built with, as `lut build --smoothing` and `--exact` set it: none
/// given, chosen from the samples (none for exact ones); 0, none; a weight, that weight.
pub fn smoothing(weight: Option<f64>, exact: bool) -> Smoothing {
    match weight {
        None if exact => Smoothing::Off,
        None => Smoothing::Auto,
        Some(0.0) => Smoothing::Off,
        Some(w) => Smoothing::Weight(w),
    }
}

/// A table's build options, as `lut build`'s flags give them.
pub struct BuildOptions {
    pub exact: bool,
    pub keep_outliers: bool,
    pub smoothing: Option<f64>,
    pub max_phi_deg: Option<f64>,
}

impl BuildOptions {
    /// Builds a table of `samples` (marked exact if `exact` says so), with the GIL released.
    fn build(&self, py: Python<'_>, samples: lut_core::Samples) -> PyResult<Table> {
        let samples = if self.exact { samples.exact() } else { samples };
        let options = TableOptions {
            outliers: if self.keep_outliers {
                OutlierPolicy::Keep
            } else {
                OutlierPolicy::Exclude
            },
            max_phi_deg: self.max_phi_deg,
            smoothing: smoothing(self.smoothing, samples.is_exact()),
        };
        let table = detached(py, || {
            options.check().map_err(value_error)?;
            lut_core::Table::from_samples(&samples, &options).map_err(value_error)
        })?;
        Ok(Table::of(table))
    }
}

/// The ray -> pixel table of one lens: where each ray ``(phi, theta)`` lands in its photos.
///
/// Build it from samples (:meth:`build`, :meth:`from_arrays`), or :meth:`load` a ``.lut``
/// file that ``lut build`` or :meth:`save` wrote. Then :meth:`lookup` rays, make the maps of
/// a :class:`View` (:meth:`map`, :meth:`reverse_map`), correct photos (:meth:`undistort`) or
/// a stream of frames (:meth:`corrector`).
#[pyclass(module = "fisheye_lut", frozen)]
pub struct Table {
    pub inner: Arc<lut_core::Table>,
}

#[pymethods]
impl Table {
    /// Builds the table of ``samples`` (a :class:`Samples`, or the path of a samples file) with
    /// ``lut build``'s options: ``exact`` (the samples are a lens model's exact projections:
    /// no outlier screening, no smoothing), ``keep_outliers``, ``smoothing`` (a weight above
    /// 0, 0 for none; default chosen from the samples by leave-one-out) and ``max_phi_deg``
    /// (the largest phi the lens sees; default the outermost sample plus 5 degrees).
    #[staticmethod]
    #[pyo3(signature = (samples, *, exact = false, keep_outliers = false, smoothing = None, max_phi_deg = None))]
    fn build(
        py: Python<'_>,
        samples: &Bound<'_, PyAny>,
        exact: bool,
        keep_outliers: bool,
        smoothing: Option<f64>,
        max_phi_deg: Option<f64>,
    ) -> PyResult<Table> {
        let options = BuildOptions {
            exact,
            keep_outliers,
            smoothing,
            max_phi_deg,
        };
        let samples = match samples.cast::<Samples>() {
            Ok(s) => s.get().inner.clone(),
            Err(_) => {
                let path: PathBuf = samples.extract().map_err(|_| {
                    PyValueError::new_err(
                        "samples: expected fisheye_lut.Samples or the path of a samples file",
                    )
                })?;
                Samples::load(py, path)?.inner
            }
        };
        options.build(py, samples)
    }

    /// Builds the table of samples given as four arrays (see :meth:`Samples.from_arrays`),
    /// with :meth:`build`'s options.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (phi_deg, theta_deg, x, y, *, image_size = None, exact = false, keep_outliers = false, smoothing = None, max_phi_deg = None))]
    fn from_arrays(
        py: Python<'_>,
        phi_deg: PyReadonlyArrayDyn<'_, f64>,
        theta_deg: PyReadonlyArrayDyn<'_, f64>,
        x: PyReadonlyArrayDyn<'_, f64>,
        y: PyReadonlyArrayDyn<'_, f64>,
        image_size: Option<(u32, u32)>,
        exact: bool,
        keep_outliers: bool,
        smoothing: Option<f64>,
        max_phi_deg: Option<f64>,
    ) -> PyResult<Table> {
        let samples = Samples::from_arrays(py, phi_deg, theta_deg, x, y, image_size, exact)?;
        BuildOptions {
            exact,
            keep_outliers,
            smoothing,
            max_phi_deg,
        }
        .build(py, samples.inner)
    }

    /// Loads a ``.lut`` file. ``OSError`` if it cannot be read, ``ValueError`` if it is not a
    /// valid table.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Table> {
        let bytes = read_bytes(&path)?;
        let table = detached(py, || {
            lut_core::Table::from_bytes(&bytes).map_err(|e| file_value_error(&path, e))
        })?;
        Ok(Table::of(table))
    }

    /// A table from the bytes of a ``.lut`` file.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Table> {
        let table = detached(py, || {
            lut_core::Table::from_bytes(data).map_err(value_error)
        })?;
        Ok(Table::of(table))
    }

    /// Writes the table as a ``.lut`` file (the one ``lut build`` writes).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let bytes = py.detach(|| self.inner.to_bytes());
        write_bytes(&path, &bytes)
    }

    /// The bytes of the ``.lut`` file.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = py.detach(|| self.inner.to_bytes());
        PyBytes::new(py, &bytes)
    }

    /// ``(width, height)`` of the photos the table is of, if its samples said.
    #[getter]
    fn image_size(&self) -> Option<(f64, f64)> {
        self.inner.image_size().map(|s| (s.width, s.height))
    }

    /// The largest phi the table covers, degrees.
    #[getter]
    fn max_phi_deg(&self) -> f64 {
        self.inner.max_phi_deg()
    }

    /// The samples the table was built of (the outliers it left out not among them).
    fn samples(&self) -> PyResult<Samples> {
        let rows = self.inner.samples().to_vec();
        let inner = lut_core::Samples::new(rows, self.inner.image_size()).map_err(value_error)?;
        Ok(Samples { inner })
    }

    /// Where rays land: ``phi_deg`` and ``theta_deg`` (degrees, arrays of one shape, or
    /// numbers) to ``(x, y)``, float64 arrays of that shape, NaN for rays the table does not
    /// cover.
    #[allow(clippy::type_complexity)]
    fn lookup<'py>(
        &self,
        py: Python<'py>,
        phi_deg: PyReadonlyArrayDyn<'py, f64>,
        theta_deg: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>)> {
        if phi_deg.shape() != theta_deg.shape() {
            return Err(PyValueError::new_err(format!(
                "phi_deg has shape {:?} but theta_deg {:?}",
                phi_deg.shape(),
                theta_deg.shape()
            )));
        }
        let shape = phi_deg.shape().to_vec();
        let (phi, theta) = (phi_deg.as_array(), theta_deg.as_array());
        let (x, y) = detached(py, || {
            Ok(phi
                .iter()
                .zip(theta.iter())
                .map(|(&p, &t)| match self.inner.pixel(Ray::from_degrees(p, t)) {
                    Some(px) => (px.x, px.y),
                    None => (f64::NAN, f64::NAN),
                })
                .unzip::<f64, f64, Vec<f64>, Vec<f64>>())
        })?;
        let array = |v: Vec<f64>| {
            ArrayD::from_shape_vec(shape.clone(), v)
                .expect("one value a ray")
                .into_pyarray(py)
        };
        Ok((array(x), array(y)))
    }

    /// The maps of ``view`` for photos of ``photo_size`` ``(width, height)``: ``(map_x, map_y)``,
    /// float32 arrays of the view's ``(height, width)`` that ``cv2.remap`` takes as they are
    /// (``-1`` where the view shows nothing, ``BORDER_CONSTANT`` fills those), the very values
    /// of ``lut export --to opencv``.
    #[allow(clippy::type_complexity)]
    fn map<'py>(
        &self,
        py: Python<'py>,
        view: &View,
        photo_size: (u32, u32),
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>)> {
        let map = self.build_map(py, view, photo_size, false)?;
        Ok(opencv_arrays(py, &map))
    }

    /// The reverse maps (``lut export --redistort``): for each pixel of a photo of
    /// ``photo_size``, where it lies in ``view``'s image, as :meth:`map`'s arrays (the photo's
    /// ``(height, width)``), so that ``cv2.remap`` of a corrected image gives the fisheye photo
    /// back.
    #[allow(clippy::type_complexity)]
    fn reverse_map<'py>(
        &self,
        py: Python<'py>,
        view: &View,
        photo_size: (u32, u32),
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>)> {
        let map = self.build_map(py, view, photo_size, true)?;
        Ok(opencv_arrays(py, &map))
    }

    /// Corrects one photo: ``image`` (a ``(height, width)`` or ``(height, width, channels)``
    /// array of uint8, uint16 or float32, 1 to 4 channels) seen through ``view``, sampled with
    /// ``interp`` (``"nearest"``, ``"bilinear"``, ``"bicubic"`` or ``"area"``, antialiased).
    /// Pixels the lens does not see get ``fill`` (one number, or one per channel; default
    /// black, opaque). ``out``, an array of the result's shape and dtype, is written instead of
    /// a new one. For a stream of frames of one size, a :meth:`corrector` keeps the map.
    #[pyo3(signature = (image, view, *, interp = "bilinear", fill = None, out = None))]
    fn undistort<'py>(
        &self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
        view: &View,
        interp: &str,
        fill: Option<Vec<f64>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let interpolation = interpolation(interp)?;
        let size = crate::remap::photo_size(image)?;
        let map = self.build_map(py, view, size, false)?;
        crate::remap::correct(py, image, &map, interpolation, &Filling(fill), out)
    }

    /// A :class:`Corrector` for frames of ``photo_size`` ``(width, height)`` through ``view``:
    /// it builds the map once and corrects each frame with it.
    #[pyo3(signature = (view, photo_size, *, interp = "bilinear", fill = None))]
    fn corrector(
        &self,
        py: Python<'_>,
        view: &View,
        photo_size: (u32, u32),
        interp: &str,
        fill: Option<Vec<f64>>,
    ) -> PyResult<Corrector> {
        let interpolation = interpolation(interp)?;
        let map = self.build_map(py, view, photo_size, false)?;
        Ok(Corrector::new(map, interpolation, fill))
    }

    fn __repr__(&self) -> String {
        let size = self
            .inner
            .image_size()
            .map_or(String::new(), |s| format!(", photos {s}"));
        format!(
            "<fisheye_lut.Table: phi up to {:.2} deg{size}>",
            self.inner.max_phi_deg()
        )
    }
}

impl Table {
    fn of(table: lut_core::Table) -> Table {
        Table {
            inner: Arc::new(table),
        }
    }

    /// The map (or the reverse map) of `view` for photos of `size`, with the GIL released.
    pub fn build_map(
        &self,
        py: Python<'_>,
        view: &View,
        (width, height): (u32, u32),
        reverse: bool,
    ) -> PyResult<Arc<Map>> {
        let view = view.inner;
        let map = detached(py, || {
            if reverse {
                Map::redistort(&self.inner, &view, width, height)
            } else {
                Map::new(&self.inner, &view, width, height)
            }
            .map_err(value_error)
        })?;
        Ok(Arc::new(map))
    }
}

/// A map's `cv2.remap` float maps as two `(height, width)` arrays (moved, not copied).
pub fn opencv_arrays<'py>(
    py: Python<'py>,
    map: &Map,
) -> (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>) {
    let (w, h) = map.size();
    let [x, y] = py.detach(|| map.opencv_maps());
    let array = |v: Vec<f32>| {
        Array2::from_shape_vec((h as usize, w as usize), v)
            .expect("one value a pixel")
            .into_pyarray(py)
    };
    (array(x), array(y))
}
