//! Dense kernels, one module each: the Cholesky factorisation
//! ([`cholesky`]), the forward and backward triangular solves
//! ([`forward`], [`backward`]), the product with `H` ([`gemv`]), the
//! mirrored copy of `H` ([`mirror`]), the gather of the free block
//! ([`gather`]), the measures of the KKT report ([`kkt`]) and the scalar
//! reductions ([`reduce`]). The factor that uses them, with its add and
//! delete updates, is [`Factor`](crate::factor::Factor).
//!
//! Storage is column-major with an explicit leading dimension `ld`, as in
//! LAPACK and nalgebra. Every inner loop runs down a contiguous column, with
//! rows as the lanes of explicit SIMD registers ([`Lanes`](lanes::Lanes):
//! four with FMA where the CPU has AVX2, else SSE2 / NEON pairs, chosen at
//! run time by [`dispatch!`](lanes::dispatch)). Explicit, because at these
//! sizes the auto-vectoriser tends to pair *columns* instead and pay for
//! transposes. A loop over rows takes full registers, then (four-lane case)
//! one pair, then one last row. Nothing here allocates.
//!
//! Each module keeps a plain scalar version of its kernel, simple loops in
//! the textbook order, as the oracle its tests compare the optimised kernel
//! against, on both register widths and on sizes that leave every kind of
//! remainder. They are test-only: nothing in a solve runs them.

use wide::f64x2;

pub(crate) mod backward;
pub(crate) mod cholesky;
pub(crate) mod forward;
pub(crate) mod gather;
pub(crate) mod gemv;
pub(crate) mod kkt;
pub(crate) mod lanes;
pub(crate) mod mirror;
pub(crate) mod reduce;

pub use cholesky::cholesky_in_place;

/// Square root that works without `std`, through the `sqrtpd` intrinsic.
///
/// Not `libm::sqrt`: on x86 that is a legacy-SSE `sqrtsd` in inline
/// assembly, which the compiler can neither schedule nor encode as VEX, and
/// in a build with AVX enabled every call then pays an SSE/AVX transition
/// (measured: the whole solve ran 2-3 times slower).
#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    f64x2::splat(x).sqrt().to_array()[0]
}

/// The consecutive `len`-long pieces of `a` (columns, or pairs of them),
/// each known to be exactly `len` long: unlike `chunks_exact`, no division
/// for the count up front, and unlike `chunks`, no bounds check on the
/// pieces' entries below `len`.
#[inline(always)]
pub(crate) fn pieces(a: &[f64], len: usize) -> impl Iterator<Item = &[f64]> {
    let mut rest = a;
    core::iter::from_fn(move || {
        let (piece, tail) = rest.split_at_checked(len)?;
        rest = tail;
        Some(piece)
    })
}

/// `H_ij` of a symmetric matrix stored as its lower triangle.
#[inline(always)]
pub(crate) fn sym(h: &[f64], n: usize, i: usize, j: usize) -> f64 {
    if i >= j { h[j * n + i] } else { h[i * n + j] }
}

/// Test data and the harness that runs a check on every register width.
#[cfg(test)]
pub(crate) mod testing {
    use alloc::vec::Vec;

    /// Runs the generic check `$check` with every [`Lanes`](super::lanes::Lanes)
    /// this CPU has: the portable pairs always (the only path off x86-64 or
    /// without AVX2), and the AVX2 quads where present, so both kernels are
    /// tested on any machine that can run them.
    macro_rules! each_lanes {
        ($check:ident) => {{
            $check($crate::kernels::lanes::Pairs);
            #[cfg(target_arch = "x86_64")]
            if let Some(v3) = pulp::x86::V3::try_new() {
                $check($crate::kernels::lanes::Quads(v3));
            }
        }};
    }
    pub(crate) use each_lanes;

    /// A seeded generator of uniform numbers in `[-0.5, 0.5)`.
    pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut rng = cdpr_rng::Rng::new(seed);
        move || rng.uniform() - 0.5
    }

    /// `M^T M + I / 2` for a random `n x n` `M`: symmetric positive
    /// definite, both triangles filled, column-major.
    pub(crate) fn spd(n: usize, seed: u64) -> Vec<f64> {
        let mut rnd = uniform(seed);
        let m: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
        let mut h = alloc::vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut t = 0.0;
                for k in 0..n {
                    t += m[k * n + i] * m[k * n + j];
                }
                h[j * n + i] = t + if i == j { 0.5 } else { 0.0 };
            }
        }
        h
    }

    /// The Cholesky factor of [`spd`]`(n, seed)` by the scalar reference,
    /// leading dimension `ld`, with NaN in its strict upper triangle and in
    /// the rows past `n`, which no solve may read; and its `1 / l_kk`.
    pub(crate) fn factor_of(n: usize, ld: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let h = spd(n, seed);
        let mut l = alloc::vec![f64::NAN; ld * n];
        for j in 0..n {
            l[j * ld + j..j * ld + n].copy_from_slice(&h[j * n + j..j * n + n]);
        }
        super::cholesky::cholesky_scalar(&mut l, (n, n), ld).unwrap();
        let dinv = (0..n).map(|k| 1.0 / l[k * ld + k]).collect();
        (l, dinv)
    }

    /// Whether `got` and `want` agree to `tol` relative to `1 + |want|`,
    /// entry by entry.
    pub(crate) fn close(got: &[f64], want: &[f64], tol: f64) -> bool {
        got.len() == want.len()
            && got.iter().zip(want).all(|(g, w)| (g - w).abs() <= tol * (1.0 + w.abs()))
    }
}
