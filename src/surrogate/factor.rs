//! The interpolation system of a Gaussian RBF fit and its factorisation.
//!
//! `A w = y` with `A_ij = φ(‖S(z_i − z_j)‖) + λ δ_ij`, `φ(r) = exp(−(ε r)²)` (seed 001 eq. 7; nugget
//! `λ = 0` unless needed; `S = diag(s_1..s_d)` the per-input scales, `S = I` for the isotropic
//! kernel, applied as kernel coordinates `s_a z_a` before every distance), solved by Cholesky (`A` is symmetric positive definite for distinct
//! centres); with a polynomial tail the augmented system `[A P; Pᵀ 0][w; c] = [y; 0]` is solved
//! by LU with partial pivoting (Fasshauer, *Meshfree Approximation Methods with MATLAB*, 2007,
//! ch. 6). The explicit inverse gives the exact 1-norm condition number `κ₁ = ‖M‖₁ ‖M⁻¹‖₁` and
//! Rippa's leave-one-out errors ([`super::loocv`]).

use super::spec::{check_points, check_values, ModelSpec, PolynomialTail, RbfParams, SolverKind};
use super::{Result, SurrogateError};
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, Side};

/// Validated, normalised training data.
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    /// Row-major `n × d` normalised centres.
    pub z: Vec<f64>,
    /// Row-major `n × d` kernel coordinates `s_a z_a` (equal to `z` for unit scales).
    pub zk: Vec<f64>,
    /// Per-input scales `s_a > 0` of the kernel coordinates.
    pub scales: Vec<f64>,
    /// Number of inputs.
    pub d: usize,
    /// Outputs.
    pub y: Vec<f64>,
    /// Tail.
    pub tail: PolynomialTail,
    /// Samples whose leave-one-out error enters the LOOCV cost.
    pub scored: Vec<bool>,
}

impl Prepared {
    /// Number of samples.
    pub fn n(&self) -> usize {
        self.y.len()
    }

    /// Sets the per-input scales (`scales.len() == d`, all finite and > 0, checked by the
    /// caller) and recomputes the kernel coordinates.
    pub fn set_scales(&mut self, scales: &[f64]) {
        debug_assert_eq!(scales.len(), self.d);
        self.scales = scales.to_vec();
        self.zk = scale_rows(&self.z, scales);
    }

    /// Validates and normalises the training data; with `exclude_corners`, samples at a
    /// corner of the normalised box are left out of the LOOCV cost (unless all are corners).
    pub fn new(
        spec: &ModelSpec,
        points: &[Vec<f64>],
        values: &[f64],
        tail: PolynomialTail,
        exclude_corners: bool,
    ) -> Result<Self> {
        spec.check()?;
        let d = spec.inputs.len();
        check_points(points, d, "sample")?;
        check_values(values, points.len(), "sample output")?;
        let n = points.len();
        let m = tail.n_terms(d);
        if m > 0 && n < m + 1 {
            return Err(SurrogateError::TooFewForTail {
                n,
                degree: tail.degree().unwrap_or(0),
                dims: d,
                needed: m + 1,
            });
        }
        let mut z = Vec::with_capacity(n * d);
        for p in points {
            z.extend(p.iter().zip(&spec.inputs).map(|(x, ax)| ax.normalise(*x)));
        }
        // Duplicate centres make A singular (SPEC §4): refuse them with their indices.
        for i in 0..n {
            for j in 0..i {
                let r2: f64 = (0..d).map(|a| (z[i * d + a] - z[j * d + a]).powi(2)).sum();
                if r2.sqrt() <= 1e-12 {
                    return Err(SurrogateError::DuplicateCentres {
                        first: j,
                        second: i,
                    });
                }
            }
        }
        let mut scored: Vec<bool> = z
            .chunks_exact(d)
            .map(|c| {
                !(exclude_corners && c.iter().all(|v| v.abs() <= 1e-9 || (v - 1.0).abs() <= 1e-9))
            })
            .collect();
        if !scored.contains(&true) {
            scored.fill(true);
        }
        Ok(Self {
            zk: z.clone(),
            scales: vec![1.0; d],
            z,
            d,
            y: values.to_vec(),
            tail,
            scored,
        })
    }
}

/// Kernel coordinates `s_a z_a` of row-major `n × d` points `z`.
pub(crate) fn scale_rows(z: &[f64], scales: &[f64]) -> Vec<f64> {
    z.chunks_exact(scales.len())
        .flat_map(|row| row.iter().zip(scales).map(|(v, s)| v * s))
        .collect()
}

/// Result of one factorisation of the (augmented) system at one ε and nugget.
#[derive(Debug, Clone)]
pub(crate) struct Factorised {
    /// Shape parameter.
    pub epsilon: f64,
    /// Nugget.
    pub nugget: f64,
    /// RBF weights (n).
    pub weights: Vec<f64>,
    /// Tail coefficients (m).
    pub tail_coefficients: Vec<f64>,
    /// Diagonal of the inverse of the system matrix, first n entries.
    pub inv_diag: Vec<f64>,
    /// 1-norm condition number.
    pub condition: f64,
    /// Factorisation used.
    pub solver: SolverKind,
}

impl Factorised {
    /// Rippa's leave-one-out errors `e_k = c_k / (M⁻¹)_kk`, `e_k = y_k − f⁽ᵏ⁾(z_k)`.
    pub fn loo_errors(&self) -> Vec<f64> {
        self.weights
            .iter()
            .zip(&self.inv_diag)
            .map(|(w, g)| w / g)
            .collect()
    }

    /// (RMSE, max |e|) of the leave-one-out errors of the `scored` samples.
    pub fn loo_summary(&self, scored: &[bool]) -> (f64, f64) {
        let e: Vec<f64> = self
            .loo_errors()
            .into_iter()
            .zip(scored)
            .filter_map(|(e, s)| s.then_some(e))
            .collect();
        let n = e.len().max(1) as f64;
        let rmse = (e.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        let max = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (rmse, max)
    }
}

/// Builds and factorises the system at `epsilon` with `nugget`; `Err` names the failure
/// (not factorisable, non-finite, or condition above `max_condition`).
pub(crate) fn factorise(
    data: &Prepared,
    epsilon: f64,
    nugget: f64,
    max_condition: f64,
) -> std::result::Result<Factorised, String> {
    let n = data.n();
    let d = data.d;
    let m = data.tail.n_terms(d);
    let size = n + m;
    let z = &data.z;
    let zk = &data.zk;
    let mut mat = Mat::<f64>::zeros(size, size);
    let e2 = epsilon * epsilon;
    for i in 0..n {
        mat[(i, i)] = 1.0 + nugget;
        for j in 0..i {
            let r2: f64 = (0..d)
                .map(|a| (zk[i * d + a] - zk[j * d + a]).powi(2))
                .sum();
            let v = (-e2 * r2).exp();
            mat[(i, j)] = v;
            mat[(j, i)] = v;
        }
        if m > 0 {
            mat[(i, n)] = 1.0;
            mat[(n, i)] = 1.0;
            if m > 1 {
                for a in 0..d {
                    mat[(i, n + 1 + a)] = z[i * d + a];
                    mat[(n + 1 + a, i)] = z[i * d + a];
                }
            }
        }
    }
    let norm1 = one_norm(&mat);
    let mut rhs = Mat::<f64>::zeros(size, 1);
    for (i, y) in data.y.iter().enumerate() {
        rhs[(i, 0)] = *y;
    }
    let (inv, solver) = if m == 0 {
        let llt = mat.llt(Side::Lower).map_err(|e| {
            format!("Cholesky failed ({e:?}): matrix not numerically positive definite")
        })?;
        llt.solve_in_place(rhs.as_mut());
        (llt.inverse(), SolverKind::Cholesky)
    } else {
        let lu = mat.partial_piv_lu();
        lu.solve_in_place(rhs.as_mut());
        (lu.inverse(), SolverKind::Lu)
    };
    let inv_norm1 = one_norm(&inv);
    let condition = norm1 * inv_norm1;
    if !condition.is_finite() {
        return Err("singular system (non-finite inverse)".to_string());
    }
    if condition > max_condition {
        return Err(format!(
            "condition number {condition:.3e} above the limit {max_condition:.3e}"
        ));
    }
    let sol: Vec<f64> = (0..size).map(|i| rhs[(i, 0)]).collect();
    if sol.iter().any(|v| !v.is_finite()) {
        return Err("non-finite weights".to_string());
    }
    let inv_diag: Vec<f64> = (0..n).map(|i| inv[(i, i)]).collect();
    if inv_diag.iter().any(|v| !(v.is_finite() && *v != 0.0)) {
        return Err("zero or non-finite diagonal of the inverse".to_string());
    }
    Ok(Factorised {
        epsilon,
        nugget,
        weights: sol[..n].to_vec(),
        tail_coefficients: sol[n..].to_vec(),
        inv_diag,
        condition,
        solver,
    })
}

fn one_norm(m: &Mat<f64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Factorises at `epsilon` without a nugget if admissible, else with the smallest nugget of a
/// decade ladder (from about `‖A‖₁ / (10 κ_max)` up to `max_nugget`) that makes it admissible.
pub(crate) fn factorise_with_nugget(
    data: &Prepared,
    epsilon: f64,
    params: &RbfParams,
) -> std::result::Result<Factorised, String> {
    let first = match factorise(data, epsilon, 0.0, params.max_condition) {
        Ok(f) => return Ok(f),
        Err(e) => e,
    };
    // ‖A‖₁ ≤ n for the Gaussian; a nugget λ bounds κ₂(A + λI) by (n + λ)/λ.
    let n = data.n() as f64;
    let mut lambda = (n / params.max_condition / 10.0).max(1e-15);
    let mut last = first.clone();
    while lambda <= params.max_nugget * (1.0 + 1e-12) {
        match factorise(data, epsilon, lambda, params.max_condition) {
            Ok(f) => return Ok(f),
            Err(e) => last = e,
        }
        if lambda == params.max_nugget {
            break;
        }
        lambda = (lambda * 10.0).min(params.max_nugget);
    }
    Err(format!(
        "{first}; still inadmissible with a nugget up to {:.1e}: {last}",
        params.max_nugget
    ))
}
