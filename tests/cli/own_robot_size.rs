//! The example `own_robot_size` (included from `examples/`), step by step against
//! independent computations, so that it cannot rot.

#[allow(dead_code)]
#[path = "../../examples/own_robot_size.rs"]
mod example;

use nalgebra::{SVector, Vector3};

#[test]
fn own_robot_size_steps_hold() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("own_robot_size");
    let f = example::run(&dir).unwrap();
    // The TOML file reads back to the model that was written.
    assert_eq!(f.model, example::cube16());
    assert!(std::fs::read_to_string(&f.path).unwrap().contains("name = \"cube16\""));
    assert_eq!((f.model.dof(), f.model.cable_count()), (6, 16));

    // Lengths: |a_i - (p + b_i)| at R = I, from the model's points directly.
    let home = SVector::<f64, 6>::from(example::HOME);
    let p = Vector3::new(home[0], home[1], home[2]);
    let points: Vec<(Vector3<f64>, Vector3<f64>)> =
        f.model.cables.iter().map(|c| (c.anchor, p + c.attachment)).collect();
    assert_eq!(f.lengths.len(), 16);
    for (i, (a, b)) in points.iter().enumerate() {
        assert!((f.lengths[i] - (a - b).norm()).abs() < 1e-12, "cable {}", i + 1);
    }

    // The distribution holds the weight: sum tau_i u_i + m g = 0 and
    // sum (b_i - p) x tau_i u_i = 0 (centre of mass at the reference point), in the limits.
    assert!(f.feasible && f.residual < 1e-8, "{} {}", f.feasible, f.residual);
    let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
    for (i, (a, b)) in points.iter().enumerate() {
        let t = f.tensions[i];
        assert!((f.model.cables[i].tension_min..=f.model.cables[i].tension_max).contains(&t));
        let pull = t * (a - b).normalize();
        force += pull;
        moment += (b - p).cross(&pull);
    }
    let weight = f.model.platform.mass * f.model.gravity;
    assert!((force + weight).norm() < 1e-8, "{force} against {weight}");
    assert!(moment.norm() < 1e-8, "{moment}");

    // The workspace map: 7^3 positions; the volume is the count times the cell volume.
    assert_eq!(f.workspace.0, 343);
    assert!(f.workspace.1 > 0 && f.workspace.1 <= 343);
    let cell = (3.0 / 7.0) * (3.0 / 7.0) * (2.2 / 7.0);
    assert!((f.volume - f.workspace.1 as f64 * cell).abs() < 1e-9, "{}", f.volume);

    // The hover: the full 5 s, no trip, sub-millimetre, commands within the limits.
    let h = &f.hover;
    assert_eq!(h.simulated_s, example::HOVER);
    assert!(h.supervisor_trip.is_none(), "{:?}", h.supervisor_trip);
    assert!(h.max_translation_error_mm < 1.0, "{} mm", h.max_translation_error_mm);
    assert!(h.max_orientation_error_deg < 0.1, "{} deg", h.max_orientation_error_deg);
    assert_eq!(h.limit_violations, 0);
    assert!(h.commanded_tension_min >= 50.0 - 1e-9 && h.commanded_tension_max <= 800.0 + 1e-9);
}
