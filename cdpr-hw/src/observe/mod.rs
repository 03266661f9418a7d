//! Observers: what consumes the runner's [`Tick`]s.
//!
//! The runner only produces one [`Tick`] per tick; everything that accumulates over a run
//! is an [`Observer`]: the [`Statistics`] of a [`RunSummary`], the [`Recorder`] that keeps
//! the logged records in memory, and the [`CsvObserver`] that hands them to a writer
//! thread. Observers compose: `Option<O>` observes when present, a tuple observes with
//! each member in order, `&mut O` lends one.
//!
//! [`Observer::observe`] runs on the loop thread, inside the tick's deadline: an observer
//! allocates nothing after construction and, in real-time mode, never blocks.

mod csv;
mod stats;

pub use csv::{Backpressure, CSV_BATCH, CSV_BATCHES, CsvFile, CsvFinished, CsvObserver};
pub use stats::{
    CONTROLLER_TIMES, ControllerTimeStats, Extremes, RunSummary, Statistics, TrackingStats,
};

use crate::log::Record;
use crate::runner::{Runner, Tick};

/// Consumes the runner's ticks.
pub trait Observer<const N: usize, const M: usize> {
    /// One tick, on the loop thread: must not allocate, and in real-time mode not block.
    fn observe(&mut self, tick: &Tick<N, M>);
}

impl<const N: usize, const M: usize> Observer<N, M> for () {
    fn observe(&mut self, _tick: &Tick<N, M>) {}
}

impl<O: Observer<N, M> + ?Sized, const N: usize, const M: usize> Observer<N, M> for &mut O {
    fn observe(&mut self, tick: &Tick<N, M>) {
        (**self).observe(tick)
    }
}

impl<O: Observer<N, M>, const N: usize, const M: usize> Observer<N, M> for Option<O> {
    fn observe(&mut self, tick: &Tick<N, M>) {
        if let Some(o) = self {
            o.observe(tick)
        }
    }
}

impl<A: Observer<N, M>, B: Observer<N, M>, const N: usize, const M: usize> Observer<N, M>
    for (A, B)
{
    fn observe(&mut self, tick: &Tick<N, M>) {
        self.0.observe(tick);
        self.1.observe(tick);
    }
}

impl<A, B, C, const N: usize, const M: usize> Observer<N, M> for (A, B, C)
where
    A: Observer<N, M>,
    B: Observer<N, M>,
    C: Observer<N, M>,
{
    fn observe(&mut self, tick: &Tick<N, M>) {
        self.0.observe(tick);
        self.1.observe(tick);
        self.2.observe(tick);
    }
}

/// Keeps the logged records in memory, up to a capacity fixed at construction (the
/// records beyond it are not kept).
#[derive(Debug, Clone)]
pub struct Recorder<const N: usize, const M: usize> {
    records: Vec<Record<N, M>>,
}

impl<const N: usize, const M: usize> Recorder<N, M> {
    /// Room for `capacity` records.
    pub fn with_capacity(capacity: usize) -> Self {
        Recorder { records: Vec::with_capacity(capacity) }
    }

    /// Room for every logged record of a run of `duration` seconds with `runner`, up to
    /// [`RECORDER_BYTES`] of records: a longer run keeps its first records (the CSV log
    /// has them all), and no duration makes it reserve more.
    pub fn for_run(runner: &Runner<N, M>, duration: f64) -> Self {
        let wanted = (ticks_for(runner, duration) / runner.settings().log_every).saturating_add(2);
        let most = RECORDER_BYTES / core::mem::size_of::<Record<N, M>>().max(1);
        Self::with_capacity(wanted.min(most))
    }

    /// The records kept.
    pub fn records(&self) -> &[Record<N, M>] {
        &self.records
    }

    /// The records kept, by value.
    pub fn into_records(self) -> Vec<Record<N, M>> {
        self.records
    }
}

impl<const N: usize, const M: usize> Observer<N, M> for Recorder<N, M> {
    fn observe(&mut self, tick: &Tick<N, M>) {
        if tick.logged && self.records.len() < self.records.capacity() {
            self.records.push(tick.record);
        }
    }
}

/// The most memory [`Recorder::for_run`] reserves for records: 256 MiB, about 350,000
/// records of a spatial robot with 8 cables (6 minutes at 1 kHz).
pub const RECORDER_BYTES: usize = 256 << 20;

/// An upper bound on the ticks of a run of `duration` seconds, for sizing buffers
/// (saturating: callers cap what they reserve).
pub(crate) fn ticks_for<const N: usize, const M: usize>(
    runner: &Runner<N, M>,
    duration: f64,
) -> usize {
    let duration = if duration.is_finite() { duration.max(0.0) } else { 0.0 };
    // `as` saturates; only the `+ 2` could overflow.
    ((duration / runner.period()).ceil() as usize).saturating_add(2)
}
