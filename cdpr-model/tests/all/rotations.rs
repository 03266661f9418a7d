//! Rotation matrices written with few digits (issue 16, item 5): within 1e-5 of a rotation
//! they are replaced by the nearest rotation and recorded; beyond, refused with the
//! measured error.

use crate::common::{RandomVectors, Rng, fixture};
use cdpr_model::io::{self, wirex};
use cdpr_model::pose::{
    ROTATION_REPAIR_TOLERANCE, nearest_rotation, rotation_error, rotation_from_euler_xyz,
};
use cdpr_model::{ErrorKind, ImportNote, Pulley, presets};
use nalgebra::Matrix3;

/// A rotation times a symmetric positive definite stretch `I + S`: by the polar
/// decomposition its nearest rotation is exactly the rotation, an answer that does not
/// come from an SVD.
fn stretched(rng: &mut Rng, size: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let r = rotation_from_euler_xyz(&rng.vec3(3.0));
    let e = Matrix3::from_fn(|_, _| rng.range(-size, size));
    let s = Matrix3::identity() + (e + e.transpose()) / 2.0;
    (r, r * s)
}

#[test]
fn the_nearest_rotation_is_the_polar_factor() {
    let mut rng = Rng::new(16);
    for _ in 0..200 {
        let (r, m) = stretched(&mut rng, 1e-3);
        let q = nearest_rotation(&m);
        assert!((q - r).abs().max() < 1e-13, "{q} vs {r}");
        assert!(rotation_error(&q) < 1e-14);
    }
    // A reflection is never returned: the nearest rotation to diag(1, 1, -1) flips the
    // axis of the smallest singular value, not a rotation's.
    let q = nearest_rotation(&Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 0.9, -0.5)));
    assert!((q.determinant() - 1.0).abs() < 1e-14);
    assert!((q - Matrix3::identity()).abs().max() < 1e-14, "{q}");
}

/// The `frame` of cable 2 of the HRPCable preset (with a pulley) through a TOML file.
fn with_frame(frame: Matrix3<f64>) -> Result<cdpr_model::RobotModel, cdpr_model::ModelError> {
    let mut model = presets::hrpcable();
    model.cables[1].pulley = Some(Pulley { frame, radius: 0.05 });
    io::from_toml_str(&io::to_toml_string(&model).unwrap())
}

#[test]
fn a_frame_rounded_to_1e_6_is_reorthonormalised_and_recorded() {
    let mut rng = Rng::new(6);
    for _ in 0..50 {
        let (_, rounded) = stretched(&mut rng, 2e-6);
        let error = rotation_error(&rounded);
        assert!(error > 1e-9 && error < ROTATION_REPAIR_TOLERANCE, "{error}");
        let model = with_frame(rounded).unwrap();
        let frame = model.cables[1].pulley.unwrap().frame;
        assert!(rotation_error(&frame) < 1e-12, "orthonormal: {}", rotation_error(&frame));
        assert!((frame - rounded).abs().max() < 1e-5, "close to the input");
        assert_eq!(
            model.import_notes,
            [ImportNote::Reorthonormalized { field: "pulley_frame".into(), cable: Some(1), error }]
        );
        let text = model.import_notes[0].to_string();
        assert!(text.starts_with("cable 2 pulley_frame re-orthonormalised"), "{text}");
    }
    // Exact frames are kept bit for bit, with no note.
    let exact = rotation_from_euler_xyz(&nalgebra::Vector3::new(0.3, -0.2, 1.1));
    let model = with_frame(exact).unwrap();
    assert_eq!(model.cables[1].pulley.unwrap().frame, exact);
    assert!(model.import_notes.is_empty());
}

#[test]
fn a_frame_off_by_1e_4_is_refused_with_its_error() {
    let mut rng = Rng::new(4);
    let (_, off) = stretched(&mut rng, 2e-4);
    let error = rotation_error(&off);
    assert!(error > ROTATION_REPAIR_TOLERANCE);
    let err = with_frame(off).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::InvalidRotation, "{err}");
    assert_eq!(
        (err.cable(), err.field(), err.value()),
        (Some(1), Some("pulley_frame"), Some(error))
    );
    let text = err.to_string();
    assert!(text.contains(&format!("{error:e}")), "the measured error in {text}");
    // A model built in code is held to 1e-9 by the validation, with the error too.
    let mut model = presets::hrpcable();
    let (_, rounded) = stretched(&mut rng, 2e-6);
    model.cables[1].pulley = Some(Pulley { frame: rounded, radius: 0.05 });
    let err = model.validate().unwrap_err();
    assert_eq!(
        (err.kind(), err.value()),
        (ErrorKind::InvalidRotation, Some(rotation_error(&rounded)))
    );
    // ... and repaired on request.
    model.orthonormalize_rotations().unwrap();
    model.validate().unwrap();
    assert_eq!(model.import_notes.len(), 1);
}

#[test]
fn wirex_pulley_frames_written_to_6_digits_are_repaired() {
    // A pulley on chain 1 turned by 30 degrees about z, a11..a33 written to 6 digits as
    // WireLib does (`%f`).
    let text = std::fs::read_to_string(fixture("box.wcrfx")).unwrap();
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let attrs = format!(
        "radius=\"0.05\" a11=\"{c:.6}\" a12=\"{:.6}\" a13=\"0\" a21=\"{s:.6}\" a22=\"{c:.6}\" \
         a23=\"0\" a31=\"0\" a32=\"0\" a33=\"1\"",
        -s
    );
    let first = "<base x=\"-1.5\" y=\"-1.2\" z=\"2.5\"";
    assert!(text.contains(first), "the first chain's base");
    let rounded = text.replacen(first, &format!("{first} {attrs}"), 1);
    let model = wirex::parse(&rounded, "box.wcrfx", "box").unwrap();
    let frame = model.cables[0].pulley.unwrap().frame;
    assert!(rotation_error(&frame) < 1e-12);
    let exact = cdpr_model::pose::rot_z(30f64.to_radians());
    assert!((frame - exact).abs().max() < 1e-6, "{frame}");
    assert!(matches!(
        model.import_notes.as_slice(),
        [ImportNote::Reorthonormalized { cable: Some(0), error, .. }] if *error > 1e-9 && *error < 1e-5
    ));
    // Written to 3 digits: refused, naming the cable and the error.
    let coarse = text.replacen(
        first,
        &format!("{first} radius=\"0.05\" a11=\"0.866\" a12=\"-0.5\" a13=\"0\" a21=\"0.5\" a22=\"0.866\" a23=\"0\" a31=\"0\" a32=\"0\" a33=\"1\""),
        1,
    );
    let err = wirex::parse(&coarse, "box.wcrfx", "box").unwrap_err();
    assert_eq!((err.kind(), err.cable()), (ErrorKind::InvalidRotation, Some(0)), "{err}");
    assert!(err.value().unwrap() > 1e-5);
    assert_eq!(err.file(), Some("box.wcrfx"));
}
