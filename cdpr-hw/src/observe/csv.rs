//! The CSV log as an observer: the loop thread copies records into batches, a writer
//! thread formats and writes them.
//!
//! A fixed set of [`CSV_BATCHES`] buffers of [`CSV_BATCH`] records each, allocated at
//! construction, goes back and forth between the two threads: the loop thread fills one,
//! hands it over full and takes an empty one back; the writer thread writes a full one
//! ([`CsvLog`], the same byte format as writing directly) and returns it empty. Both
//! queues are preallocated for every buffer, so that neither side allocates in steady
//! state. The hand-over is a mutex held only to move a buffer, and a condition variable.
//!
//! When the writer falls behind and no empty buffer is left, [`Backpressure`] decides:
//! in simulation the loop thread waits for one (no record is lost); in real time it never
//! blocks, not even on the mutex, and counts the records it could not keep
//! ([`CsvObserver::dropped`], reported in the run's summary).

use std::collections::VecDeque;
use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError, TryLockError};
use std::thread::JoinHandle;

use cdpr_model::MotionPattern;

use super::Observer;
use crate::error::{HwError, Result};
use crate::log::{CSV_BUFFER, CsvLog, Record};
use crate::runner::{RunMode, Tick};

/// Records per buffer handed to the writer thread.
pub const CSV_BATCH: usize = 256;

/// Buffers going back and forth between the loop and the writer thread: with 256 records
/// each, a second of records at 1 kHz before a stalled disk costs a record.
pub const CSV_BATCHES: usize = 4;

/// What the loop thread does when the writer thread has no empty buffer to give back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backpressure {
    /// Wait for one: no record is lost (simulation).
    Wait,
    /// Never block: count the record as dropped (real time).
    Drop,
}

impl Backpressure {
    /// [`Backpressure::Drop`] in real time, [`Backpressure::Wait`] in simulation.
    pub fn for_mode(mode: RunMode) -> Self {
        match mode {
            RunMode::RealTime => Backpressure::Drop,
            RunMode::Simulation => Backpressure::Wait,
        }
    }
}

struct Queues<T> {
    full: VecDeque<Vec<T>>,
    empty: Vec<Vec<T>>,
    closed: bool,
}

struct Exchange<T> {
    queues: Mutex<Queues<T>>,
    /// Signalled when a full buffer or the close arrives (the writer waits on it).
    filled: Condvar,
    /// Signalled when an empty buffer comes back (the loop thread may wait on it).
    emptied: Condvar,
}

/// A poisoned lock only means the other side panicked; the queues stay consistent
/// (every change to them is a single push or pop).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// What the writer thread hands back.
type Written<W> = (std::io::Result<W>, u64);

/// What a finished [`CsvObserver`] wrote.
#[derive(Debug)]
pub struct CsvFinished<W> {
    /// The flushed writer.
    pub writer: W,
    /// Rows written (the header not counted).
    pub rows: u64,
    /// Logged records lost because no buffer was free ([`Backpressure::Drop`]).
    pub dropped: u64,
}

/// The file a [`CsvObserver::create`] writes.
pub type CsvFile = std::io::BufWriter<std::fs::File>;

/// Writes the logged records as CSV on a writer thread, into `W`. See the module docs.
pub struct CsvObserver<const N: usize, const M: usize, W: Write + Send + 'static = CsvFile> {
    exchange: Arc<Exchange<Record<N, M>>>,
    current: Option<Vec<Record<N, M>>>,
    backpressure: Backpressure,
    dropped: u64,
    writer: Option<JoinHandle<Written<W>>>,
}

impl<const N: usize, const M: usize, W: Write + Send + 'static> core::fmt::Debug
    for CsvObserver<N, M, W>
{
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("CsvObserver")
            .field("backpressure", &self.backpressure)
            .field("dropped", &self.dropped)
            .finish_non_exhaustive()
    }
}

impl<const N: usize, const M: usize> CsvObserver<N, M> {
    /// Creates (truncates) `path` and its parent directories, writes the header, and starts
    /// the writer thread, which writes through a buffer of [`CSV_BUFFER`] bytes.
    pub fn create(path: &Path, pattern: MotionPattern, backpressure: Backpressure) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let file = std::io::BufWriter::with_capacity(CSV_BUFFER, std::fs::File::create(path)?);
        Self::new(file, pattern, backpressure)
    }
}

impl<const N: usize, const M: usize, W: Write + Send + 'static> CsvObserver<N, M, W> {
    /// A log on `out` (unbuffered: the writer thread writes each row into it) with the
    /// default buffers of records.
    pub fn new(out: W, pattern: MotionPattern, backpressure: Backpressure) -> Result<Self> {
        Self::with_buffers(out, pattern, backpressure, CSV_BATCH, CSV_BATCHES)
    }

    /// A log on `out` with `batches` buffers of `batch` records (both at least 1).
    pub fn with_buffers(
        out: W,
        pattern: MotionPattern,
        backpressure: Backpressure,
        batch: usize,
        batches: usize,
    ) -> Result<Self> {
        for (field, n) in [("csv.batch", batch), ("csv.batches", batches)] {
            if n == 0 {
                return Err(HwError::InvalidSetting { field, value: 0.0, reason: "must be >= 1" });
            }
        }
        let log = CsvLog::new(out, pattern, M)?;
        let mut empty: Vec<Vec<Record<N, M>>> = Vec::with_capacity(batches);
        empty.extend((1..batches).map(|_| Vec::with_capacity(batch)));
        let exchange = Arc::new(Exchange {
            queues: Mutex::new(Queues {
                full: VecDeque::with_capacity(batches),
                empty,
                closed: false,
            }),
            filled: Condvar::new(),
            emptied: Condvar::new(),
        });
        let shared = Arc::clone(&exchange);
        let writer = std::thread::Builder::new()
            .name("cdpr-csv-writer".into())
            .spawn(move || write_batches(&shared, log))?;
        Ok(CsvObserver {
            exchange,
            current: Some(Vec::with_capacity(batch)),
            backpressure,
            dropped: 0,
            writer: Some(writer),
        })
    }

    /// Logged records lost so far because no buffer was free.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Hands the current buffer over when it is full and takes an empty one when there is
    /// none; under [`Backpressure::Drop`] gives up instead of waiting, even for the lock.
    fn exchange(&mut self) {
        let mut queues = match self.backpressure {
            Backpressure::Wait => lock(&self.exchange.queues),
            Backpressure::Drop => match self.exchange.queues.try_lock() {
                Ok(q) => q,
                Err(TryLockError::Poisoned(p)) => p.into_inner(),
                Err(TryLockError::WouldBlock) => return,
            },
        };
        if let Some(full) = self.current.take_if(|b| b.len() == b.capacity()) {
            queues.full.push_back(full);
            self.exchange.filled.notify_one();
        }
        if self.current.is_none() {
            if self.backpressure == Backpressure::Wait {
                while queues.empty.is_empty() {
                    queues =
                        self.exchange.emptied.wait(queues).unwrap_or_else(PoisonError::into_inner);
                }
            }
            self.current = queues.empty.pop();
        }
    }

    /// Hands over the last records, waits for the writer thread to write and flush them,
    /// and returns the writer. Fails with the first write error, or if the writer thread
    /// panicked.
    pub fn finish(mut self) -> Result<CsvFinished<W>> {
        let (written, rows) = self.close().ok_or(HwError::LogWriterPanicked)?;
        Ok(CsvFinished { writer: written?, rows, dropped: self.dropped })
    }

    fn close(&mut self) -> Option<Written<W>> {
        let handle = self.writer.take()?;
        {
            let mut queues = lock(&self.exchange.queues);
            if let Some(last) = self.current.take().filter(|b| !b.is_empty()) {
                queues.full.push_back(last);
            }
            queues.closed = true;
            self.exchange.filled.notify_one();
        }
        handle.join().ok()
    }
}

impl<const N: usize, const M: usize, W: Write + Send + 'static> Drop for CsvObserver<N, M, W> {
    /// An observer dropped without [`CsvObserver::finish`] still writes what it was given.
    fn drop(&mut self) {
        let _ = self.close();
    }
}

impl<const N: usize, const M: usize, W: Write + Send + 'static> Observer<N, M>
    for CsvObserver<N, M, W>
{
    fn observe(&mut self, tick: &Tick<N, M>) {
        if !tick.logged {
            return;
        }
        if self.current.as_ref().is_none_or(|b| b.len() == b.capacity()) {
            self.exchange();
        }
        match &mut self.current {
            Some(buffer) if buffer.len() < buffer.capacity() => {
                buffer.push(tick.record);
                if buffer.len() == buffer.capacity() {
                    // Hand it over at once, so that the writer starts while this fills
                    // the next.
                    self.exchange();
                }
            }
            _ => self.dropped += 1,
        }
    }
}

/// The writer thread: writes full buffers until closed, then flushes. After a write
/// error it keeps returning buffers unwritten, so that the loop thread never starves.
fn write_batches<const N: usize, const M: usize, W: Write>(
    exchange: &Exchange<Record<N, M>>,
    mut log: CsvLog<W>,
) -> Written<W> {
    let mut error = None;
    loop {
        let mut buffer = {
            let mut queues = lock(&exchange.queues);
            loop {
                if let Some(b) = queues.full.pop_front() {
                    break b;
                }
                if queues.closed {
                    let rows = log.rows();
                    return match error {
                        Some(e) => (Err(e), rows),
                        None => (log.finish(), rows),
                    };
                }
                queues = exchange.filled.wait(queues).unwrap_or_else(PoisonError::into_inner);
            }
        };
        if error.is_none() {
            error = buffer.iter().try_for_each(|r| log.write(r)).err();
        }
        buffer.clear();
        lock(&exchange.queues).empty.push(buffer);
        exchange.emptied.notify_one();
    }
}
