//! cdpr-sim's integration tests, in one binary: the plant against independent truths, the
//! closed loop with the runner of cdpr-hw, faults and their trips, the stall decorator,
//! ground truth, the CSV log, replay, allocation, scenarios and the paper's experiments.

mod alloc;
mod closed_loop;
mod common;
mod defaults;
mod demo;
mod experiments;
mod faults;
mod limits_proptest;
mod log;
mod plant;
mod safe_stop;
mod scenario;
mod scenario_proptest;
mod stall;
mod stiff_plant;
mod truth;
