//! The SVG cross-sections of workspace maps (`cdpr::plot`): labels, title, legend, equal
//! aspect, the colour bar, and the planar robot's only plane.

use cdpr::kinematics::workspace::{
    Criteria, InterferenceSettings, Metric, MetricSelection, OrientationSet, PoseGrid,
    PositionGrid, WorkspaceAnalyzer, WorkspaceMap,
};
use cdpr::model::{Robot, presets};
use cdpr::plot::{Plane, PlotError, SectionPlot, section_svg, write_svg};

fn hrpcable_map(metrics: MetricSelection, counts: [usize; 3], bounds: [f64; 6]) -> WorkspaceMap {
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
}

#[test]
fn planar_robots_have_only_the_xy_section() {
    let robot = Robot::<3, 4>::new(presets::planar4()).unwrap();
    let analyzer =
        WorkspaceAnalyzer::new(robot, Criteria::wrench_closure(), MetricSelection::default())
            .unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([3, 3, 1], [-0.1, 0.1, -0.1, 0.1, 0.0, 0.0]).unwrap(),
        OrientationSet::identity(),
    );
    let planar = analyzer.evaluate_grid(&grid, None).unwrap();
    assert_eq!(Plane::auto(&planar), Plane::Xy);
    let xz = SectionPlot { plane: Some(Plane::Xz), ..SectionPlot::default() };
    assert!(matches!(section_svg(&planar, &xz), Err(PlotError::Plane { plane: Plane::Xz })));
    assert!(section_svg(&planar, &SectionPlot::default()).unwrap().contains("Workspace (planar)"));
}

#[test]
fn write_svg_writes_section_svg_and_names_the_file_it_cannot_write() {
    let map = hrpcable_map(MetricSelection::default(), [6, 1, 4], [-3.0, 3.0, 0.0, 0.0, 0.0, 3.0]);
    let plot = SectionPlot::default();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("plot");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("section.svg");
    write_svg(&map, &plot, &path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), section_svg(&map, &plot).unwrap());
    let missing = dir.join("no-such-dir").join("section.svg");
    let err = write_svg(&map, &plot, &missing).unwrap_err();
    assert!(matches!(&err, PlotError::Io { path, .. } if *path == missing), "{err:?}");
    assert!(err.to_string().contains("no-such-dir"), "{err}");
}
