//! How good a table is: the accuracy report of `lut check` ([`CheckReport`]: every sample's
//! leave-one-out error, the table against the radial-polynomial baseline, the outliers),
//! control points located in a corrected view ([`control`]) and the summaries both give
//! ([`ErrorSummary`]).
//!
//! The outlier screening a table's build runs is the table's own (`table/outliers.rs`); it
//! uses the leave-one-out loop and the median here, and the report shows what it decided.

pub(crate) mod baseline;
pub mod control;
#[cfg(feature = "json")]
mod json;
pub(crate) mod loo;
mod report;
pub(crate) mod stats;

pub use report::{CheckReport, SampleCheck};
pub use stats::ErrorSummary;
