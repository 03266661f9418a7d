//! Helpers shared by the integration tests.

use std::path::PathBuf;

use cdpr_model::RobotModel;
use nalgebra::Vector3;

/// A file under `tests/fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

/// The folder of other projects' model files. The tests that call this are
/// `#[ignore = "needs CDPR_MODEL_CORPUS"]`; run with `--include-ignored` and without the
/// variable, they fail here rather than pass without checking anything.
pub fn corpus() -> PathBuf {
    match std::env::var_os("CDPR_MODEL_CORPUS") {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => panic!(
            "CDPR_MODEL_CORPUS is not set: it names the folder of other projects' model files"
        ),
    }
}

/// The workspace's one seeded generator (`cdpr-rng`), for tests that want many random
/// inputs.
pub use cdpr_rng::Rng;

/// Random 3-vectors from [`Rng`].
pub trait RandomVectors {
    /// A vector uniform in the cube `[-half, half)^3`.
    fn vec3(&mut self, half: f64) -> Vector3<f64>;
}

impl RandomVectors for Rng {
    fn vec3(&mut self, half: f64) -> Vector3<f64> {
        Vector3::new(self.range(-half, half), self.range(-half, half), self.range(-half, half))
    }
}

/// Asserts that two models have the same cables (points and limits) and platform inertia,
/// cable by cable in order, to `tol`.
pub fn assert_same_robot(a: &RobotModel, b: &RobotModel, tol: f64) {
    assert_eq!(a.motion_pattern, b.motion_pattern, "{} vs {}", a.name, b.name);
    assert_eq!(a.cable_count(), b.cable_count(), "{} vs {}", a.name, b.name);
    for (i, (ca, cb)) in a.cables.iter().zip(&b.cables).enumerate() {
        assert!(
            (ca.anchor - cb.anchor).norm() <= tol,
            "cable {}: anchor {} vs {}",
            i + 1,
            ca.anchor,
            cb.anchor
        );
        assert!(
            (ca.attachment - cb.attachment).norm() <= tol,
            "cable {}: attachment {} vs {}",
            i + 1,
            ca.attachment,
            cb.attachment
        );
        assert!((ca.tension_min - cb.tension_min).abs() <= tol, "cable {}: tension_min", i + 1);
        assert!((ca.tension_max - cb.tension_max).abs() <= tol, "cable {}: tension_max", i + 1);
    }
    assert!((a.platform.mass - b.platform.mass).abs() <= tol, "mass");
    assert!(
        (a.platform.com - b.platform.com).norm() <= tol,
        "com {} vs {}",
        a.platform.com,
        b.platform.com
    );
    assert!((a.platform.inertia - b.platform.inertia).norm() <= tol, "inertia");
}

/// `rel`-close, for derived numbers.
pub fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}
