//! Typed errors. Every variant names the field and, where there is one, the
//! index and value at fault, so that a caller can report bad input precisely.
//!
//! The conventions, which this crate sets for the workspace's error types: one
//! `#[non_exhaustive]` `thiserror` enum per crate; a variant that wraps
//! another error takes it through `#[source]` or `#[from]` and does not
//! also print it in its own message (a reporter that walks the chain would
//! show it twice); and nothing on the failure path of a solve allocates, so
//! the fields are `&'static str` names, indices and values (the enum is
//! `Copy`), never a `String` built for the occasion. `QpError` wraps no
//! other error, so it has no sources.

/// Errors returned by the solvers of this crate.
///
/// An infeasible problem is *not* an error: it is reported through
/// [`Status::Infeasible`](crate::Status::Infeasible) or
/// [`FeasibilityResult::Infeasible`](crate::FeasibilityResult::Infeasible).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum QpError {
    /// A problem dimension is larger than the capacity the solver was built for.
    #[error("{what} = {got} exceeds the solver capacity {capacity}")]
    Capacity {
        /// Which dimension (`"n"` or `"p"`).
        what: &'static str,
        /// The dimension asked for.
        got: usize,
        /// The capacity given at construction.
        capacity: usize,
    },
    /// A slice does not have the length implied by the problem dimensions.
    #[error("`{field}` has length {got}, expected {expected}")]
    Dimension {
        /// Name of the argument (`"h"`, `"d"`, `"lo"`, `"hi"`, `"a"`, `"b"`, `"warm"`).
        field: &'static str,
        /// The length implied by `n` and `p`.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A number is NaN, or infinite where only finite values make sense
    /// (`H`, `d`, `A`, `b`, `lo = +inf`, `hi = -inf`).
    #[error("`{field}[{index}]` = {value} is not allowed (must be finite{})", if *.bound { " or an infinite bound on the open side" } else { "" })]
    NonFinite {
        /// Name of the argument.
        field: &'static str,
        /// Flat (column-major for matrices) index of the bad entry.
        index: usize,
        /// The offending value.
        value: f64,
        /// Whether the field is a bound (where one infinity is allowed).
        bound: bool,
    },
    /// `lo[index] > hi[index]`.
    #[error("crossed bounds at index {index}: lo = {lo} > hi = {hi}")]
    CrossedBounds {
        /// Variable index.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A Cholesky pivot of (a principal block of) `H` was not safely positive:
    /// `H` is not positive definite, or is singular to working precision.
    #[error("H is not positive definite: pivot {pivot:e} for variable {index}")]
    NotPositiveDefinite {
        /// Variable whose pivot failed.
        index: usize,
        /// The pivot value (squared diagonal of the Cholesky factor).
        pivot: f64,
    },
    /// `H` is not symmetric: `h[row, col]` and `h[col, row]` differ by more
    /// than `1e-9 sqrt(h_ii h_jj)` (from [`check_symmetric`](crate::check_symmetric);
    /// the solvers themselves read only the lower triangle).
    #[error("H is not symmetric: H[{row},{col}] = {lower} but H[{col},{row}] = {upper}")]
    NotSymmetric {
        /// Row of the lower-triangle entry.
        row: usize,
        /// Column of the lower-triangle entry.
        col: usize,
        /// `H[row, col]`.
        lower: f64,
        /// `H[col, row]`.
        upper: f64,
    },
    /// The equality constraints are linearly dependent on the free variables
    /// (`A` does not have full row rank), so the multipliers are not unique.
    #[error("equality matrix A is rank deficient (row {row} is dependent)")]
    RankDeficient {
        /// A row of `A` found dependent on the others.
        row: usize,
    },
    /// There must be no more equalities than variables (`p <= n`).
    #[error("p = {p} equalities need p <= n = {n}")]
    TooManyEqualities {
        /// Number of equalities.
        p: usize,
        /// Number of variables.
        n: usize,
    },
}
