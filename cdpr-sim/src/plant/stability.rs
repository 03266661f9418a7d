//! The integrator's stability: the stiffest cable-platform mode, the largest step at which
//! semi-implicit Euler with the cables' explicit damping stays stable, and the step the
//! plant takes from them.
//!
//! # The bound
//!
//! Linearised about a state with every cable taut and the motors held, the platform is
//! `M tdot = -K dx - C t` with the cable stiffness `K = W diag(EA / l0_i) W^T` and the
//! cable damping `C = W diag(D / l0_i) W^T` (`D` the specific damping). Both come from the
//! same per-cable factor `1 / l0_i`, so `C = beta K` with `beta = D / EA` (s): the damping
//! is stiffness-proportional and the modes decouple. A mode of angular frequency `omega`
//! has the damping rate `gamma = beta omega^2`.
//!
//! One step of the plant on that mode (the acceleration, damping included, at the current
//! state; then the position with the new velocity) is
//! `v' = (1 - h gamma) v - h omega^2 x`, `x' = x + h v'`: a linear map with trace
//! `2 - h gamma - h^2 omega^2` and determinant `1 - h gamma`. Both roots lie inside the
//! unit circle (Jury's test) exactly when `h^2 omega^2 + 2 h gamma < 4`, that is
//!
//! `h < h_max = 2 / (gamma / 2 + sqrt(omega^2 + gamma^2 / 4))`,
//!
//! which is `2 / omega` without damping and `2 / gamma` when the damping dominates. It
//! falls as `omega` grows, so the stiffest mode sets it. On stiff, short cables and a light
//! platform the damping term is the one that binds: it is why a fixed step of 0.1 ms
//! diverges there within milliseconds.
//!
//! The motors add no bound: the drives are velocity loops whose first-order lag is
//! integrated exactly (`1 - exp(-h / tau)`, stable at any step), and the tensions do not
//! act back on them. Neglected: the geometric stiffness of the tensions (`tau_i / l_i`
//! against `EA / l_i`, that is `tau / EA`, below 1 % up to ten times the tension limits of
//! a steel rope) and the change of the mode between checks; the safety factor covers both.

use cdpr_kinematics::modes::{reduced_stiffness, symmetric_eigenvalue_range};
use cdpr_model::Robot;
use nalgebra::SVector;

/// The step the plant never exceeds on its own (s): the historical fixed step, which keeps
/// every run on a robot whose bound lies above it (HRPCable) identical.
pub const MAX_STEP: f64 = 1e-4;

/// The share of the stability bound the plant's own step takes: half. At
/// `h = h_max / 2` a cable may shorten to about half its length (the stiffness doubles)
/// before the bound is reached, and the stiffest mode's discrete frequency is off by less
/// than 5 % (`2 asin(omega h / 2) / h` at `omega h = 1`) where the slower, controlled modes
/// are far more accurate.
pub const STEP_SAFETY_FACTOR: f64 = 0.5;

/// The smallest step the plant accepts (s): 1e4 sub-steps per millisecond of simulated
/// time (one 1 kHz tick). At about a microsecond of wall time per sub-step, a smaller step
/// would take more than ten seconds per simulated second: a run that looks hung.
pub const MIN_STEP: f64 = 1e-7;

/// The physical bound on a cable's tension, in multiples of the largest tension limit of
/// the model: a tension beyond it is a plant that diverged, not a load.
pub const TENSION_BOUND_FACTOR: f64 = 10.0;

/// The largest stable step `h_max = 2 / (gamma / 2 + sqrt(omega^2 + gamma^2 / 4))` (s) of
/// the plant's semi-implicit Euler scheme on a mode of squared angular frequency
/// `omega_squared` (rad^2/s^2) and damping rate `gamma` (1/s), from the module's analysis.
/// Infinite for a mode of no stiffness and no damping.
pub fn stable_step_bound(omega_squared: f64, damping_rate: f64) -> f64 {
    let half_gamma = 0.5 * damping_rate.max(0.0);
    let omega_squared = omega_squared.max(0.0);
    2.0 / (half_gamma + (omega_squared + half_gamma * half_gamma).sqrt())
}

/// `omega_max^2`: the largest eigenvalue of `M^-1 W diag(k) W^T` at `pose`, the cables'
/// stiffnesses `k` (N/m) acting on the platform through `dl = -W^T dx` (in the symmetric
/// form `L^-1 K L^-T`, `M = L L^T`). With `quick`, a first try with the trace (an upper
/// bound, at most `N` times too large) that is returned when it already gives
/// `stable_step_bound >= step`, saving the eigenvalues on the real-time path. NaN when the
/// mass matrix is not positive definite or the state is not finite.
pub(crate) fn stiffest_mode_squared<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    stiffness: &SVector<f64, M>,
    quick: Option<(f64, f64)>,
) -> f64 {
    let Some(sym) = reduced_stiffness(robot, pose, stiffness) else { return f64::NAN };
    if let Some((step, damping_time)) = quick {
        let trace = sym.trace();
        if stable_step_bound(trace, damping_time * trace) >= step {
            return trace;
        }
    }
    symmetric_eigenvalue_range(&sym).1.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    /// The spectral radius of one step of the scheme on a mode, by the 2x2 eigenvalues.
    fn spectral_radius(h: f64, omega_squared: f64, gamma: f64) -> f64 {
        // [x, v] -> [x + h v', v'] with v' = (1 - h gamma) v - h omega^2 x.
        let a = Matrix2::new(
            1.0 - h * h * omega_squared,
            h * (1.0 - h * gamma),
            -h * omega_squared,
            1.0 - h * gamma,
        );
        let (tr, det) = (a.trace(), a.determinant());
        let disc = tr * tr - 4.0 * det;
        if disc >= 0.0 {
            let r = disc.sqrt();
            (0.5 * (tr + r)).abs().max((0.5 * (tr - r)).abs())
        } else {
            det.sqrt()
        }
    }

    #[test]
    fn the_bound_is_where_the_scheme_turns_unstable() {
        for (omega, beta) in [(479.0, 2e-3), (1e4, 2e-3), (1e4, 0.0), (100.0, 1e-5), (3e3, 1e-1)] {
            let omega_squared: f64 = omega * omega;
            let gamma = beta * omega_squared;
            let h = stable_step_bound(omega_squared, gamma);
            let inside = spectral_radius(0.999 * h, omega_squared, gamma);
            let outside = spectral_radius(1.001 * h, omega_squared, gamma);
            // Undamped, the symplectic scheme is marginally stable inside: |z| = 1.
            let stable = if beta > 0.0 { inside < 1.0 } else { inside <= 1.0 + 1e-12 };
            assert!(
                stable && outside > 1.0 + 1e-6,
                "omega {omega}, beta {beta}: {inside} {outside}"
            );
        }
        assert_eq!(stable_step_bound(0.0, 0.0), f64::INFINITY);
        assert!((stable_step_bound(4.0, 0.0) - 1.0).abs() < 1e-15, "2 / omega undamped");
    }
}
