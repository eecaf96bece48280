//! Smooth (C¹) interpolation on rectangular grids: tensor-product bicubic Hermite patches with
//! nodal slopes from the modified Akima rule.
//!
//! * Nodal slopes (`∂f/∂x`, `∂f/∂y`, and the cross slope `∂²f/∂x∂y` as the y-slope of the
//!   x-slopes) are estimated with the *modified Akima* ("makima") weights of C. Moler (2016,
//!   MathWorks blog "Makima piecewise cubic interpolation"), a variant of H. Akima, *J. ACM*
//!   17(4), 1970: `d_i = (w₁ δ_{i−1} + w₂ δ_i)/(w₁ + w₂)`, `w₁ = |δ_{i+1} − δ_i| + |δ_{i+1} +
//!   δ_i|/2`, `w₂ = |δ_{i−1} − δ_{i−2}| + |δ_{i−1} + δ_{i−2}|/2`, δ the secant slopes, extended
//!   past the ends linearly (`δ_{−1} = 2δ₀ − δ₁`, …). It avoids the overshoot of a global
//!   spline at kinks (the transonic corner at M = 1) and works on non-uniform grids.
//! * Each cell is the bicubic Hermite patch of its four corners' `(f, f_x, f_y, f_xy)`
//!   (e.g. de Boor, *A Practical Guide to Splines*). Neighbouring cells share an edge's corner
//!   data, so the value and both first partial derivatives are continuous across every cell
//!   boundary; the interpolant reproduces the nodal values exactly and reproduces any bilinear
//!   function exactly.
//! * Outside the grid each coordinate is clamped to the grid's range and the derivative with
//!   respect to a clamped coordinate is zero.

use super::{invalid, Result};

/// Modified-Akima slopes of `y(x)` at the nodes (`x` strictly increasing, same length as `y`).
pub fn makima_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    assert_eq!(n, y.len(), "makima_slopes: x and y lengths differ");
    match n {
        0 => return Vec::new(),
        1 => return vec![0.0],
        2 => {
            let s = (y[1] - y[0]) / (x[1] - x[0]);
            return vec![s, s];
        }
        _ => {}
    }
    // Secants with two extrapolated values at each end: e[k + 2] = δ_k, k = -2 … n.
    let mut e = vec![0.0; n + 3];
    for k in 0..n - 1 {
        e[k + 2] = (y[k + 1] - y[k]) / (x[k + 1] - x[k]);
    }
    e[1] = 2.0 * e[2] - e[3];
    e[0] = 2.0 * e[1] - e[2];
    e[n + 1] = 2.0 * e[n] - e[n - 1];
    e[n + 2] = 2.0 * e[n + 1] - e[n];
    (0..n)
        .map(|i| {
            // δ_{i−2} = e[i], δ_{i−1} = e[i + 1], δ_i = e[i + 2], δ_{i+1} = e[i + 3].
            let (dm2, dm1, d0, dp1) = (e[i], e[i + 1], e[i + 2], e[i + 3]);
            let w1 = (dp1 - d0).abs() + 0.5 * (dp1 + d0).abs();
            let w2 = (dm1 - dm2).abs() + 0.5 * (dm1 + dm2).abs();
            if w1 + w2 > 0.0 {
                (w1 * dm1 + w2 * d0) / (w1 + w2)
            } else {
                0.5 * (dm1 + d0)
            }
        })
        .collect()
}

/// A C¹ bicubic Hermite interpolant of gridded data `f(x_i, y_j)`.
#[derive(Debug, Clone)]
pub struct BicubicHermite {
    x: Vec<f64>,
    y: Vec<f64>,
    /// `[i · ny + j]` for each of f, f_x, f_y, f_xy.
    f: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    fxy: Vec<f64>,
}

/// Value and first and second partial derivatives of an interpolant (the second derivatives
/// are those of the cell's bicubic patch: exact for the interpolant, discontinuous across cell
/// edges).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueGradient {
    /// f
    pub value: f64,
    /// ∂f/∂x (zero where x is clamped)
    pub d_dx: f64,
    /// ∂f/∂y (zero where y is clamped)
    pub d_dy: f64,
    /// ∂²f/∂x² (zero where x is clamped)
    pub d2_dx2: f64,
    /// ∂²f/∂x∂y (zero where x or y is clamped)
    pub d2_dxdy: f64,
    /// ∂²f/∂y² (zero where y is clamped)
    pub d2_dy2: f64,
}

fn check_nodes(name: &str, v: &[f64]) -> Result<()> {
    if v.len() < 2 {
        return Err(invalid(
            name,
            format!("needs at least 2 nodes, got {}", v.len()),
        ));
    }
    super::database::check_axis(name, v)
}

impl BicubicHermite {
    /// Builds the interpolant of `values[i · y.len() + j] = f(x[i], y[j])`; each axis needs at
    /// least two strictly increasing finite nodes and every value must be finite.
    pub fn new(x: &[f64], y: &[f64], values: &[f64]) -> Result<Self> {
        check_nodes("x nodes", x)?;
        check_nodes("y nodes", y)?;
        let (nx, ny) = (x.len(), y.len());
        if values.len() != nx * ny {
            return Err(invalid(
                "values",
                format!("{} values for a {nx}×{ny} grid", values.len()),
            ));
        }
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                "values",
                format!("non-finite value at node ({}, {})", k / ny, k % ny),
            ));
        }
        let mut fx = vec![0.0; nx * ny];
        let mut fy = vec![0.0; nx * ny];
        let mut fxy = vec![0.0; nx * ny];
        for j in 0..ny {
            let col: Vec<f64> = (0..nx).map(|i| values[i * ny + j]).collect();
            for (i, d) in makima_slopes(x, &col).into_iter().enumerate() {
                fx[i * ny + j] = d;
            }
        }
        for i in 0..nx {
            let row = &values[i * ny..(i + 1) * ny];
            for (j, d) in makima_slopes(y, row).into_iter().enumerate() {
                fy[i * ny + j] = d;
            }
            let row_x = &fx[i * ny..(i + 1) * ny];
            for (j, d) in makima_slopes(y, row_x).into_iter().enumerate() {
                fxy[i * ny + j] = d;
            }
        }
        Ok(Self {
            x: x.to_vec(),
            y: y.to_vec(),
            f: values.to_vec(),
            fx,
            fy,
            fxy,
        })
    }

    /// The x nodes.
    pub fn x_nodes(&self) -> &[f64] {
        &self.x
    }

    /// The y nodes.
    pub fn y_nodes(&self) -> &[f64] {
        &self.y
    }

    /// Value and gradient at (`x`, `y`), clamped to the grid (NaN input gives NaN output).
    pub fn eval(&self, x: f64, y: f64) -> ValueGradient {
        let (i, t, hx, cx) = locate(&self.x, x);
        let (j, u, hy, cy) = locate(&self.y, y);
        let ny = self.y.len();
        // Hermite basis on [0, 1]: values and derivatives.
        let bx = basis(t);
        let by = basis(u);
        let mut v = 0.0;
        let mut vx = 0.0;
        let mut vy = 0.0;
        let (mut vxx, mut vxy, mut vyy) = (0.0, 0.0, 0.0);
        for (a, ia) in [(0usize, i), (1, i + 1)] {
            for (b, jb) in [(0usize, j), (1, j + 1)] {
                let k = ia * ny + jb;
                // (coefficient, x basis, y basis): value, derivative, second derivative
                let coeffs = [
                    (self.f[k], bx.of(0, a), by.of(0, b)),
                    (self.fx[k] * hx, bx.of(1, a), by.of(0, b)),
                    (self.fy[k] * hy, bx.of(0, a), by.of(1, b)),
                    (self.fxy[k] * hx * hy, bx.of(1, a), by.of(1, b)),
                ];
                for (c, (px, dpx, ddpx), (py, dpy, ddpy)) in coeffs {
                    v += c * px * py;
                    vx += c * dpx * py;
                    vy += c * px * dpy;
                    vxx += c * ddpx * py;
                    vxy += c * dpx * dpy;
                    vyy += c * px * ddpy;
                }
            }
        }
        ValueGradient {
            value: v,
            d_dx: if cx { 0.0 } else { vx / hx },
            d_dy: if cy { 0.0 } else { vy / hy },
            d2_dx2: if cx { 0.0 } else { vxx / (hx * hx) },
            d2_dxdy: if cx || cy { 0.0 } else { vxy / (hx * hy) },
            d2_dy2: if cy { 0.0 } else { vyy / (hy * hy) },
        }
    }
}

/// Cell index, local coordinate, cell width and whether `x` was clamped.
fn locate(axis: &[f64], x: f64) -> (usize, f64, f64, bool) {
    let n = axis.len();
    let (lo, hi) = (axis[0], axis[n - 1]);
    let clamped = !(x >= lo && x <= hi);
    let xc = if x.is_nan() { x } else { x.clamp(lo, hi) };
    let i = axis
        .partition_point(|&a| a <= xc)
        .saturating_sub(1)
        .min(n - 2);
    let h = axis[i + 1] - axis[i];
    let t = (xc - axis[i]) / h;
    (i, t, h, clamped && !x.is_nan())
}

/// Cubic Hermite basis at the two ends of the unit cell: `h0[a]` weights the value at end a,
/// `h1[a]` the (scaled) slope; `d0`, `d1` their derivatives with respect to the local coordinate
/// and `s0`, `s1` their second derivatives.
struct Basis {
    h0: [f64; 2],
    h1: [f64; 2],
    d0: [f64; 2],
    d1: [f64; 2],
    s0: [f64; 2],
    s1: [f64; 2],
}

impl Basis {
    /// (value, derivative, second derivative) of the value (`kind` 0) or slope (1) function
    /// of end `a`.
    fn of(&self, kind: usize, a: usize) -> (f64, f64, f64) {
        if kind == 0 {
            (self.h0[a], self.d0[a], self.s0[a])
        } else {
            (self.h1[a], self.d1[a], self.s1[a])
        }
    }
}

fn basis(t: f64) -> Basis {
    let t2 = t * t;
    let t3 = t2 * t;
    Basis {
        h0: [2.0 * t3 - 3.0 * t2 + 1.0, -2.0 * t3 + 3.0 * t2],
        h1: [t3 - 2.0 * t2 + t, t3 - t2],
        d0: [6.0 * t2 - 6.0 * t, -6.0 * t2 + 6.0 * t],
        d1: [3.0 * t2 - 4.0 * t + 1.0, 3.0 * t2 - 2.0 * t],
        s0: [12.0 * t - 6.0, -12.0 * t + 6.0],
        s1: [6.0 * t - 4.0, 6.0 * t - 2.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn makima_reproduces_lines() {
        let x = [0.0, 0.3, 1.0, 1.1, 2.5];
        let y: Vec<f64> = x.iter().map(|v| 3.0 * v - 1.0).collect();
        for d in makima_slopes(&x, &y) {
            assert!((d - 3.0).abs() < 1e-14);
        }
    }

    #[test]
    fn bicubic_reproduces_bilinear_and_nodes() {
        let x = [0.0, 0.5, 2.0, 3.0];
        let y = [-1.0, 0.0, 0.2, 1.0, 4.0];
        let f = |a: f64, b: f64| 1.0 + 2.0 * a - 0.5 * b + 0.25 * a * b;
        let vals: Vec<f64> = x
            .iter()
            .flat_map(|&a| y.iter().map(move |&b| f(a, b)))
            .collect();
        let it = BicubicHermite::new(&x, &y, &vals).unwrap();
        for (a, b) in [(0.1, 0.1), (1.7, 3.3), (2.99, -0.5)] {
            let r = it.eval(a, b);
            assert!((r.value - f(a, b)).abs() < 1e-12);
            assert!((r.d_dx - (2.0 + 0.25 * b)).abs() < 1e-12);
            assert!((r.d_dy - (-0.5 + 0.25 * a)).abs() < 1e-12);
        }
        // Clamping: value held, derivative zero in the clamped direction.
        let r = it.eval(5.0, 0.1);
        assert!((r.value - f(3.0, 0.1)).abs() < 1e-12 && r.d_dx == 0.0);
    }

    /// Second derivatives against central differences of the exact first derivatives inside
    /// cells (step 1e-6 of a unit-size cell; tolerance 1e-6 absolute on O(1) curvatures).
    #[test]
    fn val_second_derivatives_match_differences_of_the_gradient() {
        let x = [0.0, 0.5, 2.0, 3.0];
        let y = [-1.0, 0.0, 0.2, 1.0, 4.0];
        let f = |a: f64, b: f64| (a * b).sin() + 0.3 * a * a * b - (0.5 * b).exp();
        let vals: Vec<f64> = x
            .iter()
            .flat_map(|&a| y.iter().map(move |&b| f(a, b)))
            .collect();
        let it = BicubicHermite::new(&x, &y, &vals).unwrap();
        let h = 1e-6;
        for (a, b) in [(0.1, 0.1), (1.7, 3.3), (2.6, -0.5), (0.3, 0.6)] {
            let r = it.eval(a, b);
            let (xp, xm) = (it.eval(a + h, b), it.eval(a - h, b));
            let (yp, ym) = (it.eval(a, b + h), it.eval(a, b - h));
            let cases = [
                (r.d2_dx2, (xp.d_dx - xm.d_dx) / (2.0 * h)),
                (r.d2_dxdy, (xp.d_dy - xm.d_dy) / (2.0 * h)),
                (r.d2_dxdy, (yp.d_dx - ym.d_dx) / (2.0 * h)),
                (r.d2_dy2, (yp.d_dy - ym.d_dy) / (2.0 * h)),
            ];
            for (k, (an, fd)) in cases.into_iter().enumerate() {
                assert!((an - fd).abs() < 1e-6, "({a}, {b}) case {k}: {an} vs {fd}");
            }
        }
        // bilinear data: zero pure second derivatives, the cross term exact
        let g = |a: f64, b: f64| 1.0 + 2.0 * a - 0.5 * b + 0.25 * a * b;
        let vals: Vec<f64> = x
            .iter()
            .flat_map(|&a| y.iter().map(move |&b| g(a, b)))
            .collect();
        let r = BicubicHermite::new(&x, &y, &vals).unwrap().eval(1.7, 3.3);
        assert!(r.d2_dx2.abs() < 1e-12 && r.d2_dy2.abs() < 1e-12);
        assert!((r.d2_dxdy - 0.25).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_grids() {
        assert!(BicubicHermite::new(&[0.0], &[0.0, 1.0], &[1.0, 2.0]).is_err());
        assert!(BicubicHermite::new(&[0.0, 1.0], &[1.0, 0.0], &[1.0; 4]).is_err());
        assert!(BicubicHermite::new(&[0.0, 1.0], &[0.0, 1.0], &[1.0, f64::NAN, 1.0, 1.0]).is_err());
    }
}
