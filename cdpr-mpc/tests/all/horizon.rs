//! The prediction horizon chosen from the dynamics (`MpcSettings::horizon_from_dynamics`).

use crate::common::*;
use cdpr_model::Robot;
use cdpr_mpc::analysis::{ActiveSet, BoundSide, closed_loop_eigenvalues};
use cdpr_mpc::{MpcSettings, Regularisation};
use nalgebra::{SVector, Vector3};

/// The centre of the anchors' box, upright: a pose inside every preset's workspace.
fn centre<const N: usize, const M: usize>(robot: &Robot<N, M>) -> SVector<f64, N> {
    let sum = robot.anchors().iter().fold(Vector3::zeros(), |a, b| a + b) / M as f64;
    robot.project(&SVector::<f64, 6>::new(sum.x, sum.y, sum.z, 0.0, 0.0, 0.0))
}

/// On HRPCable the rule gives the 80 to 100 ms the P6 limit cycle was measured to need,
/// 9 steps at 10 ms, and the closed loop at P6 is stable with it, for the default cost
/// and for the paper's cost on the face where cables 1 and 4 sit at 100 N (unstable at
/// the paper's hp = 6: modulus 1.028).
#[test]
fn hrpcable_gets_the_horizon_that_removes_the_p6_cycle() {
    let robot = hrpcable();
    let home = V6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let time = MpcSettings::<6, 8>::paper().dynamics_horizon_time(&robot, &home).unwrap();
    assert!((0.08..=0.1).contains(&time), "{time}");
    let settings = MpcSettings::paper().horizon_from_dynamics(&robot, &home);
    assert_eq!(settings.prediction_horizon, 9);
    assert_eq!(settings.control_horizon, 3, "hc, and so the QP's size, is left alone");
    assert_eq!(MpcSettings::<6, 8>::paper().prediction_horizon, 6, "paper() is the paper's");
    let p6 = V6::new(1.5, 0.0, 0.9, 0.0, 0.0, 0.0);
    let default = closed_loop_eigenvalues(&robot, &settings, &p6, &ActiveSet::Solved).unwrap();
    assert!(default.spectral_radius < 0.95, "{}", default.spectral_radius);
    let face = ActiveSet::Cables(vec![(0, BoundSide::Lower), (3, BoundSide::Lower)]);
    let paper_cost = settings.clone().regularisation(Regularisation::Paper);
    let paper = closed_loop_eigenvalues(&robot, &paper_cost, &p6, &face).unwrap();
    assert!(paper.spectral_radius < 1.0, "{}", paper.spectral_radius);
    let short = paper_cost.horizons(6, 3);
    let unstable = closed_loop_eigenvalues(&robot, &short, &p6, &face).unwrap();
    assert!(unstable.spectral_radius > 1.0, "{}", unstable.spectral_radius);
}

/// `T_h` scales as the square root of the inertia: a platform 4 times heavier (mass and
/// inertia) needs twice the horizon time, whatever the geometry.
#[test]
fn the_horizon_time_grows_with_the_square_root_of_the_inertia() {
    let home = V6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let light = MpcSettings::<6, 8>::paper().dynamics_horizon_time(&hrpcable(), &home).unwrap();
    let mut model = cdpr_model::presets::hrpcable();
    model.platform.mass *= 4.0;
    model.platform.inertia *= 4.0;
    let heavy = Robot::<6, 8>::new(model).unwrap();
    let heavy = MpcSettings::<6, 8>::paper().dynamics_horizon_time(&heavy, &home).unwrap();
    assert!((heavy / light - 2.0).abs() < 1e-9, "{light} {heavy}");
}

/// The other presets get horizons of their own, within `[hc, MAX]`, and a stable closed
/// loop at their centre with them: the light planar robot (5 kg, stiff in its plane) a
/// short one, IPAnema 1 at its centre, weak in rotation there, a long one.
#[test]
fn other_robots_get_their_own_horizons_and_a_stable_loop() {
    let planar = Robot::<3, 4>::new(cdpr_model::presets::planar4()).unwrap();
    let x = centre(&planar);
    let planar_settings = MpcSettings::<3, 4>::new(SVector::repeat(2e7), SVector::repeat(1e-3))
        .uniform_tension_limits(1.0, 60.0);
    let time = planar_settings.dynamics_horizon_time(&planar, &x).unwrap();
    let planar_settings = planar_settings.horizon_from_dynamics(&planar, &x);
    eprintln!("planar4: T_h {time:.3} s, hp {}", planar_settings.prediction_horizon);
    assert!((0.01..0.06).contains(&time), "{time}");
    assert_eq!(planar_settings.prediction_horizon, (time / 0.01).ceil() as usize, "covers T_h");
    assert!(planar_settings.prediction_horizon <= 5);
    let a = closed_loop_eigenvalues(&planar, &planar_settings, &x, &ActiveSet::Solved).unwrap();
    assert!(a.spectral_radius < 1.0, "planar4: {}", a.spectral_radius);

    let ipanema = Robot::<6, 8>::new(cdpr_model::presets::ipanema1()).unwrap();
    let x = centre(&ipanema);
    let settings = MpcSettings::<6, 8>::paper().uniform_tension_limits(50.0, 720.0);
    let time = settings.dynamics_horizon_time(&ipanema, &x).unwrap();
    let settings = settings.horizon_from_dynamics(&ipanema, &x);
    eprintln!("ipanema1: T_h {time:.3} s, hp {}", settings.prediction_horizon);
    assert!((0.1..1.0).contains(&time), "{time}");
    assert!(settings.prediction_horizon > 9 && settings.prediction_horizon < 100);
    let a = closed_loop_eigenvalues(&ipanema, &settings, &x, &ActiveSet::Solved).unwrap();
    assert!(a.spectral_radius < 1.0, "ipanema1: {}", a.spectral_radius);
}
