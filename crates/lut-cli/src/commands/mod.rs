//! One module per `lut` subcommand.

pub mod build;
pub mod check;
pub mod control;
pub mod export;
pub mod grid;
pub mod lookup;
pub mod measure;
pub mod plot;
pub mod samples;
pub mod target;
pub mod undistort;
