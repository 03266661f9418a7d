//! The CSV log of a simulation, written on the writer thread, has the bytes of the rows
//! written directly from the summary's records.

use cdpr_hw::{CsvLog, RunnerSettings};
use cdpr_model::MotionPattern;
use cdpr_mpc::Mpc;
use cdpr_sim::{PlantSettings, SimulationSettings, Timing, simulate};

use crate::common::*;

#[test]
fn the_threaded_log_has_the_bytes_of_the_records() {
    for log_every in [1, 7] {
        let path = std::env::temp_dir()
            .join(format!("cdpr-sim-log-{}-{log_every}.csv", std::process::id()));
        let sim = SimulationSettings::new(PlantSettings::new(model(), start()), 1.5)
            .timing(Timing::Deterministic)
            .runner(RunnerSettings::default().log_every(log_every))
            .log_path(&path);
        let mut mpc = Mpc::hrpcable().unwrap();
        let s = simulate(&sim, &Hover(start()), &mut mpc).unwrap();
        assert_eq!(s.records.len(), 1500 / log_every + 1);
        assert_eq!(s.dropped_records, 0);
        let mut direct = CsvLog::new(Vec::new(), MotionPattern::Spatial, 8).unwrap();
        for r in &s.records {
            direct.write(r).unwrap();
        }
        let written = std::fs::read(&path).unwrap();
        assert!(written == direct.finish().unwrap(), "log_every {log_every}: bytes differ");
        let _ = std::fs::remove_file(path);
    }
}

/// A replay log that is not a regular file is refused before it is opened: a FIFO would
/// block the read forever, a directory names no log.
#[test]
fn a_replay_log_that_is_not_a_regular_file_is_refused() {
    use cdpr_sim::ReplayBackend;
    let dir = std::env::temp_dir().join(format!("cdpr-sim-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("log.csv");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    for path in [&fifo, &dir] {
        let err = ReplayBackend::<6, 8>::from_csv(path, MotionPattern::Spatial).unwrap_err();
        let cause = std::error::Error::source(&err).map(|e| e.to_string()).unwrap_or_default();
        assert!(cause.contains("not a regular file"), "{err}: {cause}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
