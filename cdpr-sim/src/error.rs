//! The crate's error type: the hardware layer's, since a simulated run fails the way a
//! configuration of the real loop does (a field out of range, an infeasible start, a log
//! that cannot be written).

pub use cdpr_hw::error::{HwError, Result, non_negative, positive};
