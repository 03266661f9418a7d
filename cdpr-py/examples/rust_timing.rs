//! The Rust side of `cdpr-py/benches/bench.py`: the same work as the Python calls, timed
//! in Rust, printed as one JSON object.
//!
//! ```text
//! cargo run --release -p cdpr-py --example rust_timing -- POSES.f64 QP.json REPEAT GRID BOUNDS TAU_MAX
//! ```
//!
//! `POSES.f64` holds k HRPCable poses (6 little-endian f64 each, row-major: what NumPy's
//! `tofile` writes); `QP.json` is `{"H": [[..]], "lo": [..], "hi": [..], "d": [[..], ..]}`.
//! `GRID` (`nx,ny,nz`), `BOUNDS` (`x0,x1,y0,y1,z0,z1`) and `TAU_MAX` give a static workspace
//! map of HRPCable, as `cdpr workspace --tension-max TAU_MAX --grid GRID --bounds BOUNDS`
//! computes it. Prints the best of `REPEAT` rounds, in nanoseconds:
//!
//! * `ik_rows_ns`: per pose, the loop behind the vectorised `Robot.ik` (`_cdpr::ik_rows`);
//! * `ik_cable_geometry_ns`: per pose, `cable_geometry` on the `DynRobot` the CLI uses;
//! * `ik_fixed_ns`: per pose, the same on the fixed-size `Robot<6, 8>` (no allocation);
//! * `resolve_ns`: per `BoxQp::update_d` + `resolve(WarmStart::Previous)`;
//! * `workspace_ns`: the whole map (`DynWorkspaceAnalyzer::evaluate_grid`, the model loaded).

use std::time::Instant;

use cdpr_kinematics::workspace::{
    Criteria, DynWorkspaceAnalyzer, MetricSelection, OrientationSet, PoseGrid, PositionGrid,
};
use cdpr_kinematics::{KinematicModel, cable_geometry};
use cdpr_model::{DynRobot, Robot, presets};
use cdpr_qp::{BoxQp, QpSolver, WarmStart};
use nalgebra::{SVector, Vector3};

fn best_of<F: FnMut()>(repeat: usize, count: usize, mut f: F) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..repeat {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / count as f64);
    }
    best
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [poses_path, qp_path, repeat, grid, bounds, tau_max] = args.as_slice() else {
        return Err("usage: rust_timing POSES.f64 QP.json REPEAT GRID BOUNDS TAU_MAX".into());
    };
    let repeat: usize = repeat.parse::<usize>()?.max(1);
    let list = |text: &str| -> Result<Vec<f64>, std::num::ParseFloatError> {
        text.split(',').map(str::parse).collect()
    };

    let bytes = std::fs::read(poses_path)?;
    let poses: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect();
    let k = poses.len() / 6;
    if k == 0 {
        return Err("no poses".into());
    }
    let dynamic = DynRobot::<6>::new(presets::hrpcable())?;
    let fixed = Robot::<6, 8>::new(presets::hrpcable())?;
    let m = dynamic.cable_count();
    let mut out = vec![0.0; k * m];

    let ik_rows_ns = best_of(repeat, k, || {
        _cdpr::ik_rows(&dynamic, KinematicModel::Point, &poses, &mut out)
            .expect("the bench poses are valid");
    });
    let ik_cable_geometry_ns = best_of(repeat, k, || {
        for (x, row) in poses.chunks_exact(6).zip(out.chunks_exact_mut(m)) {
            let x = SVector::<f64, 6>::from_column_slice(x);
            let g = cable_geometry(&dynamic, KinematicModel::Point, &x).expect("valid pose");
            row.copy_from_slice(g.lengths.as_slice());
        }
    });
    let ik_fixed_ns = best_of(repeat, k, || {
        for (x, row) in poses.chunks_exact(6).zip(out.chunks_exact_mut(m)) {
            let x = SVector::<f64, 6>::from_column_slice(x);
            let g = cable_geometry(&fixed, KinematicModel::Point, &x).expect("valid pose");
            row.copy_from_slice(g.lengths.as_slice());
        }
    });

    let qp: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(qp_path)?)?;
    let numbers = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array().map(|a| a.iter().filter_map(|x| x.as_f64()).collect()).unwrap_or_default()
    };
    let rows: Vec<Vec<f64>> = qp["H"].as_array().ok_or("H")?.iter().map(numbers).collect();
    let n = rows.len();
    let mut h = vec![0.0; n * n];
    for (i, row) in rows.iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            h[j * n + i] = x;
        }
    }
    let (lo, hi) = (numbers(&qp["lo"]), numbers(&qp["hi"]));
    let ds: Vec<Vec<f64>> = qp["d"].as_array().ok_or("d")?.iter().map(numbers).collect();
    let mut solver = BoxQp::new(n);
    solver.solve(&h, &ds[0], &lo, &hi, WarmStart::Cold)?;
    let resolve_ns = best_of(repeat, ds.len(), || {
        for d in &ds {
            solver.update_d(d).expect("valid d");
            solver.resolve(WarmStart::Previous).expect("solvable");
        }
    });

    let mut model = presets::hrpcable();
    for c in &mut model.cables {
        c.tension_max = tau_max.parse()?;
    }
    let counts: Vec<usize> = grid.split(',').map(str::parse).collect::<Result<_, _>>()?;
    let b = list(bounds)?;
    let positions =
        PositionGrid::new([counts[0], counts[1], counts[2]], [b[0], b[1], b[2], b[3], b[4], b[5]])?;
    let pose_grid = PoseGrid::new(positions, OrientationSet::single(Vector3::zeros()));
    let analyzer = DynWorkspaceAnalyzer::new(
        DynRobot::<6>::new(model)?,
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )?;
    // One untimed map first: it starts rayon's pool, which a long-running process (the
    // Python interpreter after its first map) has already started.
    let mut inside = analyzer.evaluate_grid(&pose_grid, None)?.inside_count;
    let workspace_ns = best_of(repeat, 1, || {
        inside = analyzer.evaluate_grid(&pose_grid, None).expect("a valid grid").inside_count;
    });

    println!(
        "{}",
        serde_json::json!({
            "poses": k,
            "ik_rows_ns": ik_rows_ns,
            "ik_cable_geometry_ns": ik_cable_geometry_ns,
            "ik_fixed_ns": ik_fixed_ns,
            "qp_n": n,
            "resolve_ns": resolve_ns,
            "workspace_ns": workspace_ns,
            "workspace_inside": inside,
        })
    );
    Ok(())
}
