//! The suspended HRPCable of WireX (`wirex/HRPCables.wcrfx` in the folder named by
//! `CDPR_MODEL_CORPUS`) through the workspace code: all eight drawing points are near the
//! ceiling, so the robot is never in wrench closure, and its static workspace is checked
//! against the capacity margin (a second algorithm).
#![cfg(feature = "std")]

use cdpr_kinematics::workspace::{
    Criteria, MetricSelection, OrientationSet, PoseGrid, PositionGrid, WorkspaceAnalyzer,
};
use cdpr_model::Robot;

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn wirex_suspended_hrpcable() {
    let mut model = crate::common::wirex_hrpcables();
    model.set_tension_limits(50.0, 1500.0);
    let robot = Robot::<6, 8>::new(model).unwrap();
    assert!(robot.anchors().iter().all(|a| a.z > 2.9), "a suspended layout");
    let metrics = MetricSelection { capacity_margin: true, ..Default::default() };
    let criteria = Criteria { wrench_closure: true, ..Criteria::static_equilibrium() };
    let analyzer = WorkspaceAnalyzer::new(robot, criteria, metrics).unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([9, 5, 6], [-3.6, 3.6, -1.4, 1.4, 0.3, 2.7]).unwrap(),
        OrientationSet::identity(),
    );
    let map = analyzer.evaluate_grid(&grid, None).unwrap();
    let mut feasible = 0;
    for r in &map.reports {
        assert_eq!(r.wrench_closure, Some(false), "cables only pull upwards");
        assert!(!r.inside);
        let margin = r.capacity_margin.unwrap();
        if margin.abs() > 1e-6 {
            assert_eq!(r.wrench_feasible, Some(margin > 0.0), "margin {margin}");
        }
        feasible += r.wrench_feasible.unwrap() as usize;
    }
    assert!(feasible > 10 && feasible < map.reports.len(), "{feasible} statically feasible");
}
