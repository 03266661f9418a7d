//! Per-pose statics: wrench feasibility, wrench closure and the static metrics.
//!
//! All tests work on the wrench matrix `W` (n x m) of a pose and the tension limits, so
//! they apply to any model of `W` (point anchors, pulleys).

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DefaultAllocator, Dim, Dyn, SVector, U1};

use cdpr_model::{CableAllocator, CableVector, WrenchMatrix};
use cdpr_qp::{Feasibility, FeasibilityResult};

use super::error::{Result, WorkspaceError};

/// Relative threshold on `sigma_min / sigma_max` under which `W` counts as rank deficient.
pub const RANK_TOLERANCE: f64 = 1e-10;

/// Wrench-feasibility and wrench-closure tests through `cdpr-qp` problem 3, with the
/// solver built once (no allocation per test).
///
/// * Balancing an external wrench `w_e` within the limits is the feasibility of
///   `{tau : W tau = -w_e, tau_min <= tau <= tau_max}`.
/// * Wrench closure is the feasibility of `{tau : W tau = 0, tau >= 1}` together with
///   `rank W = n` (see [`StaticsSolver::wrench_closure`]).
///
/// **Certificate reuse.** An infeasible answer comes with a Farkas certificate `y`:
/// `y^T b > sup { y^T W tau : lo <= tau <= hi }`. Such a `y` proves infeasibility for
/// *any* `(W, b, lo, hi)` for which that inequality holds, and neighbouring poses of a
/// grid are often separated by the same `y`. So the last certificate is tried first
/// (O(n m)); only if it does not separate the new problem by a clear gap is the simplex
/// run. The gap demanded, `1e-8 S` with
/// `S = sum_k |y_k| |b_k| + sum_j (sum_k |y_k| |w_kj|) max(|lo_j|, |hi_j|)`, is ten times
/// the simplex's own feasibility tolerance bound (`feas_tol = 1e-9` relative to the row
/// scales gives `y^T (W tau - b) >= -1e-9 S` at any point it accepts), so a shortcut
/// answer is always the answer the simplex would give: membership does not depend on
/// the order in which poses are visited. Turn it off with
/// [`GenericStaticsSolver::set_certificate_reuse`].
///
/// Generic over the cable dimension `M`: [`StaticsSolver<N, M>`] for a fixed m,
/// [`DynStaticsSolver<N>`] for one given at construction.
#[derive(Debug, Clone)]
pub struct GenericStaticsSolver<const N: usize, M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    feasibility: Feasibility,
    rhs: [f64; N],
    lo: CableVector<M>,
    hi: CableVector<M>,
    tensions: CableVector<M>,
    certificate: Option<[f64; N]>,
    reuse: bool,
}

/// [`GenericStaticsSolver`] of m cables fixed at compile time.
pub type StaticsSolver<const N: usize, const M: usize> = GenericStaticsSolver<N, Const<M>>;
/// [`GenericStaticsSolver`] of a cable count given at construction
/// ([`GenericStaticsSolver::new_generic`] with `Dyn(m)`).
pub type DynStaticsSolver<const N: usize> = GenericStaticsSolver<N, Dyn>;

impl<const N: usize, const M: usize> Default for StaticsSolver<N, M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const M: usize> StaticsSolver<N, M> {
    /// A solver for n x m wrench matrices.
    pub fn new() -> Self {
        Self::new_generic(Const::<M>)
    }
}

impl<const N: usize, M: Dim> GenericStaticsSolver<N, M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    /// A solver for n x m wrench matrices, m given as `Const::<m>` or `Dyn(m)`.
    pub fn new_generic(cables: M) -> Self {
        GenericStaticsSolver {
            feasibility: Feasibility::new(cables.value(), N),
            rhs: [0.0; N],
            lo: CableVector::zeros_generic(cables, U1),
            hi: CableVector::zeros_generic(cables, U1),
            tensions: CableVector::zeros_generic(cables, U1),
            certificate: None,
            reuse: true,
        }
    }

    /// The number of cables m the solver is sized for.
    pub fn cable_count(&self) -> usize {
        self.lo.len()
    }

    /// Turns the reuse of the last infeasibility certificate on (the default) or off.
    pub fn set_certificate_reuse(&mut self, on: bool) {
        self.reuse = on;
        if !on {
            self.certificate = None;
        }
    }

    /// Whether the external wrench `wrench` can be balanced, `W tau + wrench = 0`, with
    /// `tension_min <= tau <= tension_max`. On success the tensions found are kept in
    /// [`StaticsSolver::last_tensions`].
    ///
    /// # Errors
    /// [`WorkspaceError::Solver`](super::WorkspaceError::Solver) on non-finite input or
    /// crossed limits; [`WorkspaceError::Dimension`] when `W` or a limit does not have
    /// one entry per cable of the solver.
    pub fn balances(
        &mut self,
        w: &WrenchMatrix<N, M>,
        wrench: &SVector<f64, N>,
        tension_min: &CableVector<M>,
        tension_max: &CableVector<M>,
    ) -> Result<bool> {
        self.balances_shifted(w, core::slice::from_ref(wrench), tension_min, 0.0, tension_max)
    }

    /// Whether every external wrench of `wrenches` can be balanced within the limits.
    ///
    /// # Errors
    /// As [`GenericStaticsSolver::balances`].
    pub fn balances_all(
        &mut self,
        w: &WrenchMatrix<N, M>,
        wrenches: &[SVector<f64, N>],
        tension_min: &CableVector<M>,
        tension_max: &CableVector<M>,
    ) -> Result<bool> {
        self.balances_shifted(w, wrenches, tension_min, 0.0, tension_max)
    }

    /// [`GenericStaticsSolver::balances_all`] with the minimum tensions raised by
    /// `delta` (0 for the limits themselves), loaded into the solver's own buffers.
    fn balances_shifted(
        &mut self,
        w: &WrenchMatrix<N, M>,
        wrenches: &[SVector<f64, N>],
        tension_min: &CableVector<M>,
        delta: f64,
        tension_max: &CableVector<M>,
    ) -> Result<bool> {
        let m = self.cable_count();
        check_len("W", w.ncols(), m)?;
        check_len("tension_min", tension_min.len(), m)?;
        check_len("tension_max", tension_max.len(), m)?;
        for i in 0..m {
            self.lo[i] = if delta == 0.0 { tension_min[i] } else { tension_min[i] + delta };
        }
        self.hi.copy_from(tension_max);
        for wrench in wrenches {
            for k in 0..N {
                self.rhs[k] = -wrench[k];
            }
            if !self.solve(w)? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Wrench closure: every wrench can be produced by non-negative tensions. This holds
    /// iff `W` has rank n and some `tau > 0` has `W tau = 0` (Gouttefarde and Gosselin
    /// 2006, IEEE T-RO 22(3), Theorem 1; Pham et al. 2006, Mech. Mach. Theory 41(1)).
    /// Scaling such a `tau` by `1 / min_i tau_i` shows it exists iff
    /// `{W tau = 0, tau >= 1}` is feasible, which is what is solved (problem 3, upper
    /// bounds infinite). The rank test is `sigma_min > RANK_TOLERANCE sigma_max`.
    /// Robots with `m <= n` are never in wrench closure.
    ///
    /// # Errors
    /// [`WorkspaceError::Solver`](super::WorkspaceError::Solver) on non-finite `W`;
    /// [`WorkspaceError::Dimension`] when `W` does not have one column per cable of the
    /// solver.
    pub fn wrench_closure(&mut self, w: &WrenchMatrix<N, M>) -> Result<bool> {
        let m = self.cable_count();
        check_len("W", w.ncols(), m)?;
        if m <= N || condition_number(w) > 1.0 / RANK_TOLERANCE {
            return Ok(false);
        }
        self.rhs = [0.0; N];
        self.lo.fill(1.0);
        self.hi.fill(f64::INFINITY);
        self.solve(w)
    }

    /// The minimum-tension margin: the largest `delta >= 0` such that every wrench of
    /// `wrenches` can be balanced with `tension_min + delta <= tau <= tension_max`, i.e.
    /// how far above its minimum every cable can be kept. `None` when the wrenches cannot
    /// be balanced at all (`delta = 0` infeasible). Computed by bisection on `delta` in
    /// `[0, min_i (tau_max_i - tau_min_i)]` with one feasibility test per step, to an
    /// absolute tolerance of `1e-6` N (feasibility is monotone in `delta`).
    ///
    /// # Errors
    /// As [`GenericStaticsSolver::balances`].
    pub fn tension_margin(
        &mut self,
        w: &WrenchMatrix<N, M>,
        wrenches: &[SVector<f64, N>],
        tension_min: &CableVector<M>,
        tension_max: &CableVector<M>,
    ) -> Result<Option<f64>> {
        if !self.balances_all(w, wrenches, tension_min, tension_max)? {
            return Ok(None);
        }
        // The smallest range, without the vector of ranges (an allocation for `Dyn`).
        let range = tension_max
            .iter()
            .zip(tension_min.iter())
            .map(|(h, l)| h - l)
            .fold(f64::INFINITY, f64::min);
        if self.balances_shifted(w, wrenches, tension_min, range, tension_max)? {
            return Ok(Some(range));
        }
        let (mut good, mut bad) = (0.0, range);
        while bad - good > 1e-6 {
            let mid = 0.5 * (good + bad);
            if self.balances_shifted(w, wrenches, tension_min, mid, tension_max)? {
                good = mid;
            } else {
                bad = mid;
            }
        }
        Ok(Some(good))
    }

    /// The tensions of the last successful [`GenericStaticsSolver::balances`] (a feasible
    /// point, not an optimised distribution: use the tension-distribution module for
    /// that).
    pub fn last_tensions(&self) -> &CableVector<M> {
        &self.tensions
    }

    fn solve(&mut self, w: &WrenchMatrix<N, M>) -> Result<bool> {
        if let Some(y) = &self.certificate
            && separates(y, w, &self.rhs, &self.lo, &self.hi)
        {
            return Ok(false);
        }
        match self.feasibility.check(
            w.as_slice(),
            &self.rhs,
            self.lo.as_slice(),
            self.hi.as_slice(),
        )? {
            FeasibilityResult::Feasible(x) => {
                self.tensions.as_mut_slice().copy_from_slice(x);
                Ok(true)
            }
            FeasibilityResult::Infeasible(c) => {
                if self.reuse && c.y.len() == N {
                    let mut y = [0.0; N];
                    y.copy_from_slice(c.y);
                    self.certificate = Some(y);
                }
                Ok(false)
            }
        }
    }
}

/// Whether `y` proves `{W tau = b, lo <= tau <= hi}` empty with a gap of at least
/// `1e-8 S` (see [`StaticsSolver`]). Infinite bounds make the supremum infinite unless
/// the corresponding `y^T w_j` is zero; such problems are left to the simplex.
fn separates<const N: usize, M: Dim>(
    y: &[f64; N],
    w: &WrenchMatrix<N, M>,
    b: &[f64; N],
    lo: &CableVector<M>,
    hi: &CableVector<M>,
) -> bool
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let mut gap = 0.0;
    let mut scale = 0.0;
    for k in 0..N {
        gap += y[k] * b[k];
        scale += (y[k] * b[k]).abs();
    }
    for j in 0..w.ncols() {
        let col = w.column(j);
        let mut c = 0.0;
        let mut c_abs = 0.0;
        for k in 0..N {
            c += y[k] * col[k];
            c_abs += (y[k] * col[k]).abs();
        }
        let bound = if c > 0.0 { hi[j] } else { lo[j] };
        if !bound.is_finite() {
            return false;
        }
        gap -= c * bound;
        scale += c_abs * lo[j].abs().max(hi[j].abs());
    }
    gap > 1e-8 * scale && scale > 0.0
}

/// The condition number `sigma_max / sigma_min` of `W` (2-norm; `+inf` when
/// `sigma_min = 0`). `W` mixes force rows (dimensionless unit vectors) and moment rows
/// (m), so the number depends on the length unit: it is reported in SI (metres).
pub fn condition_number<const N: usize, M: Dim>(w: &WrenchMatrix<N, M>) -> f64
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let sv = DMatrix::from_column_slice(N, w.ncols(), w.as_slice()).singular_values();
    let max = sv.iter().copied().fold(0.0f64, f64::max);
    let min = sv.iter().copied().fold(f64::INFINITY, f64::min);
    if min > 0.0 { max / min } else { f64::INFINITY }
}

/// The capacity margin of a pose: by how much the available wrench set contains the
/// required one (Guay, Cardou, Cruz-Ruiz and Caro, "Measuring how well a structure
/// supports varying external wrenches", New Advances in Mechanisms, Transmissions and
/// Applications, Springer 2014; Ruiz, Caro, Cardou, Guay, "ARACHNIS: analysis of robots
/// actuated by cables with handy and neat interface software", 2015).
///
/// The available wrench set `AWS = {W tau : tau_min <= tau <= tau_max}` is a zonotope.
/// Its facet normals are found by the hyperplane-shifting method (Bouchard, Moore and
/// Gosselin, "On the ability of a cable-driven robot to generate a prescribed set of
/// wrenches", ASME J. Mechanisms Robotics 2(1), 2010; Gouttefarde and Krut 2010): for
/// every set of n-1 linearly independent columns of `W`, the unit normal `e` orthogonal to
/// them (found by Gram-Schmidt) gives the two supporting half-spaces
/// `e^T f <= sum_i max(e^T w_i tau_min_i, e^T w_i tau_max_i)` and
/// `e^T f >= sum_i min(...)`; their intersection over all sets is the AWS. What is
/// computed is
///
/// `s = min over required cable wrenches f_v = -w_e,v, min over facets j of (d_j - e_j^T f_v)`,
///
/// the smallest signed distance from a vertex of the required wrench set to a facet
/// hyperplane. `s >= 0` iff every required wrench is balanceable; when `s > 0` it is the
/// radius of the largest ball around the worst vertex that stays in the AWS. When `s < 0`
/// its magnitude is the largest facet violation (a lower bound of the distance to the AWS).
/// Distances are Euclidean in wrench space with N and N m added as numbers (the units of
/// Guay et al.); scale the moment rows beforehand if another weighting is wanted.
/// When no n-1 columns are independent (`rank W < n - 1`) the AWS has no facet and
/// `-inf` is returned.
///
/// # Panics
/// When a limit does not have one entry per column of `W` (only possible with a cable
/// count known at run time).
pub fn capacity_margin<const N: usize, M: Dim>(
    w: &WrenchMatrix<N, M>,
    tension_min: &CableVector<M>,
    tension_max: &CableVector<M>,
    wrenches: &[SVector<f64, N>],
) -> f64
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let m = w.ncols();
    assert!(
        tension_min.len() == m && tension_max.len() == m,
        "capacity_margin: {} and {} limits for {m} cables",
        tension_min.len(),
        tension_max.len()
    );
    let k = N - 1;
    let mut margin = f64::INFINITY;
    let mut found = false;
    let mut idx = [0usize; N];
    for (i, v) in idx.iter_mut().enumerate().take(k) {
        *v = i;
    }
    loop {
        if let Some(e) = facet_normal(w, &idx[..k]) {
            found = true;
            let mut up = 0.0;
            let mut down = 0.0;
            for i in 0..m {
                let p = e.dot(&w.column(i));
                let (a, b) = (p * tension_min[i], p * tension_max[i]);
                up += a.max(b);
                down += a.min(b);
            }
            for we in wrenches {
                let proj = -e.dot(we);
                margin = margin.min(up - proj).min(proj - down);
            }
        }
        // Next k-combination of 0..m in lexicographic order.
        let mut pos = k;
        loop {
            if pos == 0 {
                return if found { margin } else { f64::NEG_INFINITY };
            }
            pos -= 1;
            if idx[pos] < m - k + pos {
                break;
            }
        }
        idx[pos] += 1;
        for j in pos + 1..k {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// The unit vector orthogonal to the columns `cols` (n - 1 of them) of `w`, or `None` when
/// they are dependent.
fn facet_normal<const N: usize, M: Dim>(
    w: &WrenchMatrix<N, M>,
    cols: &[usize],
) -> Option<SVector<f64, N>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let mut basis = [SVector::<f64, N>::zeros(); N];
    for (r, &c) in cols.iter().enumerate() {
        let col: SVector<f64, N> = w.column(c).into_owned();
        let norm0 = col.norm();
        let mut v = col;
        // Two passes of Gram-Schmidt keep the basis orthogonal to rounding.
        for _ in 0..2 {
            for q in &basis[..r] {
                v -= q * q.dot(&v);
            }
        }
        let norm = v.norm();
        if norm <= 1e-10 * norm0 || norm == 0.0 {
            return None;
        }
        basis[r] = v / norm;
    }
    let r = cols.len();
    // The coordinate axis least represented in the basis has the largest residual.
    let mut best = 0;
    let mut best_weight = f64::INFINITY;
    for axis in 0..N {
        let weight: f64 = basis[..r].iter().map(|q| q[axis] * q[axis]).sum();
        if weight < best_weight {
            best_weight = weight;
            best = axis;
        }
    }
    let mut e = SVector::<f64, N>::zeros();
    e[best] = 1.0;
    for _ in 0..2 {
        for q in &basis[..r] {
            e -= q * q.dot(&e);
        }
    }
    let norm = e.norm();
    if norm == 0.0 { None } else { Some(e / norm) }
}

fn check_len(field: &'static str, got: usize, expected: usize) -> Result<()> {
    if got == expected { Ok(()) } else { Err(WorkspaceError::Dimension { field, expected, got }) }
}
