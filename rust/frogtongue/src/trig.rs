//! A fast, deterministic `sin_cos` for the hot loop.
//!
//! Cody–Waite reduction by π/2 (π/2 split into three parts of 33, 33 and 53 bits, so `k·part`
//! is exact for |k| < 2²⁰) followed by the Taylor polynomials of sin and cos on [−π/4, π/4]
//! (through x¹⁷ and x¹⁸: the truncation error is below 1e-19 there), evaluated in Horner form.
//! Accuracy is within a few units in the last place for |x| ≤ 1e5 (tested against the
//! platform's `sin_cos`); larger or non-finite arguments fall back to `f64::sin_cos`. Being our
//! own arithmetic, it gives the same bits on every platform, unlike a libm.

use crate::linalg::F2;

const PIO2_1: f64 = 1.5707963267341256; // first 33 bits of π/2
const PIO2_2: f64 = 6.077100506303966e-11; // next 33 bits
const PIO2_3: f64 = 2.0222662487959506e-21; // the rest
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
const LIMIT: f64 = 1e5;
const ROUNDER: f64 = 6755399441055744.0; // 1.5 * 2^52

// Taylor coefficients (−1)^k/(2k+1)! and (−1)^k/(2k)!.
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5040.0;
const S9: f64 = 1.0 / 362880.0;
const S11: f64 = -1.0 / 39916800.0;
const S13: f64 = 1.0 / 6227020800.0;
const S15: f64 = -1.0 / 1307674368000.0;
const S17: f64 = 1.0 / 355687428096000.0;
const C2: f64 = -0.5;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40320.0;
const C10: f64 = -1.0 / 3628800.0;
const C12: f64 = 1.0 / 479001600.0;
const C14: f64 = -1.0 / 87178291200.0;
const C16: f64 = 1.0 / 20922789888000.0;
const C18: f64 = -1.0 / 6402373705728000.0;

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() > LIMIT {
        return x.sin_cos();
    }
    // Round to the nearest integer by the 1.5·2⁵² trick (baseline x86-64 has no rounding
    // instruction, so `f64::round` would be a libm call); exact for |x·2/π| < 2⁵¹.
    let k = (x * TWO_OVER_PI + ROUNDER) - ROUNDER;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    // Estrin's scheme: the polynomial's dependency chain is logarithmic in its degree.
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let sp = ((S3 + z * S5) + z2 * (S7 + z * S9)) + z4 * ((S11 + z * S13) + z2 * (S15 + z * S17));
    let s = r + (r * z) * sp;
    let cp = ((C2 + z * C4) + z2 * (C6 + z * C8)) + z4 * ((C10 + z * C12) + z2 * (C14 + z * C16)) + z8 * C18;
    let c = 1.0 + z * cp;
    // Quadrant without branches: swap sin and cos on odd k, negate by bits of k.
    let q = (k as i64) & 3;
    let (a, b) = if q & 1 == 1 { (c, s) } else { (s, c) };
    let sa = if q & 2 == 2 { -a } else { a };
    let sb = if (q + 1) & 2 == 2 { -b } else { b };
    (sa, sb)
}

/// [`sin_cos`] of two arguments at once, lane by lane: `(sin x, cos x)` as lane pairs.
///
/// Bit-identical to calling [`sin_cos`] on each lane: the same operations in the same order,
/// each correctly rounded per lane (see [`F2`]); the quadrant is read from the low bits of
/// `x·2/π + 1.5·2⁵²` (whose mantissa holds `k` in two's complement, the same integer as
/// `k as i64`), and the swap and negations are bit selections and sign flips, exactly what the
/// scalar branches produce. Arguments beyond the reduction's range take the scalar path.
#[inline(always)]
pub fn sin_cos2(x: F2) -> (F2, F2) {
    let [x0, x1] = x.to_array();
    if x0.is_nan() || x1.is_nan() || x0.abs() > LIMIT || x1.abs() > LIMIT {
        let ((s0, c0), (s1, c1)) = (sin_cos(x0), sin_cos(x1));
        return (F2::new(s0, s1), F2::new(c0, c1));
    }
    let sp = F2::splat;
    let t = x * sp(TWO_OVER_PI) + sp(ROUNDER);
    let k = t - sp(ROUNDER);
    let r = ((x - k * sp(PIO2_1)) - k * sp(PIO2_2)) - k * sp(PIO2_3);
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let spoly = ((sp(S3) + z * sp(S5)) + z2 * (sp(S7) + z * sp(S9)))
        + z4 * ((sp(S11) + z * sp(S13)) + z2 * (sp(S15) + z * sp(S17)));
    let s = r + (r * z) * spoly;
    let cpoly = ((sp(C2) + z * sp(C4)) + z2 * (sp(C6) + z * sp(C8)))
        + z4 * ((sp(C10) + z * sp(C12)) + z2 * (sp(C14) + z * sp(C16)))
        + z8 * sp(C18);
    let c = sp(1.0) + z * cpoly;
    let (odd, neg_a, neg_b) = quadrant_masks(t);
    let a = F2::select(odd, c, s);
    let b = F2::select(odd, s, c);
    (a.flip_sign(neg_a), b.flip_sign(neg_b))
}

/// From `t = x·2/π + 1.5·2⁵²` (so that `q = k & 3` is in the low mantissa bits): an all-ones
/// mask where q is odd (sin and cos swap), and sign-bit masks where `q & 2` (negate the first
/// result) and `(q + 1) & 2` (negate the second) are set.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn quadrant_masks(t: F2) -> (F2, F2, F2) {
    use core::arch::x86_64::*;
    // SAFETY: SSE2 is always enabled on x86-64.
    unsafe {
        let q = _mm_castpd_si128(t.raw());
        let one = _mm_set1_epi64x(1);
        let two = _mm_set1_epi64x(2);
        let odd = _mm_sub_epi64(_mm_setzero_si128(), _mm_and_si128(q, one));
        let neg_a = _mm_slli_epi64::<62>(_mm_and_si128(q, two));
        let neg_b = _mm_slli_epi64::<62>(_mm_and_si128(_mm_add_epi64(q, one), two));
        (
            F2::from_raw(_mm_castsi128_pd(odd)),
            F2::from_raw(_mm_castsi128_pd(neg_a)),
            F2::from_raw(_mm_castsi128_pd(neg_b)),
        )
    }
}

#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn quadrant_masks(t: F2) -> (F2, F2, F2) {
    let q = t.to_bits();
    let odd = q.map(|q| 0u64.wrapping_sub(q & 1));
    let neg_a = q.map(|q| (q & 2) << 62);
    let neg_b = q.map(|q| (q.wrapping_add(1) & 2) << 62);
    (F2::from_bits(odd), F2::from_bits(neg_a), F2::from_bits(neg_b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_platform_sin_cos() {
        // A deterministic spread of arguments: dense near the joint-angle range, sparse out to 1e5.
        let mut worst = 0.0f64;
        let mut x = -1e5;
        let mut step = 0.001;
        while x < 1e5 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
            x += step;
            step = if x.abs() < 20.0 { 0.000737 } else { 3.1337 };
        }
        assert!(worst < 5e-16, "worst absolute error {worst:e}");
    }

    #[test]
    fn quadrant_boundaries_and_specials() {
        for x in [0.0, -0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::PI, -std::f64::consts::PI, 1e-300] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() < 5e-16 && (c - c0).abs() < 5e-16, "{x}");
        }
        let (s, c) = sin_cos(1e9);
        assert_eq!((s, c), 1e9f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
    #[test]
    fn paired_sin_cos_is_bit_identical_to_scalar() {
        // Random arguments over the joint-angle range, every quadrant and out to the limit, plus
        // quadrant edges, signed zeros and arguments that take the fallback.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            (z ^ (z >> 31)) as f64 / u64::MAX as f64
        };
        let mut xs: Vec<f64> = Vec::new();
        for i in 0..200_000 {
            let span = [4.0, 20.0, 1e3, 1e5][i % 4];
            xs.push((2.0 * next() - 1.0) * span);
        }
        let fp = std::f64::consts::FRAC_PI_2;
        for k in -8..=8 {
            let e = k as f64 * fp;
            xs.extend([e, e.next_up(), e.next_down(), e + 0.5 * fp, e - 0.5 * fp]);
        }
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 1e5, -1e5, 1e5f64.next_up(), 3e7, f64::NAN, f64::INFINITY]);
        for pair in xs.chunks(2) {
            let (x0, x1) = (pair[0], *pair.get(1).unwrap_or(&0.3));
            // Each lane, and each lane next to the fallback-triggering partner.
            for (a, b) in [(x0, x1), (x1, x0), (x0, 1e9), (1e9, x1)] {
                let (s, c) = sin_cos2(F2::new(a, b));
                let want = [sin_cos(a), sin_cos(b)];
                for (lane, (ws, wc)) in want.iter().enumerate() {
                    let (gs, gc) = (s.to_array()[lane], c.to_array()[lane]);
                    assert!(
                        gs.to_bits() == ws.to_bits() || (gs.is_nan() && ws.is_nan()),
                        "sin lane {lane} of ({a:e}, {b:e}): {gs:e} vs {ws:e}"
                    );
                    assert!(
                        gc.to_bits() == wc.to_bits() || (gc.is_nan() && wc.is_nan()),
                        "cos lane {lane} of ({a:e}, {b:e}): {gc:e} vs {wc:e}"
                    );
                }
            }
        }
    }
}
