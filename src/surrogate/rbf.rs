//! Gaussian RBF kernel, interpolation system, fitting and fast evaluation.
//!
//! - Kernel: `φ(r) = exp(−(ε r)²)` on normalised inputs `z_a = (x_a − lo_a)/(hi_a − lo_a)`
//!   (seed 001 eq. 6 with the Gaussian of SPEC §4), at `r = ‖S(z − z_i)‖` with per-input
//!   scales `S = diag(s_a)` (all 1 for the isotropic kernel; [`super::aniso`]): the kernel
//!   coordinates `s_a z_a` are formed before every distance, for centres and query points.
//! - System: `A w = y` with `A_ij = φ(‖S(z_i − z_j)‖) + λ δ_ij` (seed 001 eq. 7; nugget `λ = 0`
//!   unless needed), solved by Cholesky (`A` is symmetric positive definite for distinct
//!   centres); with a polynomial tail of degree 0 (`p = c₀`) or 1 (`p = c₀ + Σ c_a z_a`) the
//!   augmented system `[A P; Pᵀ 0][w; c] = [y; 0]` is solved by LU with partial pivoting
//!   (Fasshauer, *Meshfree Approximation Methods with MATLAB*, 2007, ch. 6).
//! - Conditioning: the 1-norm condition number `κ₁(M) = ‖M‖₁ ‖M⁻¹‖₁`, exact, from the explicit
//!   inverse that Rippa's LOOCV formula needs anyway ([`super::loocv`]).
//! - Evaluation: centres are stored axis-major and summed by the vectorised kernel of the
//!   private `kernel` module (branch-free polynomial `exp`, relative error ≲ 2e-15); no
//!   allocation per point ([`Evaluator`], [`RbfModel::predict_batch`]).

use super::factor::{factorise_with_nugget, scale_rows, Factorised, Prepared};
use super::kernel::{self, gaussian_kernel, SimdLevel};
use super::spec::{
    check_points, check_scales, check_values, AnisotropicSearch, FitInfo, InputAxis, ModelSpec,
    Normalisation, OutputInfo, PolynomialTail, RbfParams, Shape, ShapeSelection,
};
use super::validation::ValidationMetrics;
use super::variance::{Variance, VarianceInput};
use super::{Result, SurrogateError};
use std::sync::{Arc, OnceLock};

/// A fitted Gaussian RBF surrogate (immutable; build it with [`RbfModel::fit`] or load it with
/// [`super::Surrogate::load`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RbfModel {
    inputs: Vec<InputAxis>,
    output: OutputInfo,
    normalisation: Normalisation,
    /// Row-major n × d normalised centres.
    centres: Vec<f64>,
    /// Axis-major d × n normalised centres (evaluation layout).
    centres_t: Vec<f64>,
    weights: Vec<f64>,
    tail: PolynomialTail,
    tail_coefficients: Vec<f64>,
    epsilon: f64,
    /// Per-input scales `s_a` of the kernel coordinates (all 1 for the isotropic kernel).
    input_scales: Vec<f64>,
    fit: FitInfo,
    validation: Option<ValidationMetrics>,
    /// The kriging-variance factors, built on first use from the fields above.
    variance: VarianceCache,
}

/// Lazily built kriging-variance factors of a model ([`super::variance`]); a cache of what the
/// model stores, so it takes no part in equality.
#[derive(Clone, Default)]
struct VarianceCache(OnceLock<std::result::Result<Arc<Variance>, String>>);

impl PartialEq for VarianceCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for VarianceCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VarianceCache")
            .field("built", &self.0.get().is_some())
            .finish()
    }
}

/// The raw parts of a model, as stored in a file; checked by [`RbfModel::from_parts`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ModelParts {
    pub inputs: Vec<InputAxis>,
    pub output: OutputInfo,
    pub normalisation: Normalisation,
    pub centres: Vec<Vec<f64>>,
    pub weights: Vec<f64>,
    pub tail: PolynomialTail,
    pub tail_coefficients: Vec<f64>,
    pub epsilon: f64,
    pub input_scales: Vec<f64>,
    pub fit: FitInfo,
    pub validation: Option<ValidationMetrics>,
}

impl RbfModel {
    /// Fits the isotropic surrogate (unit input scales) to `points` (physical units, one `Vec`
    /// of `spec.inputs.len()` values per sample) and `values` (output units).
    ///
    /// Errors on empty, non-finite or mis-shaped data, duplicate centres, bad parameters, or
    /// when no admissible system is found.
    pub fn fit(
        spec: &ModelSpec,
        points: &[Vec<f64>],
        values: &[f64],
        params: &RbfParams,
    ) -> Result<Self> {
        Self::fit_scaled(spec, points, values, params, &vec![1.0; spec.inputs.len()])
    }

    /// Fits the surrogate with given per-input scales `s_a` (kernel `φ(‖S(z − z_i)‖)`,
    /// `S = diag(scales)`); ε is fixed or chosen by LOOCV as in [`Self::fit`]. Unit scales give
    /// the isotropic model of [`Self::fit`], bit for bit.
    pub fn fit_scaled(
        spec: &ModelSpec,
        points: &[Vec<f64>],
        values: &[f64],
        params: &RbfParams,
        scales: &[f64],
    ) -> Result<Self> {
        params.check()?;
        let mut data = Prepared::new(
            spec,
            points,
            values,
            params.tail,
            params.exclude_corners_from_loocv,
        )?;
        check_scales(scales, data.d).map_err(|reason| SurrogateError::BadOption {
            option: "input scales",
            reason,
        })?;
        data.set_scales(scales);
        let (fact, selection, evaluated, rejected) = match &params.shape {
            Shape::Fixed(eps) => {
                let f = factorise_with_nugget(&data, *eps, params).map_err(|reason| {
                    SurrogateError::Singular {
                        epsilon: *eps,
                        reason,
                    }
                })?;
                (f, ShapeSelection::Fixed, 1, 0)
            }
            Shape::Loocv(search) => {
                let out = super::loocv::search(&data, search, params)?;
                (out.best, ShapeSelection::Loocv, out.evaluated, out.rejected)
            }
        };
        Ok(Self::assemble(
            spec, params, data, fact, selection, evaluated, rejected,
        ))
    }

    /// Fits one shape parameter per input by LOOCV: a compass search over `log₁₀ ε_a` from
    /// `ε_a = start_epsilon` (the isotropic optimum, [`Self::fit`]), see [`super::aniso`]. The
    /// model stores `ε = ε_1` and the scales `s_a = ε_a / ε_1` (`s_1 = 1`). Its LOOCV RMSE is
    /// at most that of the start point when the start point is admissible.
    pub fn fit_anisotropic(
        spec: &ModelSpec,
        points: &[Vec<f64>],
        values: &[f64],
        params: &RbfParams,
        start_epsilon: f64,
        search: &AnisotropicSearch,
    ) -> Result<Self> {
        params.check()?;
        search.check()?;
        if !(start_epsilon.is_finite() && start_epsilon > 0.0) {
            return Err(SurrogateError::BadOption {
                option: "shape",
                reason: format!("start ε = {start_epsilon} must be finite and > 0"),
            });
        }
        let mut data = Prepared::new(
            spec,
            points,
            values,
            params.tail,
            params.exclude_corners_from_loocv,
        )?;
        let out = super::aniso::search(&mut data, start_epsilon, params, search)?;
        data.set_scales(&out.scales);
        Ok(Self::assemble(
            spec,
            params,
            data,
            out.best,
            ShapeSelection::LoocvAnisotropic,
            out.evaluated,
            out.rejected,
        ))
    }

    fn assemble(
        spec: &ModelSpec,
        params: &RbfParams,
        data: Prepared,
        fact: Factorised,
        selection: ShapeSelection,
        evaluated: usize,
        rejected: usize,
    ) -> Self {
        let (loocv_rmse, loocv_max) = fact.loo_summary(&data.scored);
        let loocv_scored_samples = data.scored.iter().filter(|s| **s).count();
        let fit = FitInfo {
            shape_selection: selection,
            nugget: fact.nugget,
            condition_number: fact.condition,
            solver: fact.solver,
            loocv_rmse,
            loocv_max_abs_error: loocv_max,
            loocv_scored_samples,
            candidates_evaluated: evaluated,
            candidates_rejected: rejected,
        };
        let centres_t = transpose(&data.zk, data.n(), data.d);
        Self {
            inputs: spec.inputs.clone(),
            output: spec.output.clone(),
            normalisation: spec.normalisation,
            centres: data.z,
            centres_t,
            weights: fact.weights,
            tail: params.tail,
            tail_coefficients: fact.tail_coefficients,
            epsilon: fact.epsilon,
            input_scales: data.scales,
            fit,
            validation: None,
            variance: VarianceCache::default(),
        }
    }

    /// Builds a model from stored parts, checking shapes and values.
    pub(crate) fn from_parts(p: ModelParts) -> std::result::Result<Self, String> {
        if p.inputs.is_empty() {
            return Err("`inputs` is empty".into());
        }
        for (i, a) in p.inputs.iter().enumerate() {
            if a.name.is_empty() {
                return Err(format!("inputs[{i}] has an empty name"));
            }
            if !(a.lo.is_finite() && a.hi.is_finite() && a.lo < a.hi) {
                return Err(format!(
                    "inputs[{i}] (`{}`): bounds lo = {}, hi = {} must be finite with lo < hi",
                    a.name, a.lo, a.hi
                ));
            }
            if p.inputs[..i].iter().any(|b| b.name == a.name) {
                return Err(format!("input name `{}` appears twice", a.name));
            }
        }
        let d = p.inputs.len();
        let n = p.centres.len();
        if n == 0 {
            return Err("`centres` is empty".into());
        }
        if p.weights.len() != n {
            return Err(format!(
                "{} weights for {n} centres (lengths must match)",
                p.weights.len()
            ));
        }
        let mut centres = Vec::with_capacity(n * d);
        for (i, c) in p.centres.iter().enumerate() {
            if c.len() != d {
                return Err(format!(
                    "centres[{i}] has {} coordinates, expected {d} (one per input)",
                    c.len()
                ));
            }
            if c.iter().any(|v| !v.is_finite()) {
                return Err(format!("centres[{i}] has a non-finite coordinate"));
            }
            centres.extend_from_slice(c);
        }
        if let Some(i) = p.weights.iter().position(|v| !v.is_finite()) {
            return Err(format!("weights[{i}] is not finite"));
        }
        let m = p.tail.n_terms(d);
        if p.tail_coefficients.len() != m {
            return Err(format!(
                "{} polynomial coefficients for polynomial degree {} in {d} dimensions (expected {m})",
                p.tail_coefficients.len(),
                p.tail.degree().map_or("none".to_string(), |g| g.to_string())
            ));
        }
        if let Some(i) = p.tail_coefficients.iter().position(|v| !v.is_finite()) {
            return Err(format!("polynomial coefficient {i} is not finite"));
        }
        if !(p.epsilon.is_finite() && p.epsilon > 0.0) {
            return Err(format!("epsilon = {} must be finite and > 0", p.epsilon));
        }
        check_scales(&p.input_scales, d)?;
        let f = &p.fit;
        if !(f.nugget.is_finite() && f.nugget >= 0.0) {
            return Err(format!("fit.nugget = {} must be finite and ≥ 0", f.nugget));
        }
        for (name, v) in [
            ("fit.condition_number", f.condition_number),
            ("fit.loocv_rmse", f.loocv_rmse),
            ("fit.loocv_max_abs_error", f.loocv_max_abs_error),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v} must be finite and ≥ 0"));
            }
        }
        if f.loocv_scored_samples == 0 || f.loocv_scored_samples > n {
            return Err(format!(
                "fit.loocv_scored_samples = {} must be between 1 and the {n} centres",
                f.loocv_scored_samples
            ));
        }
        if let Some(v) = &p.validation {
            v.check().map_err(|e| format!("validation: {e}"))?;
        }
        let centres_t = transpose(&scale_rows(&centres, &p.input_scales), n, d);
        Ok(Self {
            inputs: p.inputs,
            output: p.output,
            normalisation: p.normalisation,
            centres,
            centres_t,
            weights: p.weights,
            tail: p.tail,
            tail_coefficients: p.tail_coefficients,
            epsilon: p.epsilon,
            input_scales: p.input_scales,
            fit: p.fit,
            validation: p.validation,
            variance: VarianceCache::default(),
        })
    }

    /// The stored parts (for persistence).
    pub(crate) fn to_parts(&self) -> ModelParts {
        ModelParts {
            inputs: self.inputs.clone(),
            output: self.output.clone(),
            normalisation: self.normalisation,
            centres: self
                .centres
                .chunks(self.dims())
                .map(<[f64]>::to_vec)
                .collect(),
            weights: self.weights.clone(),
            tail: self.tail,
            tail_coefficients: self.tail_coefficients.clone(),
            epsilon: self.epsilon,
            input_scales: self.input_scales.clone(),
            fit: self.fit.clone(),
            validation: self.validation.clone(),
        }
    }

    /// Input axes.
    pub fn inputs(&self) -> &[InputAxis] {
        &self.inputs
    }

    /// Output description.
    pub fn output(&self) -> &OutputInfo {
        &self.output
    }

    /// Source of the normalisation bounds.
    pub fn normalisation(&self) -> Normalisation {
        self.normalisation
    }

    /// Number of inputs.
    pub fn dims(&self) -> usize {
        self.inputs.len()
    }

    /// Number of centres.
    pub fn n_centres(&self) -> usize {
        self.weights.len()
    }

    /// Normalised centre `i` (in [0, 1]ᵈ for samples inside the bounds).
    pub fn centre_normalised(&self, i: usize) -> &[f64] {
        let d = self.dims();
        &self.centres[i * d..(i + 1) * d]
    }

    /// Centre `i` in physical units.
    pub fn centre(&self, i: usize) -> Vec<f64> {
        self.centre_normalised(i)
            .iter()
            .zip(&self.inputs)
            .map(|(z, a)| a.lo + z * (a.hi - a.lo))
            .collect()
    }

    /// RBF weights `w`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Polynomial tail kind.
    pub fn tail(&self) -> PolynomialTail {
        self.tail
    }

    /// Polynomial tail coefficients (`c₀`, then one per input for degree 1).
    pub fn tail_coefficients(&self) -> &[f64] {
        &self.tail_coefficients
    }

    /// Shape parameter ε (normalised units).
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Per-input scales `s_a` of the kernel `φ(‖S(z − z_i)‖)` (all 1 for the isotropic kernel;
    /// the shape parameter of input `a` is `ε s_a`).
    pub fn input_scales(&self) -> &[f64] {
        &self.input_scales
    }

    /// Whether every input scale is 1 (one ε for all inputs).
    pub fn is_isotropic(&self) -> bool {
        self.input_scales.iter().all(|s| *s == 1.0)
    }

    /// Fit diagnostics.
    pub fn fit_info(&self) -> &FitInfo {
        &self.fit
    }

    /// Held-out validation metrics, if set.
    pub fn validation(&self) -> Option<&ValidationMetrics> {
        self.validation.as_ref()
    }

    /// Stores held-out validation metrics with the model (see [`super::validate`]).
    pub fn set_validation(&mut self, metrics: Option<ValidationMetrics>) {
        self.validation = metrics;
    }

    /// Whether `x` (physical units) lies inside the normalisation box (with 1e-9 relative slack).
    pub fn in_domain(&self, x: &[f64]) -> bool {
        x.len() == self.dims()
            && x.iter().zip(&self.inputs).all(|(v, a)| {
                let z = a.normalise(*v);
                (-1e-9..=1.0 + 1e-9).contains(&z)
            })
    }

    /// An evaluator holding scratch buffers, for many evaluations without allocation.
    pub fn evaluator(&self) -> Evaluator<'_> {
        Evaluator {
            model: self,
            simd: SimdLevel::detect(),
            z: vec![0.0; self.dims()],
            zk: vec![0.0; self.dims()],
            r2: vec![0.0; self.n_centres()],
        }
    }

    /// Prediction at `x` (physical units); allocates scratch, prefer [`Self::evaluator`] or
    /// [`Self::predict_batch`] in loops.
    pub fn predict(&self, x: &[f64]) -> Result<f64> {
        self.evaluator().predict(x)
    }

    /// Predictions at many points given as `Vec`s.
    pub fn predict_many(&self, points: &[Vec<f64>]) -> Result<Vec<f64>> {
        let mut ev = self.evaluator();
        points.iter().map(|p| ev.predict(p)).collect()
    }

    /// Predictions at `out.len()` points stored row-major in `points` (`dims` values each).
    pub fn predict_batch(&self, points: &[f64], out: &mut [f64]) -> Result<()> {
        let d = self.dims();
        if points.len() != out.len() * d {
            return Err(SurrogateError::LengthMismatch {
                what: "row-major query points (outputs × inputs)",
                expected: out.len() * d,
                got: points.len(),
            });
        }
        let mut ev = self.evaluator();
        for (o, p) in out.iter_mut().zip(points.chunks_exact(d)) {
            *o = ev.predict(p)?;
        }
        Ok(())
    }

    /// The samples whose leave-one-out residual entered the LOOCV cost: all, or all but the
    /// corners of the normalised box when the fit left those out (as [`FitInfo`] records).
    fn loocv_scored(&self) -> Vec<bool> {
        let d = self.dims();
        let corner: Vec<bool> = self
            .centres
            .chunks_exact(d)
            .map(|c| c.iter().all(|v| v.abs() <= 1e-9 || (v - 1.0).abs() <= 1e-9))
            .collect();
        let non_corners = corner.iter().filter(|c| !**c).count();
        if self.fit.loocv_scored_samples == non_corners && non_corners > 0 {
            corner.iter().map(|c| !c).collect()
        } else {
            vec![true; corner.len()]
        }
    }

    fn variance(&self) -> Result<&Variance> {
        let v = self.variance.0.get_or_init(|| {
            let zk = scale_rows(&self.centres, &self.input_scales);
            Variance::new(&VarianceInput {
                z: &self.centres,
                zk: &zk,
                d: self.dims(),
                epsilon: self.epsilon,
                nugget: self.fit.nugget,
                tail: self.tail,
                weights: &self.weights,
                scored: &self.loocv_scored(),
            })
            .map(Arc::new)
        });
        v.as_deref().map_err(|reason| SurrogateError::Singular {
            epsilon: self.epsilon,
            reason: format!("predictive σ: {reason}"),
        })
    }

    /// The kriging scale of the predictive standard deviation (output units, `c·s` of
    /// [`super::variance`]): how much σ grows away from the samples beyond the local error level.
    pub fn sigma_scale(&self) -> Result<f64> {
        Ok(self.variance()?.scale())
    }

    /// The coverage factor `c` of σ: how much the σ of the error model is widened (or
    /// narrowed) so that 2σ covers 95.45 % of the leave-one-out errors ([`super::variance`]).
    pub fn sigma_coverage_factor(&self) -> Result<f64> {
        Ok(self.variance()?.coverage())
    }

    /// The leave-one-out errors `e_k = y_k − f₋ₖ(x_k)` of the samples scored by the LOOCV with
    /// the σ of that leave-one-out prediction (output units): `(centre index, e_k, σ_k)`, the
    /// evidence an outlier search weighs ([`super::variance`]).
    pub fn loo_errors_with_sigma(&self) -> Result<Vec<(usize, f64, f64)>> {
        Ok(self.variance()?.loo().to_vec())
    }

    /// An evaluator of the prediction and its standard deviation σ (output units), holding
    /// scratch buffers; builds the variance factors on first use (one `n × n` Cholesky).
    pub fn sigma_evaluator(&self) -> Result<SigmaEvaluator<'_>> {
        Ok(SigmaEvaluator {
            mean: self.evaluator(),
            variance: self.variance()?,
            k: vec![0.0; self.n_centres()],
        })
    }

    /// Prediction and its standard deviation σ at `x` (physical units), output units.
    pub fn predict_with_sigma(&self, x: &[f64]) -> Result<(f64, f64)> {
        self.sigma_evaluator()?.predict(x)
    }

    /// The kernel `φ(‖S(z_x − z_y)‖)` between two points in physical units.
    pub fn kernel_between(&self, x: &[f64], y: &[f64]) -> f64 {
        let r2: f64 = x
            .iter()
            .zip(y)
            .zip(&self.inputs)
            .zip(&self.input_scales)
            .map(|(((a, b), ax), s)| ((ax.normalise(*a) - ax.normalise(*b)) * s).powi(2))
            .sum();
        gaussian_kernel(self.epsilon, r2)
    }

    /// Reference prediction with the library `exp` and no vectorisation (for tests and the
    /// benchmark's accuracy check).
    pub fn predict_reference(&self, x: &[f64]) -> Result<f64> {
        let d = self.dims();
        check_query(x, d)?;
        let z: Vec<f64> = x
            .iter()
            .zip(&self.inputs)
            .map(|(v, a)| a.normalise(*v))
            .collect();
        let mut s = 0.0;
        for (i, w) in self.weights.iter().enumerate() {
            let c = self.centre_normalised(i);
            let r2: f64 = z
                .iter()
                .zip(c)
                .zip(&self.input_scales)
                .map(|((a, b), s)| (a * s - b * s).powi(2))
                .sum();
            s += w * gaussian_kernel(self.epsilon, r2);
        }
        Ok(s + self.tail_value(&z))
    }

    #[inline]
    fn tail_value(&self, z: &[f64]) -> f64 {
        match self.tail_coefficients.split_first() {
            None => 0.0,
            Some((c0, rest)) => c0 + rest.iter().zip(z).map(|(c, v)| c * v).sum::<f64>(),
        }
    }

    /// Prediction at normalised `z` with kernel coordinates `zk` (`s_a z_a`), using `r2`
    /// (length n) as scratch.
    #[inline]
    fn eval_normalised(&self, simd: SimdLevel, z: &[f64], zk: &[f64], r2: &mut [f64]) -> f64 {
        let s = -(self.epsilon * self.epsilon);
        let sum = kernel::rbf_sum_dispatch(simd, &self.centres_t, &self.weights, s, zk, r2);
        sum + self.tail_value(z)
    }
}

fn check_query(x: &[f64], d: usize) -> Result<()> {
    if x.len() != d {
        return Err(SurrogateError::DimensionMismatch {
            what: "query point",
            index: 0,
            expected: d,
            got: x.len(),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(SurrogateError::NonFinite {
            what: "coordinate of query point",
            index: i,
        });
    }
    Ok(())
}

fn transpose(rows: &[f64], n: usize, d: usize) -> Vec<f64> {
    let mut t = vec![0.0; n * d];
    for i in 0..n {
        for a in 0..d {
            t[a * n + i] = rows[i * d + a];
        }
    }
    t
}

/// Evaluates a model at many points without allocating per point.
#[derive(Debug, Clone)]
pub struct Evaluator<'m> {
    model: &'m RbfModel,
    simd: SimdLevel,
    z: Vec<f64>,
    zk: Vec<f64>,
    r2: Vec<f64>,
}

impl Evaluator<'_> {
    /// Prediction at `x` (physical units, one value per input); errors on a wrong length or a
    /// non-finite coordinate.
    #[inline]
    pub fn predict(&mut self, x: &[f64]) -> Result<f64> {
        check_query(x, self.model.dims())?;
        let m = self.model;
        for ((((z, zk), v), a), s) in self
            .z
            .iter_mut()
            .zip(self.zk.iter_mut())
            .zip(x)
            .zip(&m.inputs)
            .zip(&m.input_scales)
        {
            *z = a.normalise(*v);
            *zk = *z * s;
        }
        Ok(m.eval_normalised(self.simd, &self.z, &self.zk, &mut self.r2))
    }
}

/// Evaluates the prediction and its standard deviation σ at many points.
#[derive(Debug, Clone)]
pub struct SigmaEvaluator<'m> {
    mean: Evaluator<'m>,
    variance: &'m Variance,
    k: Vec<f64>,
}

impl SigmaEvaluator<'_> {
    /// `(prediction, σ)` at `x` (physical units), output units; errors as
    /// [`Evaluator::predict`].
    pub fn predict(&mut self, x: &[f64]) -> Result<(f64, f64)> {
        let value = self.kernel_vector(x)?;
        let sigma = self
            .variance
            .sigma(&mut self.k, &self.mean.z, &self.mean.zk);
        Ok((value, sigma))
    }

    /// The unit-scale kriging variance `v(x)` (dimensionless, 0 at the samples, → 1 far from
    /// them; [`super::variance`]).
    pub fn kriging_variance(&mut self, x: &[f64]) -> Result<f64> {
        self.kernel_vector(x)?;
        Ok(self.variance.unit_variance(&mut self.k, &self.mean.z))
    }

    /// `(a, v)` at `x`: the whitened kernel vector `a = L⁻¹k(x)` (`A = LLᵀ`) and the unit
    /// kriging variance `v(x)`; with them the posterior covariance of two points is
    /// `φ(x, y) − a(x)·a(y)` (simple kriging: the polynomial tail's term is left out).
    pub fn whitened_kernel(&mut self, x: &[f64]) -> Result<(Vec<f64>, f64)> {
        self.kernel_vector(x)?;
        let v = self.variance.unit_variance(&mut self.k, &self.mean.z);
        Ok((self.k.clone(), v))
    }

    /// The prediction at `x`, leaving the kernel vector `k_i = φ(‖S(z − z_i)‖)` in `self.k`
    /// and the (kernel) coordinates in the mean evaluator's buffers.
    fn kernel_vector(&mut self, x: &[f64]) -> Result<f64> {
        let value = self.mean.predict(x)?;
        let m = self.mean.model;
        let n = m.n_centres();
        let e2 = m.epsilon * m.epsilon;
        for (i, k) in self.k.iter_mut().enumerate() {
            let r2: f64 = self
                .mean
                .zk
                .iter()
                .enumerate()
                .map(|(a, v)| (v - m.centres_t[a * n + i]).powi(2))
                .sum();
            *k = (-e2 * r2).exp();
        }
        Ok(value)
    }
}

/// Validates `model` on held-out `points` (physical units) with true `values`.
pub fn validate(
    model: &RbfModel,
    points: &[Vec<f64>],
    values: &[f64],
) -> Result<ValidationMetrics> {
    check_points(points, model.dims(), "test point")?;
    check_values(values, points.len(), "test-point truth")?;
    // σ is part of the validation when the variance factors can be built.
    let Ok(mut ev) = model.sigma_evaluator() else {
        let pred = model.predict_many(points)?;
        return ValidationMetrics::from_predictions(&pred, values);
    };
    let (pred, sigma): (Vec<f64>, Vec<f64>) = points
        .iter()
        .map(|p| ev.predict(p))
        .collect::<Result<Vec<(f64, f64)>>>()?
        .into_iter()
        .unzip();
    ValidationMetrics::from_predictions(&pred, values)?.with_sigma(&pred, values, &sigma)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surrogate::spec::SolverKind;

    fn spec1d() -> ModelSpec {
        ModelSpec::from_domain(
            vec![InputAxis::new("x_m", "m", 0.0, 2.0).unwrap()],
            OutputInfo::new("y_kg", "kg"),
        )
    }

    #[test]
    fn two_point_weights_closed_form() {
        // 2×2 system [[1, g], [g, 1]] w = y, g = exp(−(ε·Δz)²): w = (y₁ − g y₂, y₂ − g y₁)/(1 − g²).
        let spec = spec1d();
        let eps = 2.0;
        let m = RbfModel::fit(
            &spec,
            &[vec![0.0], vec![1.0]],
            &[3.0, 5.0],
            &RbfParams::fixed(eps),
        )
        .unwrap();
        let g = (-(eps * 0.5f64).powi(2)).exp();
        let w0 = (3.0 - g * 5.0) / (1.0 - g * g);
        let w1 = (5.0 - g * 3.0) / (1.0 - g * g);
        assert!((m.weights()[0] - w0).abs() < 1e-12 * w0.abs());
        assert!((m.weights()[1] - w1).abs() < 1e-12 * w1.abs());
        assert_eq!(m.fit_info().solver, SolverKind::Cholesky);
        assert_eq!(m.fit_info().nugget, 0.0);
    }

    #[test]
    fn predict_fast_and_reference_agree_and_batch() {
        let spec = ModelSpec::from_domain(
            vec![
                InputAxis::new("a", "-", -1.0, 1.0).unwrap(),
                InputAxis::new("b", "-", 0.0, 10.0).unwrap(),
            ],
            OutputInfo::new("f", "-"),
        );
        let pts: Vec<Vec<f64>> = (0..37)
            .map(|i| {
                let t = i as f64 / 36.0;
                vec![(7.0 * t).sin(), 10.0 * t]
            })
            .collect();
        let vals: Vec<f64> = pts.iter().map(|p| p[0] * p[0] + 0.1 * p[1]).collect();
        let m = RbfModel::fit(&spec, &pts, &vals, &RbfParams::fixed(4.0)).unwrap();
        let q: Vec<f64> = (0..50)
            .flat_map(|i| [0.03 * i as f64 - 0.7, 0.19 * i as f64])
            .collect();
        let mut out = vec![0.0; 50];
        m.predict_batch(&q, &mut out).unwrap();
        for (k, o) in out.iter().enumerate() {
            let r = m.predict_reference(&q[2 * k..2 * k + 2]).unwrap();
            assert!((o - r).abs() <= 1e-12 * (1.0 + r.abs()), "{o} vs {r}");
        }
        assert!(m.predict_batch(&q[..3], &mut out[..2]).is_err());
        assert!(matches!(
            m.predict(&[f64::NAN, 1.0]),
            Err(SurrogateError::NonFinite { .. })
        ));
        assert!(matches!(
            m.predict(&[1.0]),
            Err(SurrogateError::DimensionMismatch { .. })
        ));
        assert!(m.in_domain(&[1.0, 0.0]));
        assert!(!m.in_domain(&[1.1, 0.0]));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let spec = spec1d();
        let p = RbfParams::fixed(1.0);
        assert!(matches!(
            RbfModel::fit(&spec, &[], &[], &p),
            Err(SurrogateError::Empty)
        ));
        assert!(matches!(
            RbfModel::fit(&spec, &[vec![0.0], vec![1.0]], &[1.0], &p),
            Err(SurrogateError::LengthMismatch { .. })
        ));
        assert!(matches!(
            RbfModel::fit(&spec, &[vec![0.0], vec![1.0]], &[1.0, f64::NAN], &p),
            Err(SurrogateError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            RbfModel::fit(&spec, &[vec![0.0], vec![0.0, 1.0]], &[1.0, 2.0], &p),
            Err(SurrogateError::DimensionMismatch { index: 1, .. })
        ));
        assert!(matches!(
            RbfModel::fit(&spec, &[vec![0.5], vec![0.5]], &[1.0, 2.0], &p),
            Err(SurrogateError::DuplicateCentres {
                first: 0,
                second: 1
            })
        ));
        assert!(matches!(
            RbfModel::fit(
                &spec,
                &[vec![0.5], vec![0.7]],
                &[1.0, 2.0],
                &RbfParams::fixed(-1.0)
            ),
            Err(SurrogateError::BadOption { .. })
        ));
        let lin = RbfParams {
            tail: PolynomialTail::Linear,
            ..RbfParams::fixed(1.0)
        };
        assert!(matches!(
            RbfModel::fit(&spec, &[vec![0.5], vec![0.7]], &[1.0, 2.0], &lin),
            Err(SurrogateError::TooFewForTail { needed: 3, .. })
        ));
        assert!(InputAxis::new("v", "m/s", 1.0, 1.0).is_err());
        assert!(InputAxis::new("v", "m/s", f64::NAN, 1.0).is_err());
        assert!(InputAxis::from_samples("v", "m/s", [1.0, 1.0]).is_err());
        assert!(PolynomialTail::from_degree(Some(2)).is_err());
    }

    #[test]
    fn nugget_only_when_needed_and_bounded_residual() {
        // Nearly coincident samples with a tiny ε: κ far above the limit → nugget.
        let spec = spec1d();
        let pts: Vec<Vec<f64>> = (0..12).map(|i| vec![i as f64 / 11.0 * 2.0]).collect();
        let vals: Vec<f64> = pts.iter().map(|p| p[0].sin()).collect();
        let well = RbfModel::fit(&spec, &pts, &vals, &RbfParams::fixed(20.0)).unwrap();
        assert_eq!(well.fit_info().nugget, 0.0);
        let ill = RbfModel::fit(&spec, &pts, &vals, &RbfParams::fixed(0.05)).unwrap();
        let lambda = ill.fit_info().nugget;
        assert!(lambda > 0.0 && lambda <= 1e-6, "nugget {lambda}");
        assert!(ill.fit_info().condition_number <= 1e12);
        for (i, (p, y)) in pts.iter().zip(&vals).enumerate() {
            let r = (ill.predict(p).unwrap() - y).abs();
            let bound = lambda * ill.weights()[i].abs();
            assert!(
                (r - bound).abs() <= 1e-6 * (1.0 + bound),
                "residual {r} vs λ|w| {bound}"
            );
        }
    }

    #[test]
    fn tails_reproduce_polynomials() {
        // With a linear tail, a linear function is reproduced exactly (weights → 0).
        let spec = ModelSpec::from_domain(
            vec![
                InputAxis::new("a", "-", 0.0, 1.0).unwrap(),
                InputAxis::new("b", "-", 0.0, 1.0).unwrap(),
            ],
            OutputInfo::new("f", "-"),
        );
        let pts: Vec<Vec<f64>> = (0..20)
            .map(|i| vec![(i as f64 * 0.618_034) % 1.0, (i as f64 * 0.414_214) % 1.0])
            .collect();
        let lin = |p: &[f64]| 2.0 + 3.0 * p[0] - p[1];
        let vals: Vec<f64> = pts.iter().map(|p| lin(p)).collect();
        let params = RbfParams {
            tail: PolynomialTail::Linear,
            ..RbfParams::fixed(3.0)
        };
        let m = RbfModel::fit(&spec, &pts, &vals, &params).unwrap();
        assert_eq!(m.fit_info().solver, SolverKind::Lu);
        let c = m.tail_coefficients();
        assert!(
            (c[0] - 2.0).abs() < 1e-9 && (c[1] - 3.0).abs() < 1e-9 && (c[2] + 1.0).abs() < 1e-9
        );
        assert!(m.fit_info().loocv_rmse < 1e-9);
        let q = [0.37, 0.81];
        assert!((m.predict(&q).unwrap() - lin(&q)).abs() < 1e-9);
        let params0 = RbfParams {
            tail: PolynomialTail::Constant,
            ..RbfParams::fixed(3.0)
        };
        let m0 = RbfModel::fit(&spec, &pts, &[4.5; 20], &params0).unwrap();
        assert!((m0.tail_coefficients()[0] - 4.5).abs() < 1e-9);
    }
}
