//! Condensing: the QP data `Hc` and `d` of paper eq. 11 from the linearisation, with work
//! near the minimum.
//!
//! # Hessian
//!
//! `Hc = E^T K_Y E + K_U + Q^T K_D Q`. With `E(k, j) = [a_kj Bx; b_kj Bt]` (see
//! [`crate::prediction`]) and `K_Y` block-diagonal per step, `K_Yk = diag(Kx_k, Kt_k)`,
//!
//! ```text
//! Hc(i, j) = sum_k a_ki a_kj Bx^T Kx_k Bx + b_ki b_kj Bt^T Kt_k Bt     (m x m)
//! ```
//!
//! * `K_Y` repeated over the horizon (the paper's case): `Hc(i, j) = c_ij Gx + s_ij Gt` with
//!   `Gx = Bx^T Kx Bx`, `Gt = Bt^T Kt Bt` formed once per step (`2 n m^2` multiply-adds) and
//!   the scalars `c_ij = sum_k a_ki a_kj`, `s_ij = sum_k b_ki b_kj` tabulated at construction.
//!   Each entry of `Hc` then costs 2 multiply-adds: `2 (hc m)^2` in all.
//! * `K_Y` per step: the basis is the `2n` rank-one matrices `Bx_r^T Bx_r`, `Bt_r^T Bt_r` (rows
//!   of `Bx`, `Bt`; `2 n m^2`), with tabulated weights `sum_k a_ki a_kj Kx_k[r]`; each entry
//!   costs `2n` multiply-adds.
//!
//! Block `(i, j)` equals block `(j, i)` (a combination of symmetric matrices with coefficients
//! symmetric in `(i, j)`), so `Hc` is written column by column, each column of a block row
//! being the same combination of one column of the basis; for `hc m = 24` on HRPCable that is
//! 1 152 multiply-adds. (Computing only the lower blocks and mirroring them halves the
//! arithmetic but not the memory traffic; it measured the same speed.) `K_U + Q^T K_D Q` is constant: it
//! adds `K_U + k_du (2 I or I)` on the diagonal and `-k_du I` on the first block off-diagonals.
//! `Hc` is written column-major into the caller's buffer (the QP's own, in place).
//!
//! A dense construction (`E` explicitly, then `E^T K_Y E`) costs `(m hc)^2 2 n hp`
//! multiply-adds: 3.8 million for hp = 50, hc = 10 on HRPCable, against about 7 000 here.
//!
//! # Gradient
//!
//! `d = E^T K_Y (D y + F - Y_d) - Q^T K_D z`, and `Q^T z = [tau_prev; 0; ...]`. With the
//! residuals `r_k = A^k y + F_k - y_dk = [x + k dt P t + k(k+1)/2 vx - x_dk; t + k vt - t_dk]`
//! (about `6 n hp` flops) weighted by `K_Yk`, the horizon sums `ax_j = sum_k a_kj Kx_k rx_k`
//! and `at_j = sum_k b_kj Kt_k rt_k` follow for all `j` from three running sums over `k`
//! (the coefficients are `k - j`, 1, and triangular numbers; `5 n hp` additions), and are
//! mapped once per block: `d_j = Bx^T ax_j + Bt^T at_j` (`2 n m hc` multiply-adds). A dense
//! `E^T K_Y r` would cost `2 n hp m hc`.

use alloc::vec;
use alloc::vec::Vec;
use cdpr_kinematics::null_space_projector;
use cdpr_kinematics::trajectory::TrajectorySample;
use core::f64::consts::PI;

use cdpr_model::pose::wrap_angle;
use nalgebra::{SMatrix, SVector};

use crate::prediction::{HorizonCoefficients, Linearisation};
use crate::settings::StateWeights;

/// Builds `Hc` and `d` for fixed horizons and weights. Allocates at construction only.
#[derive(Debug, Clone)]
pub struct Condenser<const N: usize, const M: usize> {
    coefficients: HorizonCoefficients,
    /// `K_Y` per step: (pose, twist) for `k = 1..=hp`.
    weights: Vec<(SVector<f64, N>, SVector<f64, N>)>,
    /// `K_Y` repeated: the two-matrix basis applies.
    repeated: bool,
    /// Number of basis matrices (2, or 2n).
    basis_len: usize,
    /// Basis matrices, updated per step.
    basis: Vec<SMatrix<f64, M, M>>,
    /// Coefficients of block `(i, j)`: `block_coef[(j hc + i) * basis_len + q]`.
    block_coef: Vec<f64>,
    /// Diagonal of `K_U` per cable.
    tension_weights: SVector<f64, M>,
    /// `k_du`.
    step_weight: f64,
    /// Which pose entries are angles (their errors are wrapped to (-pi, pi]).
    angle_rows: [bool; N],
    /// Horizon sums `ax_j`, `at_j`.
    sums: Vec<(SVector<f64, N>, SVector<f64, N>)>,
    /// The reference tension of the internal-force regularisation; `None`: the paper's
    /// `U^T K_U U`.
    reference_tension: Option<SVector<f64, M>>,
    /// The weight of the internal-force regularisation.
    internal_force_weight: f64,
}

impl<const N: usize, const M: usize> Condenser<N, M> {
    /// A condenser for horizons `(hp, hc)` and the given weights. `weights` must hold `hp`
    /// entries when per step (validated by the settings).
    pub fn new(
        hp: usize,
        hc: usize,
        weights: &StateWeights<N>,
        tension_weights: SVector<f64, M>,
        step_weight: f64,
        angle_rows: [bool; N],
    ) -> Self {
        let coefficients = HorizonCoefficients::new(hp, hc);
        let per_step: Vec<_> = (0..hp)
            .map(|k| weights.step(k).unwrap_or((SVector::zeros(), SVector::zeros())))
            .collect();
        let repeated = per_step.iter().all(|w| *w == per_step[0]);
        let basis_len = if repeated { 2 } else { 2 * N };
        // Coefficients of every block (i, j), stored by block column: block_coef[(j hc + i) nb + q].
        let mut block_coef = vec![0.0; hc * hc * basis_len];
        for j in 0..hc {
            for i in 0..hc {
                let c = &mut block_coef[(j * hc + i) * basis_len..][..basis_len];
                for k in 1..=hp {
                    let aa = coefficients.a(k, i) * coefficients.a(k, j);
                    let bb = coefficients.b(k, i) * coefficients.b(k, j);
                    if repeated {
                        c[0] += aa;
                        c[1] += bb;
                    } else {
                        let (kx, kt) = &per_step[k - 1];
                        for r in 0..N {
                            c[r] += aa * kx[r];
                            c[N + r] += bb * kt[r];
                        }
                    }
                }
            }
        }
        Condenser {
            coefficients,
            weights: per_step,
            repeated,
            basis_len,
            basis: vec![SMatrix::zeros(); basis_len],
            block_coef,
            tension_weights,
            step_weight,
            angle_rows,
            sums: vec![(SVector::zeros(), SVector::zeros()); hc],
            reference_tension: None,
            internal_force_weight: 0.0,
        }
    }

    /// Regularises the internal force only, with `weight`, towards `reference` (`Some`), or
    /// the tensions themselves with `K_U` (`None`, the paper's cost). See
    /// [`Regularisation`](crate::settings::Regularisation).
    pub fn set_reference_tension(&mut self, reference: Option<SVector<f64, M>>, weight: f64) {
        self.reference_tension = reference;
        self.internal_force_weight = weight;
    }

    /// The per-step regularisation matrix `R` of `tau^T R tau`: `K_U` (the paper's), or
    /// `k_N N` (`k_N` the internal-force weight) with `N = I - W^T (W W^T)^-1 W` the projector on the null space of `W`
    /// (the internal force). Where `W` loses rank the projector is not defined and `K_U`
    /// itself is used, so that the QP stays strictly convex.
    pub fn regularisation_matrix(&self, lin: &Linearisation<N, M>) -> SMatrix<f64, M, M> {
        let k = SMatrix::<f64, M, M>::from_diagonal(&self.tension_weights);
        if self.reference_tension.is_none() {
            return k;
        }
        let Some(projector) = null_space_projector(&lin.wrench_matrix) else { return k };
        // N is idempotent and symmetric, so N^T k_N N = k_N N.
        projector * self.internal_force_weight
    }

    /// The tabulated horizon coefficients.
    pub fn coefficients(&self) -> &HorizonCoefficients {
        &self.coefficients
    }

    /// Whether `K_Y` is the same for every step (the two-matrix basis is used).
    pub fn is_repeated(&self) -> bool {
        self.repeated
    }

    /// Number of QP variables `hc m`.
    pub fn dimension(&self) -> usize {
        self.coefficients.control_horizon() * M
    }

    /// Writes the full symmetric `Hc` (column-major, leading dimension `hc m`) into `h`,
    /// which must hold at least `(hc m)^2` entries.
    pub fn hessian(&mut self, lin: &Linearisation<N, M>, h: &mut [f64]) {
        let hc = self.coefficients.control_horizon();
        let ld = hc * M;
        if self.repeated {
            let (kx, kt) = &self.weights[0];
            let wbx = SMatrix::<f64, N, M>::from_fn(|r, c| kx[r] * lin.bx[(r, c)]);
            let wbt = SMatrix::<f64, N, M>::from_fn(|r, c| kt[r] * lin.bt[(r, c)]);
            self.basis[0] = lin.bx.tr_mul(&wbx);
            self.basis[1] = lin.bt.tr_mul(&wbt);
            // Rounding makes B^T (K B) asymmetric in the last bit; the QP gets an exactly
            // symmetric Hc.
            for g in &mut self.basis[..2] {
                for c in 0..M {
                    for r in c + 1..M {
                        g[(c, r)] = g[(r, c)];
                    }
                }
            }
        } else {
            for r in 0..N {
                let bx = lin.bx.row(r);
                let bt = lin.bt.row(r);
                self.basis[r] = bx.tr_mul(&bx);
                self.basis[N + r] = bt.tr_mul(&bt);
            }
        }
        // Hc is filled one contiguous column at a time. Block (i, j) equals block (j, i)
        // (both are the same combination of symmetric matrices), so every column of block
        // row i is a combination of the same column of the basis matrices.
        let nb = self.basis_len;
        for jb in 0..hc {
            for col in 0..M {
                let column = &mut h[(jb * M + col) * ld..][..ld];
                let coefs = &self.block_coef[jb * hc * nb..][..hc * nb];
                if nb == 2 {
                    let g0 = &self.basis[0].as_slice()[col * M..][..M];
                    let g1 = &self.basis[1].as_slice()[col * M..][..M];
                    for (dst, c) in column.chunks_exact_mut(M).zip(coefs.chunks_exact(2)) {
                        let (c0, c1) = (c[0], c[1]);
                        for r in 0..M {
                            dst[r] = c0 * g0[r] + c1 * g1[r];
                        }
                    }
                } else {
                    for (dst, coef) in column.chunks_exact_mut(M).zip(coefs.chunks_exact(nb)) {
                        dst.fill(0.0);
                        for (q, &c) in coef.iter().enumerate() {
                            let g = &self.basis[q].as_slice()[col * M..][..M];
                            for r in 0..M {
                                dst[r] += c * g[r];
                            }
                        }
                    }
                }
            }
        }
        let kd = self.step_weight;
        let reg = self.regularisation_matrix(lin);
        for i in 0..hc {
            let q_diag = if i + 1 < hc { 2.0 * kd } else { kd };
            for c in 0..M {
                for r in 0..M {
                    h[(i * M + c) * ld + i * M + r] += reg[(r, c)];
                }
            }
            for r in 0..M {
                let v = i * M + r;
                h[v * ld + v] += q_diag;
                if i + 1 < hc {
                    let w = v + M;
                    h[v * ld + w] -= kd;
                    h[w * ld + v] -= kd;
                }
            }
        }
    }

    /// Writes `d` into `d` (`hc m` entries) for the state of `lin`, the reference window
    /// `y_d1 .. y_dhp` (at least `hp` samples; pose and twist are read) and `tau_prev`.
    ///
    /// Angle errors are wrapped to `(-pi, pi]`, so a reference that crosses `pm pi` is
    /// tracked the short way round.
    pub fn gradient(
        &mut self,
        lin: &Linearisation<N, M>,
        reference: &[TrajectorySample<N>],
        tau_prev: &SVector<f64, M>,
        d: &mut [f64],
    ) {
        let hp = self.coefficients.prediction_horizon();
        let hc = self.coefficients.control_horizon();
        // Running sums from the end of the horizon, with j = k - 1:
        //   s(j) = sum_{k>j} e_k,  r(j) = sum_{k>j} (k - j) e_k = r(j+1) + s(j),
        //   q(j) = sum_{k>j} (k - j)(k - j + 1)/2 e_k = q(j+1) + r(j),
        // so ax_j = r(j), at_j = s(j) for j < hc - 1 and ax = q, at = r for the held last
        // block: O(hp) vector additions in all, and no cancellation.
        let zero = SVector::<f64, N>::zeros();
        let (mut sx, mut rx_sum, mut qx, mut st, mut rt_sum) = (zero, zero, zero, zero, zero);
        for k in (1..=hp).rev() {
            let kf = k as f64;
            let sample = &reference[k - 1];
            let mut rx =
                lin.pose + lin.pose_rate * (kf * lin.dt) + lin.vx * (kf * (kf + 1.0) / 2.0);
            for r in 0..N {
                rx[r] -= if self.angle_rows[r] {
                    // x_d moved within pi of the current angle.
                    let delta = sample.pose[r] - lin.pose[r];
                    let delta = if delta > -PI && delta <= PI { delta } else { wrap_angle(delta) };
                    lin.pose[r] + delta
                } else {
                    sample.pose[r]
                };
            }
            let rt = lin.twist + lin.vt * kf - sample.twist;
            let (kx, kt) = &self.weights[k - 1];
            sx += kx.component_mul(&rx);
            rx_sum += sx;
            st += kt.component_mul(&rt);
            rt_sum += st;
            let j = k - 1;
            if j + 1 < hc {
                self.sums[j] = (rx_sum, st);
            } else {
                qx += rx_sum;
                if j + 1 == hc {
                    self.sums[j] = (qx, rt_sum);
                }
            }
        }
        for j in 0..hc {
            let (ax, at) = &self.sums[j];
            let dj = lin.bx.tr_mul(ax) + lin.bt.tr_mul(at);
            d[j * M..(j + 1) * M].copy_from_slice(dj.as_slice());
        }
        for r in 0..M {
            d[r] -= self.step_weight * tau_prev[r];
        }
        if let Some(reference) = &self.reference_tension {
            let pull = self.regularisation_matrix(lin) * reference;
            for j in 0..hc {
                for r in 0..M {
                    d[j * M + r] -= pull[r];
                }
            }
        }
    }
}
