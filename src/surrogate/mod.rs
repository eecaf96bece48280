//! Gaussian radial-basis-function (RBF) surrogate of one scalar output over a box of inputs.
//!
//! # Model (seed 001, §4.2, eqs. 6–7)
//!
//! With inputs normalised to the unit box per axis, `z_a = (x_a − lo_a) / (hi_a − lo_a)`, the
//! surrogate is
//!
//! ```text
//! f(z) = Σ_i w_i φ(‖z − z_i‖) [+ p(z)],      φ(r) = exp(−(ε r)²),
//! A w = y,   A_ij = φ(‖z_i − z_j‖)            (eq. 7; + λ δ_ij with a nugget λ, see below)
//! ```
//!
//! The seed prints `φ(r) = −e^{−c r}`; that is evidently a typo for the Gaussian (a negated
//! exponential would not be a Gaussian RBF and the paper calls it Gaussian), so this module
//! implements `exp(−(ε r)²)` (SPEC §4). `A` is symmetric positive definite for distinct centres
//! (Gaussian kernels are strictly positive definite; Fasshauer, *Meshfree Approximation Methods
//! with MATLAB*, 2007, ch. 4) and is factorised by Cholesky. With the optional polynomial tail
//! `p` of degree 0 or 1 (off by default, as in the seed) the augmented saddle-point system
//!
//! ```text
//! [ A   P ] [w]   [y]
//! [ Pᵀ  0 ] [c] = [0]          (Fasshauer 2007, ch. 6)
//! ```
//!
//! is symmetric indefinite and is solved by LU with partial pivoting.
//!
//! # Shape parameter
//!
//! ε is either fixed or chosen by leave-one-out cross-validation with Rippa's closed form
//! (S. Rippa, *Adv. Comput. Math.* 11, 193–210, 1999): `e_k = c_k / (M⁻¹)_kk`, `c = M⁻¹ [y; 0]`,
//! one factorisation per candidate ε instead of N refits ([`loocv`]); the domain's corners
//! (hypervertices) stay in the fit but out of the cost. Candidates whose 1-norm
//! condition number exceeds [`RbfParams::max_condition`] are rejected. A nugget `λ` is added to
//! the diagonal only when no candidate (or the fixed ε) is admissible without one; it is
//! reported in [`FitInfo::nugget`], and then the model reproduces its samples only to
//! `|y_i − f(z_i)| = λ |w_i|`.
//!
//! # One shape parameter per input
//!
//! [`RbfModel::fit_anisotropic`] fits `φ(‖S(z − z_i)‖)`, `S = diag(s_1..s_d)`, `s_1 = 1`: the
//! normalised coordinates are multiplied by `s_a` before every distance (centres and query
//! points alike), so the shape parameter of input `a` is `ε s_a`; `(ε, s)` minimise the same
//! Rippa LOOCV cost by a compass search in `log ε_a` from the isotropic optimum ([`aniso`]).
//! Unit scales are the isotropic model bit for bit ([`RbfModel::fit_scaled`]).
//!
//! # Use
//!
//! ```
//! use mecomap::surrogate::{validate, InputAxis, ModelSpec, OutputInfo, RbfModel, RbfParams,
//!                          Surrogate};
//! let spec = ModelSpec::from_domain(
//!     vec![InputAxis::new("velocity_m_s", "m/s", 1400.0, 2400.0)?,
//!          InputAxis::new("fpa_deg", "deg", 10.0, 50.0)?],
//!     OutputInfo::new("landing_mass_kg", "kg"),
//! );
//! let pts: Vec<Vec<f64>> = (0..30)
//!     .map(|i| vec![1400.0 + 1000.0 * ((i as f64 * 0.618) % 1.0), 10.0 + 40.0 * (i as f64 / 29.0)])
//!     .collect();
//! let mass: Vec<f64> = pts.iter().map(|p| 6000.0 - 1.5 * (p[0] - 1400.0) + 4.0 * p[1]).collect();
//! let mut model = RbfModel::fit(&spec, &pts, &mass, &RbfParams::default())?; // ε by LOOCV
//! let info = model.fit_info();
//! assert!(info.condition_number <= 1e12 && info.nugget == 0.0);
//! let metrics = validate(&model, &[vec![1900.0, 30.0]], &[6000.0 - 750.0 + 120.0])?;
//! model.set_validation(Some(metrics));
//! let json = Surrogate::new(model).to_json(); // or `.save("surrogate.json")`
//! let back = Surrogate::from_json_str(&json, "surrogate.json")?;
//! let m = back.model().predict(&[1900.0, 30.0])?;
//! assert!((m - 5370.0).abs() < 1.0);
//! # Ok::<(), mecomap::surrogate::SurrogateError>(())
//! ```
//!
//! # Layout
//! - [`spec`]: input axes, output, tail, shape choice, fit options and record, data checks;
//! - `factor` (private): the interpolation system and its factorisation;
//! - [`rbf`]: the model type, fitting, evaluation API and held-out validation;
//! - `kernel` (private): the vectorised kernel sum and its fast `exp`;
//! - [`loocv`]: Rippa's LOOCV errors and the search in log ε;
//! - [`aniso`]: one shape parameter per input, `φ(‖S(z − z_i)‖)` with `S = diag(s_a)`, by a
//!   LOOCV compass search from the isotropic optimum;
//! - `variance` (private): the predictive standard deviation σ(x) (universal-kriging variance,
//!   scale calibrated on the leave-one-out residuals);
//! - [`validation`]: held-out metrics (RMSE, max error, R², σ calibration);
//! - [`persist`]: the versioned `surrogate.json` schema (v1);
//! - [`mod@bench`]: evaluation-throughput benchmark.

pub mod aniso;
pub mod bench;
mod factor;
mod kernel;
pub mod loocv;
pub mod persist;
pub mod rbf;
pub mod spec;
pub mod validation;
mod variance;

pub use bench::{eval_throughput, ThroughputReport};
pub use loocv::{rippa_loo_errors, shape_scan, ShapeCandidate};
pub use persist::{FeasibilityModel, Surrogate, SCHEMA_NAME, SCHEMA_VERSION};
pub use rbf::{validate, Evaluator, RbfModel, SigmaEvaluator};
pub use spec::{
    AnisotropicSearch, FitInfo, InputAxis, ModelSpec, Normalisation, OutputInfo, PolynomialTail,
    RbfParams, Shape, ShapeSearch, ShapeSelection, SolverKind,
};
pub use validation::ValidationMetrics;

use std::path::PathBuf;

/// Errors of the surrogate: bad training data or options, numerical failure, bad files.
#[derive(Debug, thiserror::Error)]
pub enum SurrogateError {
    /// No samples were given.
    #[error("no samples to fit or validate")]
    Empty,
    /// The model needs at least one input axis.
    #[error("a surrogate needs at least one input axis")]
    NoInputs,
    /// A point has the wrong number of coordinates.
    #[error("{what} {index}: expected {expected} input values, got {got}")]
    DimensionMismatch {
        /// What the point is (sample, test point, query point).
        what: &'static str,
        /// Index of the offending point.
        index: usize,
        /// Number of inputs of the model.
        expected: usize,
        /// Number of values given.
        got: usize,
    },
    /// Two parallel arrays have different lengths.
    #[error("{what}: expected {expected} values, got {got}")]
    LengthMismatch {
        /// What was being compared.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A NaN or infinite value where a finite number is required.
    #[error("{what} {index} is not finite")]
    NonFinite {
        /// What the value is (e.g. "sample output", "input of sample").
        what: &'static str,
        /// Index of the offending point or value.
        index: usize,
    },
    /// An input axis with empty or non-finite bounds, or an empty name.
    #[error("input axis `{name}`: bounds [{lo}, {hi}] must be finite with lo < hi")]
    BadAxis {
        /// Axis name.
        name: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// Two samples coincide (after normalisation): the RBF matrix would be singular.
    #[error(
        "samples {first} and {second} coincide; duplicate centres make the RBF matrix singular \
         (deduplicate the samples)"
    )]
    DuplicateCentres {
        /// Index of the first sample.
        first: usize,
        /// Index of the second sample.
        second: usize,
    },
    /// An invalid option value.
    #[error("invalid option `{option}`: {reason}")]
    BadOption {
        /// Option name.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Too few samples for the polynomial tail.
    #[error(
        "{n} samples are too few for a degree-{degree} polynomial tail in {dims} dimensions \
         (need at least {needed})"
    )]
    TooFewForTail {
        /// Number of samples.
        n: usize,
        /// Tail degree.
        degree: usize,
        /// Number of inputs.
        dims: usize,
        /// Minimum number of samples.
        needed: usize,
    },
    /// The interpolation system could not be solved even with the largest nugget allowed.
    #[error("RBF system at ε = {epsilon} could not be solved: {reason}")]
    Singular {
        /// Shape parameter.
        epsilon: f64,
        /// What failed.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("cannot {action} `{path}`: {source}")]
    Io {
        /// "read" or "write".
        action: &'static str,
        /// File path.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A surrogate file is malformed, truncated, inconsistent or of an unknown version.
    #[error("`{path}` is not a valid surrogate file: {reason}")]
    InvalidFile {
        /// File path (or a name for an in-memory string).
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// Result type of the surrogate module.
pub type Result<T> = std::result::Result<T, SurrogateError>;

/// A test design over the unit square: `n` points of the R₂ sequence (Roberts' plastic-number
/// quasi-random sequence) with inputs `u`, `v` and the values of `f`.
#[cfg(test)]
pub(crate) fn test_design_2d(
    n: usize,
    f: impl Fn(&[f64]) -> f64,
) -> (ModelSpec, Vec<Vec<f64>>, Vec<f64>) {
    let spec = ModelSpec::from_domain(
        vec![
            InputAxis::new("u", "-", 0.0, 1.0).unwrap(),
            InputAxis::new("v", "-", 0.0, 1.0).unwrap(),
        ],
        OutputInfo::new("f", "-"),
    );
    let pts: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let t = i as f64 + 0.5;
            vec![(t * 0.754_877_666) % 1.0, (t * 0.569_840_291) % 1.0]
        })
        .collect();
    let vals = pts.iter().map(|p| f(p)).collect();
    (spec, pts, vals)
}
