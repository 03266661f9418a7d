//! Workspace benchmarks: the per-pose wrench-feasibility test of HRPCable (one pose, one
//! thread) and a parallel grid, with the cable count fixed at compile time (`Robot<6, 8>`)
//! and known at run time (`DynRobot<6>`, the CLI's path; `*_dynamic`).
//!
//! ```text
//! cargo bench -p cdpr-kinematics --bench workspace
//! ```
//! The 10^6-pose figure is printed by `cargo run --release --example workspace_map` (an example of the `cdpr` facade).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

use cdpr_kinematics::workspace::{
    Criteria, DynWorkspaceAnalyzer, MetricSelection, OrientationSet, PoseGrid, PositionGrid,
    RequiredWrench, StaticsSolver, WorkspaceAnalyzer,
};
use cdpr_model::{DynRobot, Robot, presets};
use nalgebra::SVector;

fn bench(c: &mut Criterion) {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).expect("preset");
    let mut group = c.benchmark_group("workspace");

    // Poses spread over the frame so that both answers occur.
    let poses: Vec<SVector<f64, 6>> = (0..1000)
        .map(|k| {
            let t = k as f64 / 1000.0;
            SVector::<f64, 6>::new(
                -3.0 + 6.0 * t,
                1.2 * (7.0 * t).sin(),
                0.3 + 2.4 * (13.0 * t).fract(),
                0.0,
                0.0,
                0.0,
            )
        })
        .collect();
    group.throughput(Throughput::Elements(poses.len() as u64));
    let mut solver = StaticsSolver::<6, 8>::new();
    group.bench_function("feasibility_only_1000_poses", |b| {
        let ws: Vec<_> =
            poses.iter().map(|x| (robot.wrench_matrix(x), robot.gravity_wrench(x))).collect();
        b.iter(|| {
            let mut inside = 0;
            for (w, g) in &ws {
                inside += solver
                    .balances(w, g, robot.tension_min(), robot.tension_max())
                    .expect("valid") as usize;
            }
            black_box(inside)
        })
    });
    // The raw simplex: every infeasible pose solved, no certificate reused.
    let mut raw = StaticsSolver::<6, 8>::new();
    raw.set_certificate_reuse(false);
    group.bench_function("feasibility_only_no_certificate_reuse_1000_poses", |b| {
        let ws: Vec<_> =
            poses.iter().map(|x| (robot.wrench_matrix(x), robot.gravity_wrench(x))).collect();
        b.iter(|| {
            let mut inside = 0;
            for (w, g) in &ws {
                inside += raw
                    .balances(w, g, robot.tension_min(), robot.tension_max())
                    .expect("valid") as usize;
            }
            black_box(inside)
        })
    });
    let analyzer = WorkspaceAnalyzer::new(
        robot.clone(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .expect("valid");
    group.bench_function("pose_static_equilibrium_1000_poses", |b| {
        let mut ev = analyzer.evaluator();
        b.iter(|| {
            let mut inside = 0;
            for x in &poses {
                inside += ev.evaluate(x).expect("valid").inside as usize;
            }
            black_box(inside)
        })
    });

    let dynamic = DynWorkspaceAnalyzer::new(
        DynRobot::<6>::new(presets::hrpcable()).expect("preset"),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .expect("valid");
    group.bench_function("pose_static_equilibrium_1000_poses_dynamic", |b| {
        let mut ev = dynamic.evaluator();
        b.iter(|| {
            let mut inside = 0;
            for x in &poses {
                inside += ev.evaluate(x).expect("valid").inside as usize;
            }
            black_box(inside)
        })
    });

    let grid = PoseGrid::new(
        PositionGrid::new([50, 40, 50], [-3.5, 3.5, -1.5, 1.5, 0.0, 3.0]).expect("grid"),
        OrientationSet::identity(),
    );
    group.throughput(Throughput::Elements(grid.pose_count() as u64));
    group.sample_size(10);
    group.bench_function("grid_static_equilibrium_100k_parallel", |b| {
        b.iter(|| black_box(analyzer.evaluate_grid(&grid, None).expect("valid").inside_count))
    });
    group.bench_function("grid_static_equilibrium_100k_parallel_dynamic", |b| {
        b.iter(|| black_box(dynamic.evaluate_grid(&grid, None).expect("valid").inside_count))
    });

    let boxed = WorkspaceAnalyzer::new(
        robot,
        Criteria::wrench_feasible(RequiredWrench::GravityPlusBox {
            lo: SVector::<f64, 6>::new(-10.0, -10.0, -10.0, -1.0, -1.0, -1.0),
            hi: SVector::<f64, 6>::new(10.0, 10.0, 10.0, 1.0, 1.0, 1.0),
        }),
        MetricSelection::default(),
    )
    .expect("valid");
    group.throughput(Throughput::Elements(poses.len() as u64));
    group.bench_function("pose_wrench_box_64_vertices_1000_poses", |b| {
        let mut ev = boxed.evaluator();
        b.iter(|| {
            let mut inside = 0;
            for x in &poses {
                inside += ev.evaluate(x).expect("valid").inside as usize;
            }
            black_box(inside)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
