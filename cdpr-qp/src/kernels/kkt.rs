//! The measures of the KKT report, over all the variables at once.

use crate::Simd;
use crate::kernels::lanes::{Lanes, dispatch};

/// The rows of a KKT report, all of one length: the point `x` in its
/// bounds `lo`, `hi`, the Lagrangian gradient `res`, the bound multipliers
/// `z` (0 for free variables), `wrong` (each `z` times the sign it must
/// not have: `-1` for a lower bound, `+1` for an upper one, else 0), and
/// `g`, `d` for the objective `x^T (g + d) / 2`.
pub(crate) struct KktRows<'a> {
    pub(crate) x: &'a [f64],
    pub(crate) lo: &'a [f64],
    pub(crate) hi: &'a [f64],
    pub(crate) res: &'a [f64],
    pub(crate) z: &'a [f64],
    pub(crate) wrong: &'a [f64],
    pub(crate) g: &'a [f64],
    pub(crate) d: &'a [f64],
}

/// `[stationarity, feasibility, complementarity, dual sign, objective]`
/// over `rows`: the largest `|res - z|`, bound violation, `z` times the
/// distance to the bound its sign points at (infinite for a multiplier on a
/// missing bound) and `wrong`, each at least 0, and the objective.
///
/// The last work of a solve, so its chains of maxima set the time of the
/// solve's end; in registers they are `W` times shorter. The last `n mod
/// W` entries go in one more register padded with zeros, which change no
/// measure.
pub(crate) fn kkt_measures(simd: Simd, rows: KktRows<'_>) -> [f64; 5] {
    dispatch!(simd, |l| kkt_measures_lanes(l, rows))
}

#[inline(always)]
fn kkt_measures_lanes<L: Lanes>(l: L, rows: KktRows<'_>) -> [f64; 5] {
    /// Adds `W` entries, `[x, lo, hi, res, z, wrong, g, d]`, to `acc`.
    #[inline(always)]
    fn add<L: Lanes>(l: L, v: [L::V; 8], acc: &mut [L::V; 5]) {
        let [x, lo, hi, res, z, wrong, g, d] = v;
        acc[0] = l.max(acc[0], l.abs(l.sub(res, z)));
        acc[1] = l.max(acc[1], l.max(l.sub(lo, x), l.sub(x, hi)));
        // The product is only taken where the multiplier points at that
        // bound: a missing bound then reads inf, never 0 * inf.
        let neg_z = l.sub(l.zero(), z);
        let to_lo = l.where_positive(z, l.mul(z, l.sub(x, lo)));
        let to_hi = l.where_positive(neg_z, l.mul(neg_z, l.sub(hi, x)));
        acc[2] = l.max(acc[2], l.add(to_lo, to_hi));
        acc[3] = l.max(acc[3], wrong);
        acc[4] = l.mul_add(l.mul(x, l.splat(0.5)), l.add(g, d), acc[4]);
    }
    let w = L::W;
    let KktRows { x, lo, hi, res, z, wrong, g, d } = rows;
    let inputs = [x, lo, hi, res, z, wrong, g, d];
    let n = x.len();
    assert!(inputs.iter().all(|v| v.len() == n) && w <= 4);
    let mut acc = [l.zero(); 5];
    let full = n - n % w;
    let mut i = 0;
    while i < full {
        add(l, inputs.map(|v| l.load(&v[i..i + w])), &mut acc);
        i += w;
    }
    if full < n {
        let padded = inputs.map(|v| {
            let mut t = [0.0; 4];
            t[..n - full].copy_from_slice(&v[full..]);
            l.load(&t[..w])
        });
        add(l, padded, &mut acc);
    }
    let mut lanes = [[0.0; 4]; 5];
    for (out, a) in lanes.iter_mut().zip(acc) {
        l.store(a, &mut out[..w]);
    }
    let max_of = |m: usize| lanes[m][..w].iter().fold(0.0f64, |t, &v| if v > t { v } else { t });
    [max_of(0), max_of(1), max_of(2), max_of(3), lanes[4][..w].iter().sum()]
}

/// The reference for [`kkt_measures`]: one variable at a time, each
/// measure a running maximum (the objective a running sum) in index order.
#[cfg(test)]
pub(crate) fn kkt_measures_scalar(rows: KktRows<'_>) -> [f64; 5] {
    let KktRows { x, lo, hi, res, z, wrong, g, d } = rows;
    let mut want = [0.0f64; 5];
    for i in 0..x.len() {
        want[0] = want[0].max((res[i] - z[i]).abs());
        want[1] = want[1].max(lo[i] - x[i]).max(x[i] - hi[i]);
        let comp = if z[i] > 0.0 {
            z[i] * (x[i] - lo[i])
        } else if z[i] < 0.0 {
            -z[i] * (hi[i] - x[i])
        } else {
            0.0
        };
        want[2] = want[2].max(comp);
        want[3] = want[3].max(wrong[i]);
        want[4] += 0.5 * x[i] * (g[i] + d[i]);
    }
    want
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::testing::{each_lanes, uniform};

    #[test]
    fn kkt_measures_match_naive() {
        fn check<L: Lanes>(l: L) {
            let mut rnd = uniform(0x9e37_79b9_7f4a_7c15);
            for n in 0..=13 {
                // Bounds sometimes missing, points inside, on and (by
                // rounding) just outside them, multipliers of both signs
                // and zero, some pointing at a missing bound.
                let mut rows: [Vec<f64>; 8] = core::array::from_fn(|_| Vec::new());
                for i in 0..n {
                    let lo = if i % 5 == 3 { f64::NEG_INFINITY } else { rnd() };
                    let hi = if i % 4 == 2 { f64::INFINITY } else { lo.max(-1.0) + 1.0 + rnd() };
                    let x = match i % 3 {
                        0 if lo.is_finite() => lo - 1e-12 * (i as f64),
                        1 if hi.is_finite() => hi,
                        _ => 0.25 * rnd(),
                    };
                    let z = if i % 7 == 0 { 0.0 } else { rnd() };
                    let wrong = if i % 2 == 0 { -z } else { z };
                    for (row, v) in rows.iter_mut().zip([x, lo, hi, rnd(), z, wrong, rnd(), rnd()])
                    {
                        row.push(v);
                    }
                }
                let [x, lo, hi, res, z, wrong, g, d] = &rows;
                let got = kkt_measures_lanes(l, KktRows { x, lo, hi, res, z, wrong, g, d });
                let want = kkt_measures_scalar(KktRows { x, lo, hi, res, z, wrong, g, d });
                assert_eq!(got[..4], want[..4], "n {n}");
                assert!((got[4] - want[4]).abs() <= 1e-14 * (1.0 + want[4].abs()), "n {n}");
                if (0..n).any(|i| z[i] > 0.0 && lo[i] == f64::NEG_INFINITY) {
                    assert_eq!(got[2], f64::INFINITY, "n {n}: multiplier on a missing bound");
                }
            }
        }
        each_lanes!(check);
    }

    #[test]
    fn kkt_measures_match_scalar_on_longer_rows() {
        // Past the sizes above: several whole registers before the padded
        // last one, every remainder for both widths.
        fn check<L: Lanes>(l: L) {
            let mut rnd = uniform(0x51ed_270b_2f6a_3c41);
            for n in (14..=41).chain([64, 65, 66, 67, 99]) {
                let mut rows: [Vec<f64>; 8] = core::array::from_fn(|_| Vec::new());
                for i in 0..n {
                    let lo = if i % 6 == 1 { f64::NEG_INFINITY } else { rnd() };
                    let hi = if i % 5 == 4 { f64::INFINITY } else { lo.max(-1.0) + 1.0 + rnd() };
                    let x = match i % 4 {
                        0 if lo.is_finite() => lo,
                        1 if hi.is_finite() => hi + 1e-13,
                        _ => 0.25 * rnd(),
                    };
                    let z = if i % 3 == 0 { 0.0 } else { rnd() };
                    let wrong = if i % 2 == 1 { -z } else { z };
                    for (row, v) in rows.iter_mut().zip([x, lo, hi, rnd(), z, wrong, rnd(), rnd()])
                    {
                        row.push(v);
                    }
                }
                let [x, lo, hi, res, z, wrong, g, d] = &rows;
                let got = kkt_measures_lanes(l, KktRows { x, lo, hi, res, z, wrong, g, d });
                let want = kkt_measures_scalar(KktRows { x, lo, hi, res, z, wrong, g, d });
                // Maxima do not round: they are exact whatever the order.
                assert_eq!(got[..4], want[..4], "n {n}");
                let terms: f64 = (0..n).map(|i| (0.5 * x[i] * (g[i] + d[i])).abs()).sum();
                let tol = 2.0 * n as f64 * f64::EPSILON * terms;
                assert!((got[4] - want[4]).abs() <= tol, "n {n}: {} vs {}", got[4], want[4]);
            }
        }
        each_lanes!(check);
    }
}
