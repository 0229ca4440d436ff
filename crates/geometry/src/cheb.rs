//! Chebyshev series on an interval: the building block of the arc-length tables.

use std::f64::consts::PI;

/// A Chebyshev series `sum c_j T_j(y)` with `y = (2x - a - b) / (b - a)` on `[a, b]`.
#[derive(Debug, Clone)]
pub(crate) struct Cheb {
    pub(crate) a: f64,
    pub(crate) b: f64,
    pub(crate) c: Vec<f64>,
}

impl Cheb {
    /// Interpolates `f` at the `n` Chebyshev points of the first kind on `[a, b]`.
    pub(crate) fn fit(a: f64, b: f64, n: usize, mut f: impl FnMut(f64) -> f64) -> Cheb {
        let values: Vec<f64> = (0..n).map(|k| f(node(a, b, n, k))).collect();
        Cheb::from_values(a, b, &values)
    }

    /// Coefficients from values at [`node`]`(a, b, n, k)`, `k = 0..n`.
    pub(crate) fn from_values(a: f64, b: f64, values: &[f64]) -> Cheb {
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
        Cheb { a, b, c }
    }

    /// Clenshaw evaluation.
    #[inline]
    pub(crate) fn eval(&self, x: f64) -> f64 {
        let y = (2.0 * x - self.a - self.b) / (self.b - self.a);
        clenshaw(&self.c, y)
    }

    /// The antiderivative that vanishes at `a`.
    pub(crate) fn integral(&self) -> Cheb {
        let n = self.c.len();
        let h = 0.5 * (self.b - self.a);
        let get = |j: usize| if j < n { self.c[j] } else { 0.0 };
        let mut big = vec![0.0; n + 1];
        big[1] = h * (get(0) - 0.5 * get(2));
        for (k, item) in big.iter_mut().enumerate().skip(2) {
            *item = h * (get(k - 1) - get(k + 1)) / (2.0 * k as f64);
        }
        // Choose the constant so that the antiderivative is zero at y = -1.
        let mut at_minus_one = 0.0;
        for (k, item) in big.iter().enumerate().skip(1) {
            at_minus_one += if k % 2 == 0 { *item } else { -*item };
        }
        big[0] = -at_minus_one;
        Cheb {
            a: self.a,
            b: self.b,
            c: big,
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
const GL_X: [f64; 10] = [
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
const GL_W: [f64; 10] = [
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
    for (x, w) in GL_X.iter().zip(GL_W.iter()) {
        sum += w * (f(m - h * x) + f(m + h * x));
    }
    sum * h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_and_integral_of_cosine() {
        let f = Cheb::fit(0.3, 1.7, 24, f64::cos);
        for i in 0..=10 {
            let x = 0.3 + 1.4 * i as f64 / 10.0;
            assert!((f.eval(x) - x.cos()).abs() < 1e-14);
            assert!((f.integral().eval(x) - (x.sin() - 0.3f64.sin())).abs() < 1e-14);
        }
    }

    #[test]
    fn monomial_form_matches_clenshaw() {
        let f = Cheb::fit(-1.0, 1.0, 16, |x| (0.7 * x).exp() + x.sin());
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
