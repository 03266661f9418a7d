//! The condensed prediction and the QP data against independent dense constructions.

use crate::common::*;
use cdpr_mpc::prediction::{HorizonCoefficients, Linearisation};
use cdpr_mpc::{Controller, Mpc, MpcSettings, Regularisation};
use nalgebra::{DMatrix, DVector};

fn random_state(rng: &mut Rng) -> (V6, V6) {
    let x = rng.v6([-1.5, -0.8, 0.6, -0.3, -0.3, -0.3], [1.5, 0.8, 2.0, 0.3, 0.3, 0.3]);
    let t = rng.v6([-0.5, -0.5, -0.5, -0.4, -0.4, -0.4], [0.5, 0.5, 0.5, 0.4, 0.4, 0.4]);
    (x, t)
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().chain(b).fold(0.0f64, |s, v| s.max(v.abs()));
    a.iter().zip(b).fold(0.0f64, |e, (x, y)| e.max((x - y).abs())) / scale.max(1e-300)
}

/// `Y = D y + E U + F` from the closed form equals the rollout of `(A, B, v)` built from the
/// model, with the last tension vector held beyond `hc`.
#[test]
fn condensed_prediction_matches_rollout() {
    let robot = hrpcable();
    let mut rng = Rng::new(0x9e3779b97f4a7c15);
    for &(hp, hc) in &[(6, 3), (6, 6), (9, 1), (12, 5), (4, 4)] {
        for _ in 0..8 {
            let (x, t) = random_state(&mut rng);
            let dt = rng.range(0.002, 0.02);
            let lin = Linearisation::new(&robot, dt, &x, &t).unwrap();
            let (dy, e, f) = lin.dense_prediction(&HorizonCoefficients::new(hp, hc));
            let u = DVector::from_fn(8 * hc, |_, _| rng.range(100.0, 400.0));
            let predicted = &dy + &e * &u + &f;

            let (a, b, v) = dense_abv(&robot, dt, &x, &t);
            let y0 = stack(&x, &t);
            let mut y = y0.clone();
            let mut rollout = DVector::<f64>::zeros(12 * hp);
            for k in 0..hp {
                let j = k.min(hc - 1);
                y = &a * &y + &b * u.rows(8 * j, 8) + &v;
                rollout.rows_mut(12 * k, 12).copy_from(&y);
            }
            let err = max_rel(predicted.as_slice(), rollout.as_slice());
            assert!(err < 1e-13, "hp {hp} hc {hc}: relative error {err:e}");
            // D itself, from the closed form of A^k, against dense powers.
            let d_closed = lin.dense_state_matrix(hp);
            let mut p = DMatrix::<f64>::identity(12, 12);
            for k in 0..hp {
                p = &a * &p;
                let blk = d_closed.view((12 * k, 0), (12, 12)).into_owned();
                assert!(max_rel(blk.as_slice(), p.as_slice()) < 1e-14);
            }
            assert!(max_rel((&d_closed * &y0).as_slice(), dy.as_slice()) < 1e-15);
            // The frozen model of the crate is the same A, B, v.
            let (a2, b2, v2) = lin.dense_model();
            assert!(max_rel(a.as_slice(), a2.as_slice()) < 1e-14);
            assert!(max_rel(b.as_slice(), b2.as_slice()) < 1e-12);
            assert!(max_rel(v.as_slice(), v2.as_slice()) < 1e-12);
        }
    }
}

fn check_qp_data(hp: usize, hc: usize, per_step: bool, seed: u64) {
    let robot = hrpcable();
    let mut rng = Rng::new(seed);
    let (x, t) = random_state(&mut rng);
    let dt = 0.01;
    let mut settings = MpcSettings::<6, 8>::paper()
        .regularisation(Regularisation::Paper)
        .horizons(hp, hc)
        .sampling_time(dt);
    let ky = if per_step {
        let steps: Vec<(V6, V6)> =
            (0..hp).map(|_| (rng.v6([1e6; 6], [5e7; 6]), rng.v6([1e-4; 6], [1e-2; 6]))).collect();
        let ky = DVector::from_fn(12 * hp, |i, _| {
            let (p, w) = &steps[i / 12];
            if i % 12 < 6 { p[i % 12] } else { w[i % 12 - 6] }
        });
        settings = settings.state_weights_per_step(steps);
        ky
    } else {
        paper_ky(hp)
    };
    let ku: Vec<f64> = (0..8).map(|_| rng.range(1e-3, 1e-2)).collect();
    let kdu = rng.range(0.05, 1.0);
    settings = settings.tension_weights(V8::from_column_slice(&ku)).tension_step_weight(kdu);
    let mut mpc = Mpc::new(robot.clone(), settings).unwrap();
    let reference: Vec<_> = (0..hp)
        .map(|k| {
            let p = x + rng.v6([-0.05; 6], [0.05; 6]);
            sample(k as f64, p, rng.v6([-0.2; 6], [0.2; 6]))
        })
        .collect();
    let tau_prev = V8::from_fn(|_, _| rng.range(100.0, 300.0));
    mpc.linearise(&x, &t).unwrap();
    mpc.condense(&reference, &tau_prev).unwrap();

    let (a, b, v) = dense_abv(&robot, dt, &x, &t);
    let mut z = DVector::<f64>::zeros(8 * hc);
    z.rows_mut(0, 8).copy_from(&tau_prev);
    let dense = dense_qp(
        &a,
        &b,
        &v,
        &stack(&x, &t),
        &stack_reference(&reference, hp),
        &ky,
        &ku,
        kdu,
        &z,
        hp,
        hc,
    );
    let eh = max_rel(mpc.qp_hessian(), dense.hc_mat.as_slice());
    let ed = max_rel(mpc.qp_gradient(), dense.d.as_slice());
    assert!(eh < 1e-12, "hp {hp} hc {hc} per-step {per_step}: Hc relative error {eh:e}");
    assert!(ed < 1e-10, "hp {hp} hc {hc} per-step {per_step}: d relative error {ed:e}");
    // The Hessian handed to the QP is exactly symmetric.
    let n = 8 * hc;
    let h = mpc.qp_hessian();
    for i in 0..n {
        for j in 0..n {
            assert_eq!(h[i * n + j], h[j * n + i]);
        }
    }
}

/// `Hc` and `d` against `E^T K_Y E + K_U + Q^T K_D Q` and `E^T K_Y (D y + F - Y_d) - Q^T K_D z`
/// with E, D, F from dense powers of A.
#[test]
fn hessian_and_gradient_match_dense_paper_formulas() {
    for (i, &(hp, hc)) in [(6, 3), (6, 6), (5, 1), (10, 4), (3, 2)].iter().enumerate() {
        check_qp_data(hp, hc, false, 17 + i as u64);
        check_qp_data(hp, hc, true, 1017 + i as u64);
    }
}

/// Near hover with wide limits no bound is active, and the QP solution is the
/// unconstrained minimiser `-Hc^-1 d` of the dense cost.
#[test]
fn inactive_limits_give_the_unconstrained_minimiser() {
    let robot = hrpcable_limits(0.0, 2000.0);
    for &(hp, hc) in &[(6, 3), (6, 6), (20, 5)] {
        let settings =
            MpcSettings::<6, 8>::paper().regularisation(Regularisation::Paper).horizons(hp, hc);
        let mut mpc = Mpc::new(robot.clone(), settings).unwrap();
        let x = pose(0.1, -0.05, 1.1);
        let t = V6::new(0.02, -0.01, 0.0, 0.0, 0.01, 0.0);
        let reference: Vec<_> = (0..hp)
            .map(|k| sample(k as f64, pose(0.1 + 0.001 * k as f64, -0.05, 1.1), V6::zeros()))
            .collect();
        let tau_prev = V8::repeat(300.0);
        let out = mpc.solve_step(&x, &t, &reference, &tau_prev).unwrap();
        assert!(!out.limits_active, "hp {hp} hc {hc}: a bound is active");

        let (a, b, v) = dense_abv(&robot, 0.01, &x, &t);
        let mut z = DVector::<f64>::zeros(8 * hc);
        z.rows_mut(0, 8).copy_from(&tau_prev);
        let dense = dense_qp(
            &a,
            &b,
            &v,
            &stack(&x, &t),
            &stack_reference(&reference, hp),
            &paper_ky(hp),
            &[3.3e-3; 8],
            0.3,
            &z,
            hp,
            hc,
        );
        let u_star = dense.hc_mat.clone().cholesky().unwrap().solve(&(-&dense.d));
        assert!(u_star.iter().all(|&u| u > 0.0 && u < 2000.0));
        let u = mpc.tension_sequence().unwrap();
        let err = max_rel(u, u_star.as_slice());
        assert!(err < 1e-8, "hp {hp} hc {hc}: |U - U*| relative {err:e}");
        // The predicted twist is the twist block of y_1 = A y + B tau_d + v.
        let y1 = &a * stack(&x, &t) + &b * u_star.rows(0, 8) + &v;
        assert!((out.predicted_twist - y1.rows(6, 6)).norm() < 1e-9);
        // The predicted trajectory is the rollout of the frozen model under U.
        let traj: Vec<_> = mpc.predicted_trajectory().unwrap().collect();
        assert_eq!(traj.len(), hp);
        let y = &dense.d_mat * stack(&x, &t) + &dense.e * DVector::from_column_slice(u) + &dense.f;
        for (k, (pk, tk)) in traj.iter().enumerate() {
            assert!((pk - y.rows(12 * k, 6)).norm() < 1e-9);
            assert!((tk - y.rows(12 * k + 6, 6)).norm() < 1e-9);
        }
        assert_eq!(mpc.reference_len(), hp);
    }
}
