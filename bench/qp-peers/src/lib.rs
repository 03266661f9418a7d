//! Peer-solver benchmarks for cdpr-qp (not published).
//!
//! This crate keeps Clarabel and OSQP out of the default build: it holds the
//! generator of MPC-like QP sequences, a high-accuracy reference, thin wrappers around
//! the peer solvers, a criterion bench (`benches/peers.rs`) and the
//! `qp_compare` example that prints the comparison table.

use std::time::Instant;

use cdpr_qp::{BoxQp, Method, Settings, Simd, WarmStart};

/// The workspace's one seeded generator (`cdpr-rng`): the scenarios are the same on every
/// platform.
pub use cdpr_rng::Rng;

/// One MPC period: a new `H` (column-major) and `d`.
#[derive(Debug, Clone)]
pub struct Period {
    /// Hessian, `n x n` column-major.
    pub h: Vec<f64>,
    /// Linear term.
    pub d: Vec<f64>,
}

/// A sequence of related QPs as an MPC of an 8-cable robot produces them.
///
/// Over a horizon of `N` steps the tensions `x` (n = 8N) map to predicted
/// wrenches through `E`, block lower-triangular with `E_ij = W_j c^(i-j)`,
/// where the 6 x 8 wrench matrices `W_j` drift slowly with the pose.
/// `H = E^T K E + r I` with `r` set every period so that `kappa(H)` equals
/// the requested value (`E^T K E` has a null space, so `lambda_min = r`);
/// `d` tracks the wrench of a moving tension profile that leaves
/// `[100, 400]` N part of the time, plus a pull of weight `r` to 250 N.
#[derive(Debug, Clone)]
pub struct QpSequence {
    /// Number of variables.
    pub n: usize,
    /// Lower bounds (100 N).
    pub lo: Vec<f64>,
    /// Upper bounds (400 N).
    pub hi: Vec<f64>,
    /// The periods.
    pub periods: Vec<Period>,
}

impl QpSequence {
    /// Builds `periods` QPs for a horizon of `horizon` steps (`n = 8 horizon`).
    pub fn mpc(horizon: usize, periods: usize, kappa: f64, seed: u64) -> Self {
        let (m, n) = (6 * horizon, 8 * horizon);
        let mut rng = Rng::new(seed);
        let w0: Vec<f64> = (0..48)
            .map(|k| if k % 6 < 3 { rng.range(-1.0, 1.0) } else { rng.range(-0.3, 0.3) })
            .collect();
        let dw: Vec<f64> = (0..48).map(|_| rng.range(-0.2, 0.2)).collect();
        let phase: Vec<f64> = (0..8).map(|_| rng.range(0.0, std::f64::consts::TAU)).collect();
        let kw: Vec<f64> = (0..m).map(|r| if r % 6 < 3 { 1.0 } else { 10.0 }).collect();
        let mut out = Vec::with_capacity(periods);
        for t in 0..periods {
            let mut e = vec![0.0; m * n];
            for bj in 0..horizon {
                let s = 0.02 * (t + bj) as f64;
                let w: Vec<f64> = w0.iter().zip(&dw).map(|(a, b)| a + b * s.sin()).collect();
                for bi in bj..horizon {
                    let c = 0.8f64.powi((bi - bj) as i32);
                    for col in 0..8 {
                        for row in 0..6 {
                            e[(bj * 8 + col) * m + bi * 6 + row] = c * w[col * 6 + row];
                        }
                    }
                }
            }
            let mut h = vec![0.0; n * n];
            for j in 0..n {
                for i in j..n {
                    let mut acc = 0.0;
                    for r in 0..m {
                        acc += e[i * m + r] * kw[r] * e[j * m + r];
                    }
                    h[j * n + i] = acc;
                    h[i * n + j] = acc;
                }
            }
            let r = power_iteration(&h, n) / (kappa - 1.0);
            for i in 0..n {
                h[i * n + i] += r;
            }
            let x_true: Vec<f64> = (0..n)
                .map(|j| {
                    let k = j / 8;
                    250.0 + 220.0 * (0.05 * (t + k) as f64 + phase[j % 8]).sin()
                })
                .collect();
            let mut wref = vec![0.0; m];
            for j in 0..n {
                for rr in 0..m {
                    wref[rr] += e[j * m + rr] * x_true[j];
                }
            }
            let d: Vec<f64> = (0..n)
                .map(|j| {
                    let mut acc = 0.0;
                    for rr in 0..m {
                        acc += e[j * m + rr] * kw[rr] * wref[rr];
                    }
                    -acc - r * 250.0
                })
                .collect();
            out.push(Period { h, d });
        }
        Self { n, lo: vec![100.0; n], hi: vec![400.0; n], periods: out }
    }
}

fn power_iteration(h: &[f64], n: usize) -> f64 {
    let mut v = vec![1.0; n];
    let mut lam = 0.0;
    for _ in 0..300 {
        let mut w = vec![0.0; n];
        for j in 0..n {
            for i in 0..n {
                w[i] += h[j * n + i] * v[j];
            }
        }
        let nrm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        lam = nrm / v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = w.iter().map(|x| x / nrm).collect();
    }
    lam
}

/// `a * b` as an unevaluated sum `hi + lo` (error-free with FMA).
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// `a + b` as `hi + lo`, error-free.
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// High-accuracy reference solution.
///
/// The working set comes from a cold solve with the exact active-set method;
/// the free block is then re-solved by iterative refinement whose residuals
/// are accumulated in double-double arithmetic, which removes the
/// `kappa * eps` error of a plain solve. Returns `None` if the refined point
/// violates a bound or a multiplier sign, i.e. if the working set was not
/// certified.
pub fn reference(h: &[f64], d: &[f64], lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
    let n = d.len();
    let mut qp = BoxQp::with_settings(n, Settings::default().max_refine(10));
    let sol = qp.solve(h, d, lo, hi, WarmStart::Cold).ok()?;
    let mut x = sol.x().to_vec();
    let free: Vec<usize> = (0..n).filter(|&i| !sol.active()[i].is_active()).collect();
    let f = free.len();
    let mut l = vec![0.0; f * f];
    for (c, &j) in free.iter().enumerate() {
        for (r, &i) in free.iter().enumerate() {
            l[c * f + r] = h[j * n + i];
        }
    }
    cdpr_qp::cholesky_in_place(&mut l, f, f).ok()?;
    let grad_dd = |x: &[f64], i: usize| -> f64 {
        let (mut s, mut e) = (d[i], 0.0);
        for j in 0..n {
            let (p, pe) = two_prod(h[j * n + i], x[j]);
            let (s2, se) = two_sum(s, p);
            s = s2;
            e += pe + se;
        }
        s + e
    };
    for _ in 0..8 {
        let mut r: Vec<f64> = free.iter().map(|&i| -grad_dd(&x, i)).collect();
        // L L^T z = r
        for k in 0..f {
            r[k] /= l[k * f + k];
            for i in k + 1..f {
                r[i] -= l[k * f + i] * r[k];
            }
        }
        for k in (0..f).rev() {
            for i in k + 1..f {
                r[k] -= l[k * f + i] * r[i];
            }
            r[k] /= l[k * f + k];
        }
        for (k, &i) in free.iter().enumerate() {
            x[i] += r[k];
        }
    }
    for i in 0..n {
        let g = grad_dd(&x, i);
        let ok = match sol.active()[i] {
            cdpr_qp::BoundState::Free => x[i] >= lo[i] && x[i] <= hi[i],
            cdpr_qp::BoundState::Lower => g >= -1e-9 * g.abs().max(1.0),
            cdpr_qp::BoundState::Upper => g <= 1e-9 * g.abs().max(1.0),
            cdpr_qp::BoundState::Fixed => true,
        };
        if !ok {
            return None;
        }
    }
    Some(x)
}

/// Result of one timed solve.
#[derive(Debug, Clone)]
pub struct Timed {
    /// Solution.
    pub x: Vec<f64>,
    /// Wall time in microseconds.
    pub micros: f64,
    /// Solver iterations.
    pub iterations: usize,
}

/// A solver that can be run over a [`QpSequence`].
pub trait Peer {
    /// Display name.
    fn name(&self) -> String;
    /// Solves one period (warm-starting from the previous one where the
    /// solver supports it), timing only the solve call.
    fn solve(&mut self, h: &[f64], d: &[f64], lo: &[f64], hi: &[f64]) -> Timed;
}

/// Shifts an MPC solution one step (8 variables) along the horizon,
/// repeating the last step: the standard MPC warm start.
pub fn shift<T: Copy>(prev: &[T], out: &mut [T]) {
    let n = prev.len();
    if n <= 8 {
        out.copy_from_slice(prev);
        return;
    }
    out[..n - 8].copy_from_slice(&prev[8..]);
    out[n - 8..].copy_from_slice(&prev[n - 8..]);
}

/// cdpr-qp with a given method, warm-started from the previous period's
/// solution and working set shifted by one step.
#[derive(Debug)]
pub struct CdprQp {
    qp: BoxQp,
    settings: Settings,
    x: Vec<f64>,
    st: Vec<cdpr_qp::BoundState>,
    started: bool,
}

impl CdprQp {
    /// A solver for `n` variables.
    pub fn new(n: usize, method: Method) -> Self {
        Self::with_settings(n, Settings::default().method(method))
    }

    /// A solver for `n` variables with these settings (for example
    /// [`Simd::Portable`], the two-lane kernels of a CPU without AVX2).
    pub fn with_settings(n: usize, settings: Settings) -> Self {
        Self {
            qp: BoxQp::with_settings(n, settings),
            settings,
            x: vec![0.0; n],
            st: vec![cdpr_qp::BoundState::Free; n],
            started: false,
        }
    }
}

impl Peer for CdprQp {
    fn name(&self) -> String {
        let method = match self.settings.method {
            Method::ActiveSet => "cdpr-qp active set",
            Method::PrimalDualActiveSet => "cdpr-qp paper",
        };
        match self.settings.simd {
            Simd::Portable => format!("{method} (portable)"),
            _ => method.into(),
        }
    }
    fn solve(&mut self, h: &[f64], d: &[f64], lo: &[f64], hi: &[f64]) -> Timed {
        let t = Instant::now();
        let warm =
            if self.started { WarmStart::PrimalActive(&self.x, &self.st) } else { WarmStart::Cold };
        let sol = self.qp.solve(h, d, lo, hi, warm).expect("cdpr-qp failed");
        let micros = t.elapsed().as_secs_f64() * 1e6;
        shift(sol.x(), &mut self.x);
        shift(sol.active(), &mut self.st);
        self.started = true;
        Timed { x: sol.x().to_vec(), micros, iterations: sol.iterations() }
    }
}

/// Upper triangle of a dense column-major matrix in CSC form.
fn triu_csc(h: &[f64], n: usize) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let (mut cp, mut ri, mut v) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            ri.push(i);
            v.push(h[j * n + i]);
        }
        cp.push(ri.len());
    }
    (cp, ri, v)
}

/// Clarabel 0.11 at 1e-8 tolerances. The solver is set up once; each period
/// updates `P` and `q` in place (presolve off so updates are allowed).
/// Interior-point methods cannot warm-start.
pub struct Clarabel {
    solver: Option<clarabel::solver::DefaultSolver<f64>>,
}

impl Default for Clarabel {
    fn default() -> Self {
        Self::new()
    }
}

impl Clarabel {
    /// A new wrapper.
    pub fn new() -> Self {
        Self { solver: None }
    }
}

impl Peer for Clarabel {
    fn name(&self) -> String {
        "Clarabel 0.11 (1e-8)".into()
    }
    fn solve(&mut self, h: &[f64], d: &[f64], lo: &[f64], hi: &[f64]) -> Timed {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
        let n = d.len();
        let t = Instant::now();
        match &mut self.solver {
            Some(s) => {
                let (_, _, v) = triu_csc(h, n);
                s.update_P(&v).expect("update_P");
                s.update_q(&d.to_vec()).expect("update_q");
            }
            None => {
                let (cp, ri, v) = triu_csc(h, n);
                let p = CscMatrix::new(n, n, cp, ri, v);
                // [I; -I] x + s = [hi; -lo], s >= 0
                let (mut ac, mut ar, mut av) = (vec![0usize], Vec::new(), Vec::new());
                for j in 0..n {
                    ar.extend([j, n + j]);
                    av.extend([1.0, -1.0]);
                    ac.push(ar.len());
                }
                let a = CscMatrix::new(2 * n, n, ac, ar, av);
                let mut b = hi.to_vec();
                b.extend(lo.iter().map(|v| -v));
                let cones = [SupportedConeT::NonnegativeConeT(2 * n)];
                let settings = DefaultSettingsBuilder::default()
                    .verbose(false)
                    .presolve_enable(false)
                    .tol_gap_abs(1e-8)
                    .tol_gap_rel(1e-8)
                    .tol_feas(1e-8)
                    .build()
                    .unwrap();
                self.solver = Some(
                    DefaultSolver::new(&p, d, &a, &b, &cones, settings).expect("clarabel setup"),
                );
            }
        }
        let s = self.solver.as_mut().unwrap();
        s.solve();
        let micros = t.elapsed().as_secs_f64() * 1e6;
        Timed { x: s.solution.x.clone(), micros, iterations: s.solution.iterations as usize }
    }
}

/// OSQP 0.6.3 at 1e-8 with polishing, warm-started from the previous
/// period's solution shifted by one step (as cdpr-qp is).
#[cfg(feature = "osqp")]
pub struct Osqp {
    prob: Option<osqp::Problem>,
    prev: Option<Vec<f64>>,
}

#[cfg(feature = "osqp")]
impl Default for Osqp {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(feature = "osqp")]
impl Osqp {
    /// A new wrapper.
    pub fn new() -> Self {
        Self { prob: None, prev: None }
    }
}

#[cfg(feature = "osqp")]
impl Peer for Osqp {
    fn name(&self) -> String {
        "OSQP 0.6.3 (1e-8, polish)".into()
    }
    fn solve(&mut self, h: &[f64], d: &[f64], lo: &[f64], hi: &[f64]) -> Timed {
        use osqp::{CscMatrix, Problem, Settings as OSettings, Status as OStatus};
        use std::borrow::Cow;
        let n = d.len();
        let t = Instant::now();
        let (cp, ri, v) = triu_csc(h, n);
        let pm = CscMatrix {
            nrows: n,
            ncols: n,
            indptr: Cow::Owned(cp),
            indices: Cow::Owned(ri),
            data: Cow::Owned(v),
        };
        match &mut self.prob {
            Some(p) => {
                p.update_P(pm);
                p.update_lin_cost(d);
            }
            None => {
                let am = CscMatrix {
                    nrows: n,
                    ncols: n,
                    indptr: Cow::Owned((0..=n).collect()),
                    indices: Cow::Owned((0..n).collect()),
                    data: Cow::Owned(vec![1.0; n]),
                };
                let settings = OSettings::default()
                    .verbose(false)
                    .eps_abs(1e-8)
                    .eps_rel(1e-8)
                    .polish(true)
                    .max_iter(100_000)
                    .warm_start(true);
                self.prob = Some(Problem::new(pm, d, am, lo, hi, &settings).expect("osqp setup"));
            }
        }
        let p = self.prob.as_mut().unwrap();
        if let Some(prev) = &self.prev {
            p.warm_start_x(prev);
        }
        let status = p.solve();
        let iterations = status.iter() as usize;
        let x = match status {
            OStatus::Solved(s) | OStatus::SolvedInaccurate(s) => s.x().to_vec(),
            other => match other.x() {
                Some(x) => x.to_vec(),
                None => panic!("osqp failed: {other:?}"),
            },
        };
        let micros = t.elapsed().as_secs_f64() * 1e6;
        let mut shifted = vec![0.0; n];
        shift(&x, &mut shifted);
        self.prev = Some(shifted);
        Timed { x, micros, iterations }
    }
}

/// Summary statistics of one solver over one QP sequence.
#[derive(Debug, Clone)]
pub struct Row {
    /// Solver name.
    pub name: String,
    /// Problem size.
    pub n: usize,
    /// Median time per period, microseconds.
    pub median_us: f64,
    /// 99th percentile, microseconds.
    pub p99_us: f64,
    /// Mean iterations per period.
    pub mean_iters: f64,
    /// Largest `|x - x_ref|` over all periods, newtons.
    pub max_err: f64,
}

/// Runs `peer` over the QP sequence `repeats` times (timings pooled) and
/// compares with the references. The first period of each pass is a jump
/// back to the start of the trajectory (a cold start in effect) and is left
/// out of the timing statistics, not of the error.
pub fn run(peer: &mut dyn Peer, sc: &QpSequence, refs: &[Vec<f64>], repeats: usize) -> Row {
    let mut times = Vec::new();
    let mut iters = 0usize;
    let mut err = 0.0f64;
    for _ in 0..repeats {
        for (k, (p, r)) in sc.periods.iter().zip(refs).enumerate() {
            let t = peer.solve(&p.h, &p.d, &sc.lo, &sc.hi);
            if k > 0 {
                times.push(t.micros);
                iters += t.iterations;
            }
            err = t.x.iter().zip(r).fold(err, |m, (a, b)| m.max((a - b).abs()));
        }
    }
    times.sort_by(f64::total_cmp);
    let q = |f: f64| times[((times.len() - 1) as f64 * f).round() as usize];
    Row {
        name: peer.name(),
        n: sc.n,
        median_us: q(0.5),
        p99_us: q(0.99),
        mean_iters: iters as f64 / times.len() as f64,
        max_err: err,
    }
}
