//! The integration tests of `cdpr-kinematics`, in one binary (one link instead of one per
//! file). The allocation counter counts per thread, so the allocation tests share it.

mod alloc;
mod common;
mod diff;
mod dynamic;
mod fk;
mod ik;
mod tension;
mod trajectory;
#[cfg(feature = "std")]
mod workspace_corpus;
#[cfg(feature = "std")]
mod workspace_grid;
#[cfg(feature = "std")]
mod workspace_interference;
#[cfg(feature = "std")]
mod workspace_output;
#[cfg(feature = "std")]
mod workspace_statics;
#[cfg(feature = "std")]
mod workspace_support;
