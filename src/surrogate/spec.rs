//! What a surrogate is fitted to and how: the input axes and their normalisation to [0, 1],
//! the output, the polynomial tail, the shape-parameter choice, the fit options and the record
//! of a fit, and the checks of training and query data.

use super::{Result, SurrogateError};
use serde::{Deserialize, Serialize};

/// One input of the surrogate: its name, unit and the bounds used to normalise it to [0, 1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputAxis {
    /// Column / variable name, e.g. `velocity_m_s`.
    pub name: String,
    /// Unit, e.g. `m/s`.
    pub unit: String,
    /// Lower bound of the normalisation (maps to 0), in `unit`.
    pub lo: f64,
    /// Upper bound of the normalisation (maps to 1), in `unit`.
    pub hi: f64,
}

impl InputAxis {
    /// A new axis; fails unless `lo < hi`, both finite, and the name is non-empty.
    pub fn new(name: impl Into<String>, unit: impl Into<String>, lo: f64, hi: f64) -> Result<Self> {
        let axis = Self {
            name: name.into(),
            unit: unit.into(),
            lo,
            hi,
        };
        axis.check()?;
        Ok(axis)
    }

    /// An axis normalised by the minimum and maximum of `values` (for `fit --samples`).
    pub fn from_samples(
        name: impl Into<String>,
        unit: impl Into<String>,
        values: impl IntoIterator<Item = f64>,
    ) -> Result<Self> {
        let name = name.into();
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (i, v) in values.into_iter().enumerate() {
            if !v.is_finite() {
                return Err(SurrogateError::NonFinite {
                    what: "input value of sample",
                    index: i,
                });
            }
            lo = lo.min(v);
            hi = hi.max(v);
        }
        Self::new(name, unit, lo, hi)
    }

    /// Checks the invariants (finite bounds, `lo < hi`, non-empty name).
    pub fn check(&self) -> Result<()> {
        if self.name.is_empty()
            || !self.lo.is_finite()
            || !self.hi.is_finite()
            || self.lo >= self.hi
        {
            return Err(SurrogateError::BadAxis {
                name: self.name.clone(),
                lo: self.lo,
                hi: self.hi,
            });
        }
        Ok(())
    }

    /// Normalised coordinate `(x − lo)/(hi − lo)`.
    #[inline]
    pub fn normalise(&self, x: f64) -> f64 {
        (x - self.lo) / (self.hi - self.lo)
    }
}

/// The modelled output: name and unit (e.g. `landing_mass_kg`, `kg`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputInfo {
    /// Output name.
    pub name: String,
    /// Output unit.
    pub unit: String,
}

impl OutputInfo {
    /// A new output description.
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
        }
    }
}

/// Where the normalisation bounds of the inputs come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Normalisation {
    /// The study's domain (sampling box).
    Domain,
    /// The samples' minimum and maximum per column.
    Samples,
}

/// Optional polynomial tail added to the RBF sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolynomialTail {
    /// No tail (the seed's formulation, the default).
    #[default]
    None,
    /// Degree 0: a constant `c₀`.
    Constant,
    /// Degree 1: `c₀ + Σ c_a z_a` in normalised coordinates.
    Linear,
}

impl PolynomialTail {
    /// Number of polynomial terms in `dims` dimensions.
    pub fn n_terms(self, dims: usize) -> usize {
        match self {
            Self::None => 0,
            Self::Constant => 1,
            Self::Linear => 1 + dims,
        }
    }

    /// Polynomial degree (`None` for no tail).
    pub fn degree(self) -> Option<usize> {
        match self {
            Self::None => None,
            Self::Constant => Some(0),
            Self::Linear => Some(1),
        }
    }

    /// The tail of a given degree (`None` → no tail); errors for degrees above 1.
    pub fn from_degree(degree: Option<usize>) -> Result<Self> {
        match degree {
            None => Ok(Self::None),
            Some(0) => Ok(Self::Constant),
            Some(1) => Ok(Self::Linear),
            Some(d) => Err(SurrogateError::BadOption {
                option: "polynomial tail degree",
                reason: format!("{d} (only 0 or 1 are supported)"),
            }),
        }
    }
}

/// The search in log ε for the LOOCV-optimal shape parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShapeSearch {
    /// log₁₀ of the smallest ε of the coarse grid (normalised units).
    pub log10_eps_min: f64,
    /// log₁₀ of the largest ε of the coarse grid.
    pub log10_eps_max: f64,
    /// Number of log-spaced points of the coarse grid (≥ 2).
    pub n_grid: usize,
    /// Golden-section iterations refining the best grid point between its neighbours.
    pub refine_iterations: usize,
}

impl Default for ShapeSearch {
    /// ε from 0.1 to ~316 in steps of 0.1 decade, then 16 golden-section steps.
    fn default() -> Self {
        Self {
            log10_eps_min: -1.0,
            log10_eps_max: 2.5,
            n_grid: 36,
            refine_iterations: 16,
        }
    }
}

/// How the shape parameter is obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A fixed ε (normalised units).
    Fixed(f64),
    /// Chosen by leave-one-out cross-validation (Rippa) over a search in log ε.
    Loocv(ShapeSearch),
}

/// Fitting parameters; [`Default`] is LOOCV over [`ShapeSearch::default`], no tail,
/// `max_condition = 1e12`, `max_nugget = 1e-6`, corners left out of the LOOCV cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RbfParams {
    /// Fixed or LOOCV-chosen ε.
    pub shape: Shape,
    /// Polynomial tail (default none).
    pub tail: PolynomialTail,
    /// Largest admissible 1-norm condition number of the (augmented) system matrix; ill-
    /// conditioned candidates are rejected (search) or regularised with a nugget (fixed ε).
    pub max_condition: f64,
    /// Largest nugget `λ` (added to the unit diagonal of `A`) tried before giving up.
    pub max_nugget: f64,
    /// Leave the samples at a corner of the normalised box (the design's hypervertices) out
    /// of the LOOCV cost, while keeping them in the fit (default true). Leaving a corner out
    /// makes its prediction an extrapolation beyond the hull of the other samples, which the
    /// fitted surrogate never has to do; those errors dominate the cost and bias ε toward
    /// flat kernels (see the module docs of [`super::loocv`]).
    pub exclude_corners_from_loocv: bool,
    /// In the LOOCV search, give ill-conditioned candidates the smallest admissible nugget
    /// instead of rejecting them (default false: a nugget only when no candidate is admissible
    /// without one). Flat, regularised kernels can then win when they cross-validate better.
    pub regularise_ill_conditioned: bool,
}

impl Default for RbfParams {
    fn default() -> Self {
        Self {
            shape: Shape::Loocv(ShapeSearch::default()),
            tail: PolynomialTail::None,
            max_condition: 1e12,
            max_nugget: 1e-6,
            exclude_corners_from_loocv: true,
            regularise_ill_conditioned: false,
        }
    }
}

impl RbfParams {
    /// Parameters with a fixed ε and the other defaults.
    pub fn fixed(epsilon: f64) -> Self {
        Self {
            shape: Shape::Fixed(epsilon),
            ..Self::default()
        }
    }

    /// Checks the parameter values.
    pub fn check(&self) -> Result<()> {
        let bad = |option, reason: String| Err(SurrogateError::BadOption { option, reason });
        match &self.shape {
            Shape::Fixed(e) => {
                if !(e.is_finite() && *e > 0.0) {
                    return bad("shape", format!("ε = {e} must be finite and > 0"));
                }
            }
            Shape::Loocv(s) => {
                if !(s.log10_eps_min.is_finite()
                    && s.log10_eps_max.is_finite()
                    && s.log10_eps_min < s.log10_eps_max)
                {
                    return bad(
                        "shape search",
                        format!(
                            "log10 ε range [{}, {}] must be finite and increasing",
                            s.log10_eps_min, s.log10_eps_max
                        ),
                    );
                }
                if s.n_grid < 2 {
                    return bad("shape search", format!("n_grid = {} must be ≥ 2", s.n_grid));
                }
            }
        }
        if !(self.max_condition.is_finite() && self.max_condition > 1.0) {
            return bad(
                "max_condition",
                format!("{} must be finite and > 1", self.max_condition),
            );
        }
        if !(self.max_nugget.is_finite() && self.max_nugget >= 0.0) {
            return bad(
                "max_nugget",
                format!("{} must be finite and ≥ 0", self.max_nugget),
            );
        }
        Ok(())
    }
}

/// The LOOCV search for one shape parameter per input ([`super::aniso`]) over
/// `δ_a = log₁₀(ε s_a / ε*)` from the isotropic optimum `ε*`: a log grid (the product grid,
/// or a cyclic coordinate scan when that is too large), then Nelder–Mead and a compass search
/// from the best grid points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnisotropicSearch {
    /// Grid step, in decades of ε_a.
    pub scan_step_decades: f64,
    /// Grid points on each side of the start (product grid) or of the current value
    /// (coordinate scan).
    pub scan_points_per_side: usize,
    /// Largest number of sweeps of the coordinate scan.
    pub max_sweeps: usize,
    /// Number of best grid points each refined by Nelder–Mead and the compass search.
    pub local_starts: usize,
    /// Nelder–Mead and the compass search stop below this step (decades).
    pub min_step_decades: f64,
    /// The search stops after this many LOOCV evaluations (factorisations).
    pub max_evaluations: usize,
}

impl Default for AnisotropicSearch {
    /// A grid of ±1 decade per input in 0.5-decade steps (at most 4 sweeps when scanned per
    /// coordinate), 3 local refinements with steps down to 0.01 decade (ε_a within about
    /// 2 %), at most 400 evaluations.
    fn default() -> Self {
        Self {
            scan_step_decades: 0.5,
            scan_points_per_side: 2,
            max_sweeps: 4,
            local_starts: 3,
            min_step_decades: 0.01,
            max_evaluations: 400,
        }
    }
}

impl AnisotropicSearch {
    /// Checks the option values.
    pub fn check(&self) -> Result<()> {
        let ok = self.scan_step_decades.is_finite()
            && self.min_step_decades.is_finite()
            && self.min_step_decades > 0.0
            && self.scan_step_decades >= self.min_step_decades
            && self.max_evaluations >= 1;
        if ok {
            Ok(())
        } else {
            Err(SurrogateError::BadOption {
                option: "anisotropic search",
                reason: format!(
                    "steps {} → {} decades must be finite with scan step ≥ min step > 0, and \
                     max_evaluations = {} ≥ 1",
                    self.scan_step_decades, self.min_step_decades, self.max_evaluations
                ),
            })
        }
    }
}

/// Checks per-input scales: one per input, each finite and > 0.
pub(crate) fn check_scales(scales: &[f64], dims: usize) -> std::result::Result<(), String> {
    if scales.len() != dims {
        return Err(format!(
            "{} input scales for {dims} inputs (one per input)",
            scales.len()
        ));
    }
    if let Some(i) = scales.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(format!(
            "input scale {i} = {} must be finite and > 0",
            scales[i]
        ));
    }
    Ok(())
}

/// How ε was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeSelection {
    /// Given by the user.
    Fixed,
    /// Chosen by LOOCV.
    Loocv,
    /// ε and the per-input scales chosen by LOOCV ([`super::aniso`]).
    LoocvAnisotropic,
}

/// Factorisation used for the weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// Cholesky `L Lᵀ` of the SPD kernel matrix (no tail).
    Cholesky,
    /// LU with partial pivoting of the augmented (indefinite) system (with a tail).
    Lu,
}

/// Diagnostics of a fit, saved with the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitInfo {
    /// How ε was obtained.
    pub shape_selection: ShapeSelection,
    /// Nugget `λ` added to the diagonal of `A` (0 unless the system was ill-conditioned).
    pub nugget: f64,
    /// 1-norm condition number of the final (augmented) system matrix.
    pub condition_number: f64,
    /// Factorisation used.
    pub solver: SolverKind,
    /// Root-mean-square of Rippa's leave-one-out errors, in output units.
    pub loocv_rmse: f64,
    /// Largest absolute leave-one-out error, in output units.
    pub loocv_max_abs_error: f64,
    /// Number of samples whose leave-one-out error enters the two figures above (all samples
    /// but the domain's corners, see [`RbfParams::exclude_corners_from_loocv`]).
    pub loocv_scored_samples: usize,
    /// Number of ε candidates evaluated (1 for a fixed ε).
    pub candidates_evaluated: usize,
    /// Number of candidates rejected as ill-conditioned or not factorisable.
    pub candidates_rejected: usize,
}

/// What the caller fits: the input axes (with normalisation bounds) and the output.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSpec {
    /// Input axes in the column order of the points.
    pub inputs: Vec<InputAxis>,
    /// Output description.
    pub output: OutputInfo,
    /// Where the bounds come from (recorded in the model).
    pub normalisation: Normalisation,
}

impl ModelSpec {
    /// Inputs normalised by the study's domain (`inputs` carry the domain bounds).
    pub fn from_domain(inputs: Vec<InputAxis>, output: OutputInfo) -> Self {
        Self {
            inputs,
            output,
            normalisation: Normalisation::Domain,
        }
    }

    /// Inputs normalised by the samples' min and max per column; `names_units` gives
    /// `(name, unit)` per column of `points`.
    pub fn from_samples(
        names_units: &[(&str, &str)],
        output: OutputInfo,
        points: &[Vec<f64>],
    ) -> Result<Self> {
        check_points(points, names_units.len(), "sample")?;
        let inputs = names_units
            .iter()
            .enumerate()
            .map(|(a, (name, unit))| {
                InputAxis::from_samples(*name, *unit, points.iter().map(|p| p[a]))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            inputs,
            output,
            normalisation: Normalisation::Samples,
        })
    }

    /// Checks the axes.
    pub fn check(&self) -> Result<()> {
        if self.inputs.is_empty() {
            return Err(SurrogateError::NoInputs);
        }
        for a in &self.inputs {
            a.check()?;
        }
        Ok(())
    }
}

/// Checks that `points` is non-empty, each of length `dims`, all finite.
pub(crate) fn check_points(points: &[Vec<f64>], dims: usize, what: &'static str) -> Result<()> {
    if points.is_empty() {
        return Err(SurrogateError::Empty);
    }
    for (i, p) in points.iter().enumerate() {
        if p.len() != dims {
            return Err(SurrogateError::DimensionMismatch {
                what,
                index: i,
                expected: dims,
                got: p.len(),
            });
        }
        if p.iter().any(|v| !v.is_finite()) {
            return Err(SurrogateError::NonFinite {
                what: match what {
                    "sample" => "input of sample",
                    "test point" => "input of test point",
                    _ => "input of point",
                },
                index: i,
            });
        }
    }
    Ok(())
}

/// Checks that `values` has `n` finite entries.
pub(crate) fn check_values(values: &[f64], n: usize, what: &'static str) -> Result<()> {
    if values.len() != n {
        return Err(SurrogateError::LengthMismatch {
            what,
            expected: n,
            got: values.len(),
        });
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(SurrogateError::NonFinite { what, index: i });
    }
    Ok(())
}
