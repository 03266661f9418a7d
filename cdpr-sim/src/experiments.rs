//! The experiments engine: a [`Scenario`] (a path, tension limits, payloads, faults) run
//! with one controller ([`ControllerKind`]) on the simulated plant, giving a [`RunReport`]
//! whose fields are those of `summary.json`. The engine behind
//! `examples/hrpcable_pick_place`, `cdpr simulate` and the Python package.

use cdpr_kinematics::trajectory::WaypointPath;
use cdpr_model::{MotionPattern, Robot, RobotModel};
use cdpr_mpc::{
    ComputedTorque, ComputedTorqueSettings, Mpc, MpcSettings, OffsetFree, PreviousTensions,
    Regularisation,
};
use nalgebra::{Matrix3, SVector, Vector3};
use serde::Serialize;
use std::path::PathBuf;

use cdpr_hw::supervisor::{default_slack_threshold, default_tension_margin};
use cdpr_hw::{RunSummary, RunnerSettings, SupervisorSettings};

use crate::error::{Result, SimError};
use crate::plant::{Payload, PlantEvent, PlantSettings};
use crate::scenario::{Scenario, ScenarioError};
use crate::simulate::{SimulationSettings, simulate};

/// Which controller closes the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// The MPC with the default internal-force regularisation.
    Mpc,
    /// The MPC with the paper's exact cost (`U^T K_U U`).
    MpcPaper,
    /// The MPC with the internal-force regularisation and the offset-free option.
    MpcOffsetFree,
    /// Computed-torque PID followed by a tension distribution and clamping.
    Baseline,
}

impl ControllerKind {
    /// Every controller, in the order of the tables.
    pub const ALL: [ControllerKind; 4] = [
        ControllerKind::Mpc,
        ControllerKind::MpcPaper,
        ControllerKind::MpcOffsetFree,
        ControllerKind::Baseline,
    ];

    /// `mpc`, `mpc-paper`, `mpc-offset-free` or `baseline`.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Mpc => "mpc",
            ControllerKind::MpcPaper => "mpc-paper",
            ControllerKind::MpcOffsetFree => "mpc-offset-free",
            ControllerKind::Baseline => "baseline",
        }
    }

    /// Whether this is one of the MPC variants.
    pub fn is_mpc(self) -> bool {
        self != ControllerKind::Baseline
    }
}

/// Settings shared by every run of an experiment.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ExperimentSettings {
    /// MPC prediction horizon (the paper's 6 when `None`).
    pub hp: Option<usize>,
    /// MPC control horizon (the paper's 3 when `None`).
    pub hc: Option<usize>,
    /// Controller sampling time (s), 10 ms when `None`.
    pub dt: Option<f64>,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Shorter runs (the scenario's `quick_end`).
    pub quick: bool,
    /// Where the CSV logs and figures go; nothing is written when `None`.
    pub out_dir: Option<PathBuf>,
}

impl Default for ExperimentSettings {
    /// The paper's horizons and sampling time, seed 1, full runs, nothing written.
    fn default() -> Self {
        ExperimentSettings { hp: None, hc: None, dt: None, seed: 1, quick: false, out_dir: None }
    }
}

impl ExperimentSettings {
    /// Sets the MPC prediction horizon (`None`: the paper's 6).
    pub fn hp(mut self, hp: Option<usize>) -> Self {
        self.hp = hp;
        self
    }
    /// Sets the MPC control horizon (`None`: the paper's 3).
    pub fn hc(mut self, hc: Option<usize>) -> Self {
        self.hc = hc;
        self
    }
    /// Sets the controller sampling time (s; `None`: 10 ms).
    pub fn dt(mut self, dt: Option<f64>) -> Self {
        self.dt = dt;
        self
    }
    /// Sets the seed of the sensor noise.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Whether to run the shorter versions (the scenario's `quick_end`).
    pub fn quick(mut self, quick: bool) -> Self {
        self.quick = quick;
        self
    }
    /// Sets where the CSV logs and figures go (`None`: nothing is written).
    pub fn out_dir(mut self, dir: Option<PathBuf>) -> Self {
        self.out_dir = dir;
        self
    }
}

/// One run's numbers: exactly the fields of `summary.json`, plus the errors of the
/// estimated pose (what the paper, without external measurement, reported).
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Scenario name.
    pub scenario: String,
    /// `mpc` or `baseline`.
    pub controller: String,
    /// Lowest minimum tension over the cables (N).
    pub tension_min_limit: f64,
    /// Highest maximum tension over the cables (N).
    pub tension_max_limit: f64,
    /// Where the limits come from: `model` (each cable's own) or `scenario`.
    pub tension_limits_source: String,
    /// Max translation error, true plant pose against desired (mm).
    pub max_translation_error_mm: f64,
    /// RMS translation error, true against desired (mm).
    pub rms_translation_error_mm: f64,
    /// Max orientation error, true against desired (deg).
    pub max_orientation_error_deg: f64,
    /// Lowest commanded tension (N).
    pub commanded_tension_min: f64,
    /// Highest commanded tension (N).
    pub commanded_tension_max: f64,
    /// Lowest measured tension (N).
    pub measured_tension_min: f64,
    /// Highest measured tension (N).
    pub measured_tension_max: f64,
    /// Lowest true tension, what the plant's cables carry (N; absent without ground truth).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub true_tension_min: Option<f64>,
    /// Highest true tension (N; absent without ground truth).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub true_tension_max: Option<f64>,
    /// Controller steps with a commanded tension outside the limits.
    pub limit_violations: u64,
    /// Median controller compute time per step (us).
    pub controller_time_median_us: f64,
    /// 99th percentile of the controller compute time (us).
    pub controller_time_p99_us: f64,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Max translation error, estimated pose against desired (mm).
    pub estimated_max_translation_error_mm: f64,
    /// RMS translation error, estimated against desired (mm).
    pub estimated_rms_translation_error_mm: f64,
    /// Max orientation error, estimated against desired (deg).
    pub estimated_max_orientation_error_deg: f64,
    /// Largest `|W tau - w_d|` of a wrench-requesting controller (the baseline): the
    /// wrench it asked for and did not get (N, N m); 0 for the MPC.
    pub max_wrench_error: f64,
    /// Whether the safety supervisor tripped, and why.
    pub supervisor_trip: Option<String>,
    /// Total variation of the commanded tensions per second, summed over the cables
    /// (`sum_k sum_i |tau_i(k) - tau_i(k-1)| / T`, N/s): how much the commands move; a
    /// sustained oscillation shows here.
    pub tension_total_variation_n_per_s: f64,
    /// Runs that tripped: the highest true tension from the trip to the end (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_tension_after_trip_n: Option<f64>,
    /// Runs that tripped: the lowest true tension from the trip to the end (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_tension_after_trip_n: Option<f64>,
    /// Payload runs: max translation error after the payload is added (mm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_translation_error_after_payload_mm: Option<f64>,
    /// Payload runs: max orientation error after the payload is added (deg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_orientation_error_after_payload_deg: Option<f64>,
    /// Payload runs: the same for the estimated pose (mm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimated_max_translation_error_after_payload_mm: Option<f64>,
    /// Payload runs: the same for the estimated pose (deg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimated_max_orientation_error_after_payload_deg: Option<f64>,
}

/// The pose vector of `values`, checked against the robot's dof.
fn pose_vector<const N: usize>(
    values: &[f64],
    field: impl FnOnce() -> String,
) -> Result<SVector<f64, N>, ScenarioError> {
    if values.len() != N {
        return Err(ScenarioError::Length {
            field: field(),
            found: values.len(),
            of: "the robot's pose",
            expected: N,
        });
    }
    Ok(SVector::from_column_slice(values))
}

/// The scenario's path as a reference trajectory.
pub fn build_path<const N: usize>(
    pattern: MotionPattern,
    scenario: &Scenario,
) -> Result<WaypointPath<N>, ScenarioError> {
    let mut builder =
        WaypointPath::builder(pattern, pose_vector::<N>(&scenario.start, || "start".into())?)
            .dwell(scenario.initial_dwell);
    for (k, s) in scenario.segments.iter().enumerate() {
        let to = pose_vector::<N>(&s.to, || format!("segments[{k}].to"))?;
        builder = builder.segment(to, s.duration).dwell(s.dwell);
    }
    builder.build().map_err(ScenarioError::Path)
}

/// MPC settings for any robot: the paper's weights scaled to `robot`
/// ([`MpcSettings::for_robot`]: by its mass, inertia, tension range and frame, the paper's
/// on HRPCable), on the rows of its motion pattern, with the scenario's tension limits,
/// the regularisation and offset-free option of `kind`, and (except for the paper's cost)
/// the prediction horizon `robot`'s dynamics ask for at the scenario's start.
///
/// `robot` carries its rated limits, the model's: they set the tension scale, and a
/// scenario that narrows them (HRPCable's reduced limits) does not re-weight the cost.
pub fn mpc_settings<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    kind: ControllerKind,
    options: &ExperimentSettings,
    scenario: &Scenario,
) -> MpcSettings<N, M> {
    let mut s = MpcSettings::<N, M>::for_robot(robot);
    // The run's limits: the scenario's on the model's, as run_fixed applies them (it
    // fails first when they cannot be applied).
    let mut limited = robot.model().clone();
    if scenario.apply_tension_limits(&mut limited).is_ok() {
        let min = SVector::<f64, M>::from_iterator(limited.cables.iter().map(|c| c.tension_min));
        let max = SVector::<f64, M>::from_iterator(limited.cables.iter().map(|c| c.tension_max));
        s = s.tension_limits(min, max);
    }
    if let Some(dt) = options.dt {
        s = s.sampling_time(dt);
    }
    if let Some(hc) = options.hc {
        let hp = s.prediction_horizon;
        s = s.horizons(hp, hc);
    }
    // The paper's cost keeps the paper's hp; the others take the horizon the robot's
    // dynamics ask for at the start pose (cdpr_mpc::MpcSettings::dynamics_horizon_time),
    // unless one is given.
    if kind != ControllerKind::MpcPaper
        && options.hp.is_none()
        && let Ok(start) = pose_vector::<N>(&scenario.start, || "start".into())
    {
        s = s.horizon_from_dynamics(robot, &start);
    }
    if let Some(hp) = options.hp {
        let hc = s.control_horizon;
        s = s.horizons(hp, hc);
    }
    match kind {
        ControllerKind::MpcPaper => s.regularisation(Regularisation::Paper),
        ControllerKind::MpcOffsetFree => s.offset_free(Some(OffsetFree::default())),
        // z = the last command: the measured tensions carry the load pins' noise into
        // every first tension step (docs/mpc.md, previous tensions).
        ControllerKind::Mpc => s.previous_tensions(PreviousTensions::LastCommand),
        _ => s,
    }
}

/// Runs one scenario with one controller on a robot with fixed sizes.
pub fn run_fixed<const N: usize, const M: usize>(
    model: &RobotModel,
    scenario: &Scenario,
    controller: ControllerKind,
    options: &ExperimentSettings,
) -> Result<(RunReport, RunSummary<N, M>)> {
    scenario.check()?;
    // The model's own limits: the scales of the default weights and thresholds.
    let rated = Robot::<N, M>::new(model.clone())?;
    let mut model = model.clone();
    scenario.apply_tension_limits(&mut model)?;
    let robot = Robot::<N, M>::new(model.clone())?;
    let pattern = model.motion_pattern;
    let path = build_path::<N>(pattern, scenario)?;
    let start = pose_vector::<N>(&scenario.start, || "start".into())?;

    let mut plant = PlantSettings::<N, M>::new(model.clone(), start).seed(options.seed);
    for p in &scenario.payloads {
        plant.events.push(PlantEvent::Payload(Payload {
            time: p.time,
            mass: p.mass,
            com: p.com.map_or_else(Vector3::zeros, Vector3::from),
            inertia: p.inertia.map_or_else(Matrix3::zeros, |r| Matrix3::from_fn(|i, j| r[i][j])),
        }));
    }
    plant.faults = scenario.plant_faults(M)?;
    let noise = plant.load_pins.noise_std;
    let runner = runner_settings(&rated, &robot, noise);
    let mut sim = SimulationSettings::new(plant, scenario.run_duration(options.quick))
        .nominal_model(model.clone())
        .runner(runner);
    if let Some(dir) = &options.out_dir {
        std::fs::create_dir_all(dir)
            .map_err(|source| SimError::OutputDir { path: dir.clone(), source })?;
        sim.log_path = Some(dir.join(format!("{}_{}.csv", scenario.name, controller.name())));
    }

    let summary = match controller {
        ControllerKind::Mpc | ControllerKind::MpcPaper | ControllerKind::MpcOffsetFree => {
            let settings = mpc_settings::<N, M>(&rated, controller, options, scenario);
            let mut mpc = Mpc::new(robot, settings)?;
            simulate(&sim, &path, &mut mpc)?
        }
        ControllerKind::Baseline => {
            let mut baseline = baseline_controller::<N, M>(robot, &start, options)?;
            simulate(&sim, &path, &mut baseline)?
        }
    };
    let report = report_of(scenario, controller, &summary);
    Ok((report, summary))
}

/// The report of a run: the summary's figures in the units of `summary.json`.
pub fn report_of<const N: usize, const M: usize>(
    scenario: &Scenario,
    controller: ControllerKind,
    s: &RunSummary<N, M>,
) -> RunReport {
    let mm = 1e3;
    let deg = 180.0 / std::f64::consts::PI;
    let truth = s.tracking.unwrap_or_default();
    let est = s.estimated_tracking;
    let payload_time = scenario.payloads.iter().map(|p| p.time).fold(f64::INFINITY, f64::min);
    let after = payload_time.is_finite().then(|| s.tracking_between(payload_time, f64::INFINITY));
    let after_trip = s.trip.map(|trip| true_tension_extremes_from(s, trip.time));
    let (true_min, true_max) = match true_tension_extremes_from(s, f64::NEG_INFINITY) {
        (lo, hi) if lo <= hi => (Some(lo), Some(hi)),
        _ => (None, None),
    };
    RunReport {
        scenario: scenario.name.clone(),
        controller: controller.name().into(),
        tension_min_limit: s.tension_limits.0.min(),
        tension_max_limit: s.tension_limits.1.max(),
        tension_limits_source: scenario.limits_source().name().into(),
        max_translation_error_mm: truth.max_translation * mm,
        rms_translation_error_mm: truth.rms_translation * mm,
        max_orientation_error_deg: truth.max_orientation * deg,
        commanded_tension_min: s.commanded_tension.min,
        commanded_tension_max: s.commanded_tension.max,
        measured_tension_min: s.measured_tension.min,
        measured_tension_max: s.measured_tension.max,
        true_tension_min: true_min,
        true_tension_max: true_max,
        limit_violations: s.limit_violations,
        controller_time_median_us: s.controller_time.median * 1e6,
        controller_time_p99_us: s.controller_time.p99 * 1e6,
        simulated_s: s.simulated_time,
        wall_s: s.wall_time,
        estimated_max_translation_error_mm: est.max_translation * mm,
        estimated_rms_translation_error_mm: est.rms_translation * mm,
        estimated_max_orientation_error_deg: est.max_orientation * deg,
        max_wrench_error: s.max_wrench_error,
        supervisor_trip: s.trip.as_ref().map(|t| format!("{t:?}")),
        tension_total_variation_n_per_s: commanded_total_variation(s),
        peak_tension_after_trip_n: after_trip.map(|(_, hi)| hi),
        min_tension_after_trip_n: after_trip.map(|(lo, _)| lo),
        max_translation_error_after_payload_mm: after.map(|(t, _)| t.max_translation * mm),
        max_orientation_error_after_payload_deg: after.map(|(t, _)| t.max_orientation * deg),
        estimated_max_translation_error_after_payload_mm: after
            .map(|(_, e)| e.max_translation * mm),
        estimated_max_orientation_error_after_payload_deg: after
            .map(|(_, e)| e.max_orientation * deg),
    }
}

/// The total variation per second of the logged commanded tensions, summed over the
/// cables (N/s); 0 for a run with fewer than two records.
pub fn commanded_total_variation<const N: usize, const M: usize>(s: &RunSummary<N, M>) -> f64 {
    let recs = &s.records;
    let (Some(first), Some(last)) = (recs.first(), recs.last()) else { return 0.0 };
    let span = last.time - first.time;
    if span <= 0.0 {
        return 0.0;
    }
    let total: f64 = recs
        .windows(2)
        .map(|w| (w[1].commanded_tensions - w[0].commanded_tensions).abs().sum())
        .filter(|v| v.is_finite())
        .sum();
    total / span
}

/// The lowest and highest true tension over the logged records at or after `time` (N).
pub fn true_tension_extremes_from<const N: usize, const M: usize>(
    s: &RunSummary<N, M>,
    time: f64,
) -> (f64, f64) {
    s.records
        .iter()
        .filter(|r| r.time >= time)
        .flat_map(|r| r.true_tensions.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// The computed-torque baseline with the improved closed-form tension distribution and
/// clamping, at the MPC's sampling time, with the bandwidth the sampling time and
/// `robot`'s fastest cable mode at `start` allow ([`ComputedTorqueSettings::for_robot`];
/// HRPCable at 10 ms: 10 rad/s).
pub fn baseline_controller<const N: usize, const M: usize>(
    robot: Robot<N, M>,
    start: &SVector<f64, N>,
    options: &ExperimentSettings,
) -> Result<ComputedTorque<N, M>> {
    let dt = options.dt.unwrap_or(cdpr_mpc::settings::DEFAULT_SAMPLING_TIME);
    let settings = ComputedTorqueSettings::<N, M>::for_robot(&robot, start, dt);
    Ok(ComputedTorque::new(robot, settings)?)
}

/// The runner's settings of a run: the tension loop's gains for the robot
/// ([`RunnerSettings::for_robot`]) and the supervisor's thresholds for the load pins'
/// noise `noise` (N). The thresholds are those of the model's rated limits (`rated`):
/// when the scenario narrows them (`robot`'s limits), the margin stays that of the rated
/// range (the cable's and the pin's, not the experiment's band; the smallest over the
/// cables) and the slack threshold that of the narrowed `tau_min` with the rated range
/// (the lowest over the cables, so that no cable starts in alarm). HRPCable, nominal and
/// reduced: 40 N and 20 N.
pub fn runner_settings<const N: usize, const M: usize>(
    rated: &Robot<N, M>,
    robot: &Robot<N, M>,
    noise: f64,
) -> RunnerSettings {
    let mut supervisor = SupervisorSettings::default().tension_noise(noise);
    let narrowed =
        rated.tension_min() != robot.tension_min() || rated.tension_max() != robot.tension_max();
    if narrowed {
        let (lo, hi, op_lo) = (rated.tension_min(), rated.tension_max(), robot.tension_min());
        let margin = (0..M)
            .map(|i| default_tension_margin(lo[i], hi[i], noise))
            .fold(f64::INFINITY, f64::min);
        // min(tau_min, R / 10) - 10 sigma with the narrowed tau_min and the rated range.
        let slack = (0..M)
            .map(|i| default_slack_threshold(op_lo[i], op_lo[i] + (hi[i] - lo[i]), noise))
            .fold(f64::INFINITY, f64::min);
        supervisor = supervisor.tension_margin(margin).slack_threshold(slack);
    }
    RunnerSettings::for_robot(rated).supervisor(supervisor)
}
