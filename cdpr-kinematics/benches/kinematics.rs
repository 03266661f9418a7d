//! Criterion benchmarks of the per-tick kinematics on HRPCable.
//!
//! `fk`: forward kinematics from a start 1 mm and 0.5 deg off (per axis, random signs),
//! the issue 4 target being <= 3 us per solve. `ik`, `wrench_matrix`: one evaluation.
//! `td/*`: one tension distribution of the gravity wrench per method.
//!
//! Run: `cargo bench -p cdpr-kinematics --bench kinematics`.

use std::hint::black_box;

use cdpr_kinematics::{
    ForwardKinematics, KinematicModel, TdMethod, TensionDistribution, cable_lengths, wrench_matrix,
};
use cdpr_model::{Robot, presets};
use cdpr_rng::Rng;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::SVector;

/// Deterministic poses and start errors (the workspace's seeded generator), so runs are
/// comparable.
fn cases(count: usize) -> Vec<(SVector<f64, 6>, SVector<f64, 6>)> {
    let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
    let mut next = move || rng.uniform();
    (0..count)
        .map(|_| {
            let truth = SVector::<f64, 6>::new(
                next() * 2.0 - 1.0,
                next() * 1.2 - 0.6,
                0.7 + next() * 0.8,
                (next() - 0.5) * 0.4,
                (next() - 0.5) * 0.4,
                (next() - 0.5) * 0.4,
            );
            let sign = |v: f64| if v < 0.5 { -1.0 } else { 1.0 };
            let (mm, half_deg) = (1e-3, 0.5_f64.to_radians());
            let error = SVector::<f64, 6>::new(
                sign(next()) * mm,
                sign(next()) * mm,
                sign(next()) * mm,
                sign(next()) * half_deg,
                sign(next()) * half_deg,
                sign(next()) * half_deg,
            );
            (truth, truth + error)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let fk = ForwardKinematics::new(KinematicModel::Point);
    let data: Vec<_> = cases(64)
        .into_iter()
        .map(|(truth, start)| {
            (cable_lengths(&robot, KinematicModel::Point, &truth).unwrap(), start)
        })
        .collect();
    let mut k = 0;
    c.bench_function("fk", |b| {
        b.iter(|| {
            let (l, start) = &data[k % data.len()];
            k += 1;
            black_box(fk.solve(&robot, black_box(l), black_box(start)).unwrap())
        })
    });
    let x = SVector::<f64, 6>::new(0.1, -0.2, 1.1, 0.02, -0.01, 0.03);
    c.bench_function("ik", |b| {
        b.iter(|| black_box(cable_lengths(&robot, KinematicModel::Point, black_box(&x)).unwrap()))
    });
    c.bench_function("wrench_matrix", |b| {
        b.iter(|| black_box(wrench_matrix(&robot, KinematicModel::Point, black_box(&x)).unwrap()))
    });
    let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    let w = robot.gravity_wrench(&x);
    for method in TdMethod::ALL {
        let mut td = TensionDistribution::<6, 8>::new(method).unwrap();
        c.bench_function(&format!("td/{method}"), |b| {
            b.iter(|| {
                black_box(
                    td.distribute(black_box(&w), &wm, robot.tension_min(), robot.tension_max())
                        .unwrap(),
                )
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
