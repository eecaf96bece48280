//! Predictive standard deviation σ(x) of the Gaussian RBF surrogate: the kriging variance of
//! the Gaussian process whose posterior mean is the interpolant, plus a local error level
//! learnt from the leave-one-out residuals, calibrated on those residuals.
//!
//! # Kriging variance
//!
//! The interpolant of [`super::rbf`] is the posterior mean of a Gaussian process with
//! covariance `s² φ(‖S(z − z')‖)` (the nugget `λ` adds `s² λ` at the samples) and, with a
//! polynomial tail, an unknown mean `p(z)ᵀβ` (universal kriging; Rasmussen & Williams,
//! *Gaussian Processes for Machine Learning*, 2006, §2.7). Its unit-scale predictive variance
//! at `z` is
//!
//! ```text
//! v(z) = 1 − kᵀA⁻¹k + rᵀ (PᵀA⁻¹P)⁻¹ r,   r = p(z) − PᵀA⁻¹k,
//! ```
//!
//! with `k_i = φ(‖S(z − z_i)‖)`, `A` the system matrix (with its nugget) and `P` the tail
//! matrix (`P_i = p(z_i)`); it equals `1 − [k; p]ᵀ M⁻¹ [k; p]` with the augmented matrix `M`
//! of the fit. It is computed from the Cholesky factor `A = LLᵀ`: `a = L⁻¹k`, `B = L⁻¹P`,
//! `v = 1 − aᵀa + rᵀ(BᵀB)⁻¹r`, `r = p − Bᵀa`, clamped at 0 (the difference `1 − aᵀa` carries a
//! rounding error of order `κ(A) ε_mach`). It vanishes at the samples and tends to 1 far from
//! them. The leave-one-out prediction at sample `k` has `v_k = 1 / (M⁻¹)_kk` (Dubrule,
//! *Math. Geology* 15, 687–699, 1983: the identity behind Rippa's errors `e_k = c_k / (M⁻¹)_kk`).
//!
//! # Local error level
//!
//! The Gaussian kernel is very smooth, so `v` falls off fast near a sample; the optimal-control
//! answers it interpolates are not that smooth (solver tolerance, neighbouring local optima),
//! and their errors near a sample stay of the size of the leave-one-out errors around it. The
//! error level of the data is estimated locally, by the Nadaraya–Watson mean of the squared
//! leave-one-out errors (Nadaraya 1964; Watson 1964):
//!
//! ```text
//! τ²(z) = Σ_k w_k e_k² / Σ_k w_k,   w_k = exp(−‖S(z − z_k)‖² / h²),
//! ```
//!
//! over the samples scored by the LOOCV (corners left out as in the fit), with the bandwidth
//! `h` = 2 × the root-mean-square nearest-neighbour distance of those samples (in kernel
//! coordinates): a few sample spacings, so the level follows the data's regions and not single
//! samples. The `e_k²` it averages are the parts of the squared leave-one-out errors that the
//! kriging variance does not explain, `max(e_k² − s² v_k, 0)` (with the scale `s` below;
//! alternated [`NOISE_SPLIT_ITERATIONS`] times from the raw `e_k²`): a leave-one-out error
//! carries the interpolation error of a design with a hole at `z_k`, which the term `s² v`
//! already accounts for, and counted again in `τ²` it widened σ at the points between
//! full-design samples (on the paper DRL study the mean 2σ was 3.58 × the test RMSE with the
//! raw errors, 2.99 × with the split; `docs/validation.md`).
//!
//! # σ and its calibration
//!
//! ```text
//! σ²(z) = c² [ τ²(z) + s² v(z) ]
//! ```
//!
//! `s` (output units) maximises the Gaussian likelihood of the leave-one-out errors
//! `e_k ~ N(0, τ²₋ₖ(z_k) + s² v_k)` (`τ₋ₖ` without sample `k`; grid search in `s²`, 0
//! included), refitted after each split of the errors above; it lets σ grow away from the
//! samples. `c` makes `2σ` cover the fraction
//! `Φ(2) − Φ(−2) = 0.9545` of the leave-one-out errors: `c = q_0.9545(|e_k| / σ̃_k) / 2`,
//! `σ̃_k² = τ²₋ₖ(z_k) + s² v_k` (1 for exactly Gaussian errors of those σ). Held-out test points
//! check the calibration independently ([`super::ValidationMetrics::within_2_sigma`]).
//!
//! Everything is rebuilt from the stored model (centres, ε, scales, nugget, tail, weights), so
//! a saved `surrogate.json` gives the same σ without storing the factors.

use super::spec::PolynomialTail;
use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, Side};

/// The factors of σ of one fitted model.
#[derive(Debug, Clone)]
pub(crate) struct Variance {
    n: usize,
    m: usize,
    d: usize,
    /// Row-major `n × n` lower Cholesky factor of `A`.
    l: Vec<f64>,
    /// Row-major `n × m` matrix `B = L⁻¹P`.
    b: Vec<f64>,
    /// Row-major `m × m` inverse of `BᵀB = PᵀA⁻¹P`.
    s_inv: Vec<f64>,
    /// Row-major `K × d` kernel coordinates of the scored samples.
    loo_zk: Vec<f64>,
    /// Their squared leave-one-out errors, output units².
    loo_e2: Vec<f64>,
    /// The part of each squared leave-one-out error the kriging variance does not explain,
    /// `max(e_k² − s² v_k, 0)`: what the local error level averages.
    noise_e2: Vec<f64>,
    /// Bandwidth `h` of the local error level, kernel coordinates.
    bandwidth: f64,
    /// Kriging scale `s`, output units.
    scale: f64,
    /// Coverage factor `c`.
    coverage: f64,
    /// Per scored sample: its centre index, leave-one-out error `e_k` and σ of the
    /// leave-one-out prediction `c σ̃_k` (output units).
    loo: Vec<(usize, f64, f64)>,
}

/// What [`Variance::new`] needs from a fitted model.
pub(crate) struct VarianceInput<'a> {
    /// Row-major `n × d` normalised centres (the tail's coordinates).
    pub z: &'a [f64],
    /// Row-major `n × d` kernel coordinates `s_a z_a`.
    pub zk: &'a [f64],
    /// Number of inputs.
    pub d: usize,
    /// Shape parameter.
    pub epsilon: f64,
    /// Nugget of the fit.
    pub nugget: f64,
    /// Polynomial tail.
    pub tail: PolynomialTail,
    /// RBF weights `c_k`.
    pub weights: &'a [f64],
    /// Samples whose leave-one-out residual calibrates the scale.
    pub scored: &'a [bool],
}

impl Variance {
    /// Factorises `A`, forms `B` and `(BᵀB)⁻¹`, and calibrates the scale; `Err` names what
    /// failed (a non-positive-definite `A` or a singular tail block).
    pub fn new(inp: &VarianceInput<'_>) -> Result<Self, String> {
        let (n, d) = (inp.weights.len(), inp.d);
        let m = inp.tail.n_terms(d);
        let e2 = inp.epsilon * inp.epsilon;
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                1.0 + inp.nugget
            } else {
                let r2: f64 = (0..d)
                    .map(|c| (inp.zk[i * d + c] - inp.zk[j * d + c]).powi(2))
                    .sum();
                (-e2 * r2).exp()
            }
        });
        let llt = a
            .llt(Side::Lower)
            .map_err(|e| format!("Cholesky of the kernel matrix failed ({e:?})"))?;
        let lf = llt.L();
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                l[i * n + j] = lf[(i, j)];
            }
        }
        let a_inv = llt.inverse();
        // Row-major n × m tail matrix P.
        let p: Vec<f64> = inp
            .z
            .chunks_exact(d.max(1))
            .flat_map(|zi| tail_terms(zi, m))
            .collect();
        let mut b = vec![0.0; n * m];
        for t in 0..m {
            let col: Vec<f64> = (0..n).map(|i| p[i * m + t]).collect();
            for (i, v) in forward(&l, n, &col).into_iter().enumerate() {
                b[i * m + t] = v;
            }
        }
        let s_inv = if m == 0 {
            Vec::new()
        } else {
            let s = Mat::<f64>::from_fn(m, m, |p, q| {
                (0..n).map(|i| b[i * m + p] * b[i * m + q]).sum()
            });
            let inv = s
                .llt(Side::Lower)
                .map_err(|e| format!("the polynomial tail block is singular ({e:?})"))?
                .inverse();
            (0..m * m).map(|k| inv[(k / m, k % m)]).collect()
        };
        // (M⁻¹)_kk = (A⁻¹)_kk − h_kᵀ S⁻¹ h_k with h_k the k-th row of A⁻¹P; the leave-one-out
        // error is e_k = c_k / (M⁻¹)_kk with unit-scale variance v_k = 1 / (M⁻¹)_kk.
        let mut loo_zk = Vec::new();
        let mut loo_e2 = Vec::new();
        let mut loo_v = Vec::new();
        let mut loo_e = Vec::new();
        for k in (0..n).filter(|k| inp.scored[*k]) {
            let h: Vec<f64> = (0..m)
                .map(|t| (0..n).map(|j| a_inv[(k, j)] * p[j * m + t]).sum())
                .collect();
            let g = a_inv[(k, k)] - quad(&s_inv, m, &h);
            if !(g.is_finite() && g > 0.0) {
                return Err(format!(
                    "the leave-one-out variance of sample {k} is not positive"
                ));
            }
            let e = inp.weights[k] / g;
            loo_zk.extend_from_slice(&inp.zk[k * d..(k + 1) * d]);
            loo_e2.push(e * e);
            loo_v.push(1.0 / g);
            loo_e.push((k, e));
        }
        let mut var = Self {
            n,
            m,
            d,
            l,
            b,
            s_inv,
            bandwidth: bandwidth(&loo_zk, d),
            loo_zk,
            noise_e2: loo_e2.clone(),
            loo_e2,
            scale: 0.0,
            coverage: 1.0,
            loo: Vec::new(),
        };
        let local = |var: &Self| -> Vec<f64> {
            (0..loo_v.len())
                .map(|k| var.local_error2(&var.loo_zk[k * d..(k + 1) * d], Some(k)))
                .collect()
        };
        let mut tau2 = local(&var);
        var.scale = kriging_scale(&var.loo_e2, &tau2, &loo_v);
        for _ in 0..NOISE_SPLIT_ITERATIONS {
            let s2 = var.scale * var.scale;
            var.noise_e2 = var
                .loo_e2
                .iter()
                .zip(&loo_v)
                .map(|(e2, v)| (e2 - s2 * v).max(0.0))
                .collect();
            tau2 = local(&var);
            var.scale = kriging_scale(&var.loo_e2, &tau2, &loo_v);
        }
        let sd: Vec<f64> = tau2
            .iter()
            .zip(&loo_v)
            .map(|(t, v)| (t + var.scale * var.scale * v).sqrt())
            .collect();
        var.coverage = coverage_factor(&var.loo_e2, &sd);
        var.loo = loo_e
            .iter()
            .zip(&sd)
            .map(|(&(k, e), s)| (k, e, var.coverage * s))
            .collect();
        if !(var.scale.is_finite() && var.coverage.is_finite() && var.coverage > 0.0) {
            return Err("the σ calibration is not finite".to_string());
        }
        Ok(var)
    }

    /// The kriging scale `s` times the coverage factor `c`, output units: σ far from the
    /// samples, beyond the local error level.
    pub fn scale(&self) -> f64 {
        self.coverage * self.scale
    }

    /// Per scored sample: (centre index, leave-one-out error, its σ), output units.
    pub fn loo(&self) -> &[(usize, f64, f64)] {
        &self.loo
    }

    /// The coverage factor `c`.
    pub fn coverage(&self) -> f64 {
        self.coverage
    }

    /// `τ²(z)` at kernel coordinates `zk`, without the scored sample `exclude`; the weights are
    /// shifted by the nearest sample's so that they cannot all underflow far from the samples.
    fn local_error2(&self, zk: &[f64], exclude: Option<usize>) -> f64 {
        let d = self.d;
        let d2: Vec<f64> = self
            .loo_zk
            .chunks_exact(d)
            .map(|c| c.iter().zip(zk).map(|(a, b)| (a - b).powi(2)).sum())
            .collect();
        let keep = |k: &usize| Some(*k) != exclude;
        let Some(d2_min) = (0..d2.len()).filter(keep).map(|k| d2[k]).reduce(f64::min) else {
            return 0.0;
        };
        let h2 = self.bandwidth * self.bandwidth;
        let (mut num, mut den) = (0.0, 0.0);
        for k in (0..d2.len()).filter(keep) {
            let w = (-(d2[k] - d2_min) / h2).exp();
            num += w * self.noise_e2[k];
            den += w;
        }
        num / den
    }

    /// The unit-scale kriging variance `v(z)` from the kernel vector `k` (length n,
    /// overwritten with `L⁻¹k`) and the normalised query point `z`.
    pub fn unit_variance(&self, k: &mut [f64], z: &[f64]) -> f64 {
        forward_in_place(&self.l, self.n, k);
        let mut var = 1.0 - k.iter().map(|v| v * v).sum::<f64>();
        if self.m > 0 {
            let p = tail_terms(z, self.m);
            let r: Vec<f64> = (0..self.m)
                .map(|t| {
                    p[t] - (0..self.n)
                        .map(|i| self.b[i * self.m + t] * k[i])
                        .sum::<f64>()
                })
                .collect();
            var += quad(&self.s_inv, self.m, &r);
        }
        var.max(0.0)
    }

    /// `σ(z)` from the kernel vector `k` (overwritten), the normalised query point `z` and its
    /// kernel coordinates `zk`.
    pub fn sigma(&self, k: &mut [f64], z: &[f64], zk: &[f64]) -> f64 {
        let s2v = self.scale * self.scale * self.unit_variance(k, z);
        self.coverage * (self.local_error2(zk, None) + s2v).sqrt()
    }
}

/// `h` = 2 × the root-mean-square nearest-neighbour distance of the row-major `K × d` points
/// (1 with fewer than two points).
/// Alternations of the split of the leave-one-out errors into the kriging part and the local
/// error level (module docs).
const NOISE_SPLIT_ITERATIONS: usize = 3;

fn bandwidth(zk: &[f64], d: usize) -> f64 {
    let pts: Vec<Vec<f64>> = zk.chunks_exact(d).map(<[f64]>::to_vec).collect();
    match mecomap_sampling::rms_nearest_neighbour_distance(&pts) {
        Ok(r) if r.is_finite() && r > 0.0 => 2.0 * r,
        _ => 1.0,
    }
}

/// The `s` maximising `Σ_k −½ [ln(τ_k² + s² v_k) + e_k² / (τ_k² + s² v_k)]` over `s² = 0` and
/// a log grid (10 points per decade, 10⁻⁸ to 10⁴ times `Σ e_k² / Σ v_k`).
fn kriging_scale(e2: &[f64], tau2: &[f64], v: &[f64]) -> f64 {
    let ll = |s2: f64| -> f64 {
        e2.iter()
            .zip(tau2)
            .zip(v)
            .map(|((e2, t), v)| {
                let var = (t + s2 * v).max(f64::MIN_POSITIVE);
                -0.5 * (var.ln() + e2 / var)
            })
            .sum()
    };
    let base = e2.iter().sum::<f64>() / v.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let mut best = (ll(0.0), 0.0);
    if base.is_finite() && base > 0.0 {
        for i in 0..=120 {
            let s2 = base * 10f64.powf(-8.0 + f64::from(i) / 10.0);
            let l = ll(s2);
            if l > best.0 {
                best = (l, s2);
            }
        }
    }
    best.1.sqrt()
}

/// The factor `c` that makes `2c σ̃_k` cover the fraction `Φ(2) − Φ(−2) = 0.9545` of the
/// errors `|e_k|` (linear interpolation between order statistics); 1 when no ratio is finite.
fn coverage_factor(e2: &[f64], sd: &[f64]) -> f64 {
    let mut t: Vec<f64> = e2
        .iter()
        .zip(sd)
        .map(|(e2, s)| e2.sqrt() / s)
        .filter(|t| t.is_finite())
        .collect();
    if t.is_empty() {
        return 1.0;
    }
    t.sort_by(f64::total_cmp);
    let q = mecomap_sampling::normal::quantile_sorted(&t, 0.954_499_736);
    if q > 0.0 {
        q / 2.0
    } else {
        1.0
    }
}

/// The tail's terms at `z`: `[1]` (degree 0) or `[1, z_1, …, z_d]` (degree 1); none for `m = 0`.
fn tail_terms(z: &[f64], m: usize) -> Vec<f64> {
    match m {
        0 => Vec::new(),
        1 => vec![1.0],
        _ => std::iter::once(1.0).chain(z.iter().copied()).collect(),
    }
}

/// `xᵀ Q x` for a row-major `m × m` matrix `Q`.
fn quad(q: &[f64], m: usize, x: &[f64]) -> f64 {
    (0..m)
        .map(|p| x[p] * (0..m).map(|r| q[p * m + r] * x[r]).sum::<f64>())
        .sum()
}

/// `L⁻¹ v` for a row-major lower-triangular `n × n` matrix `L`.
fn forward(l: &[f64], n: usize, v: &[f64]) -> Vec<f64> {
    let mut x = v.to_vec();
    forward_in_place(l, n, &mut x);
    x
}

fn forward_in_place(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + i];
        let s: f64 = row.iter().zip(&x[..i]).map(|(a, b)| a * b).sum();
        x[i] = (x[i] - s) / l[i * n + i];
    }
}
