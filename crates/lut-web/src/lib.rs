//! The report's two-picture window as a web page: the corrected view on the left, drawn on
//! the GPU through wgpu from the table, and the fisheye photo on the right with the outline of
//! what the view shows. All computation is `lut-core`, compiled to WebAssembly for the page.
//!
//! [`LutApp`] is the eframe app; `main.rs` holds only the native and the web entry points, so
//! the tests drive the app with egui_kittest without a browser.

mod app;
pub mod assets;
pub mod error;
pub mod export;
pub mod files;
pub mod gpu;
pub mod overlay;
pub mod views;

pub use app::{Demo, LutApp, TargetGrid};
