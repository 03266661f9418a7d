//! CSV output (the SVG sections are tested in the `cdpr` facade, which draws them).
#![cfg(feature = "std")]

use crate::workspace_support::planar_four_cable;
use cdpr_kinematics::workspace::{
    Criteria, InterferenceSettings, MetricSelection, OrientationSet, PoseGrid, PositionGrid,
    WorkspaceAnalyzer, csv_string,
};
use cdpr_model::{Robot, presets};
use nalgebra::Vector3;

fn hrpcable_map(
    metrics: MetricSelection,
    counts: [usize; 3],
    bounds: [f64; 6],
) -> cdpr_kinematics::workspace::WorkspaceMap {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let criteria = Criteria {
        interference: Some(InterferenceSettings::default()),
        ..Criteria::static_equilibrium()
    };
    let analyzer = WorkspaceAnalyzer::new(robot, criteria, metrics).unwrap();
    let grid =
        PoseGrid::new(PositionGrid::new(counts, bounds).unwrap(), OrientationSet::identity());
    analyzer.evaluate_grid(&grid, None).unwrap()
}

#[test]
fn csv_has_one_row_per_pose_with_the_computed_columns() {
    let metrics =
        MetricSelection { capacity_margin: true, tension_margin: true, condition_number: false };
    let map = hrpcable_map(metrics, [5, 2, 4], [-3.0, 3.0, -1.0, 1.0, 0.2, 2.6]);
    let csv = csv_string(&map);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "x",
            "y",
            "z",
            "alpha",
            "beta",
            "gamma",
            "inside",
            "wrench_feasible",
            "interference_free",
            "capacity_margin",
            "tension_margin",
            "min_cable_distance"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 40);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len());
        let p = map.grid.positions.position(k);
        assert_eq!(row[0].parse::<f64>().unwrap(), p.x);
        assert_eq!(row[2].parse::<f64>().unwrap(), p.z);
        let r = &map.reports[k];
        assert_eq!(row[6], if r.inside { "1" } else { "0" });
        assert_eq!(row[7] == "1", r.wrench_feasible.unwrap());
        assert_eq!(row[9].parse::<f64>().unwrap(), r.capacity_margin.unwrap());
        // The tension margin is empty exactly where the weight cannot be balanced.
        assert_eq!(row[10].is_empty(), !r.wrench_feasible.unwrap());
    }
    assert!(rows.iter().any(|r| r[6] == "1") && rows.iter().any(|r| r[6] == "0"));
}

#[test]
fn planar_csv_names_theta() {
    let robot = Robot::<3, 4>::new(planar_four_cable(1.0, 1.0, 50.0)).unwrap();
    let analyzer =
        WorkspaceAnalyzer::new(robot, Criteria::wrench_closure(), MetricSelection::default())
            .unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([3, 2, 1], [-0.5, 0.5, -0.5, 0.5, 0.0, 0.0]).unwrap(),
        OrientationSet::single(Vector3::new(0.0, 0.0, 0.25)),
    );
    let csv = csv_string(&analyzer.evaluate_grid(&grid, None).unwrap());
    assert!(csv.starts_with("x,y,theta,inside,wrench_closure\n"), "{csv}");
    assert_eq!(csv.lines().count(), 7);
    assert!(csv.lines().skip(1).all(|l| l.split(',').nth(2) == Some("0.25")));
}

/// The metric names are the CSV columns (the header of a map with every metric), each
/// read back by `from_name` with either separator; `with` selects what it names.
#[test]
fn metric_names_are_the_csv_columns() {
    use cdpr_kinematics::workspace::Metric;
    let map = hrpcable_map(MetricSelection::all(), [2, 1, 2], [-1.0, 1.0, 0.0, 0.0, 0.5, 1.5]);
    let csv = csv_string(&map);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
    assert_eq!(&header[header.len() - 4..], names.as_slice());
    for m in Metric::ALL {
        assert_eq!(Metric::from_name(m.name()), Some(m));
        assert_eq!(Metric::from_name(&m.name().replace('_', "-")), Some(m));
    }
    assert_eq!(Metric::from_name("capacity"), None);
    let none = MetricSelection::default();
    assert_eq!(none.with(Metric::TensionMargin), MetricSelection { tension_margin: true, ..none });
    assert_eq!(none.with(Metric::MinCableDistance), none);
}

/// The named criteria are the presets of `Criteria`, and the names read back.
#[test]
fn criterion_kinds_are_the_criteria_presets() {
    use cdpr_kinematics::workspace::CriterionKind;
    assert_eq!(CriterionKind::WrenchFeasible.criteria::<6>(), Criteria::static_equilibrium());
    assert_eq!(CriterionKind::WrenchClosure.criteria::<3>(), Criteria::wrench_closure());
    assert_eq!(
        CriterionKind::Interference.criteria::<6>(),
        Criteria::interference_free(InterferenceSettings::default().platform_obstacle(false))
    );
    for k in CriterionKind::ALL {
        assert_eq!(CriterionKind::from_name(k.name()), Some(k));
        assert_eq!(CriterionKind::from_name(&k.name().replace('-', "_")), Some(k));
    }
    assert_eq!(CriterionKind::from_name("wrench-feasible "), None);
    assert_eq!(CriterionKind::from_name("closure"), None);
}
