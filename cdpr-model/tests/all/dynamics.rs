//! The Newton-Euler dynamics against an independent Lagrangian computation.
//!
//! The kinetic and potential energies are written here from first principles (the
//! rotation composed of elementary rotations, the angular velocity from the Euler rates
//! axis by axis, the velocity of the centre of mass), and Lagrange's equations
//! `d/dt dT/dqdot - dT/dq + dV/dq = Q` are evaluated by numerical differentiation
//! along the motion that `Robot::forward_dynamics` predicts.

use crate::common::{RandomVectors, Rng};
use cdpr_model::{Robot, presets};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

type V6 = SVector<f64, 6>;

fn rx(a: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, a.cos(), -a.sin(), 0.0, a.sin(), a.cos())
}
fn ry(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos())
}
fn rz(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0)
}

/// The columns of the Euler-rate map, axis by axis: `e_x`, `Rx e_y`, `Rx Ry e_z`.
fn rate_axes(q: &V6) -> Matrix3<f64> {
    let ex = Vector3::x();
    let ey = rx(q[3]) * Vector3::y();
    let ez = rx(q[3]) * ry(q[4]) * Vector3::z();
    Matrix3::from_columns(&[ex, ey, ez])
}

struct Body {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
    gravity: Vector3<f64>,
}

impl Body {
    fn rotation(q: &V6) -> Matrix3<f64> {
        rx(q[3]) * ry(q[4]) * rz(q[5])
    }
    /// Kinetic energy for the twist t = [v; omega].
    fn kinetic_twist(&self, q: &V6, v: &Vector3<f64>, omega: &Vector3<f64>) -> f64 {
        let r = Self::rotation(q);
        let v_g = v + omega.cross(&(r * self.com));
        let i_base = r * self.inertia * r.transpose();
        0.5 * self.mass * v_g.norm_squared() + 0.5 * omega.dot(&(i_base * omega))
    }
    fn kinetic(&self, q: &V6, qd: &V6) -> f64 {
        let v = qd.fixed_rows::<3>(0).into_owned();
        let omega = rate_axes(q) * qd.fixed_rows::<3>(3);
        self.kinetic_twist(q, &v, &omega)
    }
    fn potential(&self, q: &V6) -> f64 {
        let p = q.fixed_rows::<3>(0).into_owned();
        -self.mass * self.gravity.dot(&(p + Self::rotation(q) * self.com))
    }
}

fn unit(j: usize) -> V6 {
    V6::from_fn(|i, _| if i == j { 1.0 } else { 0.0 })
}

/// The residual of Lagrange's equations along `q(s) = q + qd s + qdd s^2 / 2`, with the
/// generalized force `Q = J^T f` of the wrench `f` at the reference point.
fn lagrange_residual(body: &Body, q: &V6, qd: &V6, qdd: &V6, f: &V6) -> V6 {
    // T is quadratic in qdot, so this central difference is exact for any step.
    let momentum = |q: &V6, qd: &V6, j: usize| {
        (body.kinetic(q, &(qd + unit(j))) - body.kinetic(q, &(qd - unit(j)))) / 2.0
    };
    let h = 1e-4;
    let (qp, qdp) = (q + qd * h + qdd * (h * h / 2.0), qd + qdd * h);
    let (qm, qdm) = (q - qd * h + qdd * (h * h / 2.0), qd - qdd * h);
    let e = 1e-6;
    let mut jacobian = SMatrix::<f64, 6, 6>::identity();
    jacobian.fixed_view_mut::<3, 3>(3, 3).copy_from(&rate_axes(q));
    let generalized = jacobian.transpose() * f;
    V6::from_fn(|j, _| {
        let ddt = (momentum(&qp, &qdp, j) - momentum(&qm, &qdm, j)) / (2.0 * h);
        let dtdq = (body.kinetic(&(q + unit(j) * e), qd) - body.kinetic(&(q - unit(j) * e), qd))
            / (2.0 * e);
        let dvdq =
            (body.potential(&(q + unit(j) * e)) - body.potential(&(q - unit(j) * e))) / (2.0 * e);
        ddt - dtdq + dvdq - generalized[j]
    })
}

fn spatial_model(rng: &mut Rng) -> (cdpr_model::RobotModel, Body) {
    let mut model = presets::hrpcable();
    let turn = rx(rng.range(-1.0, 1.0)) * ry(rng.range(-1.0, 1.0)) * rz(rng.range(-1.0, 1.0));
    let principal = Matrix3::from_diagonal(&Vector3::new(
        rng.range(1.0, 3.0),
        rng.range(2.0, 4.0),
        rng.range(3.0, 6.0),
    ));
    let inertia = turn * principal * turn.transpose();
    model.platform.inertia = (inertia + inertia.transpose()) / 2.0;
    model.platform.com = rng.vec3(0.15);
    let body = Body {
        mass: model.platform.mass,
        com: model.platform.com,
        inertia: model.platform.inertia,
        gravity: model.gravity,
    };
    (model, body)
}

#[test]
fn mass_matrix_is_spd_and_gives_the_kinetic_energy() {
    let mut rng = Rng::new(11);
    for _ in 0..20 {
        let (model, body) = spatial_model(&mut rng);
        let robot = Robot::<6, 8>::new(model).unwrap();
        let p = Vector3::new(0.0, 0.0, 1.0) + rng.vec3(0.5);
        let psi = rng.vec3(1.0);
        let x = V6::new(p.x, p.y, p.z, psi.x, psi.y, psi.z);
        let m = robot.mass_matrix(&x);
        assert!((m - m.transpose()).amax() < 1e-12, "M not symmetric");
        let eig = m.symmetric_eigen().eigenvalues;
        assert!(eig.min() > 0.0, "M not positive definite: {eig}");
        assert!(m.cholesky().is_some());
        for _ in 0..5 {
            let t = V6::from_fn(|_, _| rng.range(-1.0, 1.0));
            let v = t.fixed_rows::<3>(0).into_owned();
            let omega = t.fixed_rows::<3>(3).into_owned();
            let expected = body.kinetic_twist(&x, &v, &omega);
            let got = 0.5 * t.dot(&(m * t));
            assert!((got - expected).abs() < 1e-10 * expected.max(1.0), "{got} vs {expected}");
        }
    }
}

#[test]
fn newton_euler_matches_lagrange_spatial() {
    let mut rng = Rng::new(12);
    for _ in 0..20 {
        let (model, body) = spatial_model(&mut rng);
        let robot = Robot::<6, 8>::new(model).unwrap();
        let p = Vector3::new(0.0, 0.0, 1.0) + rng.vec3(0.5);
        let psi = rng.vec3(0.8);
        let q = V6::new(p.x, p.y, p.z, psi.x, psi.y, psi.z);
        let qd = V6::from_fn(|_, _| rng.range(-1.5, 1.5));
        // The twist of these Euler rates, by the independent axis-by-axis map.
        let omega = rate_axes(&q) * qd.fixed_rows::<3>(3);
        let t = V6::new(qd[0], qd[1], qd[2], omega.x, omega.y, omega.z);
        let tau = SVector::<f64, 8>::from_fn(|_, _| rng.range(100.0, 400.0));
        let w_ext = V6::from_fn(|_, _| rng.range(-20.0, 20.0));
        let t_dot = robot.forward_dynamics(&q, &t, &tau, &w_ext).unwrap();
        let f = robot.wrench_matrix(&q) * tau + w_ext;
        // qdd from tdot = d/dt (J(q) qd) = J qdd + (dJ/dt) qd, dJ/dt by differences.
        let e = 1e-6;
        let rate_dot = (rate_axes(&(q + qd * e)) - rate_axes(&(q - qd * e))) / (2.0 * e);
        let omega_dot = t_dot.fixed_rows::<3>(3) - rate_dot * qd.fixed_rows::<3>(3);
        let psi_dd = rate_axes(&q).try_inverse().unwrap() * omega_dot;
        let qdd = V6::new(t_dot[0], t_dot[1], t_dot[2], psi_dd.x, psi_dd.y, psi_dd.z);
        let residual = lagrange_residual(&body, &q, &qd, &qdd, &f);
        assert!(residual.amax() < 1e-5 * (1.0 + f.amax()), "residual {residual}");
    }
}

#[test]
fn lagrange_check_detects_a_wrong_coriolis_term() {
    // Dropping C t must break the check, so the check does see the velocity terms.
    let mut rng = Rng::new(13);
    let (model, body) = spatial_model(&mut rng);
    let robot = Robot::<6, 8>::new(model).unwrap();
    let q = V6::new(0.1, 0.2, 1.0, 0.3, -0.2, 0.4);
    let qd = V6::new(0.5, -0.4, 0.3, 1.2, -0.9, 1.1);
    let omega = rate_axes(&q) * qd.fixed_rows::<3>(3);
    let t = V6::new(qd[0], qd[1], qd[2], omega.x, omega.y, omega.z);
    let d = robot.dynamics(&q, &t);
    let f = V6::zeros();
    let t_dot = d.mass.cholesky().unwrap().solve(&(d.gravity + f)); // C t left out
    let e = 1e-6;
    let rate_dot = (rate_axes(&(q + qd * e)) - rate_axes(&(q - qd * e))) / (2.0 * e);
    let omega_dot = t_dot.fixed_rows::<3>(3) - rate_dot * qd.fixed_rows::<3>(3);
    let psi_dd = rate_axes(&q).try_inverse().unwrap() * omega_dot;
    let qdd = V6::new(t_dot[0], t_dot[1], t_dot[2], psi_dd.x, psi_dd.y, psi_dd.z);
    assert!(lagrange_residual(&body, &q, &qd, &qdd, &f).amax() > 1e-2);
}

#[test]
fn newton_euler_matches_lagrange_planar() {
    // A vertical planar robot (gravity in the plane) with an offset centre of mass.
    let mut model = presets::planar4();
    model.gravity = Vector3::new(0.0, -9.81, 0.0);
    model.platform.com = Vector3::new(0.03, -0.02, 0.0);
    let (mass, izz, com) =
        (model.platform.mass, model.platform.inertia[(2, 2)], model.platform.com);
    let robot = Robot::<3, 4>::new(model).unwrap();
    let kinetic = |q: &SVector<f64, 3>, qd: &SVector<f64, 3>| {
        let c = rz(q[2]) * com;
        let v_g = Vector3::new(qd[0], qd[1], 0.0) + Vector3::new(0.0, 0.0, qd[2]).cross(&c);
        0.5 * mass * v_g.norm_squared() + 0.5 * izz * qd[2] * qd[2]
    };
    let potential = |q: &SVector<f64, 3>| {
        let g = Vector3::new(0.0, -9.81, 0.0);
        -mass * g.dot(&(Vector3::new(q[0], q[1], 0.0) + rz(q[2]) * com))
    };
    let unit3 = |j: usize| SVector::<f64, 3>::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
    let mut rng = Rng::new(14);
    for _ in 0..30 {
        let q = SVector::<f64, 3>::new(
            rng.range(-0.4, 0.4),
            rng.range(-0.4, 0.4),
            rng.range(-3.0, 3.0),
        );
        let qd = SVector::<f64, 3>::from_fn(|_, _| rng.range(-2.0, 2.0));
        let tau = SVector::<f64, 4>::from_fn(|_, _| rng.range(1.0, 60.0));
        let w_ext = SVector::<f64, 3>::from_fn(|_, _| rng.range(-5.0, 5.0));
        // For a planar robot the twist is the pose rate.
        let qdd = robot.forward_dynamics(&q, &qd, &tau, &w_ext).unwrap();
        let f = robot.wrench_matrix(&q) * tau + w_ext;
        let momentum = |q: &SVector<f64, 3>, qd: &SVector<f64, 3>, j: usize| {
            (kinetic(q, &(qd + unit3(j))) - kinetic(q, &(qd - unit3(j)))) / 2.0
        };
        let (h, e) = (1e-4, 1e-6);
        for j in 0..3 {
            let ddt = (momentum(&(q + qd * h + qdd * (h * h / 2.0)), &(qd + qdd * h), j)
                - momentum(&(q - qd * h + qdd * (h * h / 2.0)), &(qd - qdd * h), j))
                / (2.0 * h);
            let dtdq =
                (kinetic(&(q + unit3(j) * e), &qd) - kinetic(&(q - unit3(j) * e), &qd)) / (2.0 * e);
            let dvdq =
                (potential(&(q + unit3(j) * e)) - potential(&(q - unit3(j) * e))) / (2.0 * e);
            let r = ddt - dtdq + dvdq - f[j];
            assert!(r.abs() < 1e-5 * (1.0 + f.amax()), "coordinate {j}: residual {r}");
        }
        let m = robot.mass_matrix(&q);
        assert!((m - m.transpose()).amax() < 1e-14 && m.cholesky().is_some());
    }
}

#[test]
fn gravity_wrench_matches_the_docs() {
    // docs/dynamics.md#gravity-wrench: g = m_p g0 [0, 0, -1, -c_y, c_x, 0] with c = R c_local.
    let mut rng = Rng::new(15);
    let (model, body) = spatial_model(&mut rng);
    let robot = Robot::<6, 8>::new(model).unwrap();
    let q = V6::new(0.2, 0.1, 1.1, -0.3, 0.5, 0.2);
    let c = Body::rotation(&q) * body.com;
    let mg = body.mass * 9.81;
    let expected = V6::new(0.0, 0.0, -mg, -mg * c.y, mg * c.x, 0.0);
    assert!((robot.gravity_wrench(&q) - expected).amax() < 1e-12);
}

#[test]
fn pose_rates_fail_at_the_euler_singularity_only_and_name_beta() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let t = V6::new(0.1, -0.2, 0.3, 0.4, -0.5, 0.6);
    // Near the singularity the rates exist and map back onto the angular velocity.
    let near = V6::new(0.0, 0.0, 1.0, 0.2, core::f64::consts::FRAC_PI_2 - 1e-6, 0.1);
    let xdot = robot.pose_rate(&near, &t).unwrap();
    let omega = rate_axes(&near) * Vector3::new(xdot[3], xdot[4], xdot[5]);
    assert!((omega - Vector3::new(t[3], t[4], t[5])).norm() < 1e-9 * xdot.norm(), "{omega}");
    for beta in [core::f64::consts::FRAC_PI_2, -core::f64::consts::FRAC_PI_2] {
        let x = V6::new(0.0, 0.0, 1.0, 0.2, beta, 0.1);
        let err = robot.pose_rate(&x, &t).unwrap_err();
        assert_eq!(err, cdpr_model::SingularityError::EulerAngles { beta });
        // Reported as a model error, the failure keeps its kind, field and value.
        let model_error = cdpr_model::ModelError::from(err);
        assert_eq!(model_error.kind(), cdpr_model::ErrorKind::Singularity);
        assert_eq!((model_error.field(), model_error.value()), (Some("pose.beta"), Some(beta)));
    }
}

#[test]
fn solve_spd_refuses_a_matrix_that_is_not_positive_definite() {
    let b = SVector::<f64, 2>::new(1.0, 2.0);
    let spd = SMatrix::<f64, 2, 2>::new(4.0, 1.0, 1.0, 3.0);
    let z = cdpr_model::solve_spd(spd, &b).unwrap();
    assert!((spd * z - b).norm() < 1e-14);
    let indefinite = SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0);
    assert_eq!(cdpr_model::solve_spd(indefinite, &b), None);
}
