//! The integration tests, one module per problem class, in one binary:
//! one link instead of one per file. The counting allocator that `alloc`
//! uses counts per thread, so the other modules' tests, which run beside
//! it, do not enter its counts.
#![allow(missing_docs)]

mod common;

mod alloc;
mod box_qp;
mod equality_qp;
mod feasibility;
mod geometry;
mod pdas;
