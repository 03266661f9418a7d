//! The integration tests of cdpr-mpc, in one binary (one module per subject) so that the
//! crate links one test executable instead of one per file.

#[allow(dead_code)]
mod common;

mod baseline;
mod closed_loop;
mod condensing;
mod horizon;
mod regularisation;
mod safety;
mod scaling;
