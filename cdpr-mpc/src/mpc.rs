//! The MPC controller: linearise, condense, solve the box QP, extract `tau_d` and `t_MPC`.

use alloc::vec;
use alloc::vec::Vec;
use cdpr_kinematics::trajectory::TrajectorySample;
use cdpr_model::Robot;
use cdpr_qp::{BoxQp, QpSolver, Settings as QpSettings, Status, WarmStart};
use nalgebra::SVector;

use crate::condense::Condenser;
use crate::prediction::{HorizonCoefficients, Linearisation, all_finite};
use crate::settings::{MpcSettings, PreviousTensions, SettingsError};
use cdpr_kinematics::control::{
    ControlError, Controller, ControllerInput, ControllerOutput, SolveStatus,
};

/// Details of the last QP solve, beyond [`ControllerOutput`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MpcDiagnostics {
    /// Value of `1/2 U^T Hc U + d^T U` at the solution.
    pub objective: f64,
    /// QP iterations.
    pub iterations: usize,
    /// Bounds active over the whole control horizon.
    pub active_bounds: usize,
    /// Bounds active in the applied command `tau_d` (the first block of `U`).
    pub active_bounds_first_step: usize,
    /// Whether the paper's QP method cycled and the active-set method finished.
    pub qp_fell_back: bool,
    /// Stationarity residual `|Hc U + d - z|_inf` of the KKT certificate.
    pub stationarity: f64,
}

/// The MPC of Santos, Chemori and Gouttefarde (ICRA 2020) for a robot with `N` degrees of
/// freedom and `M` cables. See the [crate docs](crate) for the formulation.
///
/// Build it once with [`Mpc::new`] (all allocation happens there); each sampling instant
/// then runs [`Mpc::solve_step`] or [`Controller::step`], which allocate nothing.
#[derive(Debug, Clone)]
pub struct Mpc<const N: usize, const M: usize> {
    robot: Robot<N, M>,
    settings: MpcSettings<N, M>,
    condenser: Condenser<N, M>,
    qp: BoxQp,
    tension_min: SVector<f64, M>,
    tension_max: SVector<f64, M>,
    /// `Hc`, column-major, leading dimension `hc m`.
    h: Vec<f64>,
    d: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The warm start (previous `U` shifted by one block).
    warm: Vec<f64>,
    /// The last `U`.
    u: Vec<f64>,
    has_solution: bool,
    /// Stage bookkeeping: the linearisation and QP data of the current step.
    lin: Option<Linearisation<N, M>>,
    condensed: bool,
    last_command: Option<SVector<f64, M>>,
    diagnostics: MpcDiagnostics,
}

impl<const N: usize, const M: usize> Mpc<N, M> {
    /// Builds the MPC for `robot` with validated `settings`.
    pub fn new(robot: Robot<N, M>, settings: MpcSettings<N, M>) -> Result<Self, SettingsError> {
        settings.validate(&robot)?;
        let (hp, hc) = (settings.prediction_horizon, settings.control_horizon);
        let rows = robot.motion_pattern().spatial_indices();
        let angle_rows: [bool; N] = core::array::from_fn(|r| rows[r] >= 3);
        let condenser = Condenser::new(
            hp,
            hc,
            &settings.state_weights,
            settings.tension_weights,
            settings.tension_step_weight,
            angle_rows,
        );
        let (tension_min, tension_max) = settings.limits_for(&robot);
        let nu = hc * M;
        let lo: Vec<f64> = (0..nu).map(|i| tension_min[i % M]).collect();
        let hi: Vec<f64> = (0..nu).map(|i| tension_max[i % M]).collect();
        let mut qp_settings = QpSettings::default().method(settings.qp_method);
        if let Some(iterations) = settings.qp_max_iterations {
            qp_settings = qp_settings.max_iter(iterations);
        }
        let qp = BoxQp::with_settings(nu, qp_settings);
        Ok(Mpc {
            robot,
            settings,
            condenser,
            qp,
            tension_min,
            tension_max,
            h: vec![0.0; nu * nu],
            d: vec![0.0; nu],
            lo,
            hi,
            warm: vec![0.0; nu],
            u: vec![0.0; nu],
            has_solution: false,
            lin: None,
            condensed: false,
            last_command: None,
            diagnostics: MpcDiagnostics::default(),
        })
    }

    /// The robot model the MPC predicts with.
    pub fn robot(&self) -> &Robot<N, M> {
        &self.robot
    }

    /// The settings.
    pub fn settings(&self) -> &MpcSettings<N, M> {
        &self.settings
    }

    /// The tension limits `(tau_min, tau_max)` the commands respect.
    pub fn tension_limits(&self) -> (&SVector<f64, M>, &SVector<f64, M>) {
        (&self.tension_min, &self.tension_max)
    }

    /// The tabulated coefficients of `E` (see [`crate::prediction`]).
    pub fn coefficients(&self) -> &HorizonCoefficients {
        self.condenser.coefficients()
    }

    /// Number of QP variables `hc m`.
    pub fn qp_dimension(&self) -> usize {
        self.condenser.dimension()
    }

    /// `Hc` of the last condensing (column-major, `hc m x hc m`).
    pub fn qp_hessian(&self) -> &[f64] {
        &self.h
    }

    /// `d` of the last condensing.
    pub fn qp_gradient(&self) -> &[f64] {
        &self.d
    }

    /// The last optimal tension sequence `U = [tau_0; ...; tau_(hc-1)]`, if any.
    pub fn tension_sequence(&self) -> Option<&[f64]> {
        self.has_solution.then_some(&self.u[..])
    }

    /// The linearisation of the last step, if any.
    pub fn linearisation(&self) -> Option<&Linearisation<N, M>> {
        self.lin.as_ref()
    }

    /// Details of the last QP solve.
    pub fn diagnostics(&self) -> &MpcDiagnostics {
        &self.diagnostics
    }

    /// The last command `tau_d`, if a step succeeded since construction or [`Controller::reset`].
    pub fn last_command(&self) -> Option<&SVector<f64, M>> {
        self.last_command.as_ref()
    }

    /// The predicted trajectory `y_1 .. y_hp` of the last step as `(pose, twist)` pairs,
    /// rolled out through the frozen model from the state with the optimal `U` (the last
    /// tension vector held beyond `hc`). Computed on demand; allocation-free. `None` before
    /// the first successful step.
    pub fn predicted_trajectory(&self) -> Option<PredictedTrajectory<'_, N, M>> {
        let lin = self.lin.as_ref()?;
        if !self.has_solution {
            return None;
        }
        Some(PredictedTrajectory {
            lin,
            u: &self.u,
            hc: self.settings.control_horizon,
            hp: self.settings.prediction_horizon,
            k: 0,
            pose: lin.pose,
            twist: lin.twist,
        })
    }

    /// Stage 1 of a step: freezes the model at the state. Fails on a non-finite state or a
    /// model that cannot be evaluated there.
    pub fn linearise(
        &mut self,
        pose: &SVector<f64, N>,
        twist: &SVector<f64, N>,
    ) -> Result<&Linearisation<N, M>, ControlError> {
        self.lin = None;
        self.condensed = false;
        if !all_finite(pose.as_slice()) {
            return Err(ControlError::NonFiniteState { field: "pose" });
        }
        if !all_finite(twist.as_slice()) {
            return Err(ControlError::NonFiniteState { field: "twist" });
        }
        let lin = Linearisation::new(&self.robot, self.settings.dt, pose, twist)
            .map_err(ControlError::Singularity)?;
        let finite = all_finite(lin.bx.as_slice())
            && all_finite(lin.bt.as_slice())
            && all_finite(lin.vx.as_slice())
            && all_finite(lin.vt.as_slice())
            && all_finite(lin.pose_rate.as_slice());
        if !finite {
            return Err(ControlError::NonFiniteOutput { what: "linearisation" });
        }
        Ok(self.lin.insert(lin))
    }

    /// Stage 2: builds `Hc` and `d` for the reference window `y_d1 .. y_dhp` (at least
    /// `hp` samples) and the previous tensions `z`. Needs [`Mpc::linearise`] first.
    pub fn condense(
        &mut self,
        reference: &[TrajectorySample<N>],
        tau_prev: &SVector<f64, M>,
    ) -> Result<(), ControlError> {
        self.condensed = false;
        let Some(lin) = self.lin.as_ref() else {
            return Err(ControlError::InvalidReference {
                reason: "condense called before linearise",
            });
        };
        let hp = self.settings.prediction_horizon;
        if reference.len() < hp {
            return Err(ControlError::InvalidReference {
                reason: "fewer samples than the prediction horizon",
            });
        }
        for s in &reference[..hp] {
            if !all_finite(s.pose.as_slice()) {
                return Err(ControlError::InvalidReference { reason: "non-finite reference pose" });
            }
            if !all_finite(s.twist.as_slice()) {
                return Err(ControlError::InvalidReference {
                    reason: "non-finite reference twist",
                });
            }
        }
        if !all_finite(tau_prev.as_slice()) {
            return Err(ControlError::NonFiniteState { field: "previous tensions" });
        }
        // Hc and d are finite when the linearisation is (checked in `linearise`), short of
        // overflow, which the QP's own input check reports.
        self.condenser.hessian(lin, &mut self.h);
        self.condenser.gradient(lin, reference, tau_prev, &mut self.d);
        // The warm start: the previous U shifted by one block, the last block repeated; or
        // tau_prev throughout (the QP clamps it into the box).
        let hc = self.settings.control_horizon;
        if self.has_solution {
            self.warm[..(hc - 1) * M].copy_from_slice(&self.u[M..]);
            self.warm[(hc - 1) * M..].copy_from_slice(&self.u[(hc - 1) * M..]);
        } else {
            for (i, w) in self.warm.iter_mut().enumerate() {
                *w = tau_prev[i % M];
            }
        }
        self.condensed = true;
        Ok(())
    }

    /// Stage 3: solves the QP and extracts the command. Needs [`Mpc::condense`] first.
    pub fn solve_qp(&mut self) -> Result<ControllerOutput<N, M>, ControlError> {
        let (Some(lin), true) = (self.lin.as_ref(), self.condensed) else {
            return Err(ControlError::InvalidReference {
                reason: "solve_qp called before condense",
            });
        };
        self.condensed = false;
        self.qp.set_problem(&self.h, &self.d, &self.lo, &self.hi).map_err(ControlError::Qp)?;
        let sol = self.qp.resolve(WarmStart::Primal(&self.warm)).map_err(ControlError::Qp)?;
        let x = sol.x();
        if !all_finite(x) {
            return Err(ControlError::NonFiniteOutput { what: "QP solution" });
        }
        let status = match sol.status() {
            Status::Optimal => SolveStatus::Optimal,
            Status::MaxIterations => SolveStatus::MaxIterations,
            Status::Infeasible => SolveStatus::Infeasible,
        };
        let kkt = sol.kkt();
        let kkt_residual =
            kkt.stationarity.max(kkt.feasibility).max(kkt.complementarity).max(kkt.dual_sign);
        let active = sol.active();
        let active_bounds = active.iter().filter(|s| s.is_active()).count();
        let active_first = active[..M].iter().filter(|s| s.is_active()).count();
        self.diagnostics = MpcDiagnostics {
            objective: sol.objective(),
            iterations: sol.iterations(),
            active_bounds,
            active_bounds_first_step: active_first,
            qp_fell_back: sol.fell_back(),
            stationarity: kkt.stationarity,
        };
        self.u.copy_from_slice(x);
        self.has_solution = true;
        // The QP iterate is feasible; the clamp only guards the contract against rounding.
        let tau = SVector::<f64, M>::from_fn(|i, _| {
            self.u[i].clamp(self.tension_min[i], self.tension_max[i])
        });
        let predicted_twist = lin.twist + lin.bt * tau + lin.vt;
        self.last_command = Some(tau);
        Ok(ControllerOutput {
            tensions: tau,
            predicted_twist,
            status,
            iterations: self.diagnostics.iterations,
            kkt_residual,
            limits_active: active_bounds > 0,
            wrench_error: 0.0,
        })
    }

    /// One sampling instant: state `(pose, twist)`, reference window `Y_d` (the samples at
    /// `t + dt .. t + hp dt`; at least `hp`), and `tau_prev` (the `z` of the tension-step
    /// cost). Runs [`Mpc::linearise`], [`Mpc::condense`] and [`Mpc::solve_qp`].
    ///
    /// On error the last command is kept for [`Controller::safe_hold`].
    pub fn solve_step(
        &mut self,
        pose: &SVector<f64, N>,
        twist: &SVector<f64, N>,
        reference: &[TrajectorySample<N>],
        tau_prev: &SVector<f64, M>,
    ) -> Result<ControllerOutput<N, M>, ControlError> {
        self.linearise(pose, twist)?;
        self.condense(reference, tau_prev)?;
        self.solve_qp()
    }
}

#[cfg(feature = "presets")]
impl Mpc<6, 8> {
    /// HRPCable (nominal limits [100, 400] N) with the paper's settings and `dt = 10 ms`.
    pub fn hrpcable() -> Result<Self, SettingsError> {
        let robot = Robot::new(cdpr_model::presets::hrpcable())?;
        Mpc::new(robot, MpcSettings::paper())
    }
}

impl<const N: usize, const M: usize> Controller<N, M> for Mpc<N, M> {
    fn period(&self) -> f64 {
        self.settings.dt
    }

    fn reference_len(&self) -> usize {
        self.settings.prediction_horizon
    }

    fn step(
        &mut self,
        input: &ControllerInput<'_, N, M>,
    ) -> Result<ControllerOutput<N, M>, ControlError> {
        let tau_prev = match (self.settings.previous_tensions, self.last_command) {
            (PreviousTensions::LastCommand, Some(last)) => last,
            _ => input.measured_tensions,
        };
        self.solve_step(&input.pose, &input.twist, input.reference, &tau_prev)
    }

    fn safe_hold(&self) -> SVector<f64, M> {
        // Before the first command, the lowest admissible tensions: the least energy stored
        // in the cables that still keeps every cable taut.
        let last = self.last_command.unwrap_or(self.tension_min);
        SVector::from_fn(|i, _| {
            let v = if last[i].is_finite() { last[i] } else { self.tension_min[i] };
            v.clamp(self.tension_min[i], self.tension_max[i])
        })
    }

    fn reset(&mut self) {
        self.has_solution = false;
        self.lin = None;
        self.condensed = false;
        self.last_command = None;
        self.diagnostics = MpcDiagnostics::default();
    }

    fn name(&self) -> &'static str {
        "mpc"
    }
}

/// The predicted states `y_1 .. y_hp` of the last step, see [`Mpc::predicted_trajectory`].
#[derive(Debug, Clone)]
pub struct PredictedTrajectory<'a, const N: usize, const M: usize> {
    lin: &'a Linearisation<N, M>,
    u: &'a [f64],
    hc: usize,
    hp: usize,
    k: usize,
    pose: SVector<f64, N>,
    twist: SVector<f64, N>,
}

impl<const N: usize, const M: usize> Iterator for PredictedTrajectory<'_, N, M> {
    type Item = (SVector<f64, N>, SVector<f64, N>);

    fn next(&mut self) -> Option<Self::Item> {
        if self.k >= self.hp {
            return None;
        }
        let j = self.k.min(self.hc - 1);
        let tau = SVector::<f64, M>::from_column_slice(&self.u[j * M..(j + 1) * M]);
        (self.pose, self.twist) = self.lin.step(&self.pose, &self.twist, &tau);
        self.k += 1;
        Some((self.pose, self.twist))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.hp - self.k;
        (left, Some(left))
    }
}

impl<const N: usize, const M: usize> ExactSizeIterator for PredictedTrajectory<'_, N, M> {}
