//! Pose and twist estimation from the motor encoders, as in the paper: no external pose
//! measurement.
//!
//! Cable lengths come from the motor angles through the winch model of `cdpr-kinematics`
//! ([`WinchCalibration`]), the pose from its forward kinematics
//! ([`ForwardKinematics::solve`], Gauss-Newton with a Levenberg-Marquardt fallback, warm
//! started from the previous estimate) and the twist from the motor velocities by least
//! squares ([`estimate_twist`], `ldot = -W^T t`).
//!
//! The encoders measure how much cable left the drum, i.e. the *free* length. With
//! [`EstimatorSettings::elastic_compensation`] (default) the measured tension adds the
//! elastic stretch, `l = l0 (1 + tau / EA)`, before the FK; at 200 N on 4 m of HRPCable's
//! rope that is 0.26 mm. The calibration is a homing at a known pose
//! ([`PoseEstimator::calibrate`]).

use cdpr_kinematics::fk::{
    FkSettings, FkStatus, ForwardKinematics, WinchCalibration, estimate_twist,
};
use cdpr_kinematics::ik::KinematicModel;
use cdpr_model::Robot;
use nalgebra::{SMatrix, SVector};

use crate::error::{HwError, Result};

/// Settings of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct EstimatorSettings {
    /// Forward kinematics stopping rules.
    pub fk: FkSettings,
    /// Add the elastic stretch `l0 tau / EA` from the measured tensions.
    pub elastic_compensation: bool,
}

impl Default for EstimatorSettings {
    /// Point-anchor FK with at most 20 iterations per tick (warm started, it needs 2-3)
    /// and a 1e-9 step tolerance (the encoders resolve 72 nm of cable, so smaller steps
    /// only chase noise), elastic compensation on.
    fn default() -> Self {
        EstimatorSettings {
            fk: FkSettings::default().max_iterations(20).step_tolerance(1e-9),
            elastic_compensation: true,
        }
    }
}

impl EstimatorSettings {
    /// Sets the forward kinematics stopping rules.
    pub fn fk(mut self, fk: FkSettings) -> Self {
        self.fk = fk;
        self
    }
    /// Switches the elastic compensation `l0 tau / EA` on or off.
    pub fn elastic_compensation(mut self, on: bool) -> Self {
        self.elastic_compensation = on;
        self
    }
}

/// The estimated state at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate<const N: usize, const M: usize> {
    /// Estimated pose (the previous one when the FK failed).
    pub pose: SVector<f64, N>,
    /// Estimated twist (zero when it could not be computed).
    pub twist: SVector<f64, N>,
    /// The wrench matrix at the estimated pose.
    pub wrench_matrix: SMatrix<f64, N, M>,
    /// FK iterations.
    pub iterations: usize,
    /// FK length residual `|l_meas - l(x)|` (m); infinite when the FK failed.
    pub residual: f64,
    /// FK status; `None` when the solve or the twist failed on its input.
    pub status: Option<FkStatus>,
}

impl<const N: usize, const M: usize> Estimate<N, M> {
    /// Whether the FK found a pose and the twist was computed: converged or stationary,
    /// or out of iterations at a small residual (noisy lengths make the last steps dither
    /// at the noise level; the supervisor bounds the residual separately).
    pub fn converged(&self) -> bool {
        match self.status {
            Some(FkStatus::MaxIterations) => self.residual.is_finite(),
            Some(s) => s.is_converged(),
            None => false,
        }
    }
}

/// Forward kinematics and twist estimation from encoder readings.
#[derive(Debug, Clone)]
pub struct PoseEstimator<const N: usize, const M: usize> {
    fk: ForwardKinematics,
    calibration: Option<WinchCalibration<M>>,
    elastic: bool,
    axial_stiffness: f64,
    last_pose: SVector<f64, N>,
    last_tensions: SVector<f64, M>,
}

impl<const N: usize, const M: usize> PoseEstimator<N, M> {
    /// An uncalibrated estimator for `robot`.
    pub fn new(robot: &Robot<N, M>, settings: &EstimatorSettings) -> Self {
        PoseEstimator {
            fk: ForwardKinematics::with_settings(KinematicModel::Point, settings.fk),
            calibration: None,
            elastic: settings.elastic_compensation,
            axial_stiffness: robot.model().cable_properties.axial_stiffness,
            last_pose: SVector::zeros(),
            last_tensions: SVector::zeros(),
        }
    }

    /// Homing: the platform is at `pose` while the motors read `motor_angles` and the load
    /// pins `tensions`. Fails naming the first cable without a finite tension, or with the
    /// calibration's own error.
    pub fn calibrate(
        &mut self,
        robot: &Robot<N, M>,
        pose: &SVector<f64, N>,
        motor_angles: &SVector<f64, M>,
        tensions: &SVector<f64, M>,
    ) -> Result<()> {
        if let Some(cable) = tensions.iter().position(|t| !t.is_finite()) {
            return Err(HwError::Homing { cable, reason: "non-finite tension" });
        }
        let lengths = robot.lengths(pose);
        let reference = SVector::from_fn(|i, _| lengths[i] / self.stretch_factor(tensions[i]));
        let calibration =
            WinchCalibration::new(robot, reference, *motor_angles).map_err(HwError::Calibration)?;
        self.calibration = Some(calibration);
        self.last_pose = *pose;
        self.last_tensions = *tensions;
        Ok(())
    }

    fn stretch_factor(&self, tension: f64) -> f64 {
        if self.elastic && self.axial_stiffness > 0.0 {
            1.0 + tension.max(0.0) / self.axial_stiffness
        } else {
            1.0
        }
    }

    /// The cable lengths the encoders and tensions imply (m); `None` before calibration.
    pub fn measured_lengths(
        &self,
        motor_angles: &SVector<f64, M>,
        tensions: &SVector<f64, M>,
    ) -> Option<SVector<f64, M>> {
        let c = self.calibration.as_ref()?;
        let free = c.lengths(motor_angles);
        Some(SVector::from_fn(|i, _| {
            let t = if tensions[i].is_finite() { tensions[i] } else { self.last_tensions[i] };
            free[i] * self.stretch_factor(t)
        }))
    }

    /// The estimate for one tick. Never fails: a failed solve keeps the previous pose and
    /// reports `status: None` (the supervisor acts on it).
    pub fn estimate(
        &mut self,
        robot: &Robot<N, M>,
        motor_angles: &SVector<f64, M>,
        motor_velocities: &SVector<f64, M>,
        tensions: &SVector<f64, M>,
    ) -> Estimate<N, M> {
        let failed = |pose: SVector<f64, N>| Estimate {
            pose,
            twist: SVector::zeros(),
            wrench_matrix: robot.wrench_matrix(&pose),
            iterations: 0,
            residual: f64::INFINITY,
            status: None,
        };
        let (Some(calibration), Some(lengths)) =
            (self.calibration, self.measured_lengths(motor_angles, tensions))
        else {
            return failed(self.last_pose);
        };
        for i in 0..M {
            if tensions[i].is_finite() {
                self.last_tensions[i] = tensions[i];
            }
        }
        let Ok(sol) = self.fk.solve(robot, &lengths, &self.last_pose) else {
            return failed(self.last_pose);
        };
        if !sol.pose.iter().all(|v| v.is_finite()) {
            return failed(self.last_pose);
        }
        let rates = calibration.length_rates(motor_velocities);
        let Ok(twist) = estimate_twist(robot, KinematicModel::Point, &sol.pose, &rates) else {
            return failed(sol.pose);
        };
        if sol.status.is_converged() {
            self.last_pose = sol.pose;
        }
        Estimate {
            pose: sol.pose,
            twist,
            wrench_matrix: robot.wrench_matrix(&sol.pose),
            iterations: sol.iterations,
            residual: sol.residual,
            status: Some(sol.status),
        }
    }
}
