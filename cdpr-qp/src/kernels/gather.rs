//! The gather of the free block `H_FF` out of `H`.

/// Writes the lower triangle of `H_FF` into the leading `f x f` block of
/// `l` (leading dimension `ld`), `f = order.len()`: entry `(r, c)`, `r >=
/// c`, is `H[order[r], order[c]]`. `h` is `n x n`, column-major with
/// leading dimension `n`, and `order` ascending, so every entry comes from
/// `H`'s lower triangle. The block's strict upper triangle is not written.
///
/// Two columns at a time, which share the row indices.
#[inline(always)]
pub(crate) fn gather_free_block(l: &mut [f64], ld: usize, h: &[f64], n: usize, order: &[usize]) {
    let f = order.len();
    let column = |c: usize| &h[order[c] * n..order[c] * n + n];
    let mut c = 0;
    while c + 2 <= f {
        let (h0, h1) = (column(c), column(c + 1));
        let (l0, l1) = l[c * ld..(c + 1) * ld + f].split_at_mut(ld);
        l0[c] = h0[order[c]];
        for ((t0, t1), &o) in l0[c + 1..f].iter_mut().zip(&mut l1[c + 1..f]).zip(&order[c + 1..]) {
            *t0 = h0[o];
            *t1 = h1[o];
        }
        c += 2;
    }
    if c < f {
        l[c * ld + c] = column(c)[order[c]];
    }
}

/// The reference for [`gather_free_block`]: entry by entry.
#[cfg(test)]
pub(crate) fn gather_free_block_scalar(
    l: &mut [f64],
    ld: usize,
    h: &[f64],
    n: usize,
    order: &[usize],
) {
    for (c, &oc) in order.iter().enumerate() {
        for (r, &or) in order.iter().enumerate().skip(c) {
            l[c * ld + r] = h[oc * n + or];
        }
    }
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::testing::uniform;

    #[test]
    fn gather_matches_scalar() {
        // Free sets of every size, odd and even (one column left after the
        // pairs, or none), in several patterns; the strict upper triangle
        // of H and of the block must not be touched, nor the rows past it.
        let mut rnd = uniform(17);
        for n in (0..=13).chain([24, 33]) {
            let mut h: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
            for j in 0..n {
                for i in 0..j {
                    h[j * n + i] = f64::NAN;
                }
            }
            for pattern in 0..4u64 {
                for f in 0..=n {
                    // f of the n variables, ascending: the first, the last,
                    // every other one, or a pseudo-random choice.
                    let mut order: Vec<usize> = match pattern {
                        0 => (0..f).collect(),
                        1 => (n - f..n).collect(),
                        2 => (0..n)
                            .filter(|i| i % 2 == 1)
                            .chain((0..n).filter(|i| i % 2 == 0))
                            .take(f)
                            .collect(),
                        _ => {
                            let mut all: Vec<usize> = (0..n).collect();
                            for i in (1..n).rev() {
                                let j = ((rnd() + 0.5) * (i + 1) as f64) as usize % (i + 1);
                                all.swap(i, j);
                            }
                            all.truncate(f);
                            all
                        }
                    };
                    order.sort_unstable();
                    let ld = f + 3;
                    let mut want = alloc::vec![7.0; ld * f];
                    gather_free_block_scalar(&mut want, ld, &h, n, &order);
                    let mut got = alloc::vec![7.0; ld * f];
                    gather_free_block(&mut got, ld, &h, n, &order);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&got), bits(&want), "n {n} f {f} pattern {pattern}");
                    assert!(want.iter().all(|v| !v.is_nan()), "read H's upper triangle");
                }
            }
        }
    }
}
