//! The inner cable-tension loop of the paper (section III-B, [docs/tension-loop.md](https://github.com/cdpr-rs/cdpr/blob/main/docs/tension-loop.md)).
//!
//! Per cable, at the loop rate (default 1 kHz):
//!
//! ```text
//! qdot_d = P (tau_d - tau) + I integral(tau_d - tau) dt + qdot_ff,   qdot_ff = (N_g / r_d) W^T t_MPC
//! ```
//!
//! with `q` the motor angle, positive winding cable in, so that a positive `qdot` shortens
//! the free length and raises the tension of a taut cable (the loop's sign). The
//! feedforward is the inverse differential kinematics `qdot = -(N_g / r_d) ldot`,
//! `ldot = -W^T t`, of the twist the MPC predicts.
//!
//! Anti-windup is by conditional integration: the integrator does not move while the output
//! is saturated at the motor speed limit and the error pushes further into saturation; its
//! contribution is also bounded by the speed limit. The output is always finite and within
//! the speed limit: a non-finite error or feedforward contributes zero.
//!
//! # Tuning (HRPCable, simulated plant of `cdpr-sim`)
//!
//! Measured with `cargo run --release -p cdpr-sim --example tension_tuning`: a +30 N step
//! (largest cable) in the null space of `W`, so that the platform stays put and only the
//! internal force changes, noise-free load pins, 1 ms actuation delay, 2 ms motor
//! velocity lag, at the start pose (0, 0, 1) m and at (1.5, 0, 0.9) m, where the
//! pick-and-place has its shortest, stiffest cable (2.58 m).
//!
//! | P ((rad/s)/N) | I ((rad/s)/(N s)) | t 2 % (ms) | t 5 % (ms) | overshoot | at (1.5, 0, 0.9): t 2 %, overshoot |
//! |---|---|---|---|---|---|
//! | 0.04 | 0.75 (starting proposal) | 129 | 92 | 12.6 % | 124 ms, 12.0 % |
//! | 0.04 | 0 | 37 | 29 | 0.0 % | 36 ms, 0.6 % |
//! | 0.08 | 0 | 16 | 12 | 0.8 % | 16 ms, 2.4 % |
//! | 0.08 | 0.75 | 107 | 10 | 4.1 % | 97 ms, 4.8 % |
//! | **0.08** | **3** (default) | **63** | **44** | **13.4 %** | 61 ms, 12.7 % |
//! | 0.12 | 0 | 7 | 5 | 0.9 % | 12 ms, 4.4 % |
//! | 0.16 | 0 | 7 | 6 | 9.2 % | 13 ms, 21.8 % |
//! | 0.20 | 0 | 10 | 9 | 22.2 % | 19 ms, 42.4 % |
//!
//! How the default was chosen. The loop gain of one cable is
//! `P (EA / l0) (r_d / N_g)` (1/s): 186 rad/s at 4 m, 290 rad/s at 2.58 m with P = 0.08.
//! Above P = 0.12 the delay and the motor lag eat the phase margin at the stiff pose
//! (21.8 % overshoot at 0.16, 42 % at 0.2, P only), so P = 0.08 keeps a factor of two
//! from there. The integral removes the steady tension error the feedforward leaves
//! during motion; its zero `I / P = 37.5 rad/s` sits a fifth of the crossover below it,
//! which costs a 13 % overshoot on a pure step (the MPC never asks for steps: it
//! penalises `du`) and gave the smallest pick-and-place error of the rows tried with the
//! MPC (6.1 mm against 8.3 mm for the
//! [starting proposal](https://github.com/cdpr-rs/cdpr/blob/main/docs/tension-loop.md#starting-proposal); the MPC dominates the rest).
//! [`TUNED_SETTLING_TIME`] is checked by the test
//! `tension_step_settles_within_the_documented_time`.
//!
//! The gains are per motor, equal for all cables: a cable's loop gain scales with
//! `1 / l0`, so the shortest cable of a workspace sets the upper bound on P.

use cdpr_model::{Robot, Winch};
use nalgebra::{SMatrix, SVector};

use crate::error::{Result, non_negative, positive};

/// The 2 % settling time (s) of a +30 N null-space tension step with the default gains on
/// the default simulated HRPCable at (0, 0, 1) m: 63 ms measured, 65 ms documented
/// (see the module docs; checked by a test).
pub const TUNED_SETTLING_TIME: f64 = 0.065;

/// Gains, rate and limits of the tension loop.
///
/// ```
/// let fast = cdpr_hw::TensionLoopSettings::default().proportional(0.12).integral(0.0);
/// assert_eq!((fast.proportional, fast.rate), (0.12, 1000.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct TensionLoopSettings {
    /// Proportional gain P ((rad/s)/N at the motor).
    pub proportional: f64,
    /// Integral gain I ((rad/s)/(N s) at the motor).
    pub integral: f64,
    /// Loop rate (Hz).
    pub rate: f64,
    /// Motor speed limit (rad/s); `None` takes the winch's.
    pub speed_limit: Option<f64>,
    /// Whether to add the feedforward `(N_g / r_d) W^T t_MPC`.
    pub feedforward: bool,
}

impl Default for TensionLoopSettings {
    /// The tuned gains P = 0.08 (rad/s)/N, I = 3 (rad/s)/(N s) (module docs), 1 kHz, the
    /// winch's speed limit, feedforward on.
    fn default() -> Self {
        TensionLoopSettings {
            proportional: 0.08,
            integral: 3.0,
            rate: 1000.0,
            speed_limit: None,
            feedforward: true,
        }
    }
}

/// HRPCable's data the tension-loop rule [`TensionLoopSettings::for_robot`] is normalised
/// by (`docs/hrpcable.md`, winch and cable; written as numbers, not read from the preset).
pub mod hrpcable {
    /// The tuned proportional gain ((rad/s)/N, module docs).
    pub const PROPORTIONAL: f64 = 0.08;
    /// The tuned integral gain ((rad/s)/(N s)): `I / P = 37.5 rad/s`.
    pub const INTEGRAL: f64 = 3.0;
    /// The loop rate the gains were tuned at (Hz).
    pub const RATE: f64 = 1000.0;
    /// Gear ratio `N_g`.
    pub const GEAR_RATIO: f64 = 25.0;
    /// Drum radius `r_d` (m).
    pub const DRUM_RADIUS: f64 = 0.075;
    /// Axial stiffness `EA` (N): 1.1e11 Pa x pi (3 mm)^2, the nominal area of a 6 mm rope,
    /// as the preset writes it.
    pub const AXIAL_STIFFNESS: f64 = 3_110_176.727_053_895_6;
    /// The reference cable length (m): the smallest extent of the anchor box, the height
    /// between the highest drawing point (a_5, 3.0206 m) and the lowest (a_2, 0.2429 m).
    pub const REFERENCE_LENGTH: f64 = 3.0206 - 0.2429;
}

impl TensionLoopSettings {
    /// The loop gain `P (EA / l_ref) (r_d / N_g)` (rad/s) the default gains give one
    /// cable of length `l_ref` (m) on `winch` with axial stiffness `axial_stiffness` (N).
    pub fn loop_gain(&self, winch: &Winch, axial_stiffness: f64, l_ref: f64) -> f64 {
        self.proportional * (axial_stiffness / l_ref) * (winch.drum_radius / winch.gear_ratio)
    }

    /// The gains for `robot` at the default rate of 1 kHz:
    /// [`TensionLoopSettings::for_robot_at_rate`].
    pub fn for_robot<const N: usize, const M: usize>(robot: &Robot<N, M>) -> Self {
        Self::for_robot_at_rate(robot, hrpcable::RATE)
    }

    /// The gains for `robot` at the loop rate `rate` (Hz) (`docs/tension-loop.md`, gains
    /// for any robot): the proportional gain that gives one cable of the reference length
    /// `l_ref` the loop gain HRPCable's tuned gains give it,
    ///
    /// ```text
    /// P = P_H (l_ref / l_ref,H) (N_g / N_g,H) (EA_H / EA) (r_d,H / r_d) min(1, rate / rate_H)
    /// I = I_H P / P_H                       (the PI zero I / P = 37.5 rad/s scales with P)
    /// ```
    ///
    /// `l_ref` is the smallest extent of the box of the cable anchors, flat directions left
    /// out ([`RobotModel::anchor_box_smallest_extent`](cdpr_model::RobotModel::anchor_box_smallest_extent)): a cable's loop gain grows as `1 / l0`, and the
    /// shortest cables of a workspace scale with the frame (HRPCable: `l_ref` = 2.78 m,
    /// loop gain 269 rad/s; the pick-and-place path's shortest cable, 2.58 m, has 290
    /// rad/s). `_H` are [HRPCable's values](hrpcable), so HRPCable gets `P = 0.08`,
    /// `I = 3` exactly. The crossover is kept below the rate the gains were tuned at,
    /// scaled down with a slower loop: the loop acts one period late, and the phase that
    /// delay costs at the crossover, `omega_c / rate`, is kept; a faster loop keeps
    /// HRPCable's crossover, which the drives' velocity lag (not the period) then bounds.
    /// The other fields are [`Default`]'s, with `rate`.
    pub fn for_robot_at_rate<const N: usize, const M: usize>(
        robot: &Robot<N, M>,
        rate: f64,
    ) -> Self {
        let model = robot.model();
        let winch = &model.winch;
        let l_ref = robot.model().anchor_box_smallest_extent();
        // Ratios, each exactly 1 on HRPCable at 1 kHz.
        let scale = (l_ref / hrpcable::REFERENCE_LENGTH)
            * (winch.gear_ratio / hrpcable::GEAR_RATIO)
            * (hrpcable::AXIAL_STIFFNESS / model.cable_properties.axial_stiffness)
            * (hrpcable::DRUM_RADIUS / winch.drum_radius)
            * (rate / hrpcable::RATE).min(1.0);
        TensionLoopSettings {
            proportional: hrpcable::PROPORTIONAL * scale,
            integral: hrpcable::INTEGRAL * scale,
            rate,
            ..TensionLoopSettings::default()
        }
    }

    /// Sets the proportional gain P ((rad/s)/N).
    pub fn proportional(mut self, gain: f64) -> Self {
        self.proportional = gain;
        self
    }
    /// Sets the integral gain I ((rad/s)/(N s)).
    pub fn integral(mut self, gain: f64) -> Self {
        self.integral = gain;
        self
    }
    /// Sets the loop rate (Hz), which is the runner's tick rate.
    pub fn rate(mut self, hz: f64) -> Self {
        self.rate = hz;
        self
    }
    /// Sets the motor speed limit (rad/s); `None` takes the winch's.
    pub fn speed_limit(mut self, limit: Option<f64>) -> Self {
        self.speed_limit = limit;
        self
    }
    /// Switches the feedforward `(N_g / r_d) W^T t_MPC` on or off.
    pub fn feedforward(mut self, on: bool) -> Self {
        self.feedforward = on;
        self
    }
}

/// The per-cable PI tension controller with velocity feedforward.
#[derive(Debug, Clone)]
pub struct TensionLoop<const N: usize, const M: usize> {
    proportional: f64,
    integral_gain: f64,
    period: f64,
    speed_limit: f64,
    feedforward_gain: f64,
    feedforward: bool,
    integral: SVector<f64, M>,
}

impl<const N: usize, const M: usize> TensionLoop<N, M> {
    /// A loop for cables wound on `winch`. Fails naming the gain, rate or limit that is
    /// not finite and positive (gains may be zero).
    pub fn new(config: &TensionLoopSettings, winch: &Winch) -> Result<Self> {
        let proportional = non_negative("tension_loop.proportional", config.proportional)?;
        let integral_gain = non_negative("tension_loop.integral", config.integral)?;
        let rate = positive("tension_loop.rate", config.rate)?;
        let speed_limit = positive(
            "tension_loop.speed_limit",
            config.speed_limit.unwrap_or(winch.motor_speed_limit),
        )?;
        Ok(TensionLoop {
            proportional,
            integral_gain,
            period: 1.0 / rate,
            speed_limit,
            feedforward_gain: winch.gear_ratio / winch.drum_radius,
            feedforward: config.feedforward,
            integral: SVector::zeros(),
        })
    }

    /// The loop period (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The motor speed limit the output is clamped to (rad/s).
    pub fn speed_limit(&self) -> f64 {
        self.speed_limit
    }

    /// The feedforward motor velocities `(N_g / r_d) W^T t` (rad/s).
    pub fn feedforward(
        &self,
        wrench_matrix: &SMatrix<f64, N, M>,
        twist: &SVector<f64, N>,
    ) -> SVector<f64, M> {
        wrench_matrix.tr_mul(twist) * self.feedforward_gain
    }

    /// One loop period: the motor velocity commands (rad/s), finite and within the speed
    /// limit, from the desired and measured tensions, the wrench matrix at the estimated
    /// pose and the twist predicted by the outer controller.
    pub fn update(
        &mut self,
        desired: &SVector<f64, M>,
        measured: &SVector<f64, M>,
        wrench_matrix: &SMatrix<f64, N, M>,
        predicted_twist: &SVector<f64, N>,
    ) -> SVector<f64, M> {
        let ff = if self.feedforward {
            self.feedforward(wrench_matrix, predicted_twist)
        } else {
            SVector::zeros()
        };
        let vmax = self.speed_limit;
        let mut out = SVector::<f64, M>::zeros();
        for i in 0..M {
            let e = desired[i] - measured[i];
            let e = if e.is_finite() { e } else { 0.0 };
            let f = if ff[i].is_finite() { ff[i] } else { 0.0 };
            let candidate =
                (self.integral[i] + self.integral_gain * e * self.period).clamp(-vmax, vmax);
            let unsaturated = self.proportional * e + candidate + f;
            // Conditional integration: freeze while saturated in the direction of the error.
            let winding_up = unsaturated.abs() > vmax && unsaturated.signum() == e.signum();
            if !winding_up {
                self.integral[i] = candidate;
            }
            let u = self.proportional * e + self.integral[i] + f;
            out[i] = if u.is_finite() { u.clamp(-vmax, vmax) } else { 0.0 };
        }
        out
    }

    /// The integrator states (rad/s).
    pub fn integral(&self) -> &SVector<f64, M> {
        &self.integral
    }

    /// Clears the integrators.
    pub fn reset(&mut self) {
        self.integral = SVector::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVector;

    fn winch() -> Winch {
        Winch { drum_radius: 0.075, gear_ratio: 25.0, motor_speed_limit: 600.0, ..Winch::default() }
    }

    #[test]
    fn pi_law_matches_hand_computation() {
        let cfg =
            TensionLoopSettings::default().proportional(0.04).integral(0.75).feedforward(false);
        let mut l = TensionLoop::<1, 2>::new(&cfg, &winch()).unwrap();
        let w = SMatrix::<f64, 1, 2>::new(1.0, -1.0);
        let tau_d = SVector::<f64, 2>::new(150.0, 100.0);
        let tau = SVector::<f64, 2>::new(140.0, 110.0);
        let t = SVector::<f64, 1>::new(0.0);
        let u1 = l.update(&tau_d, &tau, &w, &t);
        // e = (10, -10): P e + I e dt = 0.4 + 0.0075 per cable.
        assert!((u1[0] - (0.04 * 10.0 + 0.75 * 10.0 * 1e-3)).abs() < 1e-15);
        assert!((u1[1] + (0.04 * 10.0 + 0.75 * 10.0 * 1e-3)).abs() < 1e-15);
        let u2 = l.update(&tau_d, &tau, &w, &t);
        assert!((u2[0] - (0.4 + 2.0 * 0.0075)).abs() < 1e-15);
    }

    #[test]
    fn feedforward_is_inverse_differential_kinematics() {
        let mut l = TensionLoop::<1, 2>::new(&TensionLoopSettings::default(), &winch()).unwrap();
        // One translational DOF, cable 1 pulls +x (u = +1), cable 2 pulls -x.
        let w = SMatrix::<f64, 1, 2>::new(1.0, -1.0);
        let t = SVector::<f64, 1>::new(0.1); // moving +x at 0.1 m/s
        let tau = SVector::<f64, 2>::new(100.0, 100.0);
        let u = l.update(&tau, &tau, &w, &t);
        // Cable 1 shortens at 0.1 m/s: the drum winds in at 0.1 / 0.075 rad/s, the motor 25
        // times faster; cable 2 pays out as fast.
        assert!((u[0] - 0.1 / 0.075 * 25.0).abs() < 1e-12);
        assert!((u[1] + 0.1 / 0.075 * 25.0).abs() < 1e-12);
    }

    #[test]
    fn anti_windup_and_saturation_and_non_finite_inputs() {
        let mut l = TensionLoop::<1, 1>::new(&TensionLoopSettings::default(), &winch()).unwrap();
        let w = SMatrix::<f64, 1, 1>::new(1.0);
        let z = SVector::<f64, 1>::zeros();
        // A huge error saturates at once; the integrator must not keep growing.
        for _ in 0..10_000 {
            let u = l.update(&SVector::from([1e6]), &SVector::from([0.0]), &w, &z);
            assert_eq!(u[0], 600.0);
        }
        assert!(l.integral()[0].abs() <= 600.0);
        let frozen = l.integral()[0];
        let _ = l.update(&SVector::from([1e6]), &SVector::from([0.0]), &w, &z);
        assert_eq!(l.integral()[0], frozen);
        // When the error reverses, the output leaves saturation within a few periods
        // (no long wind-down as with an unbounded integrator).
        let mut left = None;
        for k in 0..100 {
            let u = l.update(&SVector::from([0.0]), &SVector::from([50.0]), &w, &z);
            if u[0] < 600.0 {
                left = Some(k);
                break;
            }
        }
        assert!(left.is_some());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let u =
                l.update(&SVector::from([bad]), &SVector::from([0.0]), &w, &SVector::from([bad]));
            assert!(u[0].is_finite() && u[0].abs() <= 600.0);
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
    }

    fn hrpcable() -> Robot<6, 8> {
        Robot::new(cdpr_model::presets::hrpcable()).unwrap()
    }

    #[test]
    fn for_robot_gives_the_tuned_gains_on_hrpcable() {
        let s = TensionLoopSettings::for_robot(&hrpcable());
        assert!(close(s.proportional, 0.08) && close(s.integral, 3.0), "{s:?}");
        // Exactly: every ratio of the rule is 1 on HRPCable.
        assert_eq!(s, TensionLoopSettings::default());
        // The documented loop gains: 269 rad/s at l_ref = 2.7777 m, 290 rad/s at the
        // pick-and-place path's 2.58 m, from P (EA / l) (r_d / N_g) typed in.
        let ea = 1.1e11 * core::f64::consts::PI * 0.003 * 0.003;
        let at = |l: f64| 0.08 * ea / l * 0.075 / 25.0;
        assert!((at(2.7777) - 268.8).abs() < 0.1 && (at(2.58) - 289.4).abs() < 0.1);
        let model = cdpr_model::presets::hrpcable();
        let gain = s.loop_gain(&model.winch, model.cable_properties.axial_stiffness, 2.7777);
        assert!((gain - at(2.7777)).abs() < 1e-9, "{gain}");
    }

    #[test]
    fn gains_scale_with_frame_winch_cable_and_rate() {
        let base = TensionLoopSettings::for_robot(&hrpcable());
        let scaled = |f: &dyn Fn(&mut cdpr_model::RobotModel)| {
            let mut m = cdpr_model::presets::hrpcable();
            m.platform.shape = None;
            f(&mut m);
            TensionLoopSettings::for_robot(&Robot::<6, 8>::new(m).unwrap())
        };
        // Twice the frame: cables twice as long, half as stiff, twice the gain.
        let s = scaled(&|m| m.cables.iter_mut().for_each(|c| c.anchor *= 2.0));
        assert!(close(s.proportional, 2.0 * base.proportional));
        assert!(close(s.integral, 2.0 * base.integral));
        // Twice the gear ratio: a newton of error asks for half the cable speed per motor
        // rad/s, so twice the gain; twice the drum radius or EA: half.
        let s = scaled(&|m| m.winch.gear_ratio *= 2.0);
        assert!(close(s.proportional, 0.16));
        let s = scaled(&|m| m.winch.drum_radius *= 2.0);
        assert!(close(s.proportional, 0.04));
        let s = scaled(&|m| m.cable_properties.axial_stiffness *= 2.0);
        assert!(close(s.proportional, 0.04) && close(s.integral, 1.5));
        // A 500 Hz loop halves the crossover; a 2 kHz loop keeps it.
        let slow = TensionLoopSettings::for_robot_at_rate(&hrpcable(), 500.0);
        assert!(close(slow.proportional, 0.04) && slow.rate == 500.0);
        let fast = TensionLoopSettings::for_robot_at_rate(&hrpcable(), 2000.0);
        assert!(close(fast.proportional, 0.08) && fast.rate == 2000.0);
        // The loop gain at the reference length stays HRPCable's on every robot.
        let planar = Robot::<3, 4>::new(cdpr_model::presets::planar4()).unwrap();
        let p = TensionLoopSettings::for_robot(&planar);
        let m = planar.model();
        let l_ref = 2.1; // the KNTU frame's y extent, 2 x 1.05 m
        let model = cdpr_model::presets::hrpcable();
        let reference =
            base.loop_gain(&model.winch, model.cable_properties.axial_stiffness, 2.7777);
        assert!(close(p.loop_gain(&m.winch, m.cable_properties.axial_stiffness, l_ref), reference));
    }

    #[test]
    fn rejects_bad_configuration() {
        let bad = TensionLoopSettings::default().rate(0.0);
        let e = TensionLoop::<1, 1>::new(&bad, &winch()).unwrap_err();
        assert!(e.to_string().contains("tension_loop.rate"), "{e}");
        let bad = TensionLoopSettings::default().proportional(f64::NAN);
        assert!(TensionLoop::<1, 1>::new(&bad, &winch()).is_err());
    }
}
