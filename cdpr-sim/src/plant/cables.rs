//! The cables: massless, elastic, unilateral, their free lengths set by the winches and by
//! any cable slipped off a drum.

use cdpr_model::Robot;
use nalgebra::{Matrix3, SVector, Vector3};

/// The shortest free length the model keeps: a winch wound past its cable's end would
/// otherwise give `l0 <= 0`.
const MIN_FREE_LENGTH: f64 = 1e-3;

/// Free lengths, tensions and the wrench they put on the platform.
#[derive(Debug, Clone)]
pub(crate) struct Cables<const N: usize, const M: usize> {
    /// Free length at motor angle 0 (m).
    free_length_ref: SVector<f64, M>,
    /// Cable slipped off each drum (m).
    payout: SVector<f64, M>,
    /// `r_d / N_g`: cable per motor radian (m/rad).
    pub(crate) length_per_angle: f64,
    /// `EA` (N).
    pub(crate) axial_stiffness: f64,
    /// Specific damping `D` (N s): `c_i = D / l0_i`.
    damping: f64,
    /// At the last update.
    pub(crate) lengths: SVector<f64, M>,
    pub(crate) tensions: SVector<f64, M>,
    pub(crate) wrench: SVector<f64, N>,
}

impl<const N: usize, const M: usize> Cables<N, M> {
    /// Cables whose free lengths at motor angle 0 are `free_length_ref`.
    pub(crate) fn new(
        free_length_ref: SVector<f64, M>,
        length_per_angle: f64,
        axial_stiffness: f64,
        damping: f64,
    ) -> Self {
        Cables {
            free_length_ref,
            payout: SVector::zeros(),
            length_per_angle,
            axial_stiffness,
            damping,
            lengths: SVector::zeros(),
            tensions: SVector::zeros(),
            wrench: SVector::zeros(),
        }
    }

    /// The free length of cable `i` at motor angle `q`: `l0_ref - (r_d / N_g) q + payout`.
    pub(crate) fn free_length(&self, i: usize, q: f64) -> f64 {
        (self.free_length_ref[i] - self.length_per_angle * q + self.payout[i]).max(MIN_FREE_LENGTH)
    }

    /// `payout` metres of cable `i` slip off its drum.
    pub(crate) fn slip(&mut self, i: usize, payout: f64) {
        self.payout[i] += payout;
    }

    /// The tension law of cable `i` at `length` (m) and `length_rate` (m/s) with its motor
    /// at angle `q` and velocity `qdot`: `max(0, (EA s + D (ldot - l0dot)) / l0)` with the
    /// stretch `s = l - l0` when taut (`s > 0`), 0 when slack.
    pub(crate) fn tension(
        &self,
        i: usize,
        length: f64,
        length_rate: f64,
        q: f64,
        qdot: f64,
    ) -> f64 {
        let l0 = self.free_length(i, q);
        let stretch = length - l0;
        if stretch > 0.0 {
            let free_rate = -self.length_per_angle * qdot;
            ((self.axial_stiffness * stretch + self.damping * (length_rate - free_rate)) / l0)
                .max(0.0)
        } else {
            0.0
        }
    }

    /// Lengths, tensions and the cable wrench with the platform at `position`, `rotation`
    /// and `twist` (pattern layout), the motors at `angles` and `velocities`.
    pub(crate) fn update(
        &mut self,
        robot: &Robot<N, M>,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        twist: &SVector<f64, N>,
        angles: &SVector<f64, M>,
        velocities: &SVector<f64, M>,
    ) {
        let spatial = robot.embed(twist);
        let v = Vector3::new(spatial[0], spatial[1], spatial[2]);
        let omega = Vector3::new(spatial[3], spatial[4], spatial[5]);
        let anchors = robot.anchors();
        let attachments = robot.attachments();
        let mut rotated = SVector::<Vector3<f64>, M>::from_element(Vector3::zeros());
        let mut units = SVector::<Vector3<f64>, M>::from_element(Vector3::zeros());
        for i in 0..M {
            let rb = rotation * attachments[i];
            let cable = anchors[i] - position - rb;
            let length = cable.norm();
            let u = if length > 0.0 { cable * (1.0 / length) } else { Vector3::zeros() };
            rotated[i] = rb;
            units[i] = u;
            self.lengths[i] = length;
            let length_rate = -u.dot(&(v + omega.cross(&rb)));
            self.tensions[i] = self.tension(i, length, length_rate, angles[i], velocities[i]);
        }
        self.wrench = robot.wrench_matrix_from(&rotated, &units) * self.tensions;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdpr_model::presets;

    const EA: f64 = 1.0e5;
    const D: f64 = 50.0;

    fn cables() -> Cables<6, 8> {
        Cables::new(SVector::repeat(4.0), 0.003, EA, D)
    }

    #[test]
    fn a_taut_cable_is_a_damped_spring_on_its_free_length() {
        let c = cables();
        // Motor at 10 rad: 3 cm wound in, l0 = 3.97 m; 2 mm stretch at rest.
        let l0 = 4.0 - 0.03;
        let t = c.tension(0, l0 + 2e-3, 0.0, 10.0, 0.0);
        assert!((t - EA * 2e-3 / l0).abs() < 1e-9, "{t}");
        // Winding in at 5 rad/s shortens l0 at 15 mm/s: the damper adds D * 0.015 / l0.
        let t = c.tension(0, l0 + 2e-3, 0.0, 10.0, 5.0);
        assert!((t - (EA * 2e-3 + D * 0.015) / l0).abs() < 1e-9, "{t}");
        // The platform moving away lengthens the cable at 1 cm/s.
        let t = c.tension(0, l0 + 2e-3, 0.01, 10.0, 0.0);
        assert!((t - (EA * 2e-3 + D * 0.01) / l0).abs() < 1e-9, "{t}");
    }

    #[test]
    fn a_cable_pushes_never_and_a_slack_one_carries_nothing() {
        let mut c = cables();
        assert_eq!(c.tension(1, 3.999, 0.0, 0.0, 0.0), 0.0, "shorter than l0: slack");
        assert_eq!(c.tension(1, 4.0, 0.0, 0.0, 0.0), 0.0, "exactly l0: no stretch");
        // Taut, but shortening so fast that the damper would push: clamped at 0.
        assert_eq!(c.tension(1, 4.0 + 1e-6, -10.0, 0.0, 0.0), 0.0);
        // 5 cm slipped off the drum: the same length is now slack.
        assert!(c.tension(2, 4.01, 0.0, 0.0, 0.0) > 0.0);
        c.slip(2, 0.05);
        assert_eq!(c.free_length(2, 0.0), 4.05);
        assert_eq!(c.tension(2, 4.01, 0.0, 0.0, 0.0), 0.0);
        // A winch wound past the cable's end keeps the model defined.
        assert_eq!(c.free_length(3, 1e4), MIN_FREE_LENGTH);
    }

    #[test]
    fn update_gives_the_model_lengths_and_the_wrench_w_tau() {
        let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
        let x = SVector::<f64, 6>::new(0.2, -0.1, 1.1, 0.05, -0.02, 0.1);
        let frame = robot.frame(&x);
        let lengths = robot.lengths(&x);
        // Free lengths 1 mm short of the cables, so that every cable is taut.
        let mut c = Cables::<6, 8>::new(lengths.add_scalar(-1e-3), 0.003, EA, D);
        let zero = SVector::<f64, 8>::zeros();
        c.update(&robot, &frame.position, &frame.rotation, &SVector::zeros(), &zero, &zero);
        assert!((c.lengths - lengths).amax() < 1e-12);
        for i in 0..8 {
            let expected = EA * 1e-3 / (lengths[i] - 1e-3);
            assert!((c.tensions[i] - expected).abs() < 1e-6, "cable {i}: {}", c.tensions[i]);
        }
        let w = robot.wrench_matrix(&x) * c.tensions;
        assert!((c.wrench - w).amax() < 1e-9 * (1.0 + w.amax()), "{:?} vs {w:?}", c.wrench);
    }
}
