//! HRPCable's static-equilibrium workspace on a 10^6-pose grid: prints the time (median of
//! 5 runs) and throughput, then the workspace volume at the nominal and reduced limits.
//! With an output folder it also writes an xz section (CSV and SVG, with the capacity
//! margin) for each limit.
//!
//! ```text
//! cargo run --release --example workspace_map [-- OUT_DIR]
//! ```

use std::error::Error;
use std::time::Instant;

use cdpr::kinematics::workspace::{
    Criteria, Metric, MetricSelection, OrientationSet, PoseGrid, PositionGrid, WorkspaceAnalyzer,
    write_csv,
};
use cdpr::model::{ModelError, Robot, presets};
use cdpr::plot::{SectionPlot, write_svg};

fn hrpcable(tension_min: f64, tension_max: f64) -> Result<Robot<6, 8>, ModelError> {
    let mut model = presets::hrpcable();
    model.set_tension_limits(tension_min, tension_max);
    Robot::new(model)
}

fn main() -> Result<(), Box<dyn Error>> {
    let out_dir = std::env::args().nth(1).map(std::path::PathBuf::from);
    let threads = rayon::current_num_threads();
    let bounds = [-3.5, 3.5, -1.5, 1.5, 0.0, 3.0];
    let grid =
        PoseGrid::new(PositionGrid::new([100, 100, 100], bounds)?, OrientationSet::identity());
    println!("HRPCable, static equilibrium, {} poses, {threads} threads", grid.pose_count());
    for (lo, hi) in [(100.0, 400.0), (100.0, 260.0)] {
        let analyzer = WorkspaceAnalyzer::new(
            hrpcable(lo, hi)?,
            Criteria::static_equilibrium(),
            MetricSelection::default(),
        )?;
        let mut times = Vec::new();
        let mut map = None;
        for _ in 0..5 {
            let t = Instant::now();
            map = Some(analyzer.evaluate_grid(&grid, None)?);
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let median = times[2];
        let map = map.expect("five runs");
        println!(
            "limits [{lo}, {hi}] N: median {median:.3} s (min {:.3}, max {:.3}), {:.3} us/pose, {:.2e} poses/s; inside {} of {}, volume {:.3} m^3",
            times[0],
            times[4],
            median * 1e6 / grid.pose_count() as f64,
            grid.pose_count() as f64 / median,
            map.inside_count,
            map.points(),
            map.volume
        );
        if let Some(dir) = &out_dir {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("{}: cannot be created: {e}", dir.display()))?;
            let metrics = MetricSelection { capacity_margin: true, ..Default::default() };
            let analyzer =
                WorkspaceAnalyzer::new(hrpcable(lo, hi)?, Criteria::static_equilibrium(), metrics)?;
            let section = PoseGrid::new(
                PositionGrid::new([141, 1, 61], [-3.5, 3.5, 0.0, 0.0, 0.0, 3.0])?,
                OrientationSet::identity(),
            );
            let map = analyzer.evaluate_grid(&section, None)?;
            let stem = format!("hrpcable_{lo:.0}_{hi:.0}");
            write_csv(&map, &dir.join(format!("{stem}.csv")))?;
            let plot = SectionPlot {
                metric: Some(Metric::CapacityMargin),
                title: Some(format!(
                    "HRPCable static workspace, y = 0, R = I, tau in [{lo:.0}, {hi:.0}] N"
                )),
                ..SectionPlot::default()
            };
            write_svg(&map, &plot, &dir.join(format!("{stem}.svg")))?;
            println!("wrote {}/{stem}.csv and .svg", dir.display());
        }
    }
    Ok(())
}
