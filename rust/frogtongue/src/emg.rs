//! EMG processing: Butterworth filter design, zero-phase filtering, and the paper's envelope
//! pipeline that turns a raw EMG record into the neural input C(t) (DESIGN §4,
//! notes/model-background.md §4).
//!
//! * [`butter_zpk`], [`butter_ba`], [`butter_sos`] design a digital Butterworth filter the way
//!   `scipy.signal.butter(order, cutoff, btype, fs=rate)` does: the analog prototype's poles
//!   −exp(iπm/2N), prewarping of the normalized cutoffs Wn to 4·tan(π·Wn/2), the lp2lp / lp2hp /
//!   lp2bp / lp2bs transforms in zero–pole–gain form, the bilinear transform (fs = 2), then
//!   either the polynomial expansion with real coefficients (`ba`) or second-order sections.
//! * [`filtfilt`] and [`sosfiltfilt`] are scipy's zero-phase forward–backward filters with their
//!   defaults: odd extension by 3·ntaps samples at each end, initial state [`lfilter_zi`] (the
//!   steady state of the step response) scaled by the first sample of each pass, the forward
//!   pass, then the backward pass. The inner loops run in place over one preallocated buffer.
//! * [`process`] is the pipeline: band-pass, full-wave rectification, subtraction of the mean
//!   baseline noise (floored at 0), a low-pass envelope, normalization to the maximum, and
//!   optional resampling onto a uniform simulation clock. It keeps every stage.
//!
//! Conditioning: a Butterworth low-pass at a few hertz on 10 kHz data has its poles within
//! ~2e-3 of z = 1. In transfer-function (`ba`) form its coefficients cancel to about 1e-11, so
//! it loses ~5 significant digits; [`process`] therefore filters with second-order sections
//! ([`butter_sos`] + [`sosfiltfilt`]), which describe the same filter without that loss.

use std::f64::consts::PI;
use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::error::InputError;

// --------------------------------------------------------------------------------------------
// A minimal complex number (the design works on poles and zeros in the complex plane).
// --------------------------------------------------------------------------------------------

/// A complex number with IEEE arithmetic as numpy does it (Smith's division, a stable square
/// root), so the filter design rounds like scipy's to within a few ulps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Complex {
    pub re: f64,
    pub im: f64,
}

impl Complex {
    pub const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }
    pub const fn real(re: f64) -> Self {
        Self { re, im: 0.0 }
    }
    /// exp(iθ).
    pub fn expi(theta: f64) -> Self {
        Self::new(theta.cos(), theta.sin())
    }
    pub fn conj(self) -> Self {
        Self::new(self.re, -self.im)
    }
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
    /// Principal square root (branch cut along the negative real axis, sign of `im` kept).
    pub fn sqrt(self) -> Self {
        if self.re == 0.0 && self.im == 0.0 {
            return Self::new(0.0, self.im);
        }
        let t = ((self.re.abs() + self.abs()) / 2.0).sqrt();
        if self.re >= 0.0 {
            Self::new(t, self.im / (2.0 * t))
        } else {
            Self::new(self.im.abs() / (2.0 * t), t.copysign(self.im))
        }
    }
    /// Whether this is real to the tolerance scipy's `_cplxreal` uses (100 ulp of |z|).
    fn is_real(self) -> bool {
        self.im.abs() <= 100.0 * f64::EPSILON * self.abs()
    }
}

impl Add for Complex {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
}
impl Sub for Complex {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
}
impl Mul for Complex {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Self::new(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)
    }
}
impl Mul<f64> for Complex {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        Self::new(self.re * s, self.im * s)
    }
}
impl Div<f64> for Complex {
    type Output = Self;
    fn div(self, s: f64) -> Self {
        Self::new(self.re / s, self.im / s)
    }
}
impl Div for Complex {
    type Output = Self;
    /// Smith's algorithm, as numpy.
    fn div(self, d: Self) -> Self {
        let (ar, ai, br, bi) = (self.re, self.im, d.re, d.im);
        if br.abs() >= bi.abs() {
            if br == 0.0 && bi == 0.0 {
                return Self::new(ar / br.abs(), ai / br.abs());
            }
            let rat = bi / br;
            let scl = 1.0 / (br + bi * rat);
            Self::new((ar + ai * rat) * scl, (ai - ar * rat) * scl)
        } else {
            let rat = br / bi;
            let scl = 1.0 / (bi + br * rat);
            Self::new((ar * rat + ai) * scl, (ai * rat - ar) * scl)
        }
    }
}
impl Neg for Complex {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.re, -self.im)
    }
}

fn prod(v: &[Complex]) -> Complex {
    v.iter().fold(Complex::real(1.0), |acc, &z| acc * z)
}

// --------------------------------------------------------------------------------------------
// Butterworth design
// --------------------------------------------------------------------------------------------

/// The four band types. [`BandType::parse`] accepts scipy's names and aliases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BandType {
    Lowpass,
    Highpass,
    Bandpass,
    Bandstop,
}

impl BandType {
    /// scipy's `band_dict`, case-insensitive: lowpass/low/lp/l, highpass/high/hp/h,
    /// bandpass/band/pass/bp, bandstop/bands/stop/bs.
    pub fn parse(name: &str) -> Result<Self, InputError> {
        match name.to_ascii_lowercase().as_str() {
            "lowpass" | "low" | "lp" | "l" => Ok(Self::Lowpass),
            "highpass" | "high" | "hp" | "h" => Ok(Self::Highpass),
            "bandpass" | "band" | "pass" | "bp" => Ok(Self::Bandpass),
            "bandstop" | "bands" | "stop" | "bs" => Ok(Self::Bandstop),
            _ => Err(InputError::new(
                "btype",
                format!("unknown filter type {name:?}; expected \"lowpass\", \"highpass\", \"bandpass\" or \"bandstop\" (or scipy's aliases)"),
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Lowpass => "lowpass",
            Self::Highpass => "highpass",
            Self::Bandpass => "bandpass",
            Self::Bandstop => "bandstop",
        }
    }

    /// How many cutoff frequencies the type takes (1 or 2).
    pub fn n_cutoffs(self) -> usize {
        match self {
            Self::Lowpass | Self::Highpass => 1,
            Self::Bandpass | Self::Bandstop => 2,
        }
    }
}

/// A filter in zero–pole–gain form: H(z) = gain · Π(z − zᵢ) / Π(z − pᵢ).
#[derive(Debug, Clone, PartialEq)]
pub struct Zpk {
    pub zeros: Vec<Complex>,
    pub poles: Vec<Complex>,
    pub gain: f64,
}

/// Second-order sections: each row is `[b0, b1, b2, 1, a1, a2]`, as in scipy.
pub type Sos = Vec<[f64; 6]>;

/// The largest accepted filter order (a guard against runaway allocations; Butterworth
/// filters beyond order ~20 are numerically meaningless in `ba` form anyway).
pub const MAX_ORDER: usize = 1000;

/// The checks `scipy.signal.butter` makes, as [`InputError`]s naming the argument.
fn validate_design(order: usize, cutoff_hz: &[f64], rate_hz: f64, btype: BandType) -> Result<(), InputError> {
    if !(1..=MAX_ORDER).contains(&order) {
        return Err(InputError::new("order", format!("must be an integer in 1..={MAX_ORDER}, got {order}")));
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(InputError::new("rate_hz", format!("must be finite and > 0, got {rate_hz}")));
    }
    let need = btype.n_cutoffs();
    if cutoff_hz.len() != need {
        let what = if need == 1 { "one cutoff frequency" } else { "two cutoff frequencies (low, high)" };
        return Err(InputError::new(
            "cutoff_hz",
            format!("a {} filter takes {what}, got {}", btype.name(), cutoff_hz.len()),
        ));
    }
    let nyquist = rate_hz / 2.0;
    for &c in cutoff_hz {
        let wn = c / nyquist;
        if !(c.is_finite() && wn > 0.0 && wn < 1.0) {
            return Err(InputError::new(
                "cutoff_hz",
                format!("{c} Hz: must satisfy 0 < cutoff < rate_hz / 2 = {nyquist} Hz (the Nyquist frequency)"),
            ));
        }
    }
    if need == 2 && cutoff_hz[0] >= cutoff_hz[1] {
        return Err(InputError::new(
            "cutoff_hz",
            format!("the band edges must increase, got {} >= {} Hz", cutoff_hz[0], cutoff_hz[1]),
        ));
    }
    Ok(())
}

/// Digital Butterworth filter in zero–pole–gain form, as `scipy.signal.butter(order, cutoff_hz,
/// btype, fs=rate_hz, output="zpk")`. `cutoff_hz` holds one frequency for low/high-pass and the
/// two band edges for band-pass/stop. The digital filter has `order` poles (low/high-pass) or
/// `2·order` (band types).
pub fn butter_zpk(order: usize, cutoff_hz: &[f64], rate_hz: f64, btype: BandType) -> Result<Zpk, InputError> {
    validate_design(order, cutoff_hz, rate_hz, btype)?;
    let n = order;
    // Analog prototype (buttap): no zeros, poles -exp(iπm/2N) for m = -N+1, -N+3, ..., N-1.
    // (The angle is rounded as numpy does it: (π·m)·(1/2N), complex division by a real.)
    let inv_2n = 1.0 / (2.0 * n as f64);
    let mut poles: Vec<Complex> =
        (0..n).map(|j| -Complex::expi(PI * (2.0 * j as f64 - n as f64 + 1.0) * inv_2n)).collect();
    let mut zeros: Vec<Complex> = Vec::new();
    let mut k = 1.0;
    // Prewarp for the bilinear transform with fs = 2 (normalized frequencies).
    let fs = 2.0;
    let warped: Vec<f64> = cutoff_hz.iter().map(|&c| 2.0 * fs * (PI * (c / (rate_hz / 2.0)) / fs).tan()).collect();
    let degree = poles.len() - zeros.len();
    match btype {
        BandType::Lowpass => {
            // lp2lp_zpk
            let wo = warped[0];
            zeros.iter_mut().for_each(|z| *z = *z * wo);
            poles.iter_mut().for_each(|p| *p = *p * wo);
            k *= wo.powi(degree as i32);
        }
        BandType::Highpass => {
            // lp2hp_zpk
            let wo = warped[0];
            let gain = (prod(&zeros.iter().map(|&z| -z).collect::<Vec<_>>())
                / prod(&poles.iter().map(|&p| -p).collect::<Vec<_>>()))
            .re;
            zeros.iter_mut().for_each(|z| *z = Complex::real(wo) / *z);
            poles.iter_mut().for_each(|p| *p = Complex::real(wo) / *p);
            zeros.extend(std::iter::repeat_n(Complex::real(0.0), degree));
            k *= gain;
        }
        BandType::Bandpass | BandType::Bandstop => {
            let bw = warped[1] - warped[0];
            let wo = (warped[0] * warped[1]).sqrt();
            let wo2 = Complex::real(wo * wo);
            // lp2bp: s -> (s² + wo²)/(s·bw); lp2bs: s -> s·bw/(s² + wo²).
            let split = |v: &[Complex]| -> Vec<Complex> {
                let m: Vec<Complex> = if btype == BandType::Bandpass {
                    v.iter().map(|&x| x * bw / 2.0).collect()
                } else {
                    v.iter().map(|&x| Complex::real(bw / 2.0) / x).collect()
                };
                let mut out: Vec<Complex> = m.iter().map(|&x| x + (x * x - wo2).sqrt()).collect();
                out.extend(m.iter().map(|&x| x - (x * x - wo2).sqrt()));
                out
            };
            let gain = if btype == BandType::Bandpass {
                bw.powi(degree as i32)
            } else {
                (prod(&zeros.iter().map(|&z| -z).collect::<Vec<_>>())
                    / prod(&poles.iter().map(|&p| -p).collect::<Vec<_>>()))
                .re
            };
            let mut z_new = split(&zeros);
            let p_new = split(&poles);
            if btype == BandType::Bandpass {
                z_new.extend(std::iter::repeat_n(Complex::real(0.0), degree));
            } else {
                z_new.extend(std::iter::repeat_n(Complex::new(0.0, wo), degree));
                z_new.extend(std::iter::repeat_n(Complex::new(0.0, -wo), degree));
            }
            zeros = z_new;
            poles = p_new;
            k *= gain;
        }
    }
    // bilinear_zpk with fs = 2: z = (2fs + s)/(2fs - s); excess poles get zeros at z = -1.
    let fs2 = Complex::real(2.0 * fs);
    let degree = poles.len() - zeros.len();
    let gain = (prod(&zeros.iter().map(|&z| fs2 - z).collect::<Vec<_>>())
        / prod(&poles.iter().map(|&p| fs2 - p).collect::<Vec<_>>()))
    .re;
    let mut z_z: Vec<Complex> = zeros.iter().map(|&z| (fs2 + z) / (fs2 - z)).collect();
    let p_z: Vec<Complex> = poles.iter().map(|&p| (fs2 + p) / (fs2 - p)).collect();
    z_z.extend(std::iter::repeat_n(Complex::real(-1.0), degree));
    Ok(Zpk { zeros: z_z, poles: p_z, gain: k * gain })
}

/// Coefficients of Π(x − rᵢ), highest power first (numpy's `poly`), real parts.
fn poly(roots: &[Complex]) -> Vec<f64> {
    let mut c = vec![Complex::real(0.0); roots.len() + 1];
    c[0] = Complex::real(1.0);
    for (m, &r) in roots.iter().enumerate() {
        // c_new[i] = c[i] - r·c[i-1] for i = m+1 down to 1 (in place, from the top).
        for i in (1..=m + 1).rev() {
            c[i] = c[i] - r * c[i - 1];
        }
    }
    // Butterworth roots come in exact conjugate pairs, so the imaginary parts are rounding.
    c.iter().map(|z| z.re).collect()
}

/// Zero–pole–gain to transfer function (`scipy.signal.zpk2tf`): `b = gain·poly(zeros)`,
/// `a = poly(poles)`.
pub fn zpk_to_ba(zpk: &Zpk) -> (Vec<f64>, Vec<f64>) {
    let b = poly(&zpk.zeros).into_iter().map(|c| zpk.gain * c).collect();
    (b, poly(&zpk.poles))
}

/// Digital Butterworth filter as transfer-function coefficients `(b, a)`, highest power first,
/// `a[0] = 1`: `scipy.signal.butter(order, cutoff_hz, btype, fs=rate_hz)`.
pub fn butter_ba(
    order: usize,
    cutoff_hz: &[f64],
    rate_hz: f64,
    btype: BandType,
) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    Ok(zpk_to_ba(&butter_zpk(order, cutoff_hz, rate_hz, btype)?))
}

/// Digital Butterworth filter as second-order sections (same transfer function as
/// `scipy.signal.butter(..., output="sos")`; see [`zpk_to_sos`] for the pairing).
pub fn butter_sos(order: usize, cutoff_hz: &[f64], rate_hz: f64, btype: BandType) -> Result<Sos, InputError> {
    Ok(zpk_to_sos(&butter_zpk(order, cutoff_hz, rate_hz, btype)?))
}

/// Real and upper-half-plane representatives of a conjugate-symmetric root set.
fn split_conjugates(roots: &[Complex]) -> (Vec<f64>, Vec<Complex>) {
    let mut real = Vec::new();
    let mut upper = Vec::new();
    for &r in roots {
        if r.is_real() {
            real.push(r.re);
        } else if r.im > 0.0 {
            upper.push(r);
        }
    }
    (real, upper)
}

/// Zero–pole–gain to second-order sections, pairing like scipy's `zpk2sos(pairing="nearest")`:
/// poles are taken from the one closest to the unit circle (it goes in the last section), each
/// conjugate pair (or pair of real poles) with the nearest zeros (a conjugate pair or the two
/// nearest real zeros); a single real pole, if the order is odd, gets a first-order section
/// `[b0, b1, 0, 1, a1, 0]`. Missing zeros are placed at the origin. The gain goes into the
/// first section. The tie-breaking may pair differently from scipy, but the product of the
/// sections is the same transfer function. `zpk` must be conjugate-symmetric (a real filter):
/// only the real roots and those in the upper half plane are read.
pub fn zpk_to_sos(zpk: &Zpk) -> Sos {
    let mut zeros = zpk.zeros.clone();
    let mut poles = zpk.poles.clone();
    zeros.extend(std::iter::repeat_n(Complex::real(0.0), poles.len().saturating_sub(zeros.len())));
    poles.extend(std::iter::repeat_n(Complex::real(0.0), zeros.len().saturating_sub(poles.len())));
    let (mut z_real, mut z_cplx) = split_conjugates(&zeros);
    let (mut p_real, mut p_cplx) = split_conjugates(&poles);
    let badness = |p: Complex| (1.0 - p.abs()).abs();
    // Groups of poles (one or two), from the worst (closest to |z| = 1) to the best.
    let mut groups: Vec<(Complex, Option<Complex>)> = Vec::new();
    // A lone real pole (odd count) is paired first with a real zero; it has the fewest options.
    let mut lone: Option<(f64, f64)> = None;
    if p_real.len() % 2 == 1 {
        // The best real pole is left alone (scipy's special case: the last real pole left).
        let i = argmin(&p_real, |&p| -badness(Complex::real(p)));
        let p = p_real.remove(i);
        let j = argmin(&z_real, |&z| (z - p).abs());
        let z = if z_real.is_empty() { 0.0 } else { z_real.remove(j) };
        lone = Some((z, p));
    }
    while !p_cplx.is_empty() || !p_real.is_empty() {
        let wc = (!p_cplx.is_empty()).then(|| argmin(&p_cplx, |&p| badness(p)));
        let wr = (!p_real.is_empty()).then(|| argmin(&p_real, |&p| badness(Complex::real(p))));
        let take_complex = match (wc, wr) {
            (Some(i), Some(j)) => badness(p_cplx[i]) <= badness(Complex::real(p_real[j])),
            (Some(_), None) => true,
            _ => false,
        };
        if take_complex {
            let p = p_cplx.remove(wc.unwrap());
            groups.push((p, None));
        } else {
            let p1 = p_real.remove(wr.unwrap());
            let k = argmin(&p_real, |&p| badness(Complex::real(p)));
            let p2 = p_real.remove(k);
            groups.push((Complex::real(p1), Some(Complex::real(p2))));
        }
    }
    let mut sections: Vec<[f64; 6]> = Vec::with_capacity(groups.len() + 1);
    for &(p1, p2) in &groups {
        let a = match p2 {
            None => [1.0, -2.0 * p1.re, p1.re * p1.re + p1.im * p1.im],
            Some(p2) => [1.0, -(p1.re + p2.re), p1.re * p2.re],
        };
        // The nearest zero to p1: a conjugate pair, or two real zeros (missing ones at 0).
        if z_cplx.is_empty() {
            z_real.extend(std::iter::repeat_n(0.0, 2usize.saturating_sub(z_real.len())));
        }
        let ic = (!z_cplx.is_empty()).then(|| argmin(&z_cplx, |&z| (z - p1).abs()));
        let ir = (!z_real.is_empty()).then(|| argmin(&z_real, |&z| (Complex::real(z) - p1).abs()));
        let use_complex = match (ic, ir) {
            (Some(i), Some(j)) => (z_cplx[i] - p1).abs() <= (Complex::real(z_real[j]) - p1).abs() || z_real.len() < 2,
            (Some(_), None) => true,
            _ => false,
        };
        let b = if use_complex {
            let z = z_cplx.remove(ic.unwrap());
            [1.0, -2.0 * z.re, z.re * z.re + z.im * z.im]
        } else {
            let z1 = z_real.remove(ir.unwrap());
            let k = argmin(&z_real, |&z| (Complex::real(z) - p1).abs());
            let z2 = z_real.remove(k);
            [1.0, -(z1 + z2), z1 * z2]
        };
        sections.push([b[0], b[1], b[2], a[0], a[1], a[2]]);
    }
    if let Some((z, p)) = lone {
        sections.push([1.0, -z, 0.0, 1.0, -p, 0.0]);
    }
    // Built worst first; the worst pole goes in the last section.
    sections.reverse();
    for c in &mut sections[0][..3] {
        *c *= zpk.gain;
    }
    sections
}

fn argmin<T>(v: &[T], key: impl Fn(&T) -> f64) -> usize {
    let mut best = 0;
    let mut best_key = f64::INFINITY;
    for (i, x) in v.iter().enumerate() {
        let k = key(x);
        if k < best_key {
            best = i;
            best_key = k;
        }
    }
    best
}

// --------------------------------------------------------------------------------------------
// Filtering
// --------------------------------------------------------------------------------------------

fn check_finite(argument: &str, v: &[f64]) -> Result<(), InputError> {
    if v.is_empty() {
        return Err(InputError::new(argument, "is empty"));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(InputError::new(argument, format!("entry {i} is {}; must be finite", v[i])));
    }
    Ok(())
}

/// `b`, `a` divided by `a[0]` and zero-padded to a common length.
fn normalize_ba(b: &[f64], a: &[f64]) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    check_finite("b", b)?;
    check_finite("a", a)?;
    if a[0] == 0.0 {
        return Err(InputError::new("a", "a[0] must be nonzero"));
    }
    let n = a.len().max(b.len());
    let mut bn = vec![0.0; n];
    let mut an = vec![0.0; n];
    let a0 = a[0];
    for (d, &s) in bn.iter_mut().zip(b) {
        *d = s / a0;
    }
    for (d, &s) in an.iter_mut().zip(a) {
        *d = s / a0;
    }
    Ok((bn, an))
}

/// Initial state of the direct form II transposed filter ([`lfilter_in_place`]) for the steady
/// state of the step response (`scipy.signal.lfilter_zi`): the solution of
/// (I − Aᵀ)·zi = `b[1:] − a[1:]·b[0]`,
/// A the companion matrix of `a`. `b` and `a` are normalized (`a[0] = 1`) here; the result has
/// max(len(a), len(b)) − 1 entries. Solved by Gaussian elimination with partial pivoting, as
/// `numpy.linalg.solve`.
pub fn lfilter_zi(b: &[f64], a: &[f64]) -> Result<Vec<f64>, InputError> {
    let (bn, an) = normalize_ba(b, a)?;
    zi_normalized(&bn, &an)
}

fn zi_normalized(b: &[f64], a: &[f64]) -> Result<Vec<f64>, InputError> {
    let m = b.len() - 1;
    if m == 0 {
        return Ok(Vec::new());
    }
    // (I - companion(a)^T): first column a[1..] (+1 on the diagonal), -1 on the superdiagonal.
    let mut mat = vec![0.0; m * m];
    for i in 0..m {
        mat[i * m + i] = 1.0;
        mat[i * m] += a[i + 1];
        if i + 1 < m {
            mat[i * m + i + 1] = -1.0;
        }
    }
    let mut rhs: Vec<f64> = (0..m).map(|i| b[i + 1] - a[i + 1] * b[0]).collect();
    solve_in_place(&mut mat, &mut rhs, m).ok_or_else(|| {
        InputError::new("a", "the filter has a pole at z = 1, so its step response has no steady state")
    })?;
    Ok(rhs)
}

/// Gaussian elimination with partial pivoting; `None` if the matrix is singular.
fn solve_in_place(mat: &mut [f64], rhs: &mut [f64], m: usize) -> Option<()> {
    for col in 0..m {
        // The first largest pivot, as LAPACK's idamax.
        let mut piv = col;
        for i in col + 1..m {
            if mat[i * m + col].abs() > mat[piv * m + col].abs() {
                piv = i;
            }
        }
        if mat[piv * m + col] == 0.0 || !mat[piv * m + col].is_finite() {
            return None;
        }
        if piv != col {
            for k in 0..m {
                mat.swap(piv * m + k, col * m + k);
            }
            rhs.swap(piv, col);
        }
        let d = mat[col * m + col];
        for r in col + 1..m {
            let f = mat[r * m + col] / d;
            if f != 0.0 {
                for k in col..m {
                    mat[r * m + k] -= f * mat[col * m + k];
                }
                rhs[r] -= f * rhs[col];
            }
        }
    }
    for r in (0..m).rev() {
        let mut s = rhs[r];
        for k in r + 1..m {
            s -= mat[r * m + k] * rhs[k];
        }
        rhs[r] = s / mat[r * m + r];
    }
    rhs.iter().all(|x| x.is_finite()).then_some(())
}

/// One sample through direct form II transposed (normalized, equal-length `b`, `a`; `z` has
/// len − 1 entries), with scipy's operation order.
#[inline(always)]
fn df2t_step(b: &[f64], a: &[f64], z: &mut [f64], x: f64) -> f64 {
    let n = b.len();
    if n == 1 {
        return b[0] * x;
    }
    let y = z[0] + b[0] * x;
    for j in 0..n - 2 {
        z[j] = z[j + 1] + x * b[j + 1] - y * a[j + 1];
    }
    z[n - 2] = x * b[n - 1] - y * a[n - 1];
    y
}

/// `scipy.signal.lfilter(b, a, x, zi=zi)` in place: `buf` holds x on entry and y on exit, `zi`
/// the initial state on entry and the final state on exit. Allocation-free.
pub fn lfilter_in_place(b: &[f64], a: &[f64], zi: &mut [f64], buf: &mut [f64]) -> Result<(), InputError> {
    let (bn, an) = normalize_ba(b, a)?;
    if zi.len() + 1 != bn.len() {
        return Err(InputError::new("zi", format!("expected {} entries, got {}", bn.len() - 1, zi.len())));
    }
    for v in buf.iter_mut() {
        *v = df2t_step(&bn, &an, zi, *v);
    }
    Ok(())
}

/// The odd extension of `x` by `edge` samples at each end (`scipy.signal._arraytools.odd_ext`),
/// in a buffer of len(x) + 2·edge. Requires len(x) > edge.
fn odd_ext(x: &[f64], edge: usize) -> Vec<f64> {
    let n = x.len();
    let mut ext = Vec::with_capacity(n + 2 * edge);
    let (first, last) = (x[0], x[n - 1]);
    ext.extend((0..edge).map(|i| 2.0 * first - x[edge - i]));
    ext.extend_from_slice(x);
    ext.extend((0..edge).map(|j| 2.0 * last - x[n - 2 - j]));
    ext
}

fn check_padding(x: &[f64], edge: usize, what: &str) -> Result<(), InputError> {
    check_finite("x", x)?;
    if x.len() <= edge {
        return Err(InputError::new(
            "x",
            format!("has {} samples; it must be longer than the padding, padlen = {edge} samples ({what})", x.len()),
        ));
    }
    Ok(())
}

/// Zero-phase filtering, `scipy.signal.filtfilt(b, a, x)` with its defaults (`padtype="odd"`,
/// `padlen = 3·max(len(a), len(b))`, `method="pad"`). Errors if `x` is not longer than the
/// padding, if `a[0] == 0`, or on empty or non-finite input.
pub fn filtfilt(b: &[f64], a: &[f64], x: &[f64]) -> Result<Vec<f64>, InputError> {
    let (bn, an) = normalize_ba(b, a)?;
    let ntaps = bn.len();
    let edge = 3 * ntaps;
    check_padding(x, edge, "3 * max(len(a), len(b))")?;
    let zi = zi_normalized(&bn, &an)?;
    let mut buf = odd_ext(x, edge);
    let mut z = vec![0.0; ntaps - 1];
    // Forward pass from the steady state of the first sample.
    let x0 = buf[0];
    z.iter_mut().zip(&zi).for_each(|(s, &v)| *s = v * x0);
    for v in buf.iter_mut() {
        *v = df2t_step(&bn, &an, &mut z, *v);
    }
    // Backward pass from the steady state of the last forward output.
    let y0 = buf[buf.len() - 1];
    z.iter_mut().zip(&zi).for_each(|(s, &v)| *s = v * y0);
    for v in buf.iter_mut().rev() {
        *v = df2t_step(&bn, &an, &mut z, *v);
    }
    buf.truncate(edge + x.len());
    buf.drain(..edge);
    Ok(buf)
}

fn check_sos(sos: &[[f64; 6]]) -> Result<(), InputError> {
    if sos.is_empty() {
        return Err(InputError::new("sos", "has no sections"));
    }
    for (s, row) in sos.iter().enumerate() {
        if let Some(k) = row.iter().position(|v| !v.is_finite()) {
            return Err(InputError::new("sos", format!("sos[{s}][{k}] is {}; must be finite", row[k])));
        }
        if row[3] != 1.0 {
            return Err(InputError::new("sos", format!("sos[{s}][3] must be 1 (normalized sections), got {}", row[3])));
        }
    }
    Ok(())
}

/// Initial state of the cascade for the steady state of the step response
/// (`scipy.signal.sosfilt_zi`): each section's [`lfilter_zi`] times the DC gain of the sections
/// before it.
pub fn sosfilt_zi(sos: &[[f64; 6]]) -> Result<Vec<[f64; 2]>, InputError> {
    check_sos(sos)?;
    let mut out = Vec::with_capacity(sos.len());
    let mut scale = 1.0;
    for row in sos {
        let zi = zi_normalized(&row[..3], &row[3..]).map_err(|e| InputError::new("sos", e.message))?;
        out.push([scale * zi[0], scale * zi[1]]);
        scale *= (row[0] + row[1] + row[2]) / (row[3] + row[4] + row[5]);
    }
    Ok(out)
}

/// One sample through the cascade (scipy's `_sosfilt` operation order).
#[inline(always)]
fn sos_step(sos: &[[f64; 6]], z: &mut [[f64; 2]], x: f64) -> f64 {
    let mut cur = x;
    for (s, zs) in sos.iter().zip(z.iter_mut()) {
        let new = s[0] * cur + zs[0];
        zs[0] = s[1] * cur - s[4] * new + zs[1];
        zs[1] = s[2] * cur - s[5] * new;
        cur = new;
    }
    cur
}

/// Zero-phase filtering with second-order sections, `scipy.signal.sosfiltfilt(sos, x)` with its
/// defaults: padlen = 3·ntaps with ntaps = 2·n_sections + 1 − min(#(b2 = 0), #(a2 = 0)).
pub fn sosfiltfilt(sos: &[[f64; 6]], x: &[f64]) -> Result<Vec<f64>, InputError> {
    check_sos(sos)?;
    let n_b2 = sos.iter().filter(|r| r[2] == 0.0).count();
    let n_a2 = sos.iter().filter(|r| r[5] == 0.0).count();
    let ntaps = 2 * sos.len() + 1 - n_b2.min(n_a2);
    let edge = 3 * ntaps;
    check_padding(x, edge, "3 * (2 * n_sections + 1 - first-order sections)")?;
    let zi = sosfilt_zi(sos)?;
    let mut buf = odd_ext(x, edge);
    let mut z = zi.clone();
    let x0 = buf[0];
    z.iter_mut().zip(&zi).for_each(|(s, v)| *s = [v[0] * x0, v[1] * x0]);
    for v in buf.iter_mut() {
        *v = sos_step(sos, &mut z, *v);
    }
    let y0 = buf[buf.len() - 1];
    z.iter_mut().zip(&zi).for_each(|(s, v)| *s = [v[0] * y0, v[1] * y0]);
    for v in buf.iter_mut().rev() {
        *v = sos_step(sos, &mut z, *v);
    }
    buf.truncate(edge + x.len());
    buf.drain(..edge);
    Ok(buf)
}

// --------------------------------------------------------------------------------------------
// The pipeline
// --------------------------------------------------------------------------------------------

/// Default length of the baseline (noise) window at the start of the record (s).
pub const DEFAULT_BASELINE_S: f64 = 0.05;
/// The paper's range for the envelope low-pass cutoff (Hz). Not enforced.
pub const PAPER_LOWPASS_RANGE_HZ: (f64, f64) = (3.0, 7.0);
/// An envelope whose peak is at most this fraction of max |raw| counts as silent.
pub const SILENT_RELATIVE: f64 = 1e-12;

/// Settings of [`process`]. `Default` is the paper's pipeline (DESIGN §4) with our choices where
/// the paper is silent: 4th-order band-pass (8 poles) and 4th-order low-pass, both applied
/// forward and backward.
#[derive(Debug, Clone, PartialEq)]
pub struct EmgOptions {
    /// Band-pass edges (Hz). Paper: 300–3000 Hz.
    pub band_hz: (f64, f64),
    /// Butterworth order of the band-pass prototype (scipy's N; the digital filter has 2N poles).
    pub band_order: usize,
    /// Envelope low-pass cutoff (Hz). Paper: 3–7 Hz.
    pub lowpass_hz: f64,
    pub lowpass_order: usize,
    /// Time of sample 0 (s), on the trial clock (0 = start of mouth opening).
    pub start_s: f64,
    /// Baseline window [t0, t1) on the trial clock; `None`: the first [`DEFAULT_BASELINE_S`].
    pub baseline_window_s: Option<(f64, f64)>,
    /// Rate of the resampled C(t) (Hz); `None`: no resampling.
    pub out_rate_hz: Option<f64>,
    /// If false, a silent channel is an error; if true, it gives C(t) = 0 and `silent = true`.
    pub allow_silent: bool,
}

impl Default for EmgOptions {
    fn default() -> Self {
        Self {
            band_hz: (300.0, 3000.0),
            band_order: 4,
            lowpass_hz: 5.0,
            lowpass_order: 4,
            start_s: 0.0,
            baseline_window_s: None,
            out_rate_hz: None,
            allow_silent: true,
        }
    }
}

/// Every stage of [`process`], one value per input sample unless noted.
#[derive(Debug, Clone, PartialEq)]
pub struct EmgStages {
    /// start_s + i / rate_hz.
    pub time_s: Vec<f64>,
    pub bandpassed: Vec<f64>,
    /// |bandpassed|.
    pub rectified: Vec<f64>,
    /// The mean of `rectified` over the baseline window (a scalar, V).
    pub baseline: f64,
    /// The baseline window actually used, [t0, t1) (s), and its number of samples.
    pub baseline_window_s: (f64, f64),
    pub baseline_samples: usize,
    /// max(rectified − baseline, 0).
    pub baseline_subtracted: Vec<f64>,
    /// The zero-phase low-pass of `baseline_subtracted` (may dip slightly below 0).
    pub envelope: Vec<f64>,
    /// max(envelope).
    pub envelope_peak: f64,
    /// C(t) = max(envelope, 0) / envelope_peak, in [0, 1]; all zero if `silent`.
    pub normalized: Vec<f64>,
    /// True if envelope_peak <= SILENT_RELATIVE · max|raw| (no activity above the noise floor).
    pub silent: bool,
    /// The uniform clock k / out_rate_hz inside the record's span and C(t) on it
    /// (linear interpolation); empty without `out_rate_hz`.
    pub resampled_time_s: Vec<f64>,
    pub resampled: Vec<f64>,
}

/// The EMG pipeline of DESIGN §4 on one raw channel sampled at `rate_hz`:
///
/// 1. band-pass: [`sosfiltfilt`] with [`butter_sos`]`(band_order, band_hz, "bandpass")`;
/// 2. full-wave rectification;
/// 3. baseline: the mean of the rectified signal over the baseline window, subtracted, and
///    the result floored at 0;
/// 4. envelope: [`sosfiltfilt`] with [`butter_sos`]`(lowpass_order, lowpass_hz, "lowpass")`;
/// 5. C(t) = max(envelope, 0) / max(envelope);
/// 6. with `out_rate_hz`, C(t) linearly interpolated onto t_k = k / out_rate_hz. The rate must
///    exceed 2·lowpass_hz (the envelope holds nothing above the cutoff worth keeping, and less
///    would alias).
pub fn process(raw: &[f64], rate_hz: f64, opts: &EmgOptions) -> Result<EmgStages, InputError> {
    check_finite("raw", raw)?;
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(InputError::new("rate_hz", format!("must be finite and > 0, got {rate_hz}")));
    }
    if !opts.start_s.is_finite() {
        return Err(InputError::new("start_s", format!("must be finite, got {}", opts.start_s)));
    }
    let rename = |arg: &'static str| {
        move |e: InputError| {
            let argument = match e.argument.as_str() {
                "cutoff_hz" => format!("{arg}_hz"),
                "order" => format!("{arg}_order"),
                _ => e.argument.clone(),
            };
            InputError::new(argument, e.message)
        }
    };
    let band = butter_sos(opts.band_order, &[opts.band_hz.0, opts.band_hz.1], rate_hz, BandType::Bandpass)
        .map_err(rename("band"))?;
    let low =
        butter_sos(opts.lowpass_order, &[opts.lowpass_hz], rate_hz, BandType::Lowpass).map_err(rename("lowpass"))?;
    let n = raw.len();
    let (t0, t1) = opts.baseline_window_s.unwrap_or((opts.start_s, opts.start_s + DEFAULT_BASELINE_S));
    if !(t0.is_finite() && t1.is_finite() && t0 < t1) {
        return Err(InputError::new("baseline_window_s", format!("must be a finite window t0 < t1, got ({t0}, {t1})")));
    }
    // Samples i with t0 <= start + i/rate < t1 (with a 1e-9-sample tolerance for rounding).
    let first = ((t0 - opts.start_s) * rate_hz - 1e-9).ceil().max(0.0);
    let end = ((t1 - opts.start_s) * rate_hz - 1e-9).ceil().min(n as f64);
    if end <= first {
        return Err(InputError::new(
            "baseline_window_s",
            format!(
                "[{t0}, {t1}) s holds no sample of the record ({} to {} s)",
                opts.start_s,
                opts.start_s + (n - 1) as f64 / rate_hz
            ),
        ));
    }
    let (first, end) = (first as usize, end as usize);
    if let Some(r) = opts.out_rate_hz {
        if !(r.is_finite() && r > 2.0 * opts.lowpass_hz) {
            return Err(InputError::new(
                "out_rate_hz",
                format!(
                    "must be finite and > 2 * lowpass_hz = {} Hz (the envelope would alias), got {r}",
                    2.0 * opts.lowpass_hz
                ),
            ));
        }
    }
    let time_s: Vec<f64> = (0..n).map(|i| opts.start_s + i as f64 / rate_hz).collect();
    let bandpassed =
        sosfiltfilt(&band, raw).map_err(|e| InputError::new("raw", format!("band-pass: {}", e.message)))?;
    let rectified: Vec<f64> = bandpassed.iter().map(|v| v.abs()).collect();
    let baseline = rectified[first..end].iter().sum::<f64>() / (end - first) as f64;
    let baseline_subtracted: Vec<f64> = rectified.iter().map(|&v| (v - baseline).max(0.0)).collect();
    let envelope = sosfiltfilt(&low, &baseline_subtracted)
        .map_err(|e| InputError::new("raw", format!("low-pass: {}", e.message)))?;
    let envelope_peak = envelope.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let raw_peak = raw.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let silent = envelope_peak <= SILENT_RELATIVE * raw_peak;
    if silent && !opts.allow_silent {
        return Err(InputError::new(
            "raw",
            format!("the channel is silent: its envelope peaks at {envelope_peak:e} V after the baseline ({baseline:e} V) is removed"),
        ));
    }
    let normalized: Vec<f64> =
        if silent { vec![0.0; n] } else { envelope.iter().map(|&v| (v.max(0.0) / envelope_peak).min(1.0)).collect() };
    let (resampled_time_s, resampled) = match opts.out_rate_hz {
        None => (Vec::new(), Vec::new()),
        Some(r) => resample_linear(&normalized, opts.start_s, rate_hz, r)?,
    };
    Ok(EmgStages {
        time_s,
        bandpassed,
        rectified,
        baseline,
        baseline_window_s: (t0, t1),
        baseline_samples: end - first,
        baseline_subtracted,
        envelope,
        envelope_peak,
        normalized,
        silent,
        resampled_time_s,
        resampled,
    })
}

/// The most samples [`resample_linear`] produces.
pub const MAX_RESAMPLED: usize = 50_000_000;

/// Linear interpolation of the uniform series `v` (sample i at start_s + i/rate_hz) onto the
/// clock t_k = k / out_rate_hz for every integer k with t_k inside the series' span.
pub fn resample_linear(
    v: &[f64],
    start_s: f64,
    rate_hz: f64,
    out_rate_hz: f64,
) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    if !(out_rate_hz.is_finite() && out_rate_hz > 0.0) {
        return Err(InputError::new("out_rate_hz", format!("must be finite and > 0, got {out_rate_hz}")));
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0 && start_s.is_finite()) {
        return Err(InputError::new(
            "rate_hz",
            format!("the series' rate and start must be finite (rate > 0), got {rate_hz}, {start_s}"),
        ));
    }
    check_finite("v", v)?;
    let n = v.len();
    let t_end = start_s + (n.max(1) - 1) as f64 / rate_hz;
    let k0 = (start_s * out_rate_hz - 1e-9).ceil();
    let k1 = (t_end * out_rate_hz + 1e-9).floor();
    if k1 < k0 {
        return Err(InputError::new(
            "out_rate_hz",
            format!("the record ({start_s} to {t_end} s) holds no sample of the {out_rate_hz} Hz clock"),
        ));
    }
    // As many samples as `simulate` may record (`SimOptions::validate`): beyond that the rates
    // are nonsense, and the count would overflow or exhaust memory.
    if k1 - k0 >= MAX_RESAMPLED as f64 {
        return Err(InputError::new(
            "out_rate_hz",
            format!("{out_rate_hz} Hz over {start_s} to {t_end} s gives more than {MAX_RESAMPLED} samples"),
        ));
    }
    let count = (k1 - k0) as usize + 1;
    let mut t = Vec::with_capacity(count);
    let mut out = Vec::with_capacity(count);
    for j in 0..count {
        let tk = (k0 + j as f64) / out_rate_hz;
        let u = ((tk - start_s) * rate_hz).clamp(0.0, (n - 1) as f64);
        let i = (u.floor() as usize).min(n.saturating_sub(2));
        let frac = u - i as f64;
        let val = if n == 1 { v[0] } else { v[i] + frac * (v[i + 1] - v[i]) };
        t.push(tk);
        out.push(val);
    }
    Ok((t, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// |H(e^{iω})| of a transfer function.
    fn gain_ba(b: &[f64], a: &[f64], omega: f64) -> f64 {
        let eval = |c: &[f64]| {
            let z = Complex::expi(omega);
            c.iter().fold(Complex::real(0.0), |acc, &ci| acc * z + Complex::real(ci))
        };
        (eval(b) / eval(a)).abs()
    }

    fn gain_zpk(zpk: &Zpk, omega: f64) -> f64 {
        let z = Complex::expi(omega);
        let num: f64 = zpk.zeros.iter().map(|&r| (z - r).abs()).product();
        let den: f64 = zpk.poles.iter().map(|&r| (z - r).abs()).product();
        zpk.gain.abs() * num / den
    }

    fn gain_sos(sos: &[[f64; 6]], omega: f64) -> f64 {
        sos.iter().map(|s| gain_ba(&s[..3], &s[3..], omega)).product()
    }

    #[test]
    fn first_order_lowpass_matches_its_closed_form() {
        // Bilinear transform of wc/(s + wc) with prewarping: K = tan(π fc / fs),
        // b = [K, K]/(1 + K), a = [1, (K - 1)/(K + 1)].
        for (fc, fs) in [(5.0, 10_000.0), (100.0, 1000.0), (3000.0, 10_000.0)] {
            let (b, a) = butter_ba(1, &[fc], fs, BandType::Lowpass).unwrap();
            let k = (PI * fc / fs).tan();
            let want_b = [k / (1.0 + k), k / (1.0 + k)];
            let want_a = [1.0, (k - 1.0) / (k + 1.0)];
            for i in 0..2 {
                assert!((b[i] - want_b[i]).abs() < 1e-15 * (1.0 + want_b[i].abs()), "{b:?} vs {want_b:?}");
                assert!((a[i] - want_a[i]).abs() < 1e-15, "{a:?} vs {want_a:?}");
            }
        }
    }

    #[test]
    fn second_order_lowpass_matches_its_closed_form() {
        // K = tan(π fc/fs): b = K²/D·[1, 2, 1], a = [1, 2(K² − 1)/D, (1 − √2K + K²)/D],
        // D = 1 + √2K + K².
        let (fc, fs) = (250.0, 2000.0);
        let (b, a) = butter_ba(2, &[fc], fs, BandType::Lowpass).unwrap();
        let k = (PI * fc / fs).tan();
        let d = 1.0 + 2f64.sqrt() * k + k * k;
        let want_b = [k * k / d, 2.0 * k * k / d, k * k / d];
        let want_a = [1.0, 2.0 * (k * k - 1.0) / d, (1.0 - 2f64.sqrt() * k + k * k) / d];
        for i in 0..3 {
            assert!((b[i] - want_b[i]).abs() < 1e-14, "{b:?} vs {want_b:?}");
            assert!((a[i] - want_a[i]).abs() < 1e-14, "{a:?} vs {want_a:?}");
        }
    }

    #[test]
    fn lowpass_has_unit_dc_gain_and_half_power_at_the_cutoff() {
        for order in 1..=8 {
            let (b, a) = butter_ba(order, &[200.0], 2000.0, BandType::Lowpass).unwrap();
            let dc = b.iter().sum::<f64>() / a.iter().sum::<f64>();
            assert!((dc - 1.0).abs() < 1e-12, "order {order}: DC gain {dc}");
            let g = gain_ba(&b, &a, 2.0 * PI * 200.0 / 2000.0);
            assert!((g - 0.5f64.sqrt()).abs() < 1e-12, "order {order}: |H(fc)| = {g}");
        }
    }

    #[test]
    fn highpass_blocks_dc_and_passes_nyquist() {
        for order in 1..=7 {
            let (b, a) = butter_ba(order, &[50.0], 1000.0, BandType::Highpass).unwrap();
            // (Evaluating b and a near their roots cancels: 1e-9 is the conditioning, not the design.)
            assert!(gain_ba(&b, &a, 0.0) < 1e-9);
            assert!((gain_ba(&b, &a, PI) - 1.0).abs() < 1e-12);
            let zpk = butter_zpk(order, &[50.0], 1000.0, BandType::Highpass).unwrap();
            assert!(gain_zpk(&zpk, 0.0) == 0.0 && (gain_zpk(&zpk, PI) - 1.0).abs() < 1e-13);
        }
    }

    #[test]
    fn bandpass_has_unit_gain_at_its_centre() {
        // The centre is the geometric mean of the prewarped edges, mapped back to z.
        for order in 1..=6 {
            let (lo, hi, fs) = (300.0, 3000.0, 10_000.0);
            let (b, a) = butter_ba(order, &[lo, hi], fs, BandType::Bandpass).unwrap();
            let w = |f: f64| 4.0 * (PI * f / fs).tan();
            let centre = 2.0 * (w(lo) * w(hi)).sqrt().atan2(4.0);
            assert!((gain_ba(&b, &a, centre) - 1.0).abs() < 1e-10, "order {order}");
            assert!(gain_ba(&b, &a, 0.0) < 1e-12 && gain_ba(&b, &a, PI) < 1e-12);
            let sos = butter_sos(order, &[lo, hi], fs, BandType::Bandpass).unwrap();
            assert!((gain_sos(&sos, centre) - 1.0).abs() < 1e-10, "sos order {order}");
        }
    }

    #[test]
    fn bandstop_blocks_its_centre() {
        let (b, a) = butter_ba(3, &[40.0, 60.0], 1000.0, BandType::Bandstop).unwrap();
        let w = |f: f64| 4.0 * (PI * f / 1000.0).tan();
        let centre = 2.0 * (w(40.0) * w(60.0)).sqrt().atan2(4.0);
        assert!(gain_ba(&b, &a, centre) < 1e-10);
        assert!((gain_ba(&b, &a, 0.0) - 1.0).abs() < 1e-9);
        let zpk = butter_zpk(3, &[40.0, 60.0], 1000.0, BandType::Bandstop).unwrap();
        assert!(gain_zpk(&zpk, centre) < 1e-13 && (gain_zpk(&zpk, 0.0) - 1.0).abs() < 1e-13);
    }

    #[test]
    fn sections_and_zero_pole_gain_agree_in_frequency_response() {
        for (order, cut, bt) in [
            (5, vec![5.0], BandType::Lowpass),
            (4, vec![3.0], BandType::Lowpass),
            (3, vec![100.0], BandType::Highpass),
            (3, vec![300.0, 3000.0], BandType::Bandpass),
            (4, vec![300.0, 3000.0], BandType::Bandpass),
            (3, vec![900.0, 1100.0], BandType::Bandstop),
        ] {
            let zpk = butter_zpk(order, &cut, 10_000.0, bt).unwrap();
            let sos = butter_sos(order, &cut, 10_000.0, bt).unwrap();
            assert_eq!(sos.len(), if bt.n_cutoffs() == 1 { order.div_ceil(2) } else { order });
            for f in [0.5, 2.0, 5.0, 80.0, 300.0, 1000.0, 2500.0, 4000.0] {
                let w = 2.0 * PI * f / 10_000.0;
                let (g1, g2) = (gain_zpk(&zpk, w), gain_sos(&sos, w));
                // (Quadratic sections with poles 3e-3 from z = 1 hold ~1e-11 relative near DC.)
                assert!((g1 - g2).abs() < 1e-9 * g1.max(1e-3), "{bt:?} {order} at {f} Hz: {g1} vs {g2}");
            }
        }
    }

    #[test]
    fn filtfilt_of_a_constant_is_the_constant() {
        let x = vec![2.5; 400];
        for (order, cut) in [(1, 50.0), (2, 100.0), (4, 20.0)] {
            let (b, a) = butter_ba(order, &[cut], 1000.0, BandType::Lowpass).unwrap();
            let y = filtfilt(&b, &a, &x).unwrap();
            assert!(y.iter().all(|v| (v - 2.5).abs() < 1e-10), "order {order}");
            let sos = butter_sos(order, &[cut], 1000.0, BandType::Lowpass).unwrap();
            let y = sosfiltfilt(&sos, &x).unwrap();
            assert!(y.iter().all(|v| (v - 2.5).abs() < 1e-12), "sos order {order}");
        }
        let (b, a) = butter_ba(3, &[50.0, 150.0], 1000.0, BandType::Bandpass).unwrap();
        assert!(filtfilt(&b, &a, &x).unwrap().iter().all(|v| v.abs() < 1e-10));
    }

    #[test]
    fn filtfilt_has_zero_phase_a_passband_sine_passes_unshifted() {
        // A 10 Hz sine through a 100 Hz low-pass keeps its phase exactly (gain |H|² ≈ 1).
        let fs = 1000.0;
        let x: Vec<f64> = (0..2000).map(|i| (2.0 * PI * 10.0 * i as f64 / fs).sin()).collect();
        let sos = butter_sos(4, &[100.0], fs, BandType::Lowpass).unwrap();
        let y = sosfiltfilt(&sos, &x).unwrap();
        for i in 200..1800 {
            assert!((y[i] - x[i]).abs() < 1e-6, "sample {i}: {} vs {}", y[i], x[i]);
        }
    }

    #[test]
    fn lfilter_zi_is_the_steady_state_of_the_step_response() {
        let (b, a) = butter_ba(3, &[100.0], 1000.0, BandType::Lowpass).unwrap();
        let mut zi = lfilter_zi(&b, &a).unwrap();
        let mut buf = vec![1.0; 50];
        lfilter_in_place(&b, &a, &mut zi, &mut buf).unwrap();
        assert!(buf.iter().all(|v| (v - 1.0).abs() < 1e-12));
    }

    #[test]
    fn filtfilt_errors_name_the_argument() {
        let (b, a) = butter_ba(2, &[100.0], 1000.0, BandType::Lowpass).unwrap();
        assert_eq!(filtfilt(&b, &a, &[1.0; 9]).unwrap_err().argument, "x");
        assert!(filtfilt(&b, &a, &[1.0; 10]).is_ok());
        assert_eq!(filtfilt(&b, &[0.0, 1.0], &[1.0; 100]).unwrap_err().argument, "a");
        assert_eq!(filtfilt(&[], &a, &[1.0; 100]).unwrap_err().argument, "b");
        let mut x = vec![1.0; 100];
        x[7] = f64::NAN;
        assert_eq!(filtfilt(&b, &a, &x).unwrap_err().argument, "x");
        assert_eq!(butter_ba(0, &[1.0], 10.0, BandType::Lowpass).unwrap_err().argument, "order");
        assert_eq!(butter_ba(2, &[5.0], 10.0, BandType::Lowpass).unwrap_err().argument, "cutoff_hz");
        assert_eq!(butter_ba(2, &[3.0, 2.0], 10.0, BandType::Bandpass).unwrap_err().argument, "cutoff_hz");
        assert_eq!(BandType::parse("notch").unwrap_err().argument, "btype");
        assert_eq!(BandType::parse("Band").unwrap(), BandType::Bandpass);
    }

    fn synthetic(n: usize, fs: f64, seed: u64) -> Vec<f64> {
        // Noise everywhere, plus a burst of extra noise between 0.1 and 0.2 s.
        let mut s = seed;
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let amp = if (0.1..0.2).contains(&t) { 1.0 } else { 0.05 };
                amp * lcg(&mut s)
            })
            .collect()
    }

    #[test]
    fn process_stages_are_consistent() {
        let fs = 10_000.0;
        let raw = synthetic(4000, fs, 7);
        let opts = EmgOptions { out_rate_hz: Some(1000.0), ..EmgOptions::default() };
        let r = process(&raw, fs, &opts).unwrap();
        assert_eq!(r.baseline_samples, 500);
        assert!(!r.silent);
        let mean: f64 = r.rectified[..500].iter().sum::<f64>() / 500.0;
        assert!((r.baseline - mean).abs() < 1e-15);
        assert!(r.baseline_subtracted.iter().all(|&v| v >= 0.0));
        assert!(r.normalized.iter().all(|&v| (0.0..=1.0).contains(&v)));
        assert_eq!(r.normalized.iter().cloned().fold(0.0, f64::max), 1.0);
        // The burst is where C(t) peaks.
        let imax = r.normalized.iter().position(|&v| v == 1.0).unwrap();
        assert!((0.1..0.2).contains(&r.time_s[imax]));
        assert_eq!(r.resampled_time_s.len(), 400);
        assert_eq!(r.resampled[150], r.normalized[1500]);
    }

    #[test]
    fn a_silent_channel_gives_zero_or_an_error() {
        let raw = vec![0.0; 2000];
        let r = process(&raw, 10_000.0, &EmgOptions::default()).unwrap();
        assert!(r.silent && r.normalized.iter().all(|&v| v == 0.0));
        let strict = EmgOptions { allow_silent: false, ..EmgOptions::default() };
        assert_eq!(process(&raw, 10_000.0, &strict).unwrap_err().argument, "raw");
        // A DC offset is silent too: the band-pass removes it.
        let r = process(&vec![3.0; 2000], 10_000.0, &EmgOptions::default()).unwrap();
        assert!(r.silent && r.normalized.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn process_errors_name_the_option() {
        let raw = synthetic(2000, 10_000.0, 1);
        let bad = |o: EmgOptions| process(&raw, 10_000.0, &o).unwrap_err().argument;
        assert_eq!(bad(EmgOptions { band_hz: (300.0, 6000.0), ..Default::default() }), "band_hz");
        assert_eq!(bad(EmgOptions { band_order: 0, ..Default::default() }), "band_order");
        assert_eq!(bad(EmgOptions { lowpass_hz: -1.0, ..Default::default() }), "lowpass_hz");
        assert_eq!(bad(EmgOptions { baseline_window_s: Some((1.0, 2.0)), ..Default::default() }), "baseline_window_s");
        assert_eq!(bad(EmgOptions { out_rate_hz: Some(8.0), ..Default::default() }), "out_rate_hz");
        assert_eq!(process(&raw, f64::NAN, &EmgOptions::default()).unwrap_err().argument, "rate_hz");
        assert_eq!(process(&raw[..20], 10_000.0, &EmgOptions::default()).unwrap_err().argument, "raw");
    }

    #[test]
    fn resampling_on_the_sample_grid_is_exact() {
        let v: Vec<f64> = (0..101).map(|i| i as f64).collect();
        // Samples at -0.01 + i/1000 s; the 500 Hz clock k/500 inside [-0.01, 0.09].
        let (t, y) = resample_linear(&v, -0.01, 1000.0, 500.0).unwrap();
        assert_eq!(t.len(), 51);
        assert!((t[0] + 0.01).abs() < 1e-15 && (t[50] - 0.09).abs() < 1e-15);
        for (tk, yk) in t.iter().zip(&y) {
            assert!((yk - (tk + 0.01) * 1000.0).abs() < 1e-9);
        }
        let (_, y) = resample_linear(&v, 0.0, 1000.0, 3000.0).unwrap();
        assert!((y[1] - 1.0 / 3.0).abs() < 1e-12);
    }
}
