//! The fixed-size lists and the dynamic path: every listed size dispatches to a robot of
//! exactly that size (so a list and its dispatch cannot disagree), unlisted sizes are
//! errors that name the size, the list and the task, lists combine, and the dynamic path
//! takes any size.

use cdpr_model::{
    ErrorKind, FixedSizeVisitor, FixedSizes, MotionPattern, Robot, RobotModel, StandardSizes,
    fixed_sizes, presets, with_dyn_robot,
};
use nalgebra::SVector;

/// A valid model with `m` cables of the given pattern: the preset's cables repeated in
/// turn (shared points are legal), so that every size of a list can be built.
fn model_of_size(pattern: MotionPattern, m: usize) -> RobotModel {
    let mut model = match pattern {
        MotionPattern::Planar => presets::planar4(),
        _ => presets::hrpcable(),
    };
    model.motion_pattern = pattern;
    let cables = model.cables.clone();
    model.cables = (0..m).map(|i| cables[i % cables.len()]).collect();
    model.validate().unwrap();
    model
}

/// Reports the sizes the robot was built with, both from the type and from the robot.
struct Sizes;

impl FixedSizeVisitor for Sizes {
    type Output = (usize, usize, usize, usize);
    fn task(&self) -> &str {
        "the size check"
    }
    fn visit<const N: usize, const M: usize>(self, robot: Robot<N, M>) -> Self::Output {
        let w = robot.wrench_matrix(&SVector::zeros());
        (N, M, w.nrows(), w.ncols())
    }
}

fn patterns_of(n: usize) -> &'static [MotionPattern] {
    match n {
        3 => &[MotionPattern::Planar, MotionPattern::Translational],
        _ => &[MotionPattern::Spatial],
    }
}

#[test]
fn the_standard_list_is_every_n_with_every_m_from_n_to_16() {
    let expected: Vec<(usize, usize)> =
        [3, 6].into_iter().flat_map(|n| (n..=16).map(move |m| (n, m))).collect();
    assert_eq!(StandardSizes::sizes(), expected);
    assert_eq!(expected.len(), 25);
    assert!(StandardSizes::contains(6, 16) && !StandardSizes::contains(6, 17));
}

#[test]
fn every_listed_size_dispatches_to_a_robot_of_that_size() {
    for (n, m) in StandardSizes::sizes() {
        for &pattern in patterns_of(n) {
            let got = StandardSizes::dispatch(model_of_size(pattern, m), Sizes).unwrap();
            assert_eq!(got, (n, m, n, m), "{pattern} with {m} cables");
        }
    }
}

#[test]
fn an_unlisted_size_is_an_error_naming_the_size_the_list_and_the_task() {
    for (pattern, m) in [(MotionPattern::Spatial, 17), (MotionPattern::Planar, 32)] {
        let err = StandardSizes::dispatch(model_of_size(pattern, m), Sizes).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Unsupported);
        let text = err.to_string();
        let n = pattern.dof();
        assert!(text.contains(&format!("n = {n}, m = {m}")), "{text}");
        assert!(text.contains("StandardSizes") && text.contains("the size check"), "{text}");
        assert!(text.contains("(3, 3)") && text.contains("(6, 16)"), "{text}");
    }
}

#[test]
fn an_invalid_model_of_a_listed_size_fails_its_validation() {
    let mut model = model_of_size(MotionPattern::Spatial, 8);
    model.platform.mass = -1.0;
    let err = StandardSizes::dispatch(model, Sizes).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::NonPositiveMass);
}

fixed_sizes!(
    /// Two large sizes, as a user crate would list them.
    struct LabSizes = [(6, 20), (6, 32), (3, 24)];
);

fixed_sizes!(
    /// A list overlapping the standard one.
    struct Overlap = [(6, 8), (6, 40)];
);

#[test]
fn a_user_list_and_combinations() {
    assert_eq!(LabSizes::sizes(), vec![(6, 20), (6, 32), (3, 24)]);
    for (n, m) in LabSizes::sizes() {
        for &pattern in patterns_of(n) {
            let model = model_of_size(pattern, m);
            assert_eq!(LabSizes::dispatch(model.clone(), Sizes).unwrap(), (n, m, n, m));
            assert_eq!(<(StandardSizes, LabSizes)>::dispatch(model, Sizes).unwrap(), (n, m, n, m));
        }
    }
    // The standard sizes still work through the combination, and neither list alone
    // covers the other's sizes.
    let hrp = model_of_size(MotionPattern::Spatial, 8);
    assert_eq!(<(StandardSizes, LabSizes)>::dispatch(hrp.clone(), Sizes).unwrap(), (6, 8, 6, 8));
    assert!(LabSizes::dispatch(hrp, Sizes).is_err());
    assert!(StandardSizes::dispatch(model_of_size(MotionPattern::Spatial, 20), Sizes).is_err());

    type All = (StandardSizes, (LabSizes, Overlap));
    let sizes = All::sizes();
    assert_eq!(sizes.len(), 25 + 3 + 1, "each size once: {sizes:?}");
    assert_eq!(&sizes[25..], &[(6, 20), (6, 32), (3, 24), (6, 40)]);
    assert!(All::contains(6, 40) && !All::contains(6, 41));
    let err = All::dispatch(model_of_size(MotionPattern::Spatial, 41), Sizes).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("(StandardSizes, (LabSizes, Overlap))") && text.contains("(6, 40)"));
}

#[test]
fn the_dynamic_path_takes_any_size() {
    for (pattern, m) in [
        (MotionPattern::Planar, 3),
        (MotionPattern::Translational, 3),
        (MotionPattern::Spatial, 6),
        (MotionPattern::Spatial, 17),
        (MotionPattern::Planar, 32),
        (MotionPattern::Spatial, 40),
    ] {
        let model = model_of_size(pattern, m);
        let fixed_rows = pattern.dof();
        let (rows, cols) = with_dyn_robot!(model, robot => {
            let w = robot.wrench_matrix(&SVector::zeros());
            (w.nrows(), w.ncols())
        })
        .unwrap();
        assert_eq!((rows, cols), (fixed_rows, m));
    }
    let mut bad = presets::hrpcable();
    bad.platform.mass = 0.0;
    assert!(with_dyn_robot!(bad, robot => robot.cable_count()).is_err());
}
