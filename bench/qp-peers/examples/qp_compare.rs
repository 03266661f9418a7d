//! Prints the MPC comparison table of cdpr-qp against Clarabel and OSQP.
//!
//! ```sh
//! cargo run --release -p cdpr-qp-peers --features osqp --example qp_compare
//! ```
//! Optional arguments: the sizes to run (default `24 48 96 192`). The rows
//! marked "(portable)" force the two-lane kernels that a CPU without AVX2
//! runs ([`cdpr_qp::Simd::Portable`]).
#![allow(missing_docs)]

use cdpr_qp::{Method, Settings, Simd};
use cdpr_qp_peers::{CdprQp, Clarabel, Peer, QpSequence, reference, run};

fn main() {
    let sizes: Vec<usize> = {
        let a: Vec<usize> = std::env::args().skip(1).filter_map(|s| s.parse().ok()).collect();
        if a.is_empty() { vec![24, 48, 96, 192] } else { a }
    };
    println!("| n | solver | median us | p99 us | iterations | max abs(x - x_ref) N |");
    println!("|---|---|---:|---:|---:|---:|");
    for n in sizes {
        let periods = if n <= 48 { 400 } else { 100 };
        let sc = QpSequence::mpc(n / 8, periods, 1e6, 42);
        let refs: Vec<Vec<f64>> = sc
            .periods
            .iter()
            .map(|p| reference(&p.h, &p.d, &sc.lo, &sc.hi).expect("reference not certified"))
            .collect();
        let active: f64 = sc
            .periods
            .iter()
            .zip(&refs)
            .map(|(_, r)| r.iter().filter(|v| **v == 100.0 || **v == 400.0).count() as f64)
            .sum::<f64>()
            / periods as f64;
        eprintln!("n = {n}: {periods} periods, {active:.1} active bounds on average");
        let portable = Settings::default().simd(Simd::Portable);
        let mut peers: Vec<(Box<dyn Peer>, usize)> = vec![
            (Box::new(CdprQp::new(n, Method::ActiveSet)), if n <= 48 { 50 } else { 10 }),
            (Box::new(CdprQp::new(n, Method::PrimalDualActiveSet)), if n <= 48 { 20 } else { 5 }),
            (Box::new(CdprQp::with_settings(n, portable)), if n <= 48 { 50 } else { 10 }),
            (Box::new(Clarabel::new()), 1),
        ];
        #[cfg(feature = "osqp")]
        peers.push((Box::new(cdpr_qp_peers::Osqp::new()), 1));
        for (peer, repeats) in peers.iter_mut() {
            // One untimed pass warms caches and the warm-start state.
            let _ = run(peer.as_mut(), &sc, &refs, 1);
            let row = run(peer.as_mut(), &sc, &refs, *repeats);
            println!(
                "| {} | {} | {:.2} | {:.2} | {:.1} | {:.2e} |",
                row.n, row.name, row.median_us, row.p99_us, row.mean_iters, row.max_err
            );
        }
    }
}
