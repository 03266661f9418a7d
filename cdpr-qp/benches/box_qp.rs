//! Criterion benches of cdpr-qp alone (no peer solvers): a warm re-solve
//! after `update_d` (factor reused) and after `update_h` (refactorisation),
//! on a dense SPD problem with about half of the bounds active; each on the
//! default kernels and, in the functions marked "(portable)", on the
//! two-lane kernels of a CPU without AVX2 ([`Simd::Portable`]).
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use cdpr_qp::{BoxQp, QpSolver, Settings, Simd, WarmStart};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

/// `H = B^T B / n + 0.1 I` from a random `B` of the workspace's seeded generator.
fn problem(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut rng = cdpr_rng::Rng::new(0x2545_f491_4f6c_dd1d);
    let mut rnd = || rng.uniform() - 0.5;
    let b: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
    let mut h = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            let mut t = 0.0;
            for k in 0..n {
                t += b[i * n + k] * b[j * n + k];
            }
            h[j * n + i] = t / n as f64 + if i == j { 0.1 } else { 0.0 };
        }
    }
    let d: Vec<f64> = (0..n).map(|_| 2.0 * rnd()).collect();
    (h, d)
}

fn box_qp(c: &mut Criterion) {
    let mut g = c.benchmark_group("box_qp");
    g.sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for (simd, path) in [(Simd::Auto, ""), (Simd::Portable, " (portable)")] {
        for n in [24usize, 96, 192] {
            bench_size(&mut g, n, simd, path);
        }
    }
    g.finish();
}

fn bench_size(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    n: usize,
    simd: Simd,
    path: &str,
) {
    let (h, d) = problem(n);
    let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
    let mut qp = BoxQp::with_settings(n, Settings::default().simd(simd));
    qp.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap();
    let d2: Vec<f64> = d.iter().map(|v| v * 1.01).collect();
    let mut flip = false;
    g.bench_with_input(BenchmarkId::new(format!("update_d + resolve{path}"), n), &n, |b, _| {
        b.iter(|| {
            flip = !flip;
            qp.update_d(if flip { &d2 } else { &d }).unwrap();
            black_box(qp.resolve(WarmStart::Previous).unwrap().iterations())
        })
    });
    let mut h2 = h.clone();
    for i in 0..n {
        h2[i * n + i] *= 1.01;
    }
    g.bench_with_input(BenchmarkId::new(format!("update_h + resolve{path}"), n), &n, |b, _| {
        b.iter(|| {
            flip = !flip;
            qp.update_h(if flip { &h2 } else { &h }).unwrap();
            black_box(qp.resolve(WarmStart::Previous).unwrap().iterations())
        })
    });
}

criterion_group!(benches, box_qp);
criterion_main!(benches);
