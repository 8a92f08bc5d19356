//! Small dense linear algebra for the hot loop: an in-place Cholesky (LDLᵀ) solve on a
//! row-major buffer, so a derivative evaluation allocates nothing (checked against nalgebra's
//! Cholesky), and [`F2`], a pair of f64 lanes for packing independent operations.

/// Two f64 lanes evaluated by one SSE2 instruction per operation (plain scalar code off x86-64).
///
/// Why packed results are bit-identical to scalar ones: IEEE 754 defines +, −, ×, ÷ and √ as
/// correctly rounded, so each lane of `addpd`/`subpd`/`mulpd`/`divpd`/`sqrtpd` is exactly the
/// `addsd`/.../`sqrtsd` of that lane's operands (same rounding mode, no flush-to-zero: Rust never
/// changes MXCSR), and negation is a sign-bit flip either way. Nothing here fuses a multiply and
/// an add (the build has no FMA), so a formula evaluated lane-wise in the same operation order as
/// its scalar form gives the same bits. What packing buys is latency and throughput: the divider
/// and square-root unit take two operands for the price of one.
#[derive(Clone, Copy, Debug)]
pub struct F2(#[cfg(target_arch = "x86_64")] core::arch::x86_64::__m128d, #[cfg(not(target_arch = "x86_64"))] [f64; 2]);

#[cfg(target_arch = "x86_64")]
mod f2_impl {
    use super::F2;
    // SSE2 is part of the x86-64 baseline, so these intrinsics are always available there.
    use core::arch::x86_64::*;

    impl F2 {
        /// `[lo, hi]`.
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> Self {
            // SAFETY: SSE2 is always enabled on x86-64 (this module's cfg).
            F2(unsafe { _mm_set_pd(hi, lo) })
        }
        #[inline(always)]
        pub fn splat(v: f64) -> Self {
            F2(unsafe { _mm_set1_pd(v) })
        }
        #[inline(always)]
        pub fn lo(self) -> f64 {
            unsafe { _mm_cvtsd_f64(self.0) }
        }
        #[inline(always)]
        pub fn hi(self) -> f64 {
            unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) }
        }
        #[inline(always)]
        pub fn to_array(self) -> [f64; 2] {
            [self.lo(), self.hi()]
        }
        #[inline(always)]
        pub fn sqrt(self) -> Self {
            F2(unsafe { _mm_sqrt_pd(self.0) })
        }
        /// `[hi, lo]`.
        #[inline(always)]
        pub fn swap(self) -> Self {
            F2(unsafe { _mm_shuffle_pd::<0b01>(self.0, self.0) })
        }
        /// Flip the sign of each lane whose bit 63 is set in `sign` (exactly `-x` there).
        #[inline(always)]
        pub fn flip_sign(self, sign: F2) -> Self {
            F2(unsafe { _mm_xor_pd(self.0, sign.0) })
        }
        /// Per lane: `if mask { a } else { b }`, for a mask of all-ones or all-zeros lanes.
        #[inline(always)]
        pub fn select(mask: F2, a: F2, b: F2) -> Self {
            F2(unsafe { _mm_or_pd(_mm_and_pd(mask.0, a.0), _mm_andnot_pd(mask.0, b.0)) })
        }
        /// Per lane `if x > 0 { x } else { 0 }` (`maxpd`): what `x.max(0.0)` gives (and compiles
        /// to, `maxsd`) for every x, a NaN included (0); −0 gives +0 here.
        #[inline(always)]
        pub fn max_zero(self) -> Self {
            F2(unsafe { _mm_max_pd(self.0, _mm_setzero_pd()) })
        }
        #[inline(always)]
        pub(crate) fn raw(self) -> __m128d {
            self.0
        }
        #[inline(always)]
        pub(crate) fn from_raw(v: __m128d) -> Self {
            F2(v)
        }
    }

    macro_rules! binop {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl core::ops::$tr for F2 {
                type Output = F2;
                #[inline(always)]
                fn $f(self, rhs: F2) -> F2 {
                    F2(unsafe { $intr(self.0, rhs.0) })
                }
            }
        };
    }
    binop!(Add, add, _mm_add_pd);
    binop!(Sub, sub, _mm_sub_pd);
    binop!(Mul, mul, _mm_mul_pd);
    binop!(Div, div, _mm_div_pd);
}

#[cfg(not(target_arch = "x86_64"))]
mod f2_impl {
    use super::F2;

    impl F2 {
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> Self {
            F2([lo, hi])
        }
        #[inline(always)]
        pub fn splat(v: f64) -> Self {
            F2([v, v])
        }
        #[inline(always)]
        pub fn lo(self) -> f64 {
            self.0[0]
        }
        #[inline(always)]
        pub fn hi(self) -> f64 {
            self.0[1]
        }
        #[inline(always)]
        pub fn to_array(self) -> [f64; 2] {
            self.0
        }
        #[inline(always)]
        pub fn sqrt(self) -> Self {
            F2(self.0.map(f64::sqrt))
        }
        #[inline(always)]
        pub fn swap(self) -> Self {
            F2([self.0[1], self.0[0]])
        }
        #[inline(always)]
        pub fn flip_sign(self, sign: F2) -> Self {
            Self::from_bits([0, 1].map(|i| self.0[i].to_bits() ^ sign.0[i].to_bits()))
        }
        #[inline(always)]
        pub fn select(mask: F2, a: F2, b: F2) -> Self {
            Self::from_bits([0, 1].map(|i| {
                let m = mask.0[i].to_bits();
                (a.0[i].to_bits() & m) | (b.0[i].to_bits() & !m)
            }))
        }
        #[inline(always)]
        pub fn max_zero(self) -> Self {
            F2(self.0.map(|x| x.max(0.0)))
        }
        #[inline(always)]
        pub(crate) fn to_bits(self) -> [u64; 2] {
            self.0.map(f64::to_bits)
        }
        #[inline(always)]
        pub(crate) fn from_bits(bits: [u64; 2]) -> Self {
            F2(bits.map(f64::from_bits))
        }
    }

    macro_rules! binop {
        ($tr:ident, $f:ident, $op:tt) => {
            impl core::ops::$tr for F2 {
                type Output = F2;
                #[inline(always)]
                fn $f(self, rhs: F2) -> F2 {
                    F2([self.0[0] $op rhs.0[0], self.0[1] $op rhs.0[1]])
                }
            }
        };
    }
    binop!(Add, add, +);
    binop!(Sub, sub, -);
    binop!(Mul, mul, *);
    binop!(Div, div, /);
}

/// Solve `A x = b` for symmetric positive-definite `A` (row-major n×n, overwritten by its
/// LDLᵀ factors in the lower triangle); `b` is overwritten by `x`.
/// Returns false (leaving garbage) if `A` is not positive definite.
#[inline]
pub fn cholesky_solve_in_place(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    crate::chain::with_const_n!(n, |n| cholesky_solve_n(a, b, n))
}

#[inline(always)]
pub(crate) fn cholesky_solve_n(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    if !ldlt_factor_n(a, n) {
        return false;
    }
    ldlt_solve_n(a, b, n);
    true
}

/// Factor symmetric `A` (row-major n×n) in place as `A = L·D·Lᵀ`; false if it is not positive
/// definite (the factorization stops there, leaving garbage).
///
/// Square-root-free form (unit lower L in the strict lower triangle, D on the diagonal): the same
/// factorization as Cholesky (L_chol = L·√D) without the serial square roots; positive
/// definiteness is the positivity of every pivot D_j. Split from [`ldlt_solve_n`] so the
/// derivative can factor the mass matrix while the forces are still being computed.
#[inline(always)]
pub(crate) fn ldlt_factor_n(a: &mut [f64], n: usize) -> bool {
    let a = &mut a[..n * n];
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k] * a[k * n + k];
        }
        // d > 0 and finite (false for NaN), as two plain comparisons.
        if !(d > 0.0 && d < f64::INFINITY) {
            return false;
        }
        a[j * n + j] = d;
        let inv_d = 1.0 / d;
        for i in (j + 1)..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k] * a[k * n + k];
            }
            a[i * n + j] = s * inv_d;
        }
    }
    true
}

/// Solve `L·D·Lᵀ x = b` for factors from [`ldlt_factor_n`]; `b` is overwritten by `x`.
#[inline(always)]
pub(crate) fn ldlt_solve_n(a: &[f64], b: &mut [f64], n: usize) {
    let (a, b) = (&a[..n * n], &mut b[..n]);
    // Forward: L z = b.
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s;
    }
    // Diagonal, then backward: Lᵀ x = D⁻¹ z.
    for i in 0..n {
        b[i] /= a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s;
    }
}

/// The first N·N entries of a row-major buffer as an N×N array (panics if it is shorter).
#[inline(always)]
pub(crate) fn square_mut<const N: usize>(a: &mut [f64]) -> &mut [[f64; N]; N] {
    let a = &mut a[..N * N];
    // SAFETY: `[[f64; N]; N]` is N·N contiguous f64 (arrays have no padding) with the alignment
    // of f64, and `a` is exactly that many, borrowed mutably for the returned lifetime.
    unsafe { &mut *a.as_mut_ptr().cast::<[[f64; N]; N]>() }
}

/// [`ldlt_factor_n`] for a compile-time size N ≤ 12, as straight-line code: the same operations
/// in the same order on each entry, so the same bits, without the loop control (LLVM unrolls
/// the triangular loops only partly) and with every pivot tested at once at the end (the
/// factorization goes on through a bad pivot, leaving garbage, as a false return allows).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops: the operation order of the runtime-size form
pub(crate) fn ldlt_factor_fixed<const N: usize>(a: &mut [[f64; N]; N]) -> bool {
    const { assert!(N <= 12, "ldlt_factor_fixed unrolls at most 12 columns") };
    // d > 0 and finite (false for NaN) ⇔ its bits, as an unsigned integer, lie in
    // [1, 0x7FEF_FFFF_FFFF_FFFF] (+0 → 0; +∞ and NaNs above; negative numbers have bit 63 set):
    // bits − 1 (wrapping) below 0x7FEF_FFFF_FFFF_FFFF, so the largest over the pivots decides.
    let mut worst = 0u64;
    crate::chain::each_below_12!(N, |j| {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k] * a[k][k];
        }
        worst = worst.max(d.to_bits().wrapping_sub(1));
        a[j][j] = d;
        let inv_d = 1.0 / d;
        for i in (j + 1)..N {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k] * a[k][k];
            }
            a[i][j] = s * inv_d;
        }
    });
    worst < 0x7FEF_FFFF_FFFF_FFFF
}

/// [`ldlt_solve_n`] for factors from [`ldlt_factor_fixed`] (the same operations in the same
/// order, straight-line code).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops: the operation order of the runtime-size form
pub(crate) fn ldlt_solve_fixed<const N: usize>(a: &[[f64; N]; N], b: &mut [f64; N]) {
    const { assert!(N <= 12, "ldlt_solve_fixed unrolls at most 12 rows") };
    crate::chain::each_below_12!(N, |i| {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i][k] * b[k];
        }
        b[i] = s;
    });
    for i in 0..N {
        b[i] /= a[i][i];
    }
    crate::chain::each_below_12!(N, |r| {
        let i = N - 1 - r;
        let mut s = b[i];
        for k in (i + 1)..N {
            s -= a[k][i] * b[k];
        }
        b[i] = s;
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn cholesky_matches_nalgebra() {
        for n in 1..7 {
            // A = B Bᵀ + n I is SPD.
            let b = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) as f64 * 0.37).sin());
            let a = &b * b.transpose() + DMatrix::identity(n, n) * n as f64;
            let rhs = DVector::from_fn(n, |i, _| (i as f64 * 1.3).cos());
            let want = a.clone().cholesky().unwrap().solve(&rhs);
            let mut flat: Vec<f64> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
            let mut x: Vec<f64> = rhs.iter().copied().collect();
            assert!(cholesky_solve_in_place(&mut flat, &mut x, n));
            for i in 0..n {
                assert!((x[i] - want[i]).abs() < 1e-12, "n={n} i={i}");
            }
        }
    }

    /// The fixed-size factor and solve of an N×N matrix against the runtime-size ones, bit for
    /// bit (an SPD matrix), and the pivot test on every kind of bad pivot.
    fn fixed_matches_runtime_size<const N: usize>() {
        let b: Vec<f64> = (0..N * N).map(|k| ((k * 7 + 3) as f64 * 0.37).sin()).collect();
        let mut flat = vec![0.0; N * N];
        for i in 0..N {
            for j in 0..N {
                flat[i * N + j] =
                    (0..N).map(|k| b[i * N + k] * b[j * N + k]).sum::<f64>() + if i == j { 0.5 } else { 0.0 };
            }
        }
        let rhs: Vec<f64> = (0..N).map(|i| (i as f64 * 1.3).cos()).collect();
        let to_fixed =
            |flat: &[f64]| -> [[f64; N]; N] { core::array::from_fn(|i| core::array::from_fn(|j| flat[i * N + j])) };
        let mut fixed = to_fixed(&flat);
        let mut x_fixed: [f64; N] = core::array::from_fn(|i| rhs[i]);
        let mut x = rhs.clone();
        assert!(ldlt_factor_n(&mut flat, N) && ldlt_factor_fixed(&mut fixed));
        ldlt_solve_n(&flat, &mut x, N);
        ldlt_solve_fixed(&fixed, &mut x_fixed);
        assert_eq!(
            fixed.as_flattened().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            flat.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(x_fixed.map(f64::to_bits).to_vec(), x.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        // A bad last pivot: zero, negative, ±∞, NaN, −0; and the smallest positive values pass.
        for (bad, ok) in [
            (0.0, false),
            (-1e-300, false),
            (f64::INFINITY, false),
            (f64::NEG_INFINITY, false),
            (f64::NAN, false),
            (-0.0, false),
            (f64::MIN_POSITIVE, true),
            (5e-324, true),
            (f64::MAX, true),
        ] {
            let mut diag = vec![0.0; N * N];
            for i in 0..N {
                diag[i * N + i] = if i == N - 1 { bad } else { 1.0 };
            }
            let mut fixed = to_fixed(&diag);
            assert_eq!(ldlt_factor_fixed(&mut fixed), ok, "N={N} pivot {bad}");
            assert_eq!(ldlt_factor_n(&mut diag, N), ok, "N={N} pivot {bad}");
        }
    }

    #[test]
    fn fixed_size_factor_and_solve_match_the_runtime_size_ones_bit_for_bit() {
        fixed_matches_runtime_size::<1>();
        fixed_matches_runtime_size::<2>();
        fixed_matches_runtime_size::<3>();
        fixed_matches_runtime_size::<5>();
        fixed_matches_runtime_size::<7>();
        fixed_matches_runtime_size::<9>();
        fixed_matches_runtime_size::<11>();
        fixed_matches_runtime_size::<12>();
    }

    #[test]
    fn cholesky_reports_indefinite_matrix() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        let mut b = vec![1.0, 1.0];
        assert!(!cholesky_solve_in_place(&mut a, &mut b, 2));
    }
}
