//! Shared test helpers: the robot, an independent dense construction of the paper's QP
//! from its formulas, and a model-based closed loop.

use cdpr_kinematics::trajectory::TrajectorySample;
use cdpr_model::{Robot, presets};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

pub type V6 = SVector<f64, 6>;
pub type V8 = SVector<f64, 8>;

pub fn hrpcable() -> Robot<6, 8> {
    Robot::new(presets::hrpcable()).unwrap()
}

pub fn hrpcable_limits(min: f64, max: f64) -> Robot<6, 8> {
    let mut model = presets::hrpcable();
    model.set_tension_limits(min, max);
    Robot::new(model).unwrap()
}

pub fn pose(x: f64, y: f64, z: f64) -> V6 {
    V6::new(x, y, z, 0.0, 0.0, 0.0)
}

pub fn sample(time: f64, pose: V6, twist: V6) -> TrajectorySample<6> {
    TrajectorySample { time, pose, twist, twist_rate: V6::zeros() }
}

/// A constant reference window.
pub fn hold(pose: V6, len: usize) -> Vec<TrajectorySample<6>> {
    (0..len).map(|k| sample(k as f64, pose, V6::zeros())).collect()
}

/// `(A, B, v)` built directly from the model and docs/mpc.md#discretisation, without the crate.
pub fn dense_abv(
    robot: &Robot<6, 8>,
    dt: f64,
    x: &V6,
    t: &V6,
) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
    let n = 6;
    let dynamics = robot.dynamics(x, t);
    let minv = dynamics.mass.try_inverse().unwrap();
    let tinv = robot.twist_from_pose_rate_matrix(x).try_inverse().unwrap();
    let w = robot.wrench_matrix(x);
    let mut a = DMatrix::<f64>::identity(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).copy_from(&(tinv * dt));
    let mw: SMatrix<f64, 6, 8> = minv * w;
    let mut b = DMatrix::<f64>::zeros(2 * n, 8);
    b.view_mut((0, 0), (n, 8)).copy_from(&(tinv * mw * (dt * dt)));
    b.view_mut((n, 0), (n, 8)).copy_from(&(mw * dt));
    let h = minv * (dynamics.gravity - dynamics.coriolis);
    let mut v = DVector::<f64>::zeros(2 * n);
    v.rows_mut(0, n).copy_from(&(tinv * h * (dt * dt)));
    v.rows_mut(n, n).copy_from(&(h * dt));
    (a, b, v)
}

/// `y = [x; t]`.
pub fn stack(x: &V6, t: &V6) -> DVector<f64> {
    let mut y = DVector::<f64>::zeros(12);
    y.rows_mut(0, 6).copy_from(x);
    y.rows_mut(6, 6).copy_from(t);
    y
}

/// The paper's QP data built densely from its formulas: dense powers of A for D, E and F,
/// dense K_Y, K_U, Q and K_D.
pub struct DenseQp {
    pub d_mat: DMatrix<f64>,
    pub e: DMatrix<f64>,
    pub f: DVector<f64>,
    pub hc_mat: DMatrix<f64>,
    pub d: DVector<f64>,
}

pub fn dense_qp(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    v: &DVector<f64>,
    y0: &DVector<f64>,
    yd: &DVector<f64>,
    ky: &DVector<f64>,
    ku: &[f64],
    kdu: f64,
    z: &DVector<f64>,
    hp: usize,
    hc: usize,
) -> DenseQp {
    let (s, m) = (a.nrows(), b.ncols());
    let pow = |k: usize| -> DMatrix<f64> {
        let mut p = DMatrix::<f64>::identity(s, s);
        for _ in 0..k {
            p = &p * a;
        }
        p
    };
    let mut d_mat = DMatrix::<f64>::zeros(s * hp, s);
    let mut e = DMatrix::<f64>::zeros(s * hp, m * hc);
    let mut f = DVector::<f64>::zeros(s * hp);
    for k in 1..=hp {
        d_mat.view_mut(((k - 1) * s, 0), (s, s)).copy_from(&pow(k));
        let mut fk = DVector::<f64>::zeros(s);
        for j in 0..k {
            fk += pow(j) * v;
        }
        f.rows_mut((k - 1) * s, s).copy_from(&fk);
        for j in 0..hc {
            let block = if j + 1 < hc {
                if j < k { pow(k - 1 - j) * b } else { DMatrix::zeros(s, m) }
            } else if k >= hc {
                let mut acc = DMatrix::<f64>::zeros(s, m);
                for q in 0..=(k - hc) {
                    acc += pow(q) * b;
                }
                acc
            } else {
                DMatrix::zeros(s, m)
            };
            e.view_mut(((k - 1) * s, j * m), (s, m)).copy_from(&block);
        }
    }
    let ky_mat = DMatrix::from_diagonal(ky);
    let ku_mat = DMatrix::from_fn(m * hc, m * hc, |i, j| if i == j { ku[i % m] } else { 0.0 });
    let mut q = DMatrix::<f64>::identity(m * hc, m * hc);
    for i in m..m * hc {
        q[(i, i - m)] = -1.0;
    }
    let kd = DMatrix::<f64>::identity(m * hc, m * hc) * kdu;
    let hc_mat = e.transpose() * &ky_mat * &e + ku_mat + q.transpose() * &kd * &q;
    let d = e.transpose() * &ky_mat * (&d_mat * y0 + &f - yd) - q.transpose() * &kd * z;
    DenseQp { d_mat, e, f, hc_mat, d }
}

/// `Y_d` stacked from a reference window.
pub fn stack_reference(reference: &[TrajectorySample<6>], hp: usize) -> DVector<f64> {
    let mut yd = DVector::<f64>::zeros(12 * hp);
    for k in 0..hp {
        yd.rows_mut(12 * k, 6).copy_from(&reference[k].pose);
        yd.rows_mut(12 * k + 6, 6).copy_from(&reference[k].twist);
    }
    yd
}

/// The paper's K_Y diagonal repeated `hp` times.
pub fn paper_ky(hp: usize) -> DVector<f64> {
    let one = [2e7, 2e7, 3.3e7, 2e7, 2e7, 2e7, 1.2e-3, 0.6e-3, 0.6e-3, 0.6e-3, 1.3e-3, 0.6e-3];
    DVector::from_fn(12 * hp, |i, _| one[i % 12])
}

/// Integrates the rigid-body model with `tau` held for `dt` (RK4, `substeps` steps),
/// the twist integrated in the base frame and the pose through `T^-1`.
pub fn integrate(robot: &Robot<6, 8>, x: &mut V6, t: &mut V6, tau: &V8, dt: f64, substeps: usize) {
    let h = dt / substeps as f64;
    let zero = V6::zeros();
    let f = |x: &V6, t: &V6| -> (V6, V6) {
        let xdot = robot.pose_rate(x, t).unwrap();
        let tdot = robot.forward_dynamics(x, t, tau, &zero).unwrap();
        (xdot, tdot)
    };
    for _ in 0..substeps {
        let (k1x, k1t) = f(x, t);
        let (k2x, k2t) = f(&(*x + k1x * (h / 2.0)), &(*t + k1t * (h / 2.0)));
        let (k3x, k3t) = f(&(*x + k2x * (h / 2.0)), &(*t + k2t * (h / 2.0)));
        let (k4x, k4t) = f(&(*x + k3x * h), &(*t + k3t * h));
        *x += (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
        *t += (k1t + k2t * 2.0 + k3t * 2.0 + k4t) * (h / 6.0);
    }
}

/// The workspace's one seeded generator (`cdpr-rng`), for test data.
pub use cdpr_rng::Rng;

/// Random pattern vectors from [`Rng`].
pub trait RandomVectors {
    /// A 6-vector uniform in the box `[lo, hi)`.
    fn v6(&mut self, lo: [f64; 6], hi: [f64; 6]) -> V6;
}

impl RandomVectors for Rng {
    fn v6(&mut self, lo: [f64; 6], hi: [f64; 6]) -> V6 {
        V6::from_fn(|i, _| self.range(lo[i], hi[i]))
    }
}
