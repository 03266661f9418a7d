//! Problem generators and independent oracles for the integration tests.
//! Nothing here uses the crate's own linear algebra.
#![allow(dead_code, missing_docs)]

/// The workspace's one seeded generator (`cdpr-rng`), for test data.
pub use cdpr_rng::Rng as TestRng;

pub fn at(m: &[f64], rows: usize, i: usize, j: usize) -> f64 {
    m[j * rows + i]
}

/// `C = A^T B` for column-major `A` (m x n), `B` (m x k).
pub fn atb(a: &[f64], b: &[f64], m: usize, n: usize, k: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * k];
    for j in 0..k {
        for i in 0..n {
            let mut s = 0.0;
            for r in 0..m {
                s += a[i * m + r] * b[j * m + r];
            }
            c[j * n + i] = s;
        }
    }
    c
}

/// Random orthogonal matrix by modified Gram-Schmidt of a Gaussian matrix.
pub fn orthogonal(n: usize, rng: &mut TestRng) -> Vec<f64> {
    let mut q: Vec<f64> = (0..n * n).map(|_| rng.normal()).collect();
    for j in 0..n {
        for k in 0..j {
            let dot: f64 = (0..n).map(|r| q[j * n + r] * q[k * n + r]).sum();
            for r in 0..n {
                q[j * n + r] -= dot * q[k * n + r];
            }
        }
        let nrm: f64 = (0..n).map(|r| q[j * n + r].powi(2)).sum::<f64>().sqrt();
        for r in 0..n {
            q[j * n + r] /= nrm;
        }
    }
    q
}

/// SPD matrix `Q diag(l) Q^T`, eigenvalues log-spaced in `[1, kappa]`,
/// symmetrised exactly.
pub fn spd_with_kappa(n: usize, kappa: f64, rng: &mut TestRng) -> Vec<f64> {
    let q = orthogonal(n, rng);
    let l: Vec<f64> =
        (0..n).map(|k| if n == 1 { 1.0 } else { kappa.powf(k as f64 / (n - 1) as f64) }).collect();
    let mut h = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..=j {
            let mut s = 0.0;
            for k in 0..n {
                s += q[k * n + i] * l[k] * q[k * n + j];
            }
            h[j * n + i] = s;
            h[i * n + j] = s;
        }
    }
    h
}

/// A CDPR-shaped MPC Hessian over `horizon` steps of an 8-cable robot:
/// `E` stacks random 6 x 8 wrench matrices in a block lower-triangular
/// prediction pattern (`E_ij = W_j c^(i-j)`), `H = E^T K E + r I` with `r`
/// chosen so that `kappa(H) = kappa` (the null space of `E^T K E` makes the
/// smallest eigenvalue exactly `r`). `d` tracks the wrenches of a random
/// tension profile in `[0, 500]` N plus a pull to 250 N, so that a fair share
/// of the `[100, 400]` bounds is active. Returns `(h, d, lo, hi)`.
pub fn cdpr_problem(
    horizon: usize,
    kappa: f64,
    rng: &mut TestRng,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let (m, n) = (6 * horizon, 8 * horizon);
    let w: Vec<Vec<f64>> = (0..horizon)
        .map(|_| {
            (0..48)
                .map(|k| if k % 6 < 3 { rng.range(-1.0, 1.0) } else { rng.range(-0.3, 0.3) })
                .collect()
        })
        .collect();
    let mut e = vec![0.0; m * n];
    for bi in 0..horizon {
        for bj in 0..=bi {
            let c = 0.8f64.powi((bi - bj) as i32);
            for col in 0..8 {
                for row in 0..6 {
                    e[(bj * 8 + col) * m + bi * 6 + row] = c * w[bj][col * 6 + row];
                }
            }
        }
    }
    let kw: Vec<f64> = (0..m).map(|r| if r % 6 < 3 { 1.0 } else { 10.0 }).collect();
    let mut ke = e.clone();
    for j in 0..n {
        for r in 0..m {
            ke[j * m + r] *= kw[r];
        }
    }
    let mut h = atb(&e, &ke, m, n, n);
    symmetrise(&mut h, n);
    let lmax = power_iteration(&h, n);
    let r = lmax / (kappa - 1.0);
    for i in 0..n {
        h[i * n + i] += r;
    }
    let t: Vec<f64> = (0..n).map(|_| rng.range(0.0, 500.0)).collect();
    let mut wref = vec![0.0; m];
    for j in 0..n {
        for r in 0..m {
            wref[r] += e[j * m + r] * t[j];
        }
    }
    let kwref: Vec<f64> = wref.iter().zip(&kw).map(|(a, b)| a * b).collect();
    let etkw = atb(&e, &kwref, m, n, 1);
    let d: Vec<f64> = etkw.iter().map(|v| -v - r * 250.0).collect();
    (h, d, vec![100.0; n], vec![400.0; n])
}

pub fn symmetrise(h: &mut [f64], n: usize) {
    for j in 0..n {
        for i in j + 1..n {
            let v = 0.5 * (h[j * n + i] + h[i * n + j]);
            h[j * n + i] = v;
            h[i * n + j] = v;
        }
    }
}

pub fn power_iteration(h: &[f64], n: usize) -> f64 {
    let mut v = vec![1.0; n];
    let mut lam = 0.0;
    for _ in 0..500 {
        let w = matvec(h, n, &v);
        let nrm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        lam = nrm / v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = w.iter().map(|x| x / nrm).collect();
    }
    lam
}

pub fn matvec(h: &[f64], n: usize, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; n];
    for j in 0..n {
        for i in 0..n {
            y[i] += h[j * n + i] * x[j];
        }
    }
    y
}

pub fn objective(h: &[f64], d: &[f64], x: &[f64]) -> f64 {
    let n = d.len();
    let hx = matvec(h, n, x);
    (0..n).map(|i| 0.5 * x[i] * hx[i] + d[i] * x[i]).sum()
}

/// Independent KKT check of a box (and optional equality) solution with
/// multipliers `y`: returns the worst violation relative to the rounding
/// scale `sum_j |h_ij x_j| + |d_i| + |A^T||y|`.
pub fn kkt_violation(
    h: &[f64],
    d: &[f64],
    a: &[f64],
    b: &[f64],
    lo: &[f64],
    hi: &[f64],
    x: &[f64],
    y: &[f64],
) -> f64 {
    let n = d.len();
    let p = b.len();
    let mut worst = 0.0f64;
    for i in 0..n {
        assert!(x[i] >= lo[i] && x[i] <= hi[i], "x[{i}] = {} outside [{}, {}]", x[i], lo[i], hi[i]);
    }
    for i in 0..n {
        let mut g = d[i];
        let mut s = d[i].abs();
        for j in 0..n {
            g += h[j * n + i] * x[j];
            s += (h[j * n + i] * x[j]).abs();
        }
        for k in 0..p {
            g -= a[i * p + k] * y[k];
            s += (a[i * p + k] * y[k]).abs();
        }
        let s = s.max(1e-300);
        let v = if x[i] == lo[i] && x[i] == hi[i] {
            0.0
        } else if x[i] == lo[i] {
            (-g).max(0.0)
        } else if x[i] == hi[i] {
            g.max(0.0)
        } else {
            g.abs()
        };
        worst = worst.max(v / s);
    }
    for k in 0..p {
        let mut r = b[k];
        let mut s = b[k].abs();
        for j in 0..n {
            r -= a[j * p + k] * x[j];
            s += (a[j * p + k] * x[j]).abs();
        }
        worst = worst.max(r.abs() / s.max(1e-300));
    }
    worst
}

/// Solves `M z = r` (dense, column-major, `m x m`) by Gaussian elimination
/// with partial pivoting. Returns `None` if singular.
pub fn gauss_solve(mut mat: Vec<f64>, mut r: Vec<f64>, m: usize) -> Option<Vec<f64>> {
    for k in 0..m {
        let piv = (k..m).max_by(|&a, &b| mat[k * m + a].abs().total_cmp(&mat[k * m + b].abs()))?;
        if mat[k * m + piv].abs() < 1e-300 {
            return None;
        }
        for c in 0..m {
            mat.swap(c * m + k, c * m + piv);
        }
        r.swap(k, piv);
        for i in k + 1..m {
            let f = mat[k * m + i] / mat[k * m + k];
            for c in k..m {
                mat[c * m + i] -= f * mat[c * m + k];
            }
            r[i] -= f * r[k];
        }
    }
    for k in (0..m).rev() {
        let mut s = r[k];
        for c in k + 1..m {
            s -= mat[c * m + k] * r[c];
        }
        r[k] = s / mat[k * m + k];
    }
    Some(r)
}

/// Brute force over all 3^n working sets (free / lower / upper), with
/// optional equalities: the feasible working-set minimiser of least
/// objective is the optimum. Returns `None` if no working set is feasible.
pub fn brute_force(
    h: &[f64],
    d: &[f64],
    a: &[f64],
    b: &[f64],
    lo: &[f64],
    hi: &[f64],
) -> Option<Vec<f64>> {
    let n = d.len();
    let p = b.len();
    let mut best: Option<(f64, Vec<f64>)> = None;
    let total = 3usize.pow(n as u32);
    'sets: for code in 0..total {
        let mut c = code;
        let mut x = vec![0.0; n];
        let mut free = Vec::new();
        for i in 0..n {
            match c % 3 {
                0 => free.push(i),
                1 if lo[i].is_finite() => x[i] = lo[i],
                2 if hi[i].is_finite() && lo[i] != hi[i] => x[i] = hi[i],
                _ => continue 'sets,
            }
            c /= 3;
        }
        let f = free.len();
        if f < p {
            continue;
        }
        let m = f + p;
        let mut kkt = vec![0.0; m * m];
        let mut rhs = vec![0.0; m];
        for (r, &i) in free.iter().enumerate() {
            for (cc, &j) in free.iter().enumerate() {
                kkt[cc * m + r] = h[j * n + i];
            }
            let mut v = -d[i];
            for j in 0..n {
                if !free.contains(&j) {
                    v -= h[j * n + i] * x[j];
                }
            }
            rhs[r] = v;
            for k in 0..p {
                kkt[(f + k) * m + r] = a[i * p + k];
                kkt[r * m + f + k] = a[i * p + k];
            }
        }
        for k in 0..p {
            let mut v = b[k];
            for j in 0..n {
                if !free.contains(&j) {
                    v -= a[j * p + k] * x[j];
                }
            }
            rhs[f + k] = v;
        }
        let Some(z) = gauss_solve(kkt, rhs, m) else { continue };
        for (r, &i) in free.iter().enumerate() {
            x[i] = z[r];
            let tol = 1e-9 * (1.0 + x[i].abs());
            if x[i] < lo[i] - tol || x[i] > hi[i] + tol {
                continue 'sets;
            }
            x[i] = x[i].clamp(lo[i], hi[i]);
        }
        let obj = objective(h, d, &x);
        if best.as_ref().is_none_or(|(o, _)| obj < *o) {
            best = Some((obj, x));
        }
    }
    best.map(|(_, x)| x)
}

/// Clarabel reference solution (box rows as nonnegative-cone slacks,
/// equalities as a zero cone), at tight tolerances.
pub fn clarabel_solve(
    h: &[f64],
    d: &[f64],
    a: &[f64],
    b: &[f64],
    lo: &[f64],
    hi: &[f64],
) -> Vec<f64> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
    let n = d.len();
    let p = b.len();
    // P: upper triangle, CSC.
    let (mut pc, mut pr, mut pv) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            pr.push(i);
            pv.push(h[j * n + i]);
        }
        pc.push(pr.len());
    }
    let pm = CscMatrix::new(n, n, pc, pr, pv);
    // Rows: equalities, then x <= hi, then -x <= -lo (finite only).
    let up: Vec<usize> = (0..n).filter(|&i| hi[i].is_finite()).collect();
    let dn: Vec<usize> = (0..n).filter(|&i| lo[i].is_finite()).collect();
    let m = p + up.len() + dn.len();
    let (mut ac, mut ar, mut av) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for k in 0..p {
            if a[j * p + k] != 0.0 {
                ar.push(k);
                av.push(a[j * p + k]);
            }
        }
        if let Some(r) = up.iter().position(|&i| i == j) {
            ar.push(p + r);
            av.push(1.0);
        }
        if let Some(r) = dn.iter().position(|&i| i == j) {
            ar.push(p + up.len() + r);
            av.push(-1.0);
        }
        ac.push(ar.len());
    }
    let am = CscMatrix::new(m, n, ac, ar, av);
    let mut rhs = b.to_vec();
    rhs.extend(up.iter().map(|&i| hi[i]));
    rhs.extend(dn.iter().map(|&i| -lo[i]));
    let mut cones = Vec::new();
    if p > 0 {
        cones.push(SupportedConeT::ZeroConeT(p));
    }
    if up.len() + dn.len() > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(up.len() + dn.len()));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&pm, d, &am, &rhs, &cones, settings).unwrap();
    solver.solve();
    solver.solution.x.clone()
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}
