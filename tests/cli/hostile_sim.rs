//! Issue 17, the simulator: hostile scenarios and flags of `cdpr simulate` under a memory
//! limit and a timeout (exit code 2 and a message naming the field, nothing written
//! outside `--out`), the runner's counts at absurd durations, and a closed-loop stress
//! run with random references, sensor faults and NaN readings.

use std::path::{Path, PathBuf};

use cdpr::hw::{
    Backend, DriveFault, DriveFeedback, ManualClock, Observers, Runner, RunnerSettings,
    SupervisorSettings, TensionReading, TensionSensors, WinchDrives,
};
use cdpr::kinematics::control::Controller;
use cdpr::kinematics::trajectory::{Reference, TrajectorySample};
use cdpr::model::{Robot, presets};
use cdpr::mpc::{Mpc, MpcSettings};
use cdpr::sim::{PlantSettings, Rng, SimulationSettings, sim_backend};
use nalgebra::SVector;

use crate::limits::{MEMORY, TIMEOUT, run_limited};

/// A fresh folder for one test's files.
fn folder(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cdpr-hostile-sim-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scenario file with `name`, an initial dwell of `dwell` s, one short move and `extra`
/// TOML after it.
fn scenario(dir: &Path, file: &str, name: &str, dwell: &str, extra: &str) -> PathBuf {
    let path = dir.join(file);
    let text = format!(
        "format = 1\nname = \"{name}\"\ntension_min = 100.0\ntension_max = 400.0\n\
         start = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]\ninitial_dwell = {dwell}\n\
         [[segments]]\nto = [0.1, 0.0, 1.0, 0.0, 0.0, 0.0]\nduration = 1.0\n{extra}\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `cdpr simulate` on `scenario` with `flags`, under the limits, writing to `out`:
/// asserts exit code 2 and returns stderr.
fn refused(scenario: &str, out: &Path, flags: &[&str]) -> String {
    let out = out.to_str().unwrap();
    let mut args = vec!["simulate", "--scenario", scenario, "--out", out];
    args.extend_from_slice(flags);
    let output = run_limited(&args, MEMORY, TIMEOUT);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
    assert!(output.stdout.is_empty(), "{args:?} printed an answer");
    stderr
}

#[test]
fn durations_beyond_an_hour_are_refused_before_anything_is_reserved() {
    let dir = folder("durations");
    // 1e7 s reserved its log up front and aborted; 1e300 s ran 0 ticks and said 0.00 mm;
    // two finite dwells whose sum overflows.
    for (file, dwell) in [("long.toml", "1e7"), ("huge.toml", "1e300"), ("sum.toml", "1.7e308")] {
        let extra = if file == "sum.toml" {
            "[[segments]]\nto = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]\nduration = 1.0\ndwell = 1.7e308"
        } else {
            ""
        };
        let path = scenario(&dir, file, "long", dwell, extra);
        let err = refused(path.to_str().unwrap(), &dir.join("out"), &[]);
        assert!(err.contains("the scenario lasts") && err.contains("3600 s"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_name_with_separators_writes_nothing_outside_out() {
    let dir = folder("names");
    let out = dir.join("a").join("b").join("out");
    for name in ["../../escaped", "sub/dir", "..", "", "back\\\\slash"] {
        let path = scenario(&dir, "named.toml", name, "0.5", "");
        let err = refused(path.to_str().unwrap(), &out, &["--quick"]);
        assert!(err.contains("name = "), "{name:?}: {err}");
    }
    // Nothing but the scenario file was written anywhere under the folder.
    let mut written = Vec::new();
    let mut stack = vec![dir.clone()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() { stack.push(path) } else { written.push(path) }
        }
    }
    assert_eq!(written, vec![dir.join("named.toml")]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fault_values_out_of_range_are_refused_naming_the_field() {
    let dir = folder("faults");
    let cases = [
        // A code of -5 used to become 0 silently.
        ("kind = \"drive_fault\"\ntime = 0.2\naxis = 1\ncode = -5", "faults[0].code = -5"),
        ("kind = \"encoder_glitch\"\ntime = 0.2\naxis = 1\ncounts = -5", "faults[0].counts = -5"),
        // Not an integer at all: the TOML type check names the value.
        ("kind = \"encoder_glitch\"\ntime = 0.2\naxis = 1\ncounts = -1e300", "invalid type"),
        ("kind = \"encoder_glitch\"\ntime = 1e300\naxis = 1", "the scenario lasts"),
        ("kind = \"cable_slack\"\ntime = 0.2\ncable = 9", "faults[0].cable = 9"),
    ];
    for (k, (fault, needle)) in cases.iter().enumerate() {
        let extra = format!("[[faults]]\n{fault}");
        let dwell = if needle.contains("lasts") { "1e300" } else { "0.5" };
        let path = scenario(&dir, &format!("fault{k}.toml"), "fault", dwell, &extra);
        let err = refused(path.to_str().unwrap(), &dir.join("out"), &["--quick"]);
        assert!(err.contains(needle), "case {k}: {err} should contain {needle:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn horizons_and_sampling_times_out_of_range_are_refused() {
    let dir = folder("flags");
    let out = dir.join("out");
    // Ran for minutes, then needed 12.8 GB.
    let err = refused("payload", &out, &["--quick", "--hp", "5000", "--hc", "5000"]);
    assert!(err.contains("hp = 5000, hc = 5000") && err.contains("at most 512"), "{err}");
    let err = refused("payload", &out, &["--quick", "--hp", "2000", "--hc", "1"]);
    assert!(err.contains("at most 1000"), "{err}");
    // The period and the tick period, not their ratio 10.5.
    let err = refused("payload", &out, &["--quick", "--dt", "0.0105"]);
    assert!(err.contains("`controller.period` = 0.0105 s") && err.contains("0.001 s"), "{err}");
    assert!(!err.contains("10.5"), "{err}");
    // Ran without a single command and printed inf..-inf tensions.
    for dt in ["--dt=1e300", "--dt=0", "--dt=-0.01", "--dt=NaN"] {
        let err = refused("payload", &out, &["--quick", dt]);
        assert!(err.contains("--dt"), "{dt}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_runner_counts_and_reserves_within_bounds_at_absurd_durations() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let runner = Runner::new(robot, RunnerSettings::default(), 0.01, 6).unwrap();
    // 1e300 s overflowed `+ 1` (a panic in debug builds, 0 ticks in release).
    assert_eq!(runner.tick_count(1e300), u64::MAX);
    assert_eq!(runner.tick_count(f64::MAX), u64::MAX);
    assert_eq!(runner.tick_count(0.0), 1);
    assert_eq!(runner.tick_count(1.0), 1001);
    // A duration of 1e12 s asked for 10^15 records up front; now the reservation is
    // capped (about 256 MiB), and the observers are built.
    let observers = Observers::new(&runner, 1e12, true, None).unwrap();
    drop(observers);
    // Negative and non-finite durations are refused naming the field.
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let err = Observers::new(&runner, bad, true, None).unwrap_err().to_string();
        assert!(err.contains("`duration`"), "{err}");
    }
}

/// The simulated plant behind a decorator that corrupts its readings at random: load
/// pins that report NaN as valid, or drop out, and encoders that read NaN.
struct Hostile<B> {
    inner: B,
    rng: Rng,
}

impl<B: WinchDrives<8>> WinchDrives<8> for Hostile<B> {
    fn read_drives(&mut self) -> DriveFeedback<8> {
        let mut feedback = self.inner.read_drives();
        if self.rng.uniform() < 0.0002 {
            feedback.position[self.rng.index(8)] = f64::NAN;
        }
        if self.rng.uniform() < 0.0002 {
            feedback.velocity[self.rng.index(8)] = f64::INFINITY;
        }
        feedback
    }
    fn command_velocity(&mut self, velocity: &SVector<f64, 8>) {
        self.inner.command_velocity(velocity)
    }
    fn enable(&mut self) -> cdpr::hw::error::Result<()> {
        self.inner.enable()
    }
    fn disable(&mut self) {
        self.inner.disable()
    }
    fn fault(&self) -> Option<DriveFault> {
        self.inner.fault()
    }
    fn reset_faults(&mut self) {
        self.inner.reset_faults()
    }
}

impl<B: TensionSensors<8>> TensionSensors<8> for Hostile<B> {
    fn read_tensions(&mut self) -> TensionReading<8> {
        let mut reading = self.inner.read_tensions();
        let u = self.rng.uniform();
        let cable = self.rng.index(8);
        if u < 0.0003 {
            // A NaN that claims to be valid.
            reading.tensions[cable] = f64::NAN;
        } else if u < 0.0005 {
            reading.valid[cable] = false;
        } else if u < 0.0006 {
            reading.tensions[cable] = -1e300;
        }
        reading
    }
}

impl<B: Backend<6, 8>> Backend<6, 8> for Hostile<B> {
    fn advance_to(&mut self, time: f64) {
        self.inner.advance_to(time)
    }
}

/// Random targets, held for a random 0.05 to 1 s each: inside the frame, far outside it
/// (unreachable: 10 m up, 5 m aside) and tilted beyond any workspace.
struct RandomTargets {
    switches: Vec<(f64, SVector<f64, 6>)>,
}

impl RandomTargets {
    fn new(rng: &mut Rng, duration: f64) -> Self {
        // Half a second at the start, then anything.
        let mut switches = vec![(0.0, SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0))];
        let mut t = 0.5;
        while t < duration + 1.0 {
            let pose = match rng.index(4) {
                0 => SVector::<f64, 6>::new(0.0, 0.0, 10.0, 0.0, 0.0, 0.0),
                1 => SVector::<f64, 6>::new(rng.range(-5.0, 5.0), 5.0, 0.0, 0.0, 0.0, 0.0),
                2 => SVector::<f64, 6>::new(0.0, 0.0, 1.0, 1.2, -1.2, 3.0),
                _ => SVector::<f64, 6>::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-0.5, 0.5),
                    rng.range(0.6, 1.6),
                    rng.range(-0.1, 0.1),
                    rng.range(-0.1, 0.1),
                    rng.range(-0.1, 0.1),
                ),
            };
            switches.push((t, pose));
            t += rng.range(0.05, 1.0);
        }
        RandomTargets { switches }
    }
}

impl Reference<6> for RandomTargets {
    fn sample(&self, time: f64) -> TrajectorySample<6> {
        let k = self.switches.partition_point(|(t, _)| *t <= time).saturating_sub(1);
        TrajectorySample {
            time,
            pose: self.switches[k].1,
            twist: SVector::zeros(),
            twist_rate: SVector::zeros(),
        }
    }
    fn duration(&self) -> f64 {
        self.switches.last().map_or(0.0, |(t, _)| *t)
    }
}

/// 10^5 ticks of the MPC on the simulated plant (20 runs of 5 s at 1 kHz, each from its
/// own seed), with random and unreachable targets and corrupted readings: the tension
/// set-point applied to the tension loop is never outside the limits and never NaN, and
/// neither is any motor command, tripped or not.
#[test]
fn closed_loop_stress_never_commands_outside_the_limits_or_nan() {
    const RUNS: u64 = 20;
    const TICKS: u64 = 5_000;
    let mut model = presets::hrpcable();
    model.set_tension_limits(100.0, 400.0);
    let start = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let (mut ticks, mut trips, mut controller_steps) = (0u64, 0u64, 0u64);
    for seed in 0..RUNS {
        let mut rng = Rng::new(0x17_0000 + seed);
        let plant = PlantSettings::<6, 8>::new(model.clone(), start).seed(seed);
        let simulation = SimulationSettings::new(plant, TICKS as f64 / 1000.0);
        let mut backend = Hostile { inner: sim_backend(&simulation).unwrap(), rng: Rng::new(seed) };
        let robot = Robot::<6, 8>::new(model.clone()).unwrap();
        let mut mpc = Mpc::new(robot.clone(), MpcSettings::<6, 8>::paper()).unwrap();
        // The measured-tension trip stays out of the way of the targets' tension steps,
        // so that the runs go on long enough to meet the corrupted readings.
        let supervisor = SupervisorSettings::default().tension_margin(1e3);
        let settings = RunnerSettings::default().supervisor(supervisor);
        let mut runner = Runner::new(robot, settings, mpc.period(), mpc.reference_len()).unwrap();
        let targets = RandomTargets::new(&mut rng, TICKS as f64 / 1000.0);
        let mut clock = ManualClock::new();
        runner.start(&mut backend, &mut clock, &start).unwrap();
        for _ in 0..TICKS {
            let tick = runner.tick(&mut backend, &mut mpc, &targets, &mut clock);
            let r = &tick.record;
            for (i, &tau) in r.desired_tensions.iter().enumerate() {
                assert!(
                    (100.0..=400.0).contains(&tau),
                    "seed {seed}, t = {}: cable {} set to {tau} N",
                    r.time,
                    i + 1
                );
            }
            assert!(r.motor_commands.iter().all(|q| q.is_finite()), "seed {seed}: {r:?}");
            controller_steps += tick.control.is_some() as u64;
            ticks += 1;
        }
        trips += runner.supervisor().is_tripped() as u64;
    }
    assert_eq!(ticks, RUNS * TICKS);
    // The faults did reach the supervisor, and the controller did run.
    assert!(trips > 0, "no run tripped: the faults were not hostile enough");
    assert!(controller_steps > RUNS * 10, "{controller_steps} controller steps");
}
