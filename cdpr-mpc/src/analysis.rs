//! Closed-loop analysis of a tuning before it runs: the eigenvalues of the MPC on the rigid
//! model, linearised at a hovering pose, with a given active set of tension bounds.
//!
//! With its active set fixed, the MPC is a smooth map from the state `y = [x; t]` and the
//! previous tensions `z` to the command `tau` (the free tensions solve the QP's equality
//! problem, the active ones sit on their bounds). Closing it on the rigid-body model (the
//! controller's own, integrated exactly as the frozen prediction's scheme but with the
//! model re-evaluated along the way) and with `z` the last command (an ideal inner loop)
//! gives the discrete map
//!
//! ```text
//! s = [x; t; z]  ->  s+ = [x(t0 + dt); t(t0 + dt); tau(s)]      (2n + m states)
//! ```
//!
//! [`closed_loop_eigenvalues`] finds its fixed point for a constant reference at `pose`
//! (Newton on the map, the active set given or taken from the QP at the fixed point),
//! differentiates it there by central differences and returns the eigenvalues. A modulus
//! above 1 is an unstable equilibrium: the closed loop leaves it, typically into a limit
//! cycle of the active set, at about [`ClosedLoopAnalysis::dominant_frequency_hz`]. The
//! elastic cables, the inner tension loop, the noise and the estimator are not in this
//! model; an instability here is the MPC's own.
//!
//! With the offset-free option, the observer's estimation error decouples on the linear
//! model (it obeys `e+ = (1 - L) e`), so its `n` eigenvalues `1 - L` are appended; the MPC
//! part is analysed without the observer.
//!
//! ```
//! use cdpr_model::Robot;
//! use cdpr_mpc::analysis::{ActiveSet, closed_loop_eigenvalues};
//! use cdpr_mpc::MpcSettings;
//! use nalgebra::SVector;
//!
//! let robot = Robot::<6, 8>::new(cdpr_model::presets::hrpcable())?;
//! let pose = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
//! let a = closed_loop_eigenvalues(&robot, &MpcSettings::paper(), &pose, &ActiveSet::Solved)?;
//! assert_eq!(a.eigenvalues.len(), 2 * 6 + 8);
//! assert!(a.spectral_radius < 1.0, "hovering at the centre is stable: {}", a.spectral_radius);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use alloc::vec;
use alloc::vec::Vec;
use cdpr_kinematics::control::ControlError;
use cdpr_kinematics::trajectory::TrajectorySample;
use cdpr_model::Robot;
// `ComplexField` gives `Complex` its modulus and argument without std (libm).
use nalgebra::{Complex, ComplexField, DMatrix, DVector, SVector};

use crate::mpc::Mpc;
use crate::settings::{MpcSettings, SettingsError};

/// Which bound of a tension is active.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundSide {
    /// `tau = tau_min`.
    Lower,
    /// `tau = tau_max`.
    Upper,
}

/// The active set the analysis holds fixed.
#[derive(Debug, Clone, PartialEq)]
pub enum ActiveSet {
    /// The QP's own at the fixed point (found by alternating the QP and Newton).
    Solved,
    /// These cables (0-based) on these bounds, in every block of the control horizon.
    Cables(Vec<(usize, BoundSide)>),
}

/// What went wrong in an analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// The settings were refused.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// The MPC or the model failed at some state of the analysis.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// A cable index of the given active set is not a cable of the robot.
    #[error("active set: cable index {cable} is not below the number of cables {cables}")]
    Cable {
        /// The index given.
        cable: usize,
        /// The robot's number of cables.
        cables: usize,
    },
    /// The equality QP of the active set is not positive definite on its free tensions.
    #[error("the QP restricted to the free tensions is not positive definite")]
    NotConvex,
    /// Newton's method did not find the fixed point.
    #[error("no fixed point found (residual {residual})")]
    NoFixedPoint {
        /// The last residual.
        residual: f64,
    },
}

/// The result of [`closed_loop_eigenvalues`].
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopAnalysis<const N: usize, const M: usize> {
    /// The equilibrium pose of the closed loop (off the reference by the steady offset of
    /// the cost, if any).
    pub pose: SVector<f64, N>,
    /// The command at the equilibrium (N).
    pub tensions: SVector<f64, M>,
    /// The active bounds used: `(index in U, side)`, `U = [tau_0; ...; tau_(hc-1)]`.
    pub active: Vec<(usize, BoundSide)>,
    /// The eigenvalues of the closed-loop map (`2n + m`, and `n` more for the observer).
    pub eigenvalues: Vec<Complex<f64>>,
    /// The largest modulus: below 1 for a stable equilibrium.
    pub spectral_radius: f64,
    /// The frequency of the eigenvalue of largest modulus, `|arg| / (2 pi dt)` (Hz).
    pub dominant_frequency_hz: f64,
    /// The smallest singular value of the wrench matrix of the cables left free in the
    /// first block (0 when fewer free cables than degrees of freedom).
    pub free_wrench_sigma_min: f64,
}

/// The closed-loop eigenvalues of the MPC with `settings` on the rigid model of `robot`,
/// hovering at `pose` (a constant reference), with the active set `active`. See the
/// [module docs](self).
pub fn closed_loop_eigenvalues<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    settings: &MpcSettings<N, M>,
    pose: &SVector<f64, N>,
    active: &ActiveSet,
) -> Result<ClosedLoopAnalysis<N, M>, AnalysisError> {
    let observer = settings.offset_free;
    let mut mpc_settings = settings.clone();
    mpc_settings.offset_free = None;
    let mut lp = LoopMap::new(robot.clone(), mpc_settings, pose)?;
    // Start from rest at the pose with the QP's own command, run a little to settle.
    let mut s = DVector::<f64>::zeros(2 * N + M);
    s.rows_mut(0, N).copy_from(pose);
    let tau0 = lp.qp_command(&s)?.0;
    s.rows_mut(2 * N, M).copy_from(&tau0);
    let mut fixed = match active {
        ActiveSet::Solved => None,
        ActiveSet::Cables(list) => {
            let hc = lp.mpc.settings().control_horizon;
            let mut v = Vec::with_capacity(list.len() * hc);
            for &(cable, side) in list {
                if cable >= M {
                    return Err(AnalysisError::Cable { cable, cables: M });
                }
                for j in 0..hc {
                    v.push((j * M + cable, side));
                }
            }
            Some(v)
        }
    };
    let given = fixed.is_some();
    let mut set = match &fixed {
        Some(v) => v.clone(),
        None => lp.qp_command(&s)?.1,
    };
    for _ in 0..8 {
        s = lp.fixed_point(&s, &set)?;
        if given {
            break;
        }
        let now = lp.qp_command(&s)?.1;
        if now == set {
            break;
        }
        set = now;
    }
    fixed.get_or_insert(set);
    let set = fixed.unwrap_or_default();
    let jac = lp.jacobian(&s, &set)?;
    let mut eigenvalues: Vec<Complex<f64>> = jac.complex_eigenvalues().iter().copied().collect();
    if let Some(of) = observer {
        eigenvalues.extend(core::iter::repeat_n(Complex::new(1.0 - of.gain, 0.0), N));
    }
    let dominant = eigenvalues
        .iter()
        .copied()
        .max_by(|a, b| a.modulus().total_cmp(&b.modulus()))
        .unwrap_or(Complex::new(0.0, 0.0));
    let dt = lp.mpc.settings().dt;
    let free_pose = SVector::<f64, N>::from_fn(|r, _| s[r]);
    let w = robot.wrench_matrix(&free_pose);
    let free: Vec<usize> = (0..M).filter(|&i| !set.iter().any(|&(k, _)| k == i)).collect();
    let free_wrench_sigma_min = if free.len() >= N {
        let wf = DMatrix::<f64>::from_fn(N, free.len(), |r, c| w[(r, free[c])]);
        wf.singular_values().min()
    } else {
        0.0
    };
    Ok(ClosedLoopAnalysis {
        pose: free_pose,
        tensions: SVector::from_fn(|i, _| s[2 * N + i]),
        active: set,
        spectral_radius: dominant.modulus(),
        dominant_frequency_hz: dominant.argument().abs() / (2.0 * core::f64::consts::PI * dt),
        eigenvalues,
        free_wrench_sigma_min,
    })
}

/// Active bounds: `(index in U, side)`.
type Bounds = Vec<(usize, BoundSide)>;

/// The closed-loop map of the module docs.
struct LoopMap<const N: usize, const M: usize> {
    robot: Robot<N, M>,
    mpc: Mpc<N, M>,
    reference: Vec<TrajectorySample<N>>,
    substeps: usize,
}

impl<const N: usize, const M: usize> LoopMap<N, M> {
    fn new(
        robot: Robot<N, M>,
        settings: MpcSettings<N, M>,
        pose: &SVector<f64, N>,
    ) -> Result<Self, AnalysisError> {
        let hp = settings.prediction_horizon;
        let mpc = Mpc::new(robot.clone(), settings)?;
        let hold = TrajectorySample {
            time: 0.0,
            pose: *pose,
            twist: SVector::zeros(),
            twist_rate: SVector::zeros(),
        };
        Ok(LoopMap { robot, mpc, reference: vec![hold; hp], substeps: 20 })
    }

    fn split(s: &DVector<f64>) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, M>) {
        (
            SVector::from_fn(|r, _| s[r]),
            SVector::from_fn(|r, _| s[N + r]),
            SVector::from_fn(|r, _| s[2 * N + r]),
        )
    }

    /// The box QP's command at `s` and its active set.
    fn qp_command(&mut self, s: &DVector<f64>) -> Result<(SVector<f64, M>, Bounds), AnalysisError> {
        let (x, t, z) = Self::split(s);
        let out = self.mpc.solve_step(&x, &t, &self.reference, &z)?;
        let (lo, hi) = self.mpc.tension_limits();
        let u = self.mpc.tension_sequence().unwrap_or(&[]);
        let tol = 1e-9 * (1.0 + hi.amax());
        let set = u
            .iter()
            .enumerate()
            .filter_map(|(k, &v)| {
                if v <= lo[k % M] + tol {
                    Some((k, BoundSide::Lower))
                } else if v >= hi[k % M] - tol {
                    Some((k, BoundSide::Upper))
                } else {
                    None
                }
            })
            .collect();
        Ok((out.tensions, set))
    }

    /// The command at `s` with the active set held fixed.
    fn command(
        &mut self,
        s: &DVector<f64>,
        set: &[(usize, BoundSide)],
    ) -> Result<SVector<f64, M>, AnalysisError> {
        let (x, t, z) = Self::split(s);
        self.mpc.linearise(&x, &t)?;
        self.mpc.condense(&self.reference, &z)?;
        let nu = self.mpc.qp_dimension();
        let h = DMatrix::<f64>::from_column_slice(nu, nu, self.mpc.qp_hessian());
        let d = DVector::<f64>::from_column_slice(self.mpc.qp_gradient());
        let (lo, hi) = self.mpc.tension_limits();
        let mut u = DVector::<f64>::zeros(nu);
        let mut is_active = vec![false; nu];
        for &(k, side) in set {
            is_active[k] = true;
            u[k] = match side {
                BoundSide::Lower => lo[k % M],
                BoundSide::Upper => hi[k % M],
            };
        }
        let free: Vec<usize> = (0..nu).filter(|&k| !is_active[k]).collect();
        if !free.is_empty() {
            let hff = DMatrix::<f64>::from_fn(free.len(), free.len(), |r, c| h[(free[r], free[c])]);
            let rhs = DVector::<f64>::from_fn(free.len(), |r, _| {
                let k = free[r];
                -(d[k] + (0..nu).filter(|&j| is_active[j]).map(|j| h[(k, j)] * u[j]).sum::<f64>())
            });
            let chol = hff.cholesky().ok_or(AnalysisError::NotConvex)?;
            let uf = chol.solve(&rhs);
            for (r, &k) in free.iter().enumerate() {
                u[k] = uf[r];
            }
        }
        Ok(SVector::from_fn(|i, _| u[i]))
    }

    /// One period of the closed loop from `s`.
    fn map(
        &mut self,
        s: &DVector<f64>,
        set: &[(usize, BoundSide)],
    ) -> Result<DVector<f64>, AnalysisError> {
        let tau = self.command(s, set)?;
        let (mut x, mut t, _) = Self::split(s);
        let h = self.mpc.settings().dt / self.substeps as f64;
        for _ in 0..self.substeps {
            let a = self
                .robot
                .forward_dynamics(&x, &t, &tau, &SVector::zeros())
                .map_err(ControlError::Singularity)?;
            t += a * h;
            x += self.robot.pose_rate(&x, &t).map_err(ControlError::Singularity)? * h;
        }
        let mut out = DVector::<f64>::zeros(2 * N + M);
        out.rows_mut(0, N).copy_from(&x);
        out.rows_mut(N, N).copy_from(&t);
        out.rows_mut(2 * N, M).copy_from(&tau);
        Ok(out)
    }

    /// The Jacobian of the map at `s` by central differences, each state scaled to its
    /// own magnitude (poses in m and rad, twists, tensions in N).
    fn jacobian(
        &mut self,
        s: &DVector<f64>,
        set: &[(usize, BoundSide)],
    ) -> Result<DMatrix<f64>, AnalysisError> {
        let dim = s.len();
        let mut jac = DMatrix::<f64>::zeros(dim, dim);
        for c in 0..dim {
            let step = if c >= 2 * N { 1e-3 } else { 1e-7 };
            let mut plus = s.clone();
            plus[c] += step;
            let mut minus = s.clone();
            minus[c] -= step;
            let diff = (self.map(&plus, set)? - self.map(&minus, set)?) / (2.0 * step);
            jac.set_column(c, &diff);
        }
        Ok(jac)
    }

    /// The fixed point of the map with the active set held, by Newton from `s`.
    fn fixed_point(
        &mut self,
        s: &DVector<f64>,
        set: &[(usize, BoundSide)],
    ) -> Result<DVector<f64>, AnalysisError> {
        let mut s = s.clone();
        let dim = s.len();
        let mut residual = f64::INFINITY;
        for _ in 0..20 {
            let r = self.map(&s, set)? - &s;
            residual = r.amax();
            if residual < 1e-10 * (1.0 + s.amax()) {
                return Ok(s);
            }
            let jac = self.jacobian(&s, set)?;
            let a = DMatrix::<f64>::identity(dim, dim) - jac;
            let Some(delta) = a.lu().solve(&r) else { break };
            s += delta;
        }
        Err(AnalysisError::NoFixedPoint { residual })
    }
}
