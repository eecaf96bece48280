//! Forward-mode automatic differentiation for the equations of motion.
//!
//! The dynamics, gravity, geodesy and load models are written once, generic over [`Scalar`], and
//! evaluated either with `f64` (values) or with [`Dual<N>`] (values plus the exact gradient with
//! respect to `N` seed directions). A dual number `a + Σ_k b_k ε_k` with `ε_j ε_k = 0` carries the
//! first-order Taylor coefficients exactly, so one evaluation with `Dual<N>` seeded on the `N`
//! inputs yields the full Jacobian (Griewank & Walther, *Evaluating Derivatives*, 2nd ed., SIAM 2008,
//! ch. 3).
//!
//! Functions that are only available as `f64` routines with known derivatives — the US 1976
//! atmosphere, the aerodynamic tables — enter through [`Scalar::chain`] and
//! [`Scalar::chain2`], the chain rule for one and two arguments.
//!
//! [`Dual2<N, T>`] carries second derivatives as well (the Hessian with respect to the `N` seeds),
//! for the exact Hessian of the Lagrangian; the `f64` routines then also supply their second
//! derivatives to [`Scalar::chain`] and [`Scalar::chain2`].
//!
//! `Dual<N>` is `Copy` and allocation-free (a value and an `[f64; N]`), which matters in the
//! optimiser's inner loop; that is why mecomap carries its own small type instead of a general
//! crate with optional heap-backed derivative storage.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real number type the models can be evaluated with: `f64` or a dual number.
pub trait Scalar:
    Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// A constant (zero derivative).
    fn cst(v: f64) -> Self;
    /// The value part.
    fn re(&self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Arc cosine (derivative singular at ±1: avoid there).
    fn acos(self) -> Self;
    /// Arc tangent of `self / x` with quadrant.
    fn atan2(self, x: Self) -> Self;
    /// Real power with a constant exponent.
    fn powf(self, p: f64) -> Self;
    /// Integer power.
    fn powi(self, n: i32) -> Self;
    /// Apply a univariate function given its value `f` and first and second derivatives `df`,
    /// `d2f` at `self.re()` (first-order types ignore `d2f`).
    fn chain(self, f: f64, df: f64, d2f: f64) -> Self;
    /// Apply a bivariate function `g(self, other)` given its value, its gradient
    /// `d = [∂g/∂self, ∂g/∂other]` and its second derivatives
    /// `dd = [∂²g/∂self², ∂²g/∂self∂other, ∂²g/∂other²]` (first-order types ignore `dd`).
    fn chain2(self, other: Self, g: f64, d: [f64; 2], dd: [f64; 3]) -> Self;
}

impl Scalar for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn re(&self) -> f64 {
        *self
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn acos(self) -> Self {
        f64::acos(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline]
    fn powf(self, p: f64) -> Self {
        f64::powf(self, p)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline]
    fn chain(self, f: f64, _df: f64, _d2f: f64) -> Self {
        f
    }
    #[inline]
    fn chain2(self, _other: Self, g: f64, _d: [f64; 2], _dd: [f64; 3]) -> Self {
        g
    }
}

/// A first-order dual number with `N` derivative directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    /// Value.
    pub re: f64,
    /// Derivatives with respect to the `N` seed directions.
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant.
    #[inline]
    pub fn constant(re: f64) -> Self {
        Self { re, eps: [0.0; N] }
    }
    /// The `k`-th independent variable with value `re`.
    #[inline]
    pub fn variable(re: f64, k: usize) -> Self {
        let mut eps = [0.0; N];
        eps[k] = 1.0;
        Self { re, eps }
    }
    /// Seed a slice of values as the independent variables `offset..offset+values.len()`.
    pub fn seed(values: &[f64], offset: usize) -> Vec<Self> {
        values
            .iter()
            .enumerate()
            .map(|(i, &v)| Self::variable(v, offset + i))
            .collect()
    }
    #[inline]
    fn scale(self, re: f64, d: f64) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e *= d;
        }
        Self { re, eps }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: Self) -> Self {
        self.re += o.re;
        for k in 0..N {
            self.eps[k] += o.eps[k];
        }
        self
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: Self) -> Self {
        self.re -= o.re;
        for k in 0..N {
            self.eps[k] -= o.eps[k];
        }
        self
    }
}
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut eps = [0.0; N];
        for (k, e) in eps.iter_mut().enumerate() {
            *e = self.eps[k] * o.re + self.re * o.eps[k];
        }
        Self {
            re: self.re * o.re,
            eps,
        }
    }
}
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let re = self.re * inv;
        let mut eps = [0.0; N];
        for (k, e) in eps.iter_mut().enumerate() {
            *e = (self.eps[k] - re * o.eps[k]) * inv;
        }
        Self { re, eps }
    }
}
impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.scale(-self.re, -1.0)
    }
}
impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}
impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}
impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        self.scale(self.re * o, o)
    }
}
impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, o: f64) -> Self {
        let inv = 1.0 / o;
        self.scale(self.re * inv, inv)
    }
}
impl<const N: usize> AddAssign for Dual<N> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<const N: usize> SubAssign for Dual<N> {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
impl<const N: usize> MulAssign for Dual<N> {
    #[inline]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<const N: usize> Scalar for Dual<N> {
    #[inline]
    fn cst(v: f64) -> Self {
        Self::constant(v)
    }
    #[inline]
    fn re(&self) -> f64 {
        self.re
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        self.scale(s, 0.5 / s)
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.re.exp();
        self.scale(e, e)
    }
    #[inline]
    fn ln(self) -> Self {
        self.scale(self.re.ln(), 1.0 / self.re)
    }
    #[inline]
    fn sin(self) -> Self {
        self.scale(self.re.sin(), self.re.cos())
    }
    #[inline]
    fn cos(self) -> Self {
        self.scale(self.re.cos(), -self.re.sin())
    }
    #[inline]
    fn acos(self) -> Self {
        self.scale(self.re.acos(), -1.0 / (1.0 - self.re * self.re).sqrt())
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let r2 = self.re * self.re + x.re * x.re;
        let (a, b) = (x.re / r2, -self.re / r2);
        let mut eps = [0.0; N];
        for (k, e) in eps.iter_mut().enumerate() {
            *e = a * self.eps[k] + b * x.eps[k];
        }
        Self {
            re: self.re.atan2(x.re),
            eps,
        }
    }
    #[inline]
    fn powf(self, p: f64) -> Self {
        let v = self.re.powf(p);
        self.scale(v, p * self.re.powf(p - 1.0))
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        let v = self.re.powi(n);
        self.scale(v, f64::from(n) * self.re.powi(n - 1))
    }
    #[inline]
    fn chain(self, f: f64, df: f64, _d2f: f64) -> Self {
        self.scale(f, df)
    }
    #[inline]
    fn chain2(self, other: Self, g: f64, d: [f64; 2], _dd: [f64; 3]) -> Self {
        let mut eps = [0.0; N];
        for (k, e) in eps.iter_mut().enumerate() {
            *e = d[0] * self.eps[k] + d[1] * other.eps[k];
        }
        Self { re: g, eps }
    }
}

/// A second-order (hyper-)dual number with `N` derivative directions: the value, the gradient
/// and the Hessian with respect to the seeds; `T = N(N + 1)/2` entries hold the Hessian's
/// upper triangle.
///
/// It carries the truncated second-order Taylor polynomial
/// `a + Σ_k g_k ε_k + ½ Σ_jk H_jk ε_j ε_k`, with products of three ε dropped, so every
/// operation propagates value, gradient and Hessian exactly (Fike & Alonso, "The Development
/// of Hyper-Dual Numbers for Exact Second-Derivative Calculations", AIAA 2011-886; Griewank &
/// Walther 2008, ch. 13). For a univariate function φ, `φ(a)` has gradient `φ'(a) g` and
/// Hessian `φ'(a) H + φ''(a) g gᵀ`; a product `a b` has Hessian
/// `a H_b + b H_a + g_a g_bᵀ + g_b g_aᵀ`.
///
/// Each number also records the range `lo..hi` of seeds its derivatives may depend on (the
/// union of its operands' ranges), and operations only touch that range: in the equations of
/// motion most intermediate values depend on the position or the velocity alone, whose
/// Hessians are 3 × 3. Read entries with [`Dual2::second`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual2<const N: usize, const T: usize> {
    /// Value.
    pub re: f64,
    /// First derivatives.
    pub eps: [f64; N],
    /// Second derivatives: the upper triangle, row by row (`(i, j ≥ i)` at
    /// `i·N − i(i − 1)/2 + j − i`).
    pub hess: [f64; T],
    lo: usize,
    hi: usize,
}

/// Start of row `i` of the packed upper triangle of an `n × n` matrix, minus `i` (so entry
/// `(i, j)` is at `tri(n, i) + j`).
#[inline]
const fn tri(n: usize, i: usize) -> usize {
    i * n - i * (i + 1) / 2
}

impl<const N: usize, const T: usize> Dual2<N, T> {
    /// A constant.
    #[inline]
    pub fn constant(re: f64) -> Self {
        const { assert!(T == N * (N + 1) / 2, "Dual2<N, T> needs T = N(N + 1)/2") };
        Self {
            re,
            eps: [0.0; N],
            hess: [0.0; T],
            lo: 0,
            hi: 0,
        }
    }
    /// The `k`-th independent variable with value `re`.
    #[inline]
    pub fn variable(re: f64, k: usize) -> Self {
        let mut d = Self::constant(re);
        d.eps[k] = 1.0;
        (d.lo, d.hi) = (k, k + 1);
        d
    }
    /// ∂²/∂z_i∂z_j.
    #[inline]
    pub fn second(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        self.hess[tri(N, i) + j]
    }
    /// The union of two seed ranges.
    #[inline]
    fn span(&self, o: &Self) -> (usize, usize) {
        if self.lo == self.hi {
            (o.lo, o.hi)
        } else if o.lo == o.hi {
            (self.lo, self.hi)
        } else {
            (self.lo.min(o.lo), self.hi.max(o.hi))
        }
    }
    /// φ(self) for φ with value `f`, derivative `df` and second derivative `d2f` at `self.re`.
    #[inline]
    fn unary(&self, f: f64, df: f64, d2f: f64) -> Self {
        let mut out = Self::constant(f);
        (out.lo, out.hi) = (self.lo, self.hi);
        for i in self.lo..self.hi {
            out.eps[i] = df * self.eps[i];
            let gi = d2f * self.eps[i];
            let b = tri(N, i);
            for j in i..self.hi {
                out.hess[b + j] = df * self.hess[b + j] + gi * self.eps[j];
            }
        }
        out
    }
    /// The value, gradient and Hessian scaled by `s` (a linear map).
    #[inline]
    fn scaled(mut self, s: f64) -> Self {
        self.re *= s;
        for i in self.lo..self.hi {
            self.eps[i] *= s;
            let b = tri(N, i);
            for j in i..self.hi {
                self.hess[b + j] *= s;
            }
        }
        self
    }
    /// `self + s·o` (s = ±1).
    #[inline]
    fn plus(mut self, o: &Self, s: f64) -> Self {
        self.re += s * o.re;
        (self.lo, self.hi) = self.span(o);
        for i in o.lo..o.hi {
            self.eps[i] += s * o.eps[i];
            let b = tri(N, i);
            for j in i..o.hi {
                self.hess[b + j] += s * o.hess[b + j];
            }
        }
        self
    }
}

impl<const N: usize, const T: usize> Add for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        self.plus(&o, 1.0)
    }
}
impl<const N: usize, const T: usize> Sub for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        self.plus(&o, -1.0)
    }
}
impl<const N: usize, const T: usize> Mul for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut out = Self::constant(self.re * o.re);
        let (lo, hi) = self.span(&o);
        (out.lo, out.hi) = (lo, hi);
        for i in lo..hi {
            out.eps[i] = self.eps[i] * o.re + self.re * o.eps[i];
            let (a, c) = (self.eps[i], o.eps[i]);
            let b = tri(N, i);
            for j in i..hi {
                out.hess[b + j] = self.re * o.hess[b + j]
                    + o.re * self.hess[b + j]
                    + a * o.eps[j]
                    + c * self.eps[j];
            }
        }
        out
    }
}
impl<const N: usize, const T: usize> Div for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        self * o.unary(inv, -inv * inv, 2.0 * inv * inv * inv)
    }
}
impl<const N: usize, const T: usize> Neg for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.scaled(-1.0)
    }
}
impl<const N: usize, const T: usize> Add<f64> for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}
impl<const N: usize, const T: usize> Sub<f64> for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}
impl<const N: usize, const T: usize> Mul<f64> for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        self.scaled(o)
    }
}
impl<const N: usize, const T: usize> Div<f64> for Dual2<N, T> {
    type Output = Self;
    #[inline]
    fn div(self, o: f64) -> Self {
        self.scaled(1.0 / o)
    }
}
impl<const N: usize, const T: usize> AddAssign for Dual2<N, T> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = self.plus(&o, 1.0);
    }
}
impl<const N: usize, const T: usize> SubAssign for Dual2<N, T> {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        *self = self.plus(&o, -1.0);
    }
}
impl<const N: usize, const T: usize> MulAssign for Dual2<N, T> {
    #[inline]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<const N: usize, const T: usize> Scalar for Dual2<N, T> {
    #[inline]
    fn cst(v: f64) -> Self {
        Self::constant(v)
    }
    #[inline]
    fn re(&self) -> f64 {
        self.re
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        self.unary(s, 0.5 / s, -0.25 / (s * self.re))
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.re.exp();
        self.unary(e, e, e)
    }
    #[inline]
    fn ln(self) -> Self {
        let inv = 1.0 / self.re;
        self.unary(self.re.ln(), inv, -inv * inv)
    }
    #[inline]
    fn sin(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.unary(s, c, -s)
    }
    #[inline]
    fn cos(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.unary(c, -s, -c)
    }
    #[inline]
    fn acos(self) -> Self {
        let w = 1.0 - self.re * self.re;
        let d = -1.0 / w.sqrt();
        self.unary(self.re.acos(), d, d * self.re / w)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let (y0, x0) = (self.re, x.re);
        let r2 = y0 * y0 + x0 * x0;
        let r4 = r2 * r2;
        self.chain2(
            x,
            y0.atan2(x0),
            [x0 / r2, -y0 / r2],
            [
                -2.0 * x0 * y0 / r4,
                (y0 * y0 - x0 * x0) / r4,
                2.0 * x0 * y0 / r4,
            ],
        )
    }
    #[inline]
    fn powf(self, p: f64) -> Self {
        let v = self.re.powf(p);
        let d = p * self.re.powf(p - 1.0);
        self.unary(v, d, (p - 1.0) * p * self.re.powf(p - 2.0))
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        let v = self.re.powi(n);
        let nf = f64::from(n);
        self.unary(
            v,
            nf * self.re.powi(n - 1),
            nf * (nf - 1.0) * self.re.powi(n - 2),
        )
    }
    #[inline]
    fn chain(self, f: f64, df: f64, d2f: f64) -> Self {
        self.unary(f, df, d2f)
    }
    #[inline]
    fn chain2(self, other: Self, g: f64, d: [f64; 2], dd: [f64; 3]) -> Self {
        let mut out = Self::constant(g);
        let (lo, hi) = self.span(&other);
        (out.lo, out.hi) = (lo, hi);
        for i in lo..hi {
            let (a, c) = (self.eps[i], other.eps[i]);
            out.eps[i] = d[0] * a + d[1] * c;
            let b = tri(N, i);
            for j in i..hi {
                let (aj, cj) = (self.eps[j], other.eps[j]);
                out.hess[b + j] = d[0] * self.hess[b + j]
                    + d[1] * other.hess[b + j]
                    + dd[0] * a * aj
                    + dd[1] * (a * cj + c * aj)
                    + dd[2] * c * cj;
            }
        }
        out
    }
}

/// A [`Scalar`] that can be seeded as an independent variable (the dual number types).
pub trait Seed: Scalar {
    /// The `k`-th independent variable with value `re`.
    fn seeded(re: f64, k: usize) -> Self;
}

impl<const N: usize> Seed for Dual<N> {
    #[inline]
    fn seeded(re: f64, k: usize) -> Self {
        Self::variable(re, k)
    }
}

impl<const N: usize, const T: usize> Seed for Dual2<N, T> {
    #[inline]
    fn seeded(re: f64, k: usize) -> Self {
        Self::variable(re, k)
    }
}

/// 3-vector helpers over any [`Scalar`].
pub mod vec3 {
    use super::Scalar;

    /// Dot product.
    #[inline]
    pub fn dot<S: Scalar>(a: &[S; 3], b: &[S; 3]) -> S {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    /// Euclidean norm.
    #[inline]
    pub fn norm<S: Scalar>(a: &[S; 3]) -> S {
        dot(a, a).sqrt()
    }
    /// Cross product.
    #[inline]
    pub fn cross<S: Scalar>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    /// `a * s`.
    #[inline]
    pub fn scale<S: Scalar>(a: &[S; 3], s: S) -> [S; 3] {
        [a[0] * s, a[1] * s, a[2] * s]
    }
    /// `a + b`.
    #[inline]
    pub fn add<S: Scalar>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }
    /// `a - b`.
    #[inline]
    pub fn sub<S: Scalar>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    /// Lift an `f64` vector to constants.
    #[inline]
    pub fn cst<S: Scalar>(a: &[f64; 3]) -> [S; 3] {
        [S::cst(a[0]), S::cst(a[1]), S::cst(a[2])]
    }
    /// Values of a scalar vector.
    #[inline]
    pub fn re<S: Scalar>(a: &[S; 3]) -> [f64; 3] {
        [a[0].re(), a[1].re(), a[2].re()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<S: Scalar>(x: S, y: S) -> S {
        (x * y).sin() + (x / (y + 2.0)).exp() * x.sqrt() - y.atan2(x).powi(3) + (x * x + 1.0).ln()
            - y.powf(1.5)
            + (x * 0.3).acos()
    }

    #[test]
    fn dual_gradient_matches_central_differences() {
        let (x0, y0) = (0.7, 1.3);
        let d = f(Dual::<2>::variable(x0, 0), Dual::<2>::variable(y0, 1));
        let h = 1e-6;
        let gx = (f(x0 + h, y0) - f(x0 - h, y0)) / (2.0 * h);
        let gy = (f(x0, y0 + h) - f(x0, y0 - h)) / (2.0 * h);
        assert!((d.re - f(x0, y0)).abs() < 1e-15);
        assert!((d.eps[0] - gx).abs() < 1e-8, "{} vs {}", d.eps[0], gx);
        assert!((d.eps[1] - gy).abs() < 1e-8, "{} vs {}", d.eps[1], gy);
    }

    #[test]
    fn chain_rules_apply_given_derivatives() {
        let x = Dual::<2>::variable(2.0, 0);
        let y = Dual::<2>::variable(3.0, 1);
        // g(x) = x^3 via chain
        let g = x.chain(8.0, 12.0, 12.0);
        assert_eq!(g.eps, [12.0, 0.0]);
        // h(x, y) = x*y via chain2
        let h = x.chain2(y, 6.0, [3.0, 2.0], [0.0, 1.0, 0.0]);
        assert_eq!(h.re, 6.0);
        assert_eq!(h.eps, [3.0, 2.0]);
    }

    /// Second derivatives of `f` against central differences of its exact dual gradient
    /// (tolerance 1e-7: the truncation error of a 1e-5 step on O(1) third derivatives).
    #[test]
    fn val_dual2_hessian_matches_differences_of_the_gradient() {
        let (x0, y0) = (0.7, 1.3);
        let d = f(
            Dual2::<2, 3>::variable(x0, 0),
            Dual2::<2, 3>::variable(y0, 1),
        );
        let g1 = f(Dual::<2>::variable(x0, 0), Dual::<2>::variable(y0, 1));
        assert!((d.re - f(x0, y0)).abs() < 1e-15);
        assert!((d.eps[0] - g1.eps[0]).abs() < 1e-13 && (d.eps[1] - g1.eps[1]).abs() < 1e-13);
        let h = 1e-5;
        let grad = |x: f64, y: f64| f(Dual::<2>::variable(x, 0), Dual::<2>::variable(y, 1)).eps;
        let (gxp, gxm) = (grad(x0 + h, y0), grad(x0 - h, y0));
        let (gyp, gym) = (grad(x0, y0 + h), grad(x0, y0 - h));
        for k in 0..2 {
            let fx = (gxp[k] - gxm[k]) / (2.0 * h);
            let fy = (gyp[k] - gym[k]) / (2.0 * h);
            assert!(
                (d.second(0, k) - fx).abs() < 1e-7,
                "H[0][{k}] {} vs {fx}",
                d.second(0, k)
            );
            assert!(
                (d.second(1, k) - fy).abs() < 1e-7,
                "H[1][{k}] {} vs {fy}",
                d.second(1, k)
            );
        }
    }

    #[test]
    fn dual2_chain_rules_apply_given_derivatives() {
        let x = Dual2::<2, 3>::variable(2.0, 0);
        let y = Dual2::<2, 3>::variable(3.0, 1);
        // g(x) = x³ via chain: g'' = 6x = 12
        let g = x.chain(8.0, 12.0, 12.0);
        assert_eq!((g.eps, g.second(0, 0)), ([12.0, 0.0], 12.0));
        // h(x, y) = x²y via chain2 of (x, y): ∂² = [2y, 2x, 0]
        let h = x.chain2(y, 12.0, [12.0, 4.0], [6.0, 4.0, 0.0]);
        assert_eq!(h.eps, [12.0, 4.0]);
        assert_eq!(
            [h.second(0, 0), h.second(0, 1), h.second(1, 0)],
            [6.0, 4.0, 4.0]
        );
        // composition: (x·y)² has Hessian [[2y², 4xy], [4xy, 2x²]]
        let p = (x * y).powi(2);
        assert_eq!(
            [p.second(0, 0), p.second(0, 1), p.second(1, 1)],
            [18.0, 24.0, 8.0]
        );
    }
}
