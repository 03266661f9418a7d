//! The MPC in a model-based closed loop: the robot's forward dynamics integrated by RK4 with
//! the command held over each sampling period.

use crate::common::*;
use cdpr_kinematics::trajectory::TrajectorySample;
use cdpr_model::Robot;
use cdpr_mpc::{
    Controller, ControllerInput, ControllerOutput, Mpc, MpcSettings, Regularisation, SolveStatus,
};
use cdpr_qp::{Feasibility, FeasibilityResult};

/// Runs `steps` sampling periods tracking `reference(time)`; returns the commands and the
/// final state.
fn run(
    mpc: &mut Mpc<6, 8>,
    robot: &Robot<6, 8>,
    x0: V6,
    tau0: V8,
    steps: usize,
    reference: impl Fn(f64) -> V6,
) -> (Vec<ControllerOutput<6, 8>>, V6, V6) {
    let dt = mpc.period();
    let (mut x, mut t, mut tau) = (x0, V6::zeros(), tau0);
    let mut window: Vec<TrajectorySample<6>> = Vec::new();
    let mut outputs = Vec::new();
    for i in 0..steps {
        let time = i as f64 * dt;
        window.clear();
        window.extend(
            (1..=mpc.reference_len()).map(|k| {
                sample(time + k as f64 * dt, reference(time + k as f64 * dt), V6::zeros())
            }),
        );
        let input =
            ControllerInput { time, pose: x, twist: t, reference: &window, measured_tensions: tau };
        let out = mpc.step(&input).unwrap();
        tau = out.tensions;
        integrate(robot, &mut x, &mut t, &tau, dt, 4);
        outputs.push(out);
    }
    (outputs, x, t)
}

/// At an equilibrium pose with a constant reference, the commands converge to tensions that
/// balance gravity and the platform stays where it is.
#[test]
fn hover_balances_gravity_and_stays_put() {
    let robot = hrpcable();
    let mut mpc =
        Mpc::new(robot.clone(), MpcSettings::paper().regularisation(Regularisation::Paper))
            .unwrap();
    let x0 = pose(0.0, 0.0, 1.0);
    let (outs, x, t) = run(&mut mpc, &robot, x0, V8::repeat(150.0), 300, |_| x0);
    let tau = outs.last().unwrap().tensions;
    let residual = robot.wrench_matrix(&x) * tau + robot.gravity_wrench(&x);
    assert!(residual.norm() < 0.5, "W tau + g = {residual}");
    let drift = (x - x0).norm();
    // Without integral action the K_U term leaves a steady-state offset (about 0.8 mm here).
    assert!(drift < 1.5e-3, "pose drift {drift}");
    assert!(t.norm() < 1e-3, "twist {t}");
    // In steady state the commands no longer change.
    let last_step = (outs[299].tensions - outs[298].tensions).amax();
    assert!(last_step < 1e-3, "tension step {last_step}");
    for o in &outs {
        assert!(o.tensions.iter().all(|&v| (100.0..=400.0).contains(&v)));
        assert_eq!(o.status, SolveStatus::Optimal);
    }
}

/// The tension-step weight J_D: with a larger k_du the tensions move in smaller steps after
/// a jump of the reference.
#[test]
fn larger_tension_step_weight_gives_smaller_steps() {
    let robot = hrpcable();
    let x0 = pose(0.0, 0.0, 1.0);
    let target = pose(0.05, 0.0, 1.05);
    let max_step = |k_du: f64| {
        let mut mpc = Mpc::new(
            robot.clone(),
            MpcSettings::paper().regularisation(Regularisation::Paper).tension_step_weight(k_du),
        )
        .unwrap();
        // Settle at x0 first, then jump the reference.
        let (settle, _, _) = run(&mut mpc, &robot, x0, V8::repeat(150.0), 200, |_| x0);
        let tau_settled = settle.last().unwrap().tensions;
        mpc.reset();
        let (outs, _, _) = run(&mut mpc, &robot, x0, tau_settled, 50, |_| target);
        let mut prev = tau_settled;
        let mut worst = 0.0f64;
        for o in &outs {
            worst = worst.max((o.tensions - prev).amax());
            prev = o.tensions;
        }
        worst
    };
    let (small, medium, large) = (max_step(0.03), max_step(0.3), max_step(3.0));
    assert!(
        medium < small && large < medium,
        "max steps: k_du 0.03 -> {small}, 0.3 -> {medium}, 3 -> {large}"
    );
}

/// The paper's main point: with [100, 260] N, (-1.5, 0, 1.5) is outside the wrench-feasible
/// workspace, yet the MPC keeps every command within the limits, finite and optimal for its QP.
#[test]
fn unreachable_reference_keeps_tensions_within_limits() {
    let robot = hrpcable_limits(100.0, 260.0);
    let target = pose(-1.5, 0.0, 1.5);
    // Independent proof that the target cannot be held: {W tau = -g, 100 <= tau <= 260} is empty.
    let w = robot.wrench_matrix(&target);
    let g = robot.gravity_wrench(&target);
    let mut feas = Feasibility::new(8, 6);
    let result = feas.check(w.as_slice(), (-g).as_slice(), &[100.0; 8], &[260.0; 8]).unwrap();
    assert!(matches!(result, FeasibilityResult::Infeasible(_)), "the target should be infeasible");

    let mut mpc =
        Mpc::new(robot.clone(), MpcSettings::paper().regularisation(Regularisation::Paper))
            .unwrap();
    let x0 = pose(0.0, 0.0, 1.0);
    let (outs, x, _) = run(&mut mpc, &robot, x0, V8::repeat(150.0), 300, |time| {
        // Move to the target in 1 s, then hold it.
        let s = (time / 1.0).min(1.0);
        x0 + (target - x0) * s
    });
    let mut hit_max = false;
    for o in &outs {
        assert!(o.tensions.iter().all(|&v| v.is_finite() && (100.0..=260.0).contains(&v)));
        assert_eq!(o.status, SolveStatus::Optimal);
        hit_max |= o.tensions.iter().any(|&v| v == 260.0);
    }
    assert!(hit_max, "the upper limit should be reached");
    let err = (x.fixed_rows::<3>(0) - target.fixed_rows::<3>(0)).norm();
    assert!(err > 0.05, "an infeasible target cannot be reached, error {err}");
}

/// Held at the unreachable pose, one step returns the optimum of the box QP: its KKT
/// conditions hold on the QP data built densely from the paper's formulas.
#[test]
fn unreachable_reference_gives_the_best_feasible_tensions() {
    let robot = hrpcable_limits(100.0, 260.0);
    for target in [pose(0.0, 0.0, 1.5), pose(-1.5, 0.0, 1.5)] {
        let mut mpc =
            Mpc::new(robot.clone(), MpcSettings::paper().regularisation(Regularisation::Paper))
                .unwrap();
        let reference = hold(target, 6);
        let tau_prev = V8::repeat(200.0);
        let out = mpc.solve_step(&target, &V6::zeros(), &reference, &tau_prev).unwrap();
        assert!(out.limits_active);
        let (a, b, v) = dense_abv(&robot, 0.01, &target, &V6::zeros());
        let mut z = nalgebra::DVector::<f64>::zeros(24);
        z.rows_mut(0, 8).copy_from(&tau_prev);
        let dense = dense_qp(
            &a,
            &b,
            &v,
            &stack(&target, &V6::zeros()),
            &stack_reference(&reference, 6),
            &paper_ky(6),
            &[3.3e-3; 8],
            0.3,
            &z,
            6,
            3,
        );
        let u = nalgebra::DVector::from_column_slice(mpc.tension_sequence().unwrap());
        let grad = &dense.hc_mat * &u + &dense.d;
        let scale = grad.amax().max(1.0);
        for i in 0..24 {
            let (ui, gi) = (u[i], grad[i] / scale);
            if ui <= 100.0 {
                assert!(gi >= -1e-9, "lower bound {i} with gradient {gi}");
            } else if ui >= 260.0 {
                assert!(gi <= 1e-9, "upper bound {i} with gradient {gi}");
            } else {
                assert!(gi.abs() <= 1e-9, "free variable {i} with gradient {gi}");
            }
        }
    }
}

/// m = n (issue 16): a 6-cable robot has no redundancy, and the MPC still runs. Held at a
/// pose, its commands settle on the only tensions in equilibrium, `W^-1 (-w)` (nalgebra's
/// LU here), within the limits.
#[test]
fn six_cables_for_six_dof() {
    use cdpr_model::{Cable, CableProperties, MotionPattern, Platform, RobotModel, Winch};
    use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
    let at = |r: f64, deg: f64, z: f64| {
        let a = f64::to_radians(deg);
        Vector3::new(r * a.cos(), r * a.sin(), z)
    };
    let cables = (0..6)
        .map(|i| {
            let side = if i % 2 == 0 { -60.0 } else { 60.0 };
            let anchor = at(1.5, 120.0 * (i / 2) as f64, 3.0);
            Cable::new(anchor, at(0.3, 120.0 * (i / 2) as f64 + side, 0.0), 1.0, 1000.0)
        })
        .collect();
    let model = RobotModel {
        name: "octahedron".into(),
        motion_pattern: MotionPattern::Spatial,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 10.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.2, 0.2, 0.3)),
            shape: None,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    };
    let robot = Robot::<6, 6>::new(model).unwrap();
    let x = pose(0.05, -0.03, 1.5);
    let w = robot.gravity_wrench(&x);
    let wm: SMatrix<f64, 6, 6> = robot.wrench_matrix(&x);
    let truth = wm.lu().solve(&(-w)).unwrap();
    assert!(truth.iter().all(|t| (20.0..=900.0).contains(t)), "a pose well inside: {truth}");
    let mut mpc = Mpc::new(robot.clone(), MpcSettings::paper()).unwrap();
    let dt = mpc.period();
    let mut tau = SVector::<f64, 6>::repeat(50.0);
    for i in 0..300 {
        let time = i as f64 * dt;
        let window: Vec<_> = (1..=mpc.reference_len())
            .map(|k| sample(time + k as f64 * dt, x, V6::zeros()))
            .collect();
        let input = ControllerInput {
            time,
            pose: x,
            twist: V6::zeros(),
            reference: &window,
            measured_tensions: tau,
        };
        let out = mpc.step(&input).unwrap();
        assert_eq!(out.status, SolveStatus::Optimal, "step {i}");
        assert!(out.tensions.iter().all(|&v| (1.0..=1000.0).contains(&v)), "step {i}");
        tau = out.tensions;
    }
    assert!((tau - truth).amax() < 0.5, "{tau} vs {truth}");
}
