//! # lut-py
//!
//! The Python package `fisheye_lut`: lut-core's tables, views, maps and corrections for numpy
//! arrays, a fourth front end beside the `lut` command, the web page and lut-core's own API.
//! Like the others it is a thin layer: it converts arguments (numpy arrays, names of options,
//! paths) and errors, reads and writes the files it is given, and leaves every computation to
//! lut-core. The GIL is released while lut-core works (builds, maps, corrections, lookups), and
//! a panic inside lut-core comes back as a `RuntimeError` rather than ending the interpreter.
//!
//! The extension module is `fisheye_lut._native`; the package `fisheye_lut` (in `python/`)
//! re-exports it and adds the Dask batch helper `fisheye_lut.batch`. maturin builds it
//! (`pip install ./crates/lut-py`).

mod errors;
mod lens;
mod measure;
mod photo;
mod remap;
mod samples;
mod table;
mod view;

use pyo3::prelude::*;

/// The extension module `fisheye_lut._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<samples::Samples>()?;
    m.add_class::<table::Table>()?;
    m.add_class::<view::View>()?;
    m.add_class::<remap::Corrector>()?;
    m.add_class::<lens::Lens>()?;
    m.add_function(wrap_pyfunction!(measure::measure, m)?)?;
    m.add_function(wrap_pyfunction!(photo::read_photo, m)?)?;
    m.add_function(wrap_pyfunction!(photo::write_photo, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
