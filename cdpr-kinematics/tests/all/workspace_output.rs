//! CSV and SVG output.
#![cfg(feature = "std")]

use crate::workspace_support::planar_four_cable;
use cdpr_kinematics::workspace::{
    Criteria, InterferenceSettings, Metric, MetricSelection, OrientationSet, Plane, PoseGrid,
    PositionGrid, SectionPlot, WorkspaceAnalyzer, csv_string, section_svg,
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

fn attribute(tag: &str, name: &str) -> f64 {
    let key = format!(" {name}=\"");
    let start = tag.find(&key).unwrap() + key.len();
    let end = start + tag[start..].find('"').unwrap();
    tag[start..end].parse().unwrap()
}

#[test]
fn membership_section_has_labels_title_legend_and_equal_aspect() {
    // x from -3 to 3 in 30 cells, z from 0 to 3 in 15: square 0.2 m cells.
    let map =
        hrpcable_map(MetricSelection::default(), [30, 1, 15], [-3.0, 3.0, 0.0, 0.0, 0.0, 3.0]);
    let plot =
        SectionPlot { title: Some("HRPCable static workspace".into()), ..SectionPlot::default() };
    assert_eq!(Plane::auto(&map), Plane::Xz);
    let svg = section_svg(&map, &plot).unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("shape-rendering=\"crispEdges\""));
    for text in ["HRPCable static workspace", "x (m)", "z (m)", "inside", "outside"] {
        assert!(svg.contains(text), "missing {text}");
    }
    // Cells are drawn as filled rectangles of equal width and height (one metre is the
    // same length on both axes), to within a pixel of rounding.
    let cells: Vec<(f64, f64)> = svg
        .split("<rect")
        .skip(1)
        .map(|t| &t[..t.find("/>").unwrap_or(t.len())])
        .filter(|t| t.contains("fill=\"#2166AC\"") || t.contains("fill=\"#E8E8E8\""))
        .map(|t| (attribute(t, "width"), attribute(t, "height")))
        .collect();
    assert_eq!(cells.len(), 30 * 15 + 2, "one rectangle per cell, plus the two legend swatches");
    for (w, h) in &cells {
        assert!((w - h).abs() <= 1.0 && *w > 5.0, "cell {w} x {h}");
    }
}

#[test]
fn metric_section_has_a_colour_bar() {
    let metrics = MetricSelection { capacity_margin: true, ..Default::default() };
    let map = hrpcable_map(metrics, [12, 8, 3], [-3.0, 3.0, -1.2, 1.2, 0.5, 1.5]);
    assert_eq!(Plane::auto(&map), Plane::Xy);
    let plot = SectionPlot {
        metric: Some(Metric::CapacityMargin),
        level: Some(1.0),
        ..SectionPlot::default()
    };
    let svg = section_svg(&map, &plot).unwrap();
    assert!(svg.contains("capacity margin (N, N m)"));
    assert!(svg.contains("Workspace, section z = 1.000 m"), "default title names the slice");
    assert!(svg.contains("y (m)"));
    // The colour bar's 128 steps end with viridis's yellow.
    assert!(svg.contains("#FDE725"));
    // Xz is not a section a planar robot has.
    let robot = Robot::<3, 4>::new(planar_four_cable(1.0, 1.0, 50.0)).unwrap();
    let analyzer =
        WorkspaceAnalyzer::new(robot, Criteria::wrench_closure(), MetricSelection::default())
            .unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([3, 3, 1], [-0.5, 0.5, -0.5, 0.5, 0.0, 0.0]).unwrap(),
        OrientationSet::identity(),
    );
    let planar = analyzer.evaluate_grid(&grid, None).unwrap();
    assert!(
        section_svg(&planar, &SectionPlot { plane: Some(Plane::Xz), ..SectionPlot::default() })
            .is_err()
    );
    assert!(section_svg(&planar, &SectionPlot::default()).unwrap().contains("Workspace (planar)"));
}
