//! Your own robot, of a size no preset has: a fully constrained 6-DOF robot with 16
//! cables, written as a TOML model file, read back, and put through the stack.
//!
//! ```sh
//! cargo run --release --example own_robot_size [-- OUT_DIR]
//! ```
//!
//! The frame is a 4 m x 4 m x 3 m box with two drawing points at each of its eight
//! corners; each cable crosses to the opposite side of a 0.5 m x 0.5 m x 0.3 m box
//! platform (15 kg), so that every platform corner holds two cables, one from each
//! neighbouring frame corner. The example
//!
//! 1. writes the model to `OUT_DIR/cube16.toml` (the system's temporary folder without an
//!    argument) and loads it back with `cdpr_model::io::load`;
//! 2. prints the cable lengths at the home pose and a tension distribution there, on the
//!    dynamic path (`DynRobot<6>`: the cable count read from the file);
//! 3. maps the static workspace on a 7 x 7 x 7 grid (dynamic path);
//! 4. hovers 5 s at the home pose with the paper's MPC on the simulated plant, through
//!    `StandardSizes` (the list of fixed sizes `cdpr simulate` is compiled for, which
//!    has (6, 16)), and prints the tracking error and the tension range.
//!
//! The facade's test `own_robot_size` runs [`run`] and checks each step against an
//! independent computation.

use std::error::Error;
use std::path::{Path, PathBuf};

use cdpr::kinematics::workspace::{
    Criteria, DynWorkspaceAnalyzer, MetricSelection, OrientationSet, PoseGrid, PositionGrid,
};
use cdpr::kinematics::{DynTensionDistribution, KinematicModel, TdMethod, cable_lengths};
use cdpr::model::{
    Cable, CableProperties, DynRobot, FixedSizeVisitor, FixedSizes, MotionPattern, Platform, Robot,
    RobotModel, Shape, StandardSizes, Winch, io,
};
use cdpr::sim::experiments::{ControllerKind, ExperimentSettings, RunReport, run_fixed};
use cdpr::sim::{Scenario, SimError};
use nalgebra::{DVector, Matrix3, SVector, Vector3};

/// The frame's half width (x and y) and height (m).
const FRAME: (f64, f64) = (2.0, 3.0);
/// How far the two drawing points of a corner sit from the corner, along x and along y (m).
const ANCHOR_OFFSET: f64 = 0.25;
/// The platform's half extents (m).
const PLATFORM: [f64; 3] = [0.25, 0.25, 0.15];
/// Tension limits of every cable (N).
const TENSIONS: (f64, f64) = (50.0, 800.0);
/// The home pose: on the frame's vertical axis a little below its middle, R = I, where
/// the robot is symmetric (a degenerate vertex for the QP's phase 1, which it solves).
pub const HOME: [f64; 6] = [0.0, 0.0, 1.2, 0.0, 0.0, 0.0];
/// How long the hover lasts (s).
pub const HOVER: f64 = 5.0;

/// The 16-cable robot. Cables 1 to 8 come from the top corners, 9 to 16 from the bottom
/// ones; at each corner `(sx, sy)`, the drawing point moved in along x goes to the platform
/// corner across in y, and the one moved in along y to the corner across in x.
pub fn cube16() -> RobotModel {
    let (half, height) = FRAME;
    let [bx, by, bz] = PLATFORM;
    let mut cables = Vec::with_capacity(16);
    for (z, side) in [(height, 1.0), (0.0, -1.0)] {
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let in_x = Vector3::new(sx * (half - ANCHOR_OFFSET), sy * half, z);
            let in_y = Vector3::new(sx * half, sy * (half - ANCHOR_OFFSET), z);
            let across_y = Vector3::new(sx * bx, -sy * by, side * bz);
            let across_x = Vector3::new(-sx * bx, sy * by, side * bz);
            cables.push(Cable::new(in_x, across_y, TENSIONS.0, TENSIONS.1));
            cables.push(Cable::new(in_y, across_x, TENSIONS.0, TENSIONS.1));
        }
    }
    RobotModel {
        name: "cube16".into(),
        motion_pattern: MotionPattern::Spatial,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 15.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.5, 0.5, 0.6)),
            shape: Some(Shape::Box {
                center: Vector3::zeros(),
                half_extents: Vector3::from(PLATFORM),
            }),
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

/// What [`run`] found.
#[derive(Debug, Clone)]
pub struct Findings {
    /// The model file written.
    pub path: PathBuf,
    /// The model read back from it.
    pub model: RobotModel,
    /// Cable lengths at [`HOME`] (m).
    pub lengths: DVector<f64>,
    /// The QP tension distribution against gravity at [`HOME`] (N).
    pub tensions: DVector<f64>,
    /// Whether it is within the limits and balances the weight.
    pub feasible: bool,
    /// `|W tau + w|` of the distribution (N, N m).
    pub residual: f64,
    /// Workspace grid positions, and how many of them are in the static workspace.
    pub workspace: (usize, usize),
    /// The static workspace's volume (m^3).
    pub volume: f64,
    /// The 5 s hover with the MPC.
    pub hover: RunReport,
}

/// One MPC run of a scenario on the fixed-size robot (the visitor of [`StandardSizes`]).
struct Hover<'a> {
    scenario: &'a Scenario,
}

impl FixedSizeVisitor for Hover<'_> {
    type Output = Result<RunReport, SimError>;

    fn task(&self) -> &str {
        "the hover"
    }

    fn visit<const N: usize, const M: usize>(self, robot: Robot<N, M>) -> Self::Output {
        let options = ExperimentSettings::default(); // the paper's MPC, nothing written
        let (report, _) =
            run_fixed::<N, M>(robot.model(), self.scenario, ControllerKind::Mpc, &options)?;
        Ok(report)
    }
}

/// Writes the robot to `dir`, reads it back and runs the four steps.
///
/// # Errors
/// A file that cannot be written or read, a model or grid refused, a failed simulation.
pub fn run(dir: &Path) -> Result<Findings, Box<dyn Error>> {
    std::fs::create_dir_all(dir)?;
    let path = dir.join("cube16.toml");
    io::save(&cube16(), &path)?;
    let model = io::load(&path)?;

    // The dynamic path: m = 16 comes from the file.
    let robot = DynRobot::<6>::new(model.clone())?;
    let home = SVector::<f64, 6>::from(HOME);
    let lengths = cable_lengths(&robot, KinematicModel::Point, &home)?;
    let mut td = DynTensionDistribution::<6>::for_robot(TdMethod::Qp, &robot)?;
    let hold = td.distribute_at_pose(&robot, KinematicModel::Point, &home, None)?;

    let (half, height) = FRAME;
    let span = half - 0.5;
    let positions = PositionGrid::new([7, 7, 7], [-span, span, -span, span, 0.4, height - 0.4])?;
    let grid = PoseGrid::new(positions, OrientationSet::identity());
    let analyzer = DynWorkspaceAnalyzer::new(
        robot,
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )?;
    let map = analyzer.evaluate_grid(&grid, None)?;

    // The fixed-size path of the simulator: hold HOME for HOVER seconds.
    let scenario = Scenario {
        name: "hover".into(),
        tension_min: Some(TENSIONS.0),
        tension_max: Some(TENSIONS.1),
        start: HOME.to_vec(),
        initial_dwell: HOVER,
        segments: Vec::new(),
        ..Scenario::nominal()
    };
    let hover = StandardSizes::dispatch(model.clone(), Hover { scenario: &scenario })??;

    Ok(Findings {
        path,
        model,
        lengths,
        tensions: hold.tensions,
        feasible: hold.feasible,
        residual: hold.residual,
        workspace: (map.points(), map.inside_count),
        volume: map.volume,
        hover,
    })
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir = std::env::args().nth(1).map_or_else(std::env::temp_dir, PathBuf::from);
    let f = run(&dir)?;
    let m = &f.model;
    println!(
        "wrote and read back {}: {} ({}, n = {}, m = {} cables, {} kg)",
        f.path.display(),
        m.name,
        m.motion_pattern,
        m.dof(),
        m.cable_count(),
        m.platform.mass
    );
    let list = |v: &DVector<f64>, digits: usize| {
        v.iter().map(|x| format!("{x:.digits$}")).collect::<Vec<_>>().join(" ")
    };
    println!("cable lengths at {HOME:?} (m): {}", list(&f.lengths, 4));
    println!(
        "tension distribution (QP) there (N): {} - {}, residual {:.1e} N",
        list(&f.tensions, 1),
        if f.feasible { "feasible" } else { "infeasible" },
        f.residual
    );
    println!(
        "static workspace, 7 x 7 x 7 grid: {} of {} positions, {:.2} m^3",
        f.workspace.1, f.workspace.0, f.volume
    );
    let h = &f.hover;
    println!(
        "{HOVER} s hover with the MPC: max error {:.3} mm, rms {:.3} mm, {:.4} deg; commanded \
         tensions {:.1}..{:.1} N, measured {:.1}..{:.1} N, limits [{}, {}] N{}",
        h.max_translation_error_mm,
        h.rms_translation_error_mm,
        h.max_orientation_error_deg,
        h.commanded_tension_min,
        h.commanded_tension_max,
        h.measured_tension_min,
        h.measured_tension_max,
        h.tension_min_limit,
        h.tension_max_limit,
        h.supervisor_trip.as_ref().map(|t| format!("; supervisor trip: {t}")).unwrap_or_default()
    );
    Ok(())
}
