//! Chebyshev series on an interval, the building block of the arc-length tables, and the sine
//! and cosine that the curves are evaluated with.

use std::f64::consts::{FRAC_2_PI, PI};

/// A Chebyshev series `sum c_j T_j(y)` with `y = (2x - a - b) / (b - a)` on `[a, b]`.
#[derive(Debug, Clone)]
pub(crate) struct ChebyshevSeries {
    pub(crate) a: f64,
    pub(crate) b: f64,
    pub(crate) c: Vec<f64>,
}

impl ChebyshevSeries {
    /// Interpolates `f` at the `n` Chebyshev points of the first kind on `[a, b]`.
    pub(crate) fn fit(a: f64, b: f64, n: usize, mut f: impl FnMut(f64) -> f64) -> ChebyshevSeries {
        let values: Vec<f64> = (0..n).map(|k| f(node(a, b, n, k))).collect();
        ChebyshevSeries::from_values(a, b, &values)
    }

    /// Coefficients from values at [`node`]`(a, b, n, k)`, `k = 0..n`.
    pub(crate) fn from_values(a: f64, b: f64, values: &[f64]) -> ChebyshevSeries {
        let n = values.len();
        let mut c = vec![0.0; n];
        // c_j = 2/n sum_k v_k T_j(x_k), with T_j(x_k) by the three-term recurrence (stable on
        // [-1, 1]); one cosine per node instead of one per (j, k) keeps building cheap.
        for (k, v) in values.iter().enumerate() {
            let x = (PI * (k as f64 + 0.5) / n as f64).cos();
            let (mut t0, mut t1) = (1.0, x);
            for (j, cj) in c.iter_mut().enumerate() {
                let tj = if j == 0 { t0 } else { t1 };
                *cj += v * tj;
                if j >= 1 {
                    let t2 = 2.0 * x * t1 - t0;
                    t0 = t1;
                    t1 = t2;
                }
            }
        }
        for cj in c.iter_mut() {
            *cj *= 2.0 / n as f64;
        }
        c[0] *= 0.5;
        ChebyshevSeries { a, b, c }
    }

    /// Clenshaw evaluation.
    #[inline]
    pub(crate) fn eval(&self, x: f64) -> f64 {
        let y = (2.0 * x - self.a - self.b) / (self.b - self.a);
        clenshaw(&self.c, y)
    }

    /// The antiderivative that vanishes at `a`.
    pub(crate) fn integral(&self) -> ChebyshevSeries {
        let n = self.c.len();
        let h = 0.5 * (self.b - self.a);
        let get = |j: usize| if j < n { self.c[j] } else { 0.0 };
        let mut antiderivative = vec![0.0; n + 1];
        antiderivative[1] = h * (get(0) - 0.5 * get(2));
        for (k, item) in antiderivative.iter_mut().enumerate().skip(2) {
            *item = h * (get(k - 1) - get(k + 1)) / (2.0 * k as f64);
        }
        // Choose the constant so that the antiderivative is zero at y = -1.
        let mut at_minus_one = 0.0;
        for (k, item) in antiderivative.iter().enumerate().skip(1) {
            at_minus_one += if k % 2 == 0 { *item } else { -*item };
        }
        antiderivative[0] = -at_minus_one;
        ChebyshevSeries {
            a: self.a,
            b: self.b,
            c: antiderivative,
        }
    }
}

/// The k-th of n Chebyshev points of the first kind on `[a, b]`.
#[inline]
pub(crate) fn node(a: f64, b: f64, n: usize, k: usize) -> f64 {
    let y = (PI * (k as f64 + 0.5) / n as f64).cos();
    0.5 * (a + b) + 0.5 * (b - a) * y
}

#[inline]
pub(crate) fn clenshaw(c: &[f64], y: f64) -> f64 {
    let y2 = 2.0 * y;
    let mut b1 = 0.0;
    let mut b2 = 0.0;
    for &cj in c[1..].iter().rev() {
        // (cj - b2) does not wait for b1: the serial chain is one multiply-add per term.
        let t = (cj - b2) + y2 * b1;
        b2 = b1;
        b1 = t;
    }
    c[0] + y * b1 - b2
}

/// Power-basis coefficients `a_k` with `sum a_k y^k = sum c_j T_j(y)`.
///
/// Well conditioned on `[-1, 1]` for the series used here, whose coefficients decay faster
/// than `(1 + sqrt 2)^-j` (the growth of the power coefficients of `T_j`); the builder checks
/// the two forms against each other anyway.
pub(crate) fn to_monomial(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    let mut out = vec![0.0; n];
    let mut t_prev = vec![0.0; n];
    let mut t_cur = vec![0.0; n];
    t_prev[0] = 1.0;
    if n > 1 {
        t_cur[1] = 1.0;
    }
    for (j, cj) in c.iter().enumerate() {
        let tj = if j == 0 { &t_prev } else { &t_cur };
        for (o, t) in out.iter_mut().zip(tj.iter()) {
            *o += cj * t;
        }
        if j >= 1 {
            // T_{j+1} = 2 y T_j - T_{j-1}.
            let mut next = vec![0.0; n];
            for k in 0..n {
                let shifted = if k > 0 { 2.0 * t_cur[k - 1] } else { 0.0 };
                next[k] = shifted - t_prev[k];
            }
            t_prev = std::mem::replace(&mut t_cur, next);
        }
    }
    out
}

/// Evaluates `sum a_k y^k` by Estrin's scheme: a tree of independent multiply-adds, far
/// shorter in latency than Horner's or Clenshaw's serial chains.
#[inline(always)]
pub(crate) fn estrin<const N: usize>(a: &[f64; N], y: f64) -> f64 {
    let mut v = *a;
    let mut n = N;
    let mut x = y;
    while n > 1 {
        let half = n / 2;
        for i in 0..half {
            v[i] = v[2 * i] + v[2 * i + 1] * x;
        }
        if n % 2 == 1 {
            v[half] = v[n - 1];
            n = half + 1;
        } else {
            n = half;
        }
        x *= x;
    }
    v[0]
}

/// 20-point Gauss-Legendre nodes and weights on [-1, 1] (positive half).
const GAUSS_LEGENDRE_NODES: [f64; 10] = [
    0.076_526_521_133_497_33,
    0.227_785_851_141_645_08,
    0.373_706_088_715_419_56,
    0.510_867_001_950_827_1,
    0.636_053_680_726_515,
    0.746_331_906_460_150_8,
    0.839_116_971_822_218_8,
    0.912_234_428_251_326,
    0.963_971_927_277_913_8,
    0.993_128_599_185_094_9,
];
const GAUSS_LEGENDRE_WEIGHTS: [f64; 10] = [
    0.152_753_387_130_725_85,
    0.149_172_986_472_603_75,
    0.142_096_109_318_382_05,
    0.131_688_638_449_176_63,
    0.118_194_531_961_518_42,
    0.101_930_119_817_240_44,
    0.083_276_741_576_704_75,
    0.062_672_048_334_109_06,
    0.040_601_429_800_386_94,
    0.017_614_007_139_152_12,
];

/// Gauss-Legendre quadrature of `f` over `[a, b]` with 20 nodes.
pub(crate) fn gauss_legendre(a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    let m = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let mut sum = 0.0;
    for (x, w) in GAUSS_LEGENDRE_NODES
        .iter()
        .zip(GAUSS_LEGENDRE_WEIGHTS.iter())
    {
        sum += w * (f(m - h * x) + f(m + h * x));
    }
    sum * h
}

/// `(sin x, cos x)` in plain Rust, for the curves' evaluations at query time.
///
/// # Why not `f64::sin_cos`
///
/// `f64::sin_cos` calls the C library, whose x86-64 versions (glibc's `__sincos_fma`) are
/// VEX-encoded, while this crate is compiled for baseline SSE2. faer's x86 matrix kernels
/// (hand-written AVX-512/AVX2 assembly) return without `vzeroupper`, leaving the upper halves
/// of the vector registers dirty; from then on every call from SSE code into VEX code and back
/// pays an SSE/AVX state transition that makes the call many times slower, so an ellipse
/// evaluated in a Levenberg-Marquardt loop after the localization grid's faer product would
/// run several times slower than the spline, which calls no C library function. This version
/// compiles to the same SSE2 code as the rest of the crate, so it pays nothing.
///
/// # Why not `libm::sincos`
///
/// libm (plain Rust as well, so free of the transition, and as accurate) evaluates the sine of
/// `|x| <= pi/4` with fdlibm's kernel in its tail-free form, which rounds differently from this
/// version's reduce-then-kernel path in the last bit for about one argument in a hundred there;
/// those last bits change the command line's outputs (which of two equally good answers is
/// listed first, the last digits of costs), so the curves keep this version.
///
/// # Method and accuracy
///
/// The classical fdlibm algorithm: `x = n pi/2 + y` with `pi/2` in three parts (Cody and
/// Waite; a second and third part only when cancellation calls for them), so `y` is exact to
/// well beyond double precision for `|x| < 1e5`, then the fdlibm minimax kernels for `sin` and
/// `cos` on `[-pi/4, pi/4]` with the tail of `y`, and the quadrant. The error is below one ulp
/// (the kernels' documented bound), like the C library's (checked in the tests against values
/// correctly rounded from 300-bit arithmetic, and against the C library to one ulp on a dense
/// grid). Larger or non-finite arguments (the tables' parameters stay in one period, but a
/// disk's angle `s / r` is unbounded) go to `f64::sin_cos`.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs().partial_cmp(&1.0e5) != Some(std::cmp::Ordering::Less) {
        return x.sin_cos();
    }
    let (n, y0, y1) = reduce_half_pi(x);
    let s = sin_kernel(y0, y1);
    let c = cos_kernel(y0, y1);
    // The quadrant without a branch on it (the positions of one residual evaluation spread
    // over all four): swap for odd n, then the signs; multiplying by +-1 is exact.
    let q = n & 3;
    let (p0, p1) = if q & 1 == 0 { (s, c) } else { (c, s) };
    let sin_sign = if q & 2 == 0 { 1.0 } else { -1.0 };
    let cos_sign = if (q + 1) & 2 == 0 { 1.0 } else { -1.0 };
    (sin_sign * p0, cos_sign * p1)
}

/// `pi / 2` in three parts of 33 bits plus tails (fdlibm's `__rem_pio2`, bit patterns as
/// published there): `n` times a part is exact for `|n| < 2^20`.
const PIO2_1: f64 = f64::from_bits(0x3ff921fb_54400000);
const PIO2_1T: f64 = f64::from_bits(0x3dd0b461_1a626331);
const PIO2_2: f64 = f64::from_bits(0x3dd0b461_1a600000);
const PIO2_2T: f64 = f64::from_bits(0x3ba3198a_2e037073);
const PIO2_3: f64 = f64::from_bits(0x3ba3198a_2e000000);
const PIO2_3T: f64 = f64::from_bits(0x397b839a_252049c1);
/// Adding and subtracting this rounds to the nearest integer.
const TO_INT: f64 = 1.5 / f64::EPSILON;

/// `x = n pi/2 + (y0 + y1)`, `|y0 + y1| <= pi/4` (about), for `|x| < 1e5`.
#[inline(always)]
fn reduce_half_pi(x: f64) -> (i64, f64, f64) {
    let biased_exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    let n_float = (x * FRAC_2_PI + TO_INT) - TO_INT;
    let n = n_float as i64;
    let mut r = x - n_float * PIO2_1;
    let mut w = n_float * PIO2_1T;
    let mut y0 = r - w;
    let x_exponent = biased_exponent(x);
    if x_exponent - biased_exponent(y0) > 16 {
        // x is close to a multiple of pi/2: the first part cancelled, take more bits.
        let t = r;
        w = n_float * PIO2_2;
        r = t - w;
        w = n_float * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if x_exponent - biased_exponent(y0) > 49 {
            let t = r;
            w = n_float * PIO2_3;
            r = t - w;
            w = n_float * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

/// fdlibm's `__kernel_sin(x, y, 1)`: `sin(x + y)` for `|x| <= pi/4`, `y` the tail of `x`.
#[inline(always)]
fn sin_kernel(x: f64, y: f64) -> f64 {
    const S1: f64 = f64::from_bits(0xbfc55555_55555549);
    const S2: f64 = f64::from_bits(0x3f811111_1110f8a6);
    const S3: f64 = f64::from_bits(0xbf2a01a0_19c161d5);
    const S4: f64 = f64::from_bits(0x3ec71de3_57b1fe7d);
    const S5: f64 = f64::from_bits(0xbe5ae5e6_8a2b9ceb);
    const S6: f64 = f64::from_bits(0x3de5d93a_5acfd57c);
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// fdlibm's `__kernel_cos(x, y)`: `cos(x + y)` for `|x| <= pi/4`, `y` the tail of `x`.
#[inline(always)]
fn cos_kernel(x: f64, y: f64) -> f64 {
    const C1: f64 = f64::from_bits(0x3fa55555_5555554c);
    const C2: f64 = f64::from_bits(0xbf56c16c_16c15177);
    const C3: f64 = f64::from_bits(0x3efa01a0_19cb1590);
    const C4: f64 = f64::from_bits(0xbe927e4f_809c52ad);
    const C5: f64 = f64::from_bits(0x3e21ee9e_bdb4b1c4);
    const C6: f64 = f64::from_bits(0xbda8fae9_be8838d4);
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in ulps between two doubles of the same sign (or both tiny).
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |v: f64| {
            let bits = v.to_bits() as i64;
            if bits < 0 { i64::MIN - bits } else { bits }
        };
        key(a).abs_diff(key(b))
    }

    /// The plain-Rust sine and cosine agree with the C library's to one ulp over the
    /// parameter ranges the curves use and beyond, including the arguments next to multiples
    /// of pi/2 where the reduction cancels. (How often they agree exactly depends on the
    /// installed C library, so that is not asserted; accuracy is checked against an
    /// independent reference below.)
    #[test]
    fn sin_cos_matches_the_c_library_to_one_ulp() {
        use std::f64::consts::FRAC_PI_2;
        let mut args: Vec<f64> = (0..=200_000)
            .map(|i| -7.0 + 21.0 * i as f64 / 200_000.0)
            .collect();
        for k in -8..=40 {
            let m = k as f64 * FRAC_PI_2;
            let mut v = m;
            for _ in 0..40 {
                args.push(v);
                v = f64::from_bits(v.to_bits() + 1);
            }
            args.extend([m * (1.0 + 1e-15), m * (1.0 - 1e-15), m + 1e-9, m - 1e-12]);
        }
        args.extend([0.0, -0.0, 1e-300, 3e-9, -2.5e-8, 9.9e4, -7.7e4]);
        for &x in &args {
            let (s, c) = sin_cos(x);
            let (s_ref, c_ref) = x.sin_cos();
            for (got, want) in [(s, s_ref), (c, c_ref)] {
                // Both are within an ulp of the true value, so within an ulp of each other.
                assert!(
                    ulps(got, want) <= 1,
                    "sin_cos({x:e}) = ({s:e}, {c:e}), library ({s_ref:e}, {c_ref:e})"
                );
            }
        }
        // Outside the reduction's range the library answers.
        assert_eq!(sin_cos(3e5), 3e5f64.sin_cos());
    }

    /// Within one ulp of the correctly rounded sine and cosine (fdlibm's bound), on arguments
    /// that include the floats nearest to multiples of pi/2 up to 1e5, where the reduction
    /// needs all three parts of pi/2.
    #[test]
    fn sin_cos_is_within_one_ulp_of_a_high_precision_reference() {
        // (x, sin x, cos x) as bit patterns, x exact, sin and cos correctly rounded from
        // 300-bit mpmath values (crates/geometry has no high-precision arithmetic of its own).
        const REFERENCE: [(u64, u64, u64); 50] = [
            (0x3fb999999999999a, 0x3fb98eaecb8bcb2c, 0x3fefd712f9a817c1), // 0.1
            (0x3fe0000000000000, 0x3fdeaee8744b05f0, 0x3fec1528065b7d50), // 0.5
            (0x3fe921fb54442d18, 0x3fe6a09e667f3bcc, 0x3fe6a09e667f3bcd), // 0.7853981633974483
            (0x3fe921fb54442d15, 0x3fe6a09e667f3bca, 0x3fe6a09e667f3bcf), // 0.785398163397448
            (0x3fe921fb54442d19, 0x3fe6a09e667f3bcd, 0x3fe6a09e667f3bcc), // 0.7853981633974484
            (0x3ff0000000000000, 0x3feaed548f090cee, 0x3fe14a280fb5068c), // 1.0
            (0x3ff921fb54442d18, 0x3ff0000000000000, 0x3c91a62633145c07), // 1.5707963267948966
            (0x4000000000000000, 0x3fed18f6ead1b446, 0xbfdaa22657537205), // 2.0
            (0x4002d97c7f3321d2, 0x3fe6a09e667f3bcd, 0xbfe6a09e667f3bcc), // 2.356194490192345
            (0x400921fb54442d18, 0x3ca1a62633145c07, 0xbff0000000000000), // 3.141592653589793
            (0x4012d97c7f3321d2, 0xbff0000000000000, 0xbcaa79394c9e8a0a), // 4.71238898038469
            (0x4015fdbbe9bba775, 0xbfe6a09e667f3bce, 0x3fe6a09e667f3bcb), // 5.497787143782138
            (0x401921fb54442d18, 0xbcb1a62633145c07, 0x3ff0000000000000), // 6.283185307179586
            (0x4024000000000000, 0xbfe1689ef5f34f52, 0xbfead9ac890c6b1f), // 10.0
            (0x4036000000000000, 0xbf8220a29f6eb9f4, 0xbfefffadd8d4acda), // 22.0
            (0x4059000000000000, 0xbfe03425b78c4db8, 0x3feb981dbf665fdf), // 100.0
            (0x4076300000000000, 0xbeff9bd0307d1de3, 0xbfefffffffc18e4c), // 355.0
            (0x408f400000000000, 0x3fea75cc150a206b, 0x3fe1ff026793f1bb), // 1000.0
            (0x40c81cd6c8b43958, 0xbfe687d5890974a5, 0x3fe6b94c3bbe24b8), // 12345.678
            (0x40f869f000000000, 0x3feb8727670dd450, 0xbfe050e628324337), // 99999.0
            (0xbfd3333333333333, 0xbfd2e9cd95baba33, 0x3fee921dd42f09ba), // -0.3
            (0xc004000000000000, 0xbfe326af0dcfcab1, 0xbfe9a2f7ef858b7d), // -2.5
            (0xc01c000000000000, 0xbfe50608c26d0a08, 0x3fe81ff79ed92017), // -7.0
            (0x4040800000000000, 0x3fefff4728416238, 0xbf8b30d6d8f65f78), // 33.0
            (0x3e45798ee2308c3a, 0x3e45798ee2308c3a, 0x3ff0000000000000), // 1e-08
            (0x3eff75104d551d69, 0x3eff75104d40d943, 0x3fefffffffc22708), // 3e-05
            (0xbf547ae147ae147b, 0xbf547ae0ee3396ec, 0x3feffffe5c91d4e2), // -0.00125
            (0x4012d97c7f3321d2, 0xbff0000000000000, 0xbcaa79394c9e8a0a), // 4.71238898038469
            (0x401f6a7a2955385e, 0x3ff0000000000000, 0x3cb60fafbfd97309), // 7.853981633974483
            (0x402f6a7a2955385e, 0x3cc60fafbfd97309, 0xbff0000000000000), // 15.707963267948966
            (0x4063a28c59d5433b, 0x3cd1b19140c0c0d5, 0x3ff0000000000000), // 157.07963267948966
            (0x40988b2f704a940a, 0x3d32c3beb21e1e21, 0x3ff0000000000000), // 1570.7963267948967
            (0x40e7027c7945eac9, 0xbd69a1f4e40f0f03, 0x3ff0000000000000), // 47123.8898038469
            (0x40f82902b28969ba, 0x3d9c78afb755a5a9, 0x3ff0000000000000), // 98960.1685880785
            (0x3fdefc7ffc346e10, 0x3fddca33186f4037, 0x3fec52751eaa6dfb), // 0.4841613734185737
            (0x400980522f9f7238, 0xbfa79394469ec5fe, 0xbfeff74f6b125210), // 3.187656757405673
            (0x400e312abf041a34, 0xbfe2ea3e4748935a, 0xbfe9cfb0316c3846), // 3.7740073130728664
            (0x40196ea75475c05a, 0x3fb3266a9f979f6c, 0x3fefe90c2b448434), // 6.358060187994932
            (0x4010c56209aab576, 0xbfebc6abe1d5ee46, 0xbfdfc7a764f81bbe), // 4.192756796879044
            (0x4028babc1e73d6e4, 0xbfc9a31c1c97f715, 0x3fef5a00987dbf63), // 12.36471648372703
            (0x4021cd213bf6659e, 0x3fe003cb83fc44c0, 0xbfebb449a800a4c7), // 8.900644182040931
            (0x402564d97f98e3e8, 0xbfee957e081eabaf, 0xbfd2d3ec41f53b45), // 10.696971881306993
            (0x40121b56bcb694ae, 0xbfef732bb37e16ab, 0xbfc7a1cfed1a513c), // 4.526698063510748
            (0xc01431c5595d75c8, 0x3fee3554820e7c8e, 0x3fd51d5b3c2c5af2), // -5.048604389504767
            (0xbff12291a6194228, 0xbfec15b823dcc54c, 0x3fdeacd8c310576a), // -1.0709396827916269
            (0xbffc74c82c0add04, 0xbfef4fe91f1eed5f, 0xbfca65900570d3ad), // -1.7785112114341368
            (0x40c3ea2827101200, 0xbfeeccc6d6c15d62, 0x3fd15cd8229aa9e1), // 10196.313692101277
            (0xc0f2e435d7a5e6e1, 0xbfeddd9cf825ce69, 0xbfd6fb5a9b962f17), // -77379.36514845073
            (0x40b637f70d509b40, 0x3fefcd163b936392, 0xbfbc7f3b73338e06), // 5687.965046918776
            (0x40ed8826c9a31110, 0xbfe554e0aa913be3, 0x3fe7da5d2719805c), // 60481.21211388905
        ];
        for (x, s_bits, c_bits) in REFERENCE {
            let x = f64::from_bits(x);
            let (s, c) = sin_cos(x);
            let (s_ref, c_ref) = (f64::from_bits(s_bits), f64::from_bits(c_bits));
            assert!(
                ulps(s, s_ref) <= 1,
                "sin({x:e}) = {s:e}, reference {s_ref:e}"
            );
            assert!(
                ulps(c, c_ref) <= 1,
                "cos({x:e}) = {c:e}, reference {c_ref:e}"
            );
        }
    }

    /// Non-finite arguments give NaN for both, the sign of zero survives in the sine, and
    /// subnormal (and tiny normal) arguments give `sin x = x` and `cos x = 1` exactly, the
    /// correctly rounded values.
    #[test]
    fn sin_cos_special_values() {
        for x in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "sin_cos({x}) = ({s}, {c})");
        }
        for zero in [0.0f64, -0.0] {
            let (s, c) = sin_cos(zero);
            assert_eq!(s.to_bits(), zero.to_bits(), "sin({zero:?}) = {s:?}");
            assert_eq!(c, 1.0);
        }
        let tiny = [
            f64::from_bits(1),
            f64::from_bits(0x000f_ffff_ffff_ffff),
            f64::MIN_POSITIVE,
            1e-300,
            1e-20,
        ];
        for x in tiny.iter().flat_map(|&v| [v, -v]) {
            let (s, c) = sin_cos(x);
            assert_eq!(s.to_bits(), x.to_bits(), "sin({x:e}) = {s:e}");
            assert_eq!(c, 1.0, "cos({x:e}) = {c:e}");
        }
    }

    #[test]
    fn fit_and_integral_of_cosine() {
        let f = ChebyshevSeries::fit(0.3, 1.7, 24, f64::cos);
        for i in 0..=10 {
            let x = 0.3 + 1.4 * i as f64 / 10.0;
            assert!((f.eval(x) - x.cos()).abs() < 1e-14);
            assert!((f.integral().eval(x) - (x.sin() - 0.3f64.sin())).abs() < 1e-14);
        }
    }

    #[test]
    fn monomial_form_matches_clenshaw() {
        let f = ChebyshevSeries::fit(-1.0, 1.0, 16, |x| (0.7 * x).exp() + x.sin());
        let m = to_monomial(&f.c);
        let mut a = [0.0; 16];
        a.copy_from_slice(&m);
        for i in 0..=20 {
            let y = -1.0 + i as f64 / 10.0;
            assert!((estrin(&a, y) - clenshaw(&f.c, y)).abs() < 1e-14);
        }
    }

    #[test]
    fn gauss_legendre_exact_on_polynomials() {
        let v = gauss_legendre(-0.5, 2.0, |x| x.powi(7) - 3.0 * x * x);
        let exact = (2.0f64.powi(8) - 0.5f64.powi(8)) / 8.0 - (8.0 + 0.125);
        assert!((v - exact).abs() < 1e-12);
    }
}
