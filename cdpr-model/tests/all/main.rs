//! The integration tests of `cdpr-model`, in one binary (one link instead of one per
//! file). The allocation counter counts per thread, so the allocation tests share it.

mod actuation;
mod alloc;
mod common;
mod corpus;
mod dispatch;
mod dynamics;
mod formats;
mod ocdpr;
mod parsers_proptest;
mod presets;
mod proptests;
mod rotations;
mod wrench_matrix_fd;
