//! Workspace-level tests: accuracy targets, the shipped data, whole corrections, and the `lut`
//! binary end to end.

mod util;

mod accuracy;
mod cli;
mod end_to_end;
mod fc_e8;
