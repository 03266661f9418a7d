//! Scalar reductions: the dot product and the largest magnitude.

/// `max_i |v_i|` (0 for an empty `v`; `v` must hold no NaN), over four
/// partial maxima: one chain of `maxsd` would wait on each step.
#[inline(always)]
pub(crate) fn max_abs(v: &[f64]) -> f64 {
    let mut m = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            let a = c[k].abs();
            m[k] = if a > m[k] { a } else { m[k] };
        }
    }
    let mut t = if m[0] > m[1] { m[0] } else { m[1] };
    let u = if m[2] > m[3] { m[2] } else { m[3] };
    t = if u > t { u } else { t };
    for &x in chunks.remainder() {
        let a = x.abs();
        t = if a > t { a } else { t };
    }
    t
}

/// Dot product with four partial sums (breaks the add dependency chain).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut t = (s[0] + s[2]) + (s[1] + s[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        t += x * y;
    }
    t
}

/// The reference for [`max_abs`]: one running maximum.
#[cfg(test)]
pub(crate) fn max_abs_scalar(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// The reference for [`dot`]: one running sum.
#[cfg(test)]
pub(crate) fn dot_scalar(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::testing::uniform;

    // Scalar code with partial results in four chains: one width only, but
    // every remainder past the last group of four.

    #[test]
    fn max_abs_matches_scalar() {
        let mut rnd = uniform(3);
        for n in (0..=21).chain([64, 99]) {
            for peak in 0..n.max(1) {
                let mut v: Vec<f64> = (0..n).map(|_| rnd()).collect();
                if let Some(p) = v.get_mut(peak) {
                    *p = -2.0;
                }
                assert_eq!(max_abs(&v), max_abs_scalar(&v), "n {n} peak {peak}");
            }
        }
    }

    #[test]
    fn dot_matches_scalar() {
        let mut rnd = uniform(5);
        for n in (0..=21).chain([64, 99]) {
            let a: Vec<f64> = (0..n).map(|_| rnd()).collect();
            let b: Vec<f64> = (0..n + 3).map(|_| rnd()).collect();
            // Over the shorter of the two, as the kernel.
            let want = dot_scalar(&a, &b[..n]);
            let terms: f64 = a.iter().zip(&b).map(|(x, y)| (x * y).abs()).sum();
            let got = dot(&a, &b);
            assert!((got - want).abs() <= 2.0 * n as f64 * f64::EPSILON * terms, "n {n}");
            assert_eq!(dot(&b, &a).to_bits(), got.to_bits(), "n {n}: either order");
        }
    }
}
