//! The vector width of the dense kernels, chosen at run time.
//!
//! Every kernel in [`kernels`](crate::kernels) is written once, generic over
//! [`Lanes`], and entered through [`dispatch!`]: on an x86-64 CPU with
//! AVX2 and FMA (nearly every one since 2013) it runs on [`Quads`], four
//! rows per register and fused multiply-adds, compiled for those features
//! by `pulp`'s safe `vectorize`; everywhere else on [`Pairs`], the portable
//! SSE2 / NEON pairs of `wide`. The check is one cached load per kernel
//! call, so a binary built for baseline x86-64 still runs the wide kernels.
//! [`Simd::Portable`](crate::Simd::Portable) skips it and takes the pairs
//! on any CPU.
//!
//! The two paths differ only in rounding (fused or separate multiply-add),
//! which every tolerance of the crate already accounts for.

use wide::f64x2;

/// A SIMD register of `W` `f64` lanes and the arithmetic the kernels use.
pub(crate) trait Lanes: Copy {
    /// The register.
    type V: Copy;
    /// Number of lanes.
    const W: usize;
    fn zero(self) -> Self::V;
    fn splat(self, x: f64) -> Self::V;
    /// The first `W` elements of `s`.
    fn load(self, s: &[f64]) -> Self::V;
    /// Into the first `W` elements of `s`.
    fn store(self, v: Self::V, s: &mut [f64]);
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    /// Lane-wise maximum, for lanes that hold no NaN.
    fn max(self, a: Self::V, b: Self::V) -> Self::V;
    /// `v` in the lanes where `c > 0`, and `+0` in the others.
    fn where_positive(self, c: Self::V, v: Self::V) -> Self::V;
    /// `c + a b`, fused where the hardware has it.
    fn mul_add(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// `c - a b`, fused where the hardware has it.
    fn mul_sub_from(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    fn abs(self, a: Self::V) -> Self::V;
    /// Sum of the lanes.
    fn sum(self, a: Self::V) -> f64;
    /// A `W x W` block as its `W` column registers.
    type Block: Copy;
    /// Column `c` of a block.
    fn column(self, block: Self::Block, c: usize) -> Self::V;
    /// The `W x W` block at the start of `src` (column-major, leading
    /// dimension `ld`).
    fn load_block(self, src: &[f64], ld: usize) -> Self::Block;
    /// Stores the block's columns to the start of `dst` (leading dimension
    /// `ld`).
    fn store_block(self, block: Self::Block, dst: &mut [f64], ld: usize);
    /// The transposed block (its rows as columns).
    fn transpose(self, cols: Self::Block) -> Self::Block;
    /// The symmetric block whose lower triangle is that of `cols` (its
    /// transpose being `rows`).
    fn symmetric_from_lower(self, cols: Self::Block, rows: Self::Block) -> Self::Block;
}

/// Two lanes through [`wide::f64x2`]: SSE2 on x86-64, NEON on aarch64,
/// plain arrays elsewhere. Also the half-width tail of [`Quads`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pairs;

impl Lanes for Pairs {
    type V = f64x2;
    const W: usize = 2;
    #[inline(always)]
    fn zero(self) -> f64x2 {
        f64x2::ZERO
    }
    #[inline(always)]
    fn splat(self, x: f64) -> f64x2 {
        f64x2::splat(x)
    }
    #[inline(always)]
    fn load(self, s: &[f64]) -> f64x2 {
        f64x2::new([s[0], s[1]])
    }
    #[inline(always)]
    fn store(self, v: f64x2, s: &mut [f64]) {
        s[..2].copy_from_slice(&v.to_array());
    }
    #[inline(always)]
    fn add(self, a: f64x2, b: f64x2) -> f64x2 {
        a + b
    }
    #[inline(always)]
    fn sub(self, a: f64x2, b: f64x2) -> f64x2 {
        a - b
    }
    #[inline(always)]
    fn mul(self, a: f64x2, b: f64x2) -> f64x2 {
        a * b
    }
    #[inline(always)]
    fn max(self, a: f64x2, b: f64x2) -> f64x2 {
        a.fast_max(b)
    }
    #[inline(always)]
    fn where_positive(self, c: f64x2, v: f64x2) -> f64x2 {
        v & c.simd_gt(f64x2::ZERO)
    }
    #[inline(always)]
    fn mul_add(self, a: f64x2, b: f64x2, c: f64x2) -> f64x2 {
        // Not `wide`'s mul_add: without FMA in the build it is the same
        // two operations, and with it, it would differ between call sites.
        c + a * b
    }
    #[inline(always)]
    fn mul_sub_from(self, a: f64x2, b: f64x2, c: f64x2) -> f64x2 {
        c - a * b
    }
    #[inline(always)]
    fn abs(self, a: f64x2) -> f64x2 {
        a.abs()
    }
    #[inline(always)]
    fn sum(self, a: f64x2) -> f64 {
        let [x, y] = a.to_array();
        x + y
    }
    type Block = [f64x2; 2];
    #[inline(always)]
    fn column(self, block: [f64x2; 2], c: usize) -> f64x2 {
        block[c]
    }
    #[inline(always)]
    fn load_block(self, src: &[f64], ld: usize) -> [f64x2; 2] {
        [self.load(&src[..2]), self.load(&src[ld..ld + 2])]
    }
    #[inline(always)]
    fn store_block(self, block: [f64x2; 2], dst: &mut [f64], ld: usize) {
        let dst = &mut dst[..ld + 2];
        self.store(block[0], &mut dst[..2]);
        self.store(block[1], &mut dst[ld..ld + 2]);
    }
    #[inline(always)]
    fn transpose(self, [a, b]: [f64x2; 2]) -> [f64x2; 2] {
        let ([a0, a1], [b0, b1]) = (a.to_array(), b.to_array());
        [f64x2::new([a0, b0]), f64x2::new([a1, b1])]
    }
    #[inline(always)]
    fn symmetric_from_lower(self, cols: [f64x2; 2], rows: [f64x2; 2]) -> [f64x2; 2] {
        [cols[0], f64x2::new([rows[1].to_array()[0], cols[1].to_array()[1]])]
    }
}

/// Four lanes with fused multiply-add (x86-64 with AVX2 and FMA). Only
/// obtainable from [`dispatch!`], which has checked the CPU.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub(crate) struct Quads(pub(crate) pulp::x86::V3);

#[cfg(target_arch = "x86_64")]
impl Lanes for Quads {
    type V = pulp::f64x4;
    const W: usize = 4;
    #[inline(always)]
    fn zero(self) -> pulp::f64x4 {
        self.0.splat_f64x4(0.0)
    }
    #[inline(always)]
    fn splat(self, x: f64) -> pulp::f64x4 {
        self.0.splat_f64x4(x)
    }
    #[inline(always)]
    fn load(self, s: &[f64]) -> pulp::f64x4 {
        // One bounds check and one unaligned vector load (building the
        // struct field by field compiles to four scalar loads).
        let a: [f64; 4] = s[..4].try_into().unwrap_or([0.0; 4]);
        pulp::cast(a)
    }
    #[inline(always)]
    fn store(self, v: pulp::f64x4, s: &mut [f64]) {
        s[..4].copy_from_slice(&pulp::cast::<_, [f64; 4]>(v));
    }
    #[inline(always)]
    fn add(self, a: pulp::f64x4, b: pulp::f64x4) -> pulp::f64x4 {
        self.0.add_f64x4(a, b)
    }
    #[inline(always)]
    fn sub(self, a: pulp::f64x4, b: pulp::f64x4) -> pulp::f64x4 {
        self.0.sub_f64x4(a, b)
    }
    #[inline(always)]
    fn mul(self, a: pulp::f64x4, b: pulp::f64x4) -> pulp::f64x4 {
        self.0.mul_f64x4(a, b)
    }
    #[inline(always)]
    fn max(self, a: pulp::f64x4, b: pulp::f64x4) -> pulp::f64x4 {
        self.0.max_f64x4(a, b)
    }
    #[inline(always)]
    fn where_positive(self, c: pulp::f64x4, v: pulp::f64x4) -> pulp::f64x4 {
        let positive = self.0.cmp_gt_f64x4(c, self.zero());
        self.0.select_f64x4(positive, v, self.zero())
    }
    #[inline(always)]
    fn mul_add(self, a: pulp::f64x4, b: pulp::f64x4, c: pulp::f64x4) -> pulp::f64x4 {
        self.0.mul_add_f64x4(a, b, c)
    }
    #[inline(always)]
    fn mul_sub_from(self, a: pulp::f64x4, b: pulp::f64x4, c: pulp::f64x4) -> pulp::f64x4 {
        self.0.negate_mul_add_f64x4(a, b, c)
    }
    #[inline(always)]
    fn abs(self, a: pulp::f64x4) -> pulp::f64x4 {
        self.0.abs_f64x4(a)
    }
    #[inline(always)]
    fn sum(self, a: pulp::f64x4) -> f64 {
        (a.0 + a.2) + (a.1 + a.3)
    }
    type Block = [pulp::f64x4; 4];
    #[inline(always)]
    fn column(self, block: [pulp::f64x4; 4], c: usize) -> pulp::f64x4 {
        block[c]
    }
    #[inline(always)]
    fn load_block(self, src: &[f64], ld: usize) -> [pulp::f64x4; 4] {
        // Exact window, so that the four offsets need no further checks.
        let src = &src[..3 * ld + 4];
        [
            self.load(&src[..4]),
            self.load(&src[ld..ld + 4]),
            self.load(&src[2 * ld..2 * ld + 4]),
            self.load(&src[3 * ld..3 * ld + 4]),
        ]
    }
    #[inline(always)]
    fn store_block(self, block: [pulp::f64x4; 4], dst: &mut [f64], ld: usize) {
        let dst = &mut dst[..3 * ld + 4];
        self.store(block[0], &mut dst[..4]);
        self.store(block[1], &mut dst[ld..ld + 4]);
        self.store(block[2], &mut dst[2 * ld..2 * ld + 4]);
        self.store(block[3], &mut dst[3 * ld..3 * ld + 4]);
    }
    /// Two rounds of shuffles.
    #[inline(always)]
    fn transpose(self, cols: [pulp::f64x4; 4]) -> [pulp::f64x4; 4] {
        use core::arch::x86_64::__m256d;
        let avx = self.0.avx;
        let [a0, a1, a2, a3]: [__m256d; 4] =
            [pulp::cast(cols[0]), pulp::cast(cols[1]), pulp::cast(cols[2]), pulp::cast(cols[3])];
        // a_c = (x_0c, x_1c, x_2c, x_3c)
        let t0 = avx._mm256_unpacklo_pd(a0, a1); // x00 x01 x20 x21
        let t1 = avx._mm256_unpackhi_pd(a0, a1); // x10 x11 x30 x31
        let t2 = avx._mm256_unpacklo_pd(a2, a3); // x02 x03 x22 x23
        let t3 = avx._mm256_unpackhi_pd(a2, a3); // x12 x13 x32 x33
        [
            pulp::cast(avx._mm256_permute2f128_pd::<0x20>(t0, t2)),
            pulp::cast(avx._mm256_permute2f128_pd::<0x20>(t1, t3)),
            pulp::cast(avx._mm256_permute2f128_pd::<0x31>(t0, t2)),
            pulp::cast(avx._mm256_permute2f128_pd::<0x31>(t1, t3)),
        ]
    }
    #[inline(always)]
    fn symmetric_from_lower(
        self,
        cols: [pulp::f64x4; 4],
        rows: [pulp::f64x4; 4],
    ) -> [pulp::f64x4; 4] {
        use core::arch::x86_64::__m256d;
        // Column c: rows below c from the column, rows above from row c
        // (the transposed column).
        let avx = self.0.avx;
        let blend = |c: usize| -> pulp::f64x4 {
            let (a, r): (__m256d, __m256d) = (pulp::cast(cols[c]), pulp::cast(rows[c]));
            pulp::cast(match c {
                1 => avx._mm256_blend_pd::<0b0001>(a, r),
                2 => avx._mm256_blend_pd::<0b0011>(a, r),
                _ => avx._mm256_blend_pd::<0b0111>(a, r),
            })
        };
        [cols[0], blend(1), blend(2), blend(3)]
    }
}

/// Runs `$body` with `$l` bound to the widest [`Lanes`] this CPU has,
/// compiled for that CPU's features, or to [`Pairs`] whatever the CPU when
/// `$simd` is [`Simd::Portable`](crate::Simd::Portable). Expands to an
/// expression (the value of `$body`).
///
/// The features reach only code inlined into `pulp`'s `vectorize`: so the
/// closure is `#[inline(always)]` (a large kernel body once made LLVM keep
/// it out of line, and every intrinsic then ran as a function call), and
/// `$body` must only call `#[inline(always)]` code.
macro_rules! dispatch {
    ($simd:expr, |$l:ident| $body:expr) => {{
        // The switch first: a byte of the settings, tested before the
        // CPU's features are read (a cached atomic load in `pulp`).
        #[cfg(target_arch = "x86_64")]
        let wide = match $simd {
            $crate::Simd::Auto => pulp::x86::V3::try_new(),
            $crate::Simd::Portable => None,
        };
        #[cfg(not(target_arch = "x86_64"))]
        let wide: Option<core::convert::Infallible> = {
            let _: $crate::Simd = $simd;
            None
        };
        match wide {
            #[cfg(target_arch = "x86_64")]
            Some(v3) => v3.vectorize(
                #[inline(always)]
                || {
                    let $l = $crate::kernels::lanes::Quads(v3);
                    $body
                },
            ),
            #[cfg(not(target_arch = "x86_64"))]
            Some(never) => match never {},
            None => {
                let $l = $crate::kernels::lanes::Pairs;
                $body
            }
        }
    }};
}
pub(crate) use dispatch;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simd;

    #[inline(always)]
    fn lanes_of<L: Lanes>(_: L) -> usize {
        L::W
    }

    fn width(simd: Simd) -> usize {
        dispatch!(simd, |l| lanes_of(l))
    }

    #[test]
    fn portable_switch_takes_the_pairs() {
        assert_eq!(width(Simd::Portable), 2);
        #[cfg(target_arch = "x86_64")]
        let widest = if pulp::x86::V3::try_new().is_some() { 4 } else { 2 };
        #[cfg(not(target_arch = "x86_64"))]
        let widest = 2;
        assert_eq!(width(Simd::Auto), widest);
    }
}
