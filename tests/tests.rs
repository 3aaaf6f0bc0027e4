//! Workspace-level tests: accuracy targets, the shipped data, whole corrections, and the `lut`
//! binary end to end.

// The accuracy tests print the figures they measure (see them with `--nocapture`).
#![allow(clippy::print_stderr)]

mod util;

mod accuracy;
mod antialiasing;
mod batch;
mod bomb_png;
mod bombs;
mod check_plot;
mod cli;
mod control_points;
mod end_to_end;
mod export;
mod faults;
mod fc_e8;
mod golden;
mod gyroflow;
mod lensfun;
mod measure;
mod messages;
mod models;
mod soak;
mod target;
mod video;
mod view_chain_props;
mod views;
