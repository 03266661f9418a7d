//! The small dense linear algebra of the kinematics: a Householder QR, the one
//! factorisation behind the FK steps (least squares), the closed-form tension
//! distributions (minimum-norm solutions) and the null-space bases; and the products and
//! norms whose rounding must not depend on whether m is known at compile time.
//!
//! nalgebra's own QR needs `DimMin` bounds that generic code cannot state, so this small
//! version works on any `R x C` matrix with `R >= C` directly. With fixed sizes it
//! allocates nothing.
//!
//! **Rounding independent of the dimension type.** The same robot must give the same bits
//! as a [`Robot`](cdpr_model::Robot) and as a [`DynRobot`](cdpr_model::DynRobot) (the CLI
//! runs on the latter, and its output is compared to the digit). nalgebra rounds two
//! things differently for `Dyn`: products with every dimension above 5 go to
//! `matrixmultiply` (another summation order), and dot products of 2, 3 or 4 entries of a
//! `Const` dimension use a fixed pairing that the `Dyn` loop does not. [`product_to`]
//! and [`norm_squared`] pin both to the fixed-size arithmetic; every product of two matrices
//! and every norm over the cables in this crate goes through them.

#[cfg(not(feature = "std"))]
use nalgebra::ComplexField;
use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, Matrix, OMatrix, OVector, Storage, StorageMut, U1, Vector};

/// `A = Q R` of an `R x C` matrix with `R >= C`, Householder vectors stored below the
/// diagonal.
#[derive(Debug, Clone)]
pub(crate) struct Qr<R: Dim, C: Dim>
where
    DefaultAllocator: Allocator<R, C> + Allocator<R> + Allocator<C>,
{
    qr: OMatrix<f64, R, C>,
    diag: OVector<f64, C>,
    beta: OVector<f64, C>,
}

impl<R: Dim, C: Dim> Qr<R, C>
where
    DefaultAllocator: Allocator<R, C> + Allocator<R> + Allocator<C>,
{
    /// Factorises `a` (`R >= C`; with `R < C` only the first `R` columns are reduced).
    pub(crate) fn new(mut a: OMatrix<f64, R, C>) -> Self {
        let (r, c) = a.shape_generic();
        let (rows, cols) = (r.value(), c.value());
        let mut diag = OVector::<f64, C>::zeros_generic(c, U1);
        let mut beta = OVector::<f64, C>::zeros_generic(c, U1);
        for k in 0..cols.min(rows) {
            let mut norm2 = 0.0;
            for i in k..rows {
                norm2 += a[(i, k)] * a[(i, k)];
            }
            let norm = norm2.sqrt();
            if norm == 0.0 {
                continue;
            }
            let akk = a[(k, k)];
            let alpha = if akk >= 0.0 { -norm } else { norm };
            a[(k, k)] = akk - alpha;
            // |v|^2 = 2 |x| (|x| + |x_k|) for v = x - alpha e_k.
            let b = 1.0 / (norm * (norm + akk.abs()));
            for j in (k + 1)..cols {
                let mut s = 0.0;
                for i in k..rows {
                    s += a[(i, k)] * a[(i, j)];
                }
                s *= b;
                for i in k..rows {
                    a[(i, j)] -= s * a[(i, k)];
                }
            }
            diag[k] = alpha;
            beta[k] = b;
        }
        Qr { qr: a, diag, beta }
    }

    fn rows(&self) -> usize {
        self.qr.nrows()
    }

    fn cols(&self) -> usize {
        self.qr.ncols()
    }

    /// Whether `|R_kk| > tol max_j |R_jj|` for every k (full column rank, numerically).
    pub(crate) fn is_full_rank(&self, tol: f64) -> bool {
        let max = self.diag.amax();
        max > 0.0 && self.diag.iter().all(|d| d.abs() > tol * max)
    }

    /// `y <- Q^T y`.
    fn apply_qt(&self, y: &mut OVector<f64, R>) {
        let rows = self.rows();
        for k in 0..self.cols().min(rows) {
            if self.beta[k] == 0.0 {
                continue;
            }
            let mut s = 0.0;
            for i in k..rows {
                s += self.qr[(i, k)] * y[i];
            }
            s *= self.beta[k];
            for i in k..rows {
                y[i] -= s * self.qr[(i, k)];
            }
        }
    }

    /// `y <- Q y`.
    fn apply_q(&self, y: &mut OVector<f64, R>) {
        let rows = self.rows();
        for k in (0..self.cols().min(rows)).rev() {
            if self.beta[k] == 0.0 {
                continue;
            }
            let mut s = 0.0;
            for i in k..rows {
                s += self.qr[(i, k)] * y[i];
            }
            s *= self.beta[k];
            for i in k..rows {
                y[i] -= s * self.qr[(i, k)];
            }
        }
    }

    /// The least-squares solution of `A x = b` (`R delta = Q^T b`). Requires full rank.
    pub(crate) fn solve_least_squares(&self, b: &OVector<f64, R>) -> OVector<f64, C> {
        let mut y = b.clone();
        self.apply_qt(&mut y);
        let cols = self.cols();
        let mut x = OVector::<f64, C>::zeros_generic(self.qr.shape_generic().1, U1);
        for k in (0..cols).rev() {
            let mut s = y[k];
            for j in (k + 1)..cols {
                s -= self.qr[(k, j)] * x[j];
            }
            x[k] = s / self.diag[k];
        }
        x
    }

    /// The minimum-norm solution `z` of `A^T z = y` (`z = Q_1 R^-T y`). Requires full rank.
    ///
    /// With `A = W^T` this is `W^+ y`, the pseudo-inverse of the closed-form methods.
    pub(crate) fn solve_min_norm_transposed(&self, y: &OVector<f64, C>) -> OVector<f64, R> {
        let mut z = OVector::<f64, R>::zeros_generic(self.qr.shape_generic().0, U1);
        for k in 0..self.cols() {
            let mut s = y[k];
            for j in 0..k {
                s -= self.qr[(j, k)] * z[j];
            }
            z[k] = s / self.diag[k];
        }
        self.apply_q(&mut z);
        z
    }

    /// Column `j` of the full `R x R` orthogonal factor `Q`. Columns `C..R` span the
    /// orthogonal complement of the range of `A` (the null space of `A^T`).
    pub(crate) fn q_column(&self, j: usize) -> OVector<f64, R> {
        let mut e = OVector::<f64, R>::zeros_generic(self.qr.shape_generic().0, U1);
        e[j] = 1.0;
        self.apply_q(&mut e);
        e
    }
}

/// `out = a b`, column by column through gemv: the arithmetic of nalgebra's fixed-size
/// product, whatever the dimension types (see the module docs). The caller allocates
/// `out`, which also spares generic callers an allocator bound that nalgebra's
/// where-clause inference would misread.
pub(crate) fn product_to<R1: Dim, C1: Dim, C2: Dim, SA, SB, SO>(
    a: &Matrix<f64, R1, C1, SA>,
    b: &Matrix<f64, C1, C2, SB>,
    out: &mut Matrix<f64, R1, C2, SO>,
) where
    SA: Storage<f64, R1, C1>,
    SB: Storage<f64, C1, C2>,
    SO: StorageMut<f64, R1, C2>,
{
    for j in 0..b.ncols() {
        out.column_mut(j).gemv(1.0, a, &b.column(j), 0.0);
    }
}

/// `|v|^2`, rounded as nalgebra rounds a fixed-size vector of the same length (see the
/// module docs).
pub(crate) fn norm_squared<D: Dim, S: Storage<f64, D>>(v: &Vector<f64, D, S>) -> f64 {
    match v.len() {
        2 => v.fixed_rows::<2>(0).norm_squared(),
        3 => v.fixed_rows::<3>(0).norm_squared(),
        4 => v.fixed_rows::<4>(0).norm_squared(),
        _ => v.norm_squared(),
    }
}

/// `|v|_2`, through [`norm_squared`].
pub(crate) fn norm<D: Dim, S: Storage<f64, D>>(v: &Vector<f64, D, S>) -> f64 {
    norm_squared(v).sqrt()
}

/// The Frobenius norm, summed column by column as nalgebra does, each column through
/// [`norm_squared`].
pub(crate) fn frobenius_norm<R: Dim, C: Dim, S: Storage<f64, R, C>>(
    a: &Matrix<f64, R, C, S>,
) -> f64 {
    let mut sum = 0.0;
    for j in 0..a.ncols() {
        sum += norm_squared(&a.column(j));
    }
    sum.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix4x2, Vector2, Vector4};

    fn sample() -> Matrix4x2<f64> {
        Matrix4x2::new(1.0, 2.0, -3.0, 0.5, 0.25, 4.0, 2.0, -1.0)
    }

    #[test]
    fn least_squares_matches_normal_equations() {
        let a = sample();
        let b = Vector4::new(1.0, -2.0, 0.5, 3.0);
        let x = Qr::new(a).solve_least_squares(&b);
        let normal = (a.transpose() * a).cholesky().unwrap().solve(&(a.transpose() * b));
        assert!((x - normal).amax() < 1e-12);
    }

    #[test]
    fn min_norm_matches_pseudo_inverse() {
        let a = sample();
        let y = Vector2::new(0.3, -1.7);
        let z = Qr::new(a).solve_min_norm_transposed(&y);
        // z = A (A^T A)^-1 y solves A^T z = y with the least norm.
        let expected = a * (a.transpose() * a).cholesky().unwrap().solve(&y);
        assert!((z - expected).amax() < 1e-12);
    }

    #[test]
    fn complement_columns_are_orthonormal_and_orthogonal_to_range() {
        let a = sample();
        let qr = Qr::new(a);
        let q2 = qr.q_column(2);
        let q3 = qr.q_column(3);
        assert!((q2.norm() - 1.0).abs() < 1e-12 && (q3.norm() - 1.0).abs() < 1e-12);
        assert!(q2.dot(&q3).abs() < 1e-12);
        assert!((a.transpose() * q2).amax() < 1e-12 && (a.transpose() * q3).amax() < 1e-12);
    }

    /// The reason for `product_to` and `norm_squared`: with nalgebra's own product and
    /// norm, a `Dyn` instantiation would not give the fixed-size bits.
    #[test]
    fn products_and_norms_round_alike_for_fixed_and_dynamic_sizes() {
        use nalgebra::{DMatrix, DVector, SMatrix};
        let a = SMatrix::<f64, 6, 8>::from_fn(|i, j| ((i * 8 + j) as f64 * 0.37).sin() / 3.0);
        let b = SMatrix::<f64, 8, 6>::from_fn(|i, j| ((i * 6 + j) as f64 * 0.71).cos() * 7.0);
        let ad = DMatrix::from_column_slice(6, 8, a.as_slice());
        let bd = DMatrix::from_column_slice(8, 6, b.as_slice());
        let fixed = a * b;
        let mut dynamic = DMatrix::zeros(6, 6);
        product_to(&ad, &bd, &mut dynamic);
        assert_eq!(fixed.as_slice(), dynamic.as_slice());
        let mut also_fixed = SMatrix::<f64, 6, 6>::zeros();
        product_to(&a, &b, &mut also_fixed);
        assert_eq!(fixed, also_fixed);
        // nalgebra's own product of the dynamic matrices rounds differently here, so the
        // equality above tests something.
        assert_ne!(fixed.as_slice(), (&ad * &bd).as_slice(), "nalgebra's Dyn product");
        for v in [[0.1, 0.7, 1e-3, 3.3], [1.0 / 3.0, 2.0 / 7.0, 5.0 / 11.0, 1.0 / 13.0]] {
            let (f, d) = (Vector4::from(v), DVector::from_column_slice(&v));
            assert_eq!(norm_squared(&f).to_bits(), f.norm_squared().to_bits());
            assert_eq!(norm_squared(&d).to_bits(), f.norm_squared().to_bits());
            assert_ne!(
                d.norm_squared().to_bits(),
                f.norm_squared().to_bits(),
                "nalgebra's Dyn norm"
            );
        }
    }

    #[test]
    fn rank_deficiency_is_detected() {
        let mut a = sample();
        let c0 = a.column(0).into_owned();
        a.set_column(1, &(2.0 * c0));
        assert!(!Qr::new(a).is_full_rank(1e-12));
        assert!(Qr::new(sample()).is_full_rank(1e-12));
    }
}
