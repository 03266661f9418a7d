//! The prediction model: the linearisation `y_(k+1) = A y_k + B tau_k + v` and the closed
//! form of the condensed prediction `Y = D y + E U + F` ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/mpc.md#condensed-prediction)).
//!
//! # Structure
//!
//! With `P = T(psi)^-1`, `G = M^-1 W` and `h = M^-1 (g - C t)`, all frozen at the current
//! state, the semi-implicit Euler step is
//!
//! ```text
//! A = [[I, dt P], [0, I]],   B = [[Bx], [Bt]] = [[dt^2 P G], [dt G]],
//! v = [[vx], [vt]] = [[dt^2 P h], [dt h]].
//! ```
//!
//! `A` is unipotent, so `A^k = [[I, k dt P], [0, I]]`, and because `dt P Bt = Bx` and
//! `dt P vt = vx` every block of the condensed prediction is a scalar combination of `Bx`,
//! `Bt`, `vx`, `vt`:
//!
//! ```text
//! A^k B              = [(k + 1) Bx; Bt]
//! sum_{s=0}^{r} A^s B = [(r + 1)(r + 2)/2 Bx; (r + 1) Bt]
//! D_k y = A^k y      = [x + k dt P t; t]
//! F_k                = [k (k + 1)/2 vx; k vt]
//! E(k, j)            = [a_kj Bx; b_kj Bt]
//! ```
//!
//! with `a_kj = k - j`, `b_kj = 1` for `j < hc - 1` and `j < k`;
//! `a_k,hc-1 = (r + 1)(r + 2)/2`, `b_k,hc-1 = r + 1` for `r = k - hc >= 0`; zero otherwise.
//! These
//! coefficients depend on `hp` and `hc` only and are tabulated once ([`HorizonCoefficients`]).
//! Nothing of size `2 n hp x m hc` is ever formed on the real-time path;
//! [`Linearisation::dense_prediction`] builds D, E, F densely for inspection and tests.

use alloc::vec;
use alloc::vec::Vec;
use cdpr_model::{MotionPattern, Robot, SingularityError};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// The tabulated scalars `a_kj`, `b_kj` of `E(k, j) = [a_kj Bx; b_kj Bt]`.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonCoefficients {
    hp: usize,
    hc: usize,
    /// `a[(k - 1) * hc + j]`.
    a: Vec<f64>,
    /// `b[(k - 1) * hc + j]`.
    b: Vec<f64>,
}

impl HorizonCoefficients {
    /// The coefficients for prediction horizon `hp` and control horizon `hc` (`1 <= hc <= hp`).
    pub fn new(hp: usize, hc: usize) -> Self {
        let mut a = vec![0.0; hp * hc];
        let mut b = vec![0.0; hp * hc];
        for k in 1..=hp {
            for j in 0..hc {
                let (ak, bk) = if j + 1 < hc {
                    // A^(k-1-j) B for j <= k - 1.
                    if j < k { ((k - j) as f64, 1.0) } else { (0.0, 0.0) }
                } else if k >= hc {
                    // sum_{s=0}^{k-hc} A^s B: the last tension vector is held to the horizon.
                    let r = (k - hc) as f64;
                    ((r + 1.0) * (r + 2.0) / 2.0, r + 1.0)
                } else {
                    (0.0, 0.0)
                };
                a[(k - 1) * hc + j] = ak;
                b[(k - 1) * hc + j] = bk;
            }
        }
        HorizonCoefficients { hp, hc, a, b }
    }

    /// Prediction horizon `hp`.
    pub fn prediction_horizon(&self) -> usize {
        self.hp
    }

    /// Control horizon `hc`.
    pub fn control_horizon(&self) -> usize {
        self.hc
    }

    /// `a_kj` (pose block multiplier of `Bx`) for `k = 1..=hp`, `j = 0..hc`.
    #[inline]
    pub fn a(&self, k: usize, j: usize) -> f64 {
        self.a[(k - 1) * self.hc + j]
    }

    /// `b_kj` (twist block multiplier of `Bt`) for `k = 1..=hp`, `j = 0..hc`.
    #[inline]
    pub fn b(&self, k: usize, j: usize) -> f64 {
        self.b[(k - 1) * self.hc + j]
    }

    /// The first `k` with a non-zero block in column `j` (`E(k, j) = 0` for `k <= j`).
    #[inline]
    pub fn first_row(&self, j: usize) -> usize {
        j + 1
    }
}

/// The model frozen at one state: everything the prediction needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation<const N: usize, const M: usize> {
    /// Sampling time.
    pub dt: f64,
    /// Pose `x` of the state.
    pub pose: SVector<f64, N>,
    /// Twist `t` of the state.
    pub twist: SVector<f64, N>,
    /// `P = T(psi)^-1` (`dx/dt = P t`).
    pub pose_rate_map: SMatrix<f64, N, N>,
    /// `P t`.
    pub pose_rate: SVector<f64, N>,
    /// The wrench matrix `W`.
    pub wrench_matrix: SMatrix<f64, N, M>,
    /// `Bx = dt^2 P M^-1 W`.
    pub bx: SMatrix<f64, N, M>,
    /// `Bt = dt M^-1 W`.
    pub bt: SMatrix<f64, N, M>,
    /// `vx = dt^2 P M^-1 (g - C t)`.
    pub vx: SVector<f64, N>,
    /// `vt = dt M^-1 (g - C t)`.
    pub vt: SVector<f64, N>,
}

impl<const N: usize, const M: usize> Linearisation<N, M> {
    /// Freezes the model of `robot` at pose `x`, twist `t`.
    ///
    /// Fails at the Euler singularity (`cos beta = 0`) or with a mass matrix that is not
    /// positive definite.
    pub fn new(
        robot: &Robot<N, M>,
        dt: f64,
        x: &SVector<f64, N>,
        t: &SVector<f64, N>,
    ) -> Result<Self, SingularityError> {
        // pose_rate carries the model's singularity test and error.
        let pose_rate = robot.pose_rate(x, t)?;
        // T = blkdiag(I3, S) for spatial robots and I otherwise, so only S is inverted.
        let mut pose_rate_map = robot.twist_from_pose_rate_matrix(x);
        if robot.motion_pattern() == MotionPattern::Spatial {
            let s_inv = pose_rate_map
                .fixed_view::<3, 3>(3, 3)
                .into_owned()
                .try_inverse()
                .ok_or(SingularityError::EulerAngles { beta: x[4] })?;
            pose_rate_map.fixed_view_mut::<3, 3>(3, 3).copy_from(&s_inv);
        }
        let dynamics = robot.dynamics(x, t);
        let w = robot.wrench_matrix(x);
        let chol = dynamics.mass.cholesky().ok_or(SingularityError::MassMatrix)?;
        let g = chol.solve(&w);
        let h = chol.solve(&(dynamics.gravity - dynamics.coriolis));
        let bt = g * dt;
        let vt = h * dt;
        let bx = pose_rate_map * bt * dt;
        let vx = pose_rate_map * vt * dt;
        Ok(Linearisation {
            dt,
            pose: *x,
            twist: *t,
            pose_rate_map,
            pose_rate,
            wrench_matrix: w,
            bx,
            bt,
            vx,
            vt,
        })
    }

    /// One step of the frozen model from `(x, t)` under `tau`: `y' = A y + B tau + v`.
    pub fn step(
        &self,
        x: &SVector<f64, N>,
        t: &SVector<f64, N>,
        tau: &SVector<f64, M>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let t_next = t + self.bt * tau + self.vt;
        let x_next = x + self.pose_rate_map * t_next * self.dt;
        (x_next, t_next)
    }

    /// The dense `A` (2n x 2n), `B` (2n x m) and `v` (2n), for inspection and tests.
    pub fn dense_model(&self) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
        let mut a = DMatrix::<f64>::identity(2 * N, 2 * N);
        a.view_mut((0, N), (N, N)).copy_from(&(self.pose_rate_map * self.dt));
        let mut b = DMatrix::<f64>::zeros(2 * N, M);
        b.view_mut((0, 0), (N, M)).copy_from(&self.bx);
        b.view_mut((N, 0), (N, M)).copy_from(&self.bt);
        let mut v = DVector::<f64>::zeros(2 * N);
        v.rows_mut(0, N).copy_from(&self.vx);
        v.rows_mut(N, N).copy_from(&self.vt);
        (a, b, v)
    }

    /// The condensed prediction `(D y, E, F)` built densely from the closed form (allocates;
    /// not for the real-time path). `D y` is returned rather than `D` because only the
    /// product is ever used; [`Linearisation::dense_state_matrix`] gives `D` itself.
    pub fn dense_prediction(
        &self,
        coefficients: &HorizonCoefficients,
    ) -> (DVector<f64>, DMatrix<f64>, DVector<f64>) {
        let (hp, hc) = (coefficients.prediction_horizon(), coefficients.control_horizon());
        let mut dy = DVector::<f64>::zeros(2 * N * hp);
        let mut e = DMatrix::<f64>::zeros(2 * N * hp, M * hc);
        let mut f = DVector::<f64>::zeros(2 * N * hp);
        for k in 1..=hp {
            let row = (k - 1) * 2 * N;
            let kf = k as f64;
            dy.rows_mut(row, N).copy_from(&(self.pose + self.pose_rate * (kf * self.dt)));
            dy.rows_mut(row + N, N).copy_from(&self.twist);
            f.rows_mut(row, N).copy_from(&(self.vx * (kf * (kf + 1.0) / 2.0)));
            f.rows_mut(row + N, N).copy_from(&(self.vt * kf));
            for j in 0..hc {
                e.view_mut((row, j * M), (N, M)).copy_from(&(self.bx * coefficients.a(k, j)));
                e.view_mut((row + N, j * M), (N, M)).copy_from(&(self.bt * coefficients.b(k, j)));
            }
        }
        (dy, e, f)
    }

    /// The dense `D = [A; A^2; ...; A^hp]` (2n hp x 2n) from the closed form of `A^k`.
    pub fn dense_state_matrix(&self, hp: usize) -> DMatrix<f64> {
        let mut d = DMatrix::<f64>::zeros(2 * N * hp, 2 * N);
        for k in 1..=hp {
            let row = (k - 1) * 2 * N;
            d.view_mut((row, 0), (2 * N, 2 * N)).fill_with_identity();
            d.view_mut((row, N), (N, N)).copy_from(&(self.pose_rate_map * (k as f64 * self.dt)));
        }
        d
    }
}

/// Checks a vector for NaN and infinities.
pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}
