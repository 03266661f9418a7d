//! cdpr-hw's integration tests, in one binary: the runner, the supervisor, the limit
//! decorators and the observers against a small ideal backend of this crate (no plant:
//! the simulator is tested in cdpr-sim).

mod common;
mod csv;
mod limits;
mod runner;
mod supervisor;
