//! Criterion: one MPC period per iteration (H and d change, warm start from
//! the shifted previous solution), kappa = 1e6, bounds [100, 400] N,
//! for cdpr-qp (both methods, and the active set on the two-lane kernels of
//! a CPU without AVX2), Clarabel and, with `--features osqp`, OSQP.
//!
//! ```sh
//! cargo bench -p cdpr-qp-peers --features osqp --bench peers
//! ```
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use cdpr_qp::{Method, Settings, Simd};
use cdpr_qp_peers::{CdprQp, Clarabel, Peer, QpSequence};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn bench_peer(
    c: &mut Criterion,
    group: &str,
    sizes: &[usize],
    make: &dyn Fn(usize) -> Box<dyn Peer>,
) {
    let mut g = c.benchmark_group(group);
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for &n in sizes {
        let sc = QpSequence::mpc(n / 8, 64, 1e6, 42);
        let mut peer = make(n);
        let mut k = 0usize;
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                let p = &sc.periods[k % sc.periods.len()];
                k += 1;
                black_box(peer.solve(&p.h, &p.d, &sc.lo, &sc.hi).iterations)
            })
        });
    }
    g.finish();
}

fn peers(c: &mut Criterion) {
    let all = [24, 48, 96, 192];
    bench_peer(c, "cdpr-qp active set", &all, &|n| Box::new(CdprQp::new(n, Method::ActiveSet)));
    bench_peer(c, "cdpr-qp paper", &all, &|n| {
        Box::new(CdprQp::new(n, Method::PrimalDualActiveSet))
    });
    let portable = Settings::default().simd(Simd::Portable);
    bench_peer(c, "cdpr-qp active set (portable)", &all, &|n| {
        Box::new(CdprQp::with_settings(n, portable))
    });
    bench_peer(c, "clarabel", &all, &|_| Box::new(Clarabel::new()));
    #[cfg(feature = "osqp")]
    bench_peer(c, "osqp", &all, &|_| Box::new(cdpr_qp_peers::Osqp::new()));
}

criterion_group!(benches, peers);
criterion_main!(benches);
