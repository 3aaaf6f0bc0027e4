//! Workspace-level tests: accuracy targets, the shipped data, and the `lut` binary end to end.

mod util;

mod accuracy;
