//! Real-time shape: after construction no solve allocates. The counting
//! global allocator of `allocation-counter` sees every allocation of this
//! thread inside `measure`.

use crate::common::*;
use cdpr_qp::{BoundState, BoxQp, EqualityQp, Feasibility, Method, QpSolver, Settings, WarmStart};

#[test]
fn box_solves_do_not_allocate() {
    let mut rng = TestRng::new(1);
    let problems: Vec<_> = (0..5).map(|_| cdpr_problem(4, 1e6, &mut rng)).collect();
    let small = cdpr_problem(2, 1e4, &mut rng);
    let mut qp = BoxQp::new(64);
    let mut paper =
        BoxQp::with_settings(64, Settings::default().method(Method::PrimalDualActiveSet));
    let cyc_h = [18.01, 13.0, -13.0, 13.0, 10.01, -11.0, -13.0, -11.0, 14.01];
    let free = [BoundState::Free; 3];
    let info = allocation_counter::measure(|| {
        for (h, d, lo, hi) in &problems {
            qp.solve(h, d, lo, hi, WarmStart::Previous).unwrap();
            paper.solve(h, d, lo, hi, WarmStart::Cold).unwrap();
        }
        let (h, d, lo, hi) = &small;
        qp.solve(h, d, lo, hi, WarmStart::Cold).unwrap();
    });
    assert_eq!(info.count_total, 0, "{info:?}");
    let d2: Vec<f64> = small.1.iter().map(|v| v * 0.7).collect();
    let info = allocation_counter::measure(|| {
        qp.update_d(&d2).unwrap();
        qp.update_h(&small.0).unwrap();
        qp.resolve(WarmStart::Previous).unwrap();
        let st: [BoundState; 16] = [BoundState::Lower; 16];
        qp.resolve(WarmStart::Active(&st)).unwrap();
        qp.resolve(WarmStart::Primal(&d2)).unwrap();
        // The cycling example: paper method, fallback included.
        let s = paper
            .solve(
                &cyc_h,
                &[-1.0, -2.0, 3.0],
                &[0.0; 3],
                &[f64::INFINITY; 3],
                WarmStart::Active(&free),
            )
            .unwrap();
        assert!(s.fell_back());
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}

#[test]
fn equality_and_feasibility_do_not_allocate() {
    let mut rng = TestRng::new(2);
    let (n, p) = (8, 6);
    let a: Vec<f64> = (0..p * n).map(|_| rng.range(-1.0, 1.0)).collect();
    let t: Vec<f64> = (0..n).map(|_| rng.range(120.0, 380.0)).collect();
    let mut b = vec![0.0; p];
    for j in 0..n {
        for k in 0..p {
            b[k] += a[j * p + k] * t[j];
        }
    }
    let b_bad: Vec<f64> = b.iter().map(|v| v * 100.0).collect();
    let h = spd_with_kappa(n, 1e4, &mut rng);
    let d = vec![-1.0; n];
    let (lo, hi) = (vec![100.0; n], vec![400.0; n]);
    let mut qp = EqualityQp::new(n, p);
    let mut f = Feasibility::new(n, p);
    let info = allocation_counter::measure(|| {
        qp.solve(&h, &d, &a, &b, &lo, &hi, WarmStart::Cold).unwrap();
        qp.resolve(WarmStart::Previous).unwrap();
        qp.update_equalities(&a, &b_bad).unwrap();
        qp.resolve(WarmStart::Previous).unwrap();
        f.check(&a, &b, &lo, &hi).unwrap();
        f.check(&a, &b_bad, &lo, &hi).unwrap();
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}
