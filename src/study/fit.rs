//! The study surrogate (seed 001 §4.2, SPEC §3–4): a Gaussian RBF of the landing mass over the
//! MECO inputs, fitted to the design points (LHS + vertices) and validated on the held-out test
//! points.
//!
//! **One continuous output for performance and feasibility.** The fitted value is
//! `landing_mass_kg = m_dry + margin`, with the feasibility margin of SPEC §3 (m_f − m_dry where
//! the stage lands with propellant to spare, m_MECO − m0,min where it cannot): on the feasible
//! side it *is* the landing mass; on the infeasible side it continues below the dry mass by the
//! shortfall, so the field is continuous, its `m_dry` level set is the feasibility boundary, and
//! the propellant required is `m_MECO − value` on both sides (= m_MECO − m_f, or m0,min − m_dry).
//!
//! **Failed solves** (no converged main or margin problem after multistart) have no value: they
//! are not fitted, but they are kept in the model file (`failed_points`, normalised inputs), and a
//! prediction whose nearest design sample is a failed one is reported as not feasible — the
//! nearest-neighbour veto, documented in the map legends.
//!
//! **DRL's two-part design.** The parts share the vertices on their common face; those are
//! sampled once, so one surrogate over the whole domain sees no duplicate centres. The fit also
//! measures the alternative, one surrogate per part (each validated on its own part's test
//! points), and reports both test RMSEs (`FitReport::per_part_test_rmse_kg`).

use crate::config::{Config, Strategy};
use crate::surrogate::{
    validate, AnisotropicSearch, InputAxis, ModelSpec, OutputInfo, RbfModel, RbfParams, Shape,
    Surrogate, ValidationMetrics,
};
use mecomap_sampling::PointKind;

use super::{SolveRecord, StudyDesign};

/// What the fit did, for the summary and the maps.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FitReport {
    /// Strategy.
    pub strategy: Strategy,
    /// Design points fitted.
    pub fitted: usize,
    /// Design points without a value (failed solves).
    pub failed_design_points: usize,
    /// Test points with a value.
    pub test_points: usize,
    /// Chosen shape parameter ε.
    pub epsilon: f64,
    /// LOOCV RMSE, kg.
    pub loocv_rmse_kg: f64,
    /// Test RMSE, kg (NaN without test points).
    pub test_rmse_kg: f64,
    /// Largest test error, kg.
    pub test_max_error_kg: f64,
    /// Test R².
    pub test_r2: Option<f64>,
    /// Condition number of the interpolation matrix.
    pub condition_number: f64,
    /// Nugget added to the diagonal (0 when none was needed).
    pub nugget: f64,
    /// DRL only: test RMSE with one surrogate per domain part, kg.
    pub per_part_test_rmse_kg: Option<f64>,
    /// Per-input scales `s_a` of the kept model (all 1 when isotropic; input `a` has shape
    /// parameter `epsilon · s_a`).
    pub input_scales: Vec<f64>,
    /// Which fit is kept: `"isotropic"` or `"anisotropic"`.
    pub shape_kept: String,
    /// Isotropic fit: ε.
    pub isotropic_epsilon: f64,
    /// Isotropic fit: LOOCV RMSE, kg.
    pub isotropic_loocv_rmse_kg: f64,
    /// Isotropic fit: test RMSE, kg (NaN without test points).
    pub isotropic_test_rmse_kg: f64,
    /// Anisotropic fit: ε of the first input (`None` when not fitted: fixed ε or no admissible
    /// candidate).
    pub anisotropic_epsilon: Option<f64>,
    /// Anisotropic fit: per-input scales `s_a` (`s_1 = 1`).
    pub anisotropic_input_scales: Option<Vec<f64>>,
    /// Anisotropic fit: per-input shape parameters `ε s_a`.
    pub anisotropic_epsilon_per_input: Option<Vec<f64>>,
    /// Anisotropic fit: LOOCV RMSE, kg.
    pub anisotropic_loocv_rmse_kg: Option<f64>,
    /// Anisotropic fit: test RMSE, kg.
    pub anisotropic_test_rmse_kg: Option<f64>,
    /// Kriging scale of the predictive standard deviation σ of the kept fit, kg (how σ grows
    /// away from the samples; `None` when the variance factors could not be built).
    pub sigma_scale_kg: Option<f64>,
    /// Coverage factor of σ (2σ covers 95.45 % of the leave-one-out errors).
    pub sigma_coverage_factor: Option<f64>,
    /// Fraction of the test points whose error is within 1σ.
    pub test_within_1_sigma: Option<f64>,
    /// Fraction of the test points whose error is within 2σ.
    pub test_within_2_sigma: Option<f64>,
    /// Mean 2σ over the test points, kg.
    pub test_mean_2_sigma_kg: Option<f64>,
}

impl FitReport {
    /// Two lines comparing the isotropic and anisotropic fits, and which one is kept.
    pub fn shape_summary(&self) -> String {
        let iso = format!(
            "isotropic:   ε = {:.3}, LOOCV RMSE {:.3} kg, test RMSE {:.3} kg",
            self.isotropic_epsilon, self.isotropic_loocv_rmse_kg, self.isotropic_test_rmse_kg
        );
        let an = match (
            &self.anisotropic_epsilon_per_input,
            self.anisotropic_loocv_rmse_kg,
            self.anisotropic_test_rmse_kg,
        ) {
            (Some(e), Some(l), Some(t)) => {
                let e: Vec<String> = e.iter().map(|v| format!("{v:.3}")).collect();
                format!(
                    "anisotropic: ε per input = [{}], LOOCV RMSE {l:.3} kg, test RMSE {t:.3} kg",
                    e.join(", ")
                )
            }
            _ => "anisotropic: not fitted".to_string(),
        };
        format!("{iso}\n{an}\nkept: {}", self.shape_kept)
    }

    /// One line on the predictive σ and its calibration on the test points.
    pub fn sigma_summary(&self) -> String {
        let (Some(s), Some(c)) = (self.sigma_scale_kg, self.sigma_coverage_factor) else {
            return "predictive σ: not available (variance factors could not be built)".into();
        };
        match (
            self.test_within_1_sigma,
            self.test_within_2_sigma,
            self.test_mean_2_sigma_kg,
        ) {
            (Some(w1), Some(w2), Some(m2)) => format!(
                "predictive σ (kriging scale {s:.3} kg, coverage factor {c:.2}): {:.0} % of the test errors within 1σ, {:.0} % \
                 within 2σ; mean 2σ {m2:.3} kg = {:.2} × test RMSE",
                100.0 * w1,
                100.0 * w2,
                m2 / self.test_rmse_kg
            ),
            _ => format!("predictive σ (kriging scale {s:.3} kg, coverage factor {c:.2}): no test points to check it on"),
        }
    }
}

/// A fitted model with its held-out metrics.
struct Candidate {
    model: RbfModel,
    metrics: Option<ValidationMetrics>,
}

impl Candidate {
    fn new(
        model: RbfModel,
        test_pts: &[Vec<f64>],
        test_vals: &[f64],
    ) -> crate::surrogate::Result<Self> {
        let metrics = if test_pts.is_empty() {
            None
        } else {
            Some(validate(&model, test_pts, test_vals)?)
        };
        Ok(Self { model, metrics })
    }

    fn test_rmse(&self) -> f64 {
        self.metrics.as_ref().map_or(f64::NAN, |m| m.rmse)
    }

    fn loocv(&self) -> f64 {
        self.model.fit_info().loocv_rmse
    }
}

/// Errors of the study fit.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// Too few usable design points.
    #[error("{strategy}: only {n} design points have a value; at least 4 are needed to fit")]
    TooFew {
        /// Strategy.
        strategy: Strategy,
        /// Usable points.
        n: usize,
    },
    /// The surrogate rejected the data.
    #[error("{strategy}: {source}")]
    Surrogate {
        /// Strategy.
        strategy: Strategy,
        /// Cause.
        source: crate::surrogate::SurrogateError,
    },
}

fn inputs_of(design: &StudyDesign) -> Vec<InputAxis> {
    let units = ["m/s", "deg", "km"];
    design
        .domain
        .names()
        .iter()
        .zip(design.domain.bounds())
        .zip(units)
        .map(|((n, &(lo, hi)), u)| InputAxis {
            name: n.clone(),
            unit: u.to_string(),
            lo,
            hi,
        })
        .collect()
}

fn x_of(r: &SolveRecord) -> Vec<f64> {
    vec![r.velocity_m_s, r.fpa_deg, r.third]
}

/// The records the study surrogate is fitted to, in the order of its centres: design samples
/// (LHS, vertex, infill) with a computed margin.
pub fn fitted_records<'r>(
    design: &StudyDesign,
    records: &'r [SolveRecord],
) -> Vec<&'r SolveRecord> {
    records
        .iter()
        .filter(|r| is_design_record(design, r) && r.has_margin())
        .collect()
}

fn is_design_record(design: &StudyDesign, r: &SolveRecord) -> bool {
    design
        .samples
        .get(r.id)
        .map(|s| s.kind)
        .unwrap_or(PointKind::Test)
        .is_design()
}

/// Neighbours of the local linear fit of [`loo_outliers`]: twice the `1 + d` coefficients of a
/// linear model in `d = 3` inputs, plus two.
pub const OUTLIER_NEIGHBOURS_FIT: usize = 10;

/// The solved samples (design and test points with a computed margin) that sit off their
/// neighbours' trend: for each, the leave-one-out residual of a local linear fit,
/// `r_k = y_k − ℓ₋ₖ(x_k)` with `ℓ₋ₖ` the least-squares plane through its
/// [`OUTLIER_NEIGHBOURS_FIT`] nearest solved neighbours (normalised inputs), against the local
/// error scale `σ_k = 1.4826 · median_j |r_j|` over those neighbours (a robust standard
/// deviation; floored at a quarter of the same over all samples). The sample with the largest
/// `|r_k| / σ_k` above `k` is flagged and left out of every neighbourhood, and the search
/// repeats (at most n/10 flags). Returns `(id, r_k, σ_k)` of the flagged samples in the order
/// found.
///
/// Why not the surrogate's own leave-one-out errors: the interpolant through a sample 40 kg off
/// its neighbours' optimum swings, so the neighbours' leave-one-out errors grow as large as the
/// sample's own (measured in `tests/study_fit.rs`: −36 kg at the sample, +41 kg at its nearest
/// neighbour) and the sample is masked. A local plane fitted without the sample takes one
/// tenth of the offset into each neighbour's residual.
///
/// Why the test points too: they are solved by the same batch, and a test point in a worse local
/// optimum is a wrong answer of the solver like any other. Left alone it is charged to the
/// surrogate (one DRL test point 76 kg below its neighbours' trend doubles the test RMSE). The
/// detector never looks at the surrogate, so the test points stay an independent check of it.
pub fn loo_outliers(
    design: &StudyDesign,
    records: &[SolveRecord],
    k: f64,
) -> Vec<(usize, f64, f64)> {
    let fitted: Vec<&SolveRecord> = records
        .iter()
        .filter(|r| design.samples.get(r.id).is_some() && r.has_margin())
        .collect();
    let n = fitted.len();
    let m = OUTLIER_NEIGHBOURS_FIT.min(n.saturating_sub(1));
    if m < 5 {
        return Vec::new();
    }
    let x: Vec<Vec<f64>> = fitted
        .iter()
        .map(|r| design.domain.to_unit(&[r.velocity_m_s, r.fpa_deg, r.third]))
        .collect();
    let y: Vec<f64> = fitted.iter().map(|r| r.margin_kg).collect();
    // Backward stepping: the worst sample above the threshold is flagged and taken out of
    // every neighbourhood, then the residuals are recomputed, so that one outlier does not
    // drag its neighbours' planes (and flags) with it.
    let mut out: Vec<(usize, f64, f64)> = Vec::new();
    let mut excluded = vec![false; n];
    for _ in 0..n.div_ceil(10) {
        let worst = local_residuals(&x, &y, &excluded, m)
            .into_iter()
            .filter(|(i, r, sigma)| !excluded[*i] && r.abs() > k * sigma)
            .max_by(|a, b| (a.1.abs() / a.2).total_cmp(&(b.1.abs() / b.2)));
        let Some((i, r, sigma)) = worst else { break };
        excluded[i] = true;
        out.push((fitted[i].id, r, sigma));
    }
    out
}

/// Per sample `(index, r_i, σ_i)` of [`loo_outliers`], with the `excluded` samples left out of
/// every neighbourhood; `σ_i` from the neighbours' residuals computed without sample `i`, so
/// that an outlier does not inflate its own scale.
fn local_residuals(
    x: &[Vec<f64>],
    y: &[f64],
    excluded: &[bool],
    m: usize,
) -> Vec<(usize, f64, f64)> {
    let n = x.len();
    // m + 1 nearest, so that one can be dropped
    let neighbours: Vec<Vec<usize>> = (0..n)
        .map(|i| {
            let mut d: Vec<(f64, usize)> = (0..n)
                .filter(|j| *j != i && !excluded[*j])
                .map(|j| {
                    (
                        x[i].iter().zip(&x[j]).map(|(a, b)| (a - b).powi(2)).sum(),
                        j,
                    )
                })
                .collect();
            d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            d.into_iter().take(m + 1).map(|(_, j)| j).collect()
        })
        .collect();
    let residual = |j: usize, without: Option<usize>| {
        let nb: Vec<usize> = neighbours[j]
            .iter()
            .copied()
            .filter(|v| Some(*v) != without)
            .take(m)
            .collect();
        y[j] - local_plane(x, y, &nb, &x[j])
    };
    let r: Vec<f64> = (0..n).map(|i| residual(i, None)).collect();
    let robust = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        1.4826 * mecomap_sampling::normal::quantile_sorted(&v, 0.5)
    };
    let kept = (0..n)
        .filter(|i| !excluded[*i])
        .map(|i| r[i].abs())
        .collect();
    let floor = 0.25 * robust(kept) + 1e-9;
    (0..n)
        .map(|i| {
            let around = neighbours[i]
                .iter()
                .take(m)
                .map(|&j| residual(j, Some(i)).abs())
                .collect();
            (i, r[i], robust(around).max(floor))
        })
        .collect()
}

/// The least-squares plane `c₀ + Σ c_a x_a` through the points `idx`, evaluated at `at`
/// (normal equations with a 1e-12 ridge, Gaussian elimination with partial pivoting).
fn local_plane(x: &[Vec<f64>], y: &[f64], idx: &[usize], at: &[f64]) -> f64 {
    let d = at.len();
    let p = d + 1;
    let row = |j: usize| {
        std::iter::once(1.0)
            .chain(x[j].iter().copied())
            .collect::<Vec<f64>>()
    };
    let mut a = vec![vec![0.0; p + 1]; p];
    for &j in idx {
        let rj = row(j);
        for u in 0..p {
            for v in 0..p {
                a[u][v] += rj[u] * rj[v];
            }
            a[u][p] += rj[u] * y[j];
        }
    }
    for (u, r) in a.iter_mut().enumerate() {
        r[u] += 1e-12;
    }
    for c in 0..p {
        let piv = (c..p)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap_or(c);
        a.swap(c, piv);
        let pivot = a[c].clone();
        for row in a.iter_mut().skip(c + 1) {
            let f = row[c] / pivot[c];
            for (v, pv) in row.iter_mut().zip(&pivot).skip(c) {
                *v -= f * pv;
            }
        }
    }
    let mut coef = vec![0.0; p];
    for c in (0..p).rev() {
        let s: f64 = (c + 1..p).map(|v| a[c][v] * coef[v]).sum();
        coef[c] = (a[c][p] - s) / a[c][c];
    }
    coef[0] + coef[1..].iter().zip(at).map(|(c, v)| c * v).sum::<f64>()
}

/// Fit the study surrogate from the design and one record per sample.
pub fn fit_study(
    cfg: &Config,
    design: &StudyDesign,
    records: &[SolveRecord],
    params: &RbfParams,
) -> Result<(Surrogate, FitReport), FitError> {
    let strategy = design.strategy;
    let err = |source| FitError::Surrogate { strategy, source };
    let dry = cfg.vehicle.dry_mass_kg;
    let mut pts = Vec::new();
    let mut vals = Vec::new();
    let mut failed = Vec::new();
    let mut test_pts = Vec::new();
    let mut test_vals = Vec::new();
    for r in records {
        let design_point = is_design_record(design, r);
        match (design_point, r.has_margin()) {
            (true, true) => {
                pts.push(x_of(r));
                vals.push(dry + r.margin_kg);
            }
            (true, false) => failed.push(design.domain.to_unit(&x_of(r))),
            (false, true) => {
                test_pts.push(x_of(r));
                test_vals.push(dry + r.margin_kg);
            }
            (false, false) => {}
        }
    }
    if pts.len() < 4 {
        return Err(FitError::TooFew {
            strategy,
            n: pts.len(),
        });
    }
    let spec = ModelSpec::from_domain(inputs_of(design), OutputInfo::new("landing_mass_kg", "kg"));
    let iso = RbfModel::fit(&spec, &pts, &vals, params).map_err(err)?;
    let iso = Candidate::new(iso, &test_pts, &test_vals).map_err(err)?;
    // The anisotropic alternative from the isotropic optimum; without an admissible candidate
    // the isotropic fit stands.
    let aniso = match params.shape {
        Shape::Loocv(_) => RbfModel::fit_anisotropic(
            &spec,
            &pts,
            &vals,
            params,
            iso.model.epsilon(),
            &AnisotropicSearch::default(),
        )
        .ok()
        .map(|m| Candidate::new(m, &test_pts, &test_vals))
        .transpose()
        .map_err(err)?,
        Shape::Fixed(_) => None,
    };

    // DRL: the per-part alternative, for the record.
    let per_part_test_rmse_kg = if design.parts.len() > 1 && !test_pts.is_empty() {
        per_part_rmse(design, records, dry, params, &inputs_of(design)).ok()
    } else {
        None
    };

    let keep_aniso = aniso.as_ref().is_some_and(|a| a.loocv() < iso.loocv());
    let (iso_eps, iso_loocv, iso_test) = (iso.model.epsilon(), iso.loocv(), iso.test_rmse());
    let an = aniso.as_ref();
    let an_scales = an.map(|a| a.model.input_scales().to_vec());
    let an_eps = an.map(|a| a.model.epsilon());
    let an_loocv = an.map(Candidate::loocv);
    let an_test = an.map(Candidate::test_rmse);
    let kept = match aniso {
        Some(a) if keep_aniso => a,
        _ => iso,
    };
    let Candidate { mut model, metrics } = kept;
    model.set_validation(metrics.clone());
    let info = model.fit_info().clone();
    let report = FitReport {
        strategy,
        fitted: pts.len(),
        failed_design_points: failed.len(),
        test_points: test_pts.len(),
        epsilon: model.epsilon(),
        loocv_rmse_kg: info.loocv_rmse,
        test_rmse_kg: metrics.as_ref().map_or(f64::NAN, |m| m.rmse),
        test_max_error_kg: metrics.as_ref().map_or(f64::NAN, |m| m.max_abs_error),
        test_r2: metrics.as_ref().and_then(|m| m.r_squared),
        condition_number: info.condition_number,
        nugget: info.nugget,
        per_part_test_rmse_kg,
        input_scales: model.input_scales().to_vec(),
        shape_kept: if keep_aniso {
            "anisotropic"
        } else {
            "isotropic"
        }
        .to_string(),
        isotropic_epsilon: iso_eps,
        isotropic_loocv_rmse_kg: iso_loocv,
        isotropic_test_rmse_kg: iso_test,
        anisotropic_epsilon: an_eps,
        anisotropic_epsilon_per_input: an_scales
            .as_ref()
            .zip(an_eps)
            .map(|(s, e)| s.iter().map(|v| e * v).collect()),
        anisotropic_input_scales: an_scales,
        anisotropic_loocv_rmse_kg: an_loocv,
        anisotropic_test_rmse_kg: an_test,
        sigma_scale_kg: model.sigma_scale().ok(),
        sigma_coverage_factor: model.sigma_coverage_factor().ok(),
        test_within_1_sigma: metrics.as_ref().and_then(|m| m.within_1_sigma),
        test_within_2_sigma: metrics.as_ref().and_then(|m| m.within_2_sigma),
        test_mean_2_sigma_kg: metrics.as_ref().and_then(|m| m.mean_sigma).map(|s| 2.0 * s),
    };
    let mut s = Surrogate::new(model);
    let md = s.metadata_mut();
    md.insert("strategy".into(), strategy.name().into());
    md.insert("meco_mass_kg".into(), cfg.vehicle.meco_mass_kg.into());
    md.insert("dry_mass_kg".into(), dry.into());
    md.insert(
        "output_definition".into(),
        "landing_mass_kg = dry_mass_kg + feasibility margin (SPEC §3); feasible where \
         landing_mass_kg >= dry_mass_kg and the nearest design sample did not fail"
            .into(),
    );
    md.insert(
        "failed_points".into(),
        serde_json::to_value(&failed).unwrap_or_default(),
    );
    md.insert(
        "fit_report".into(),
        serde_json::to_value(&report).unwrap_or_default(),
    );
    Ok((s, report))
}

fn per_part_rmse(
    design: &StudyDesign,
    records: &[SolveRecord],
    dry: f64,
    params: &RbfParams,
    inputs: &[InputAxis],
) -> Result<f64, crate::surrogate::SurrogateError> {
    let mut sq = 0.0;
    let mut n = 0usize;
    for (p, part) in design.parts.iter().enumerate() {
        let in_part = |r: &SolveRecord| {
            design
                .samples
                .get(r.id)
                .is_some_and(|s| s.parts.contains(&p))
        };
        let mut pts = Vec::new();
        let mut vals = Vec::new();
        let mut tp = Vec::new();
        let mut tv = Vec::new();
        for r in records.iter().filter(|r| in_part(r) && r.has_margin()) {
            if design.samples[r.id].kind.is_design() {
                pts.push(x_of(r));
                vals.push(dry + r.margin_kg);
            } else {
                tp.push(x_of(r));
                tv.push(dry + r.margin_kg);
            }
        }
        if pts.len() < 4 || tp.is_empty() {
            continue;
        }
        let axes: Vec<InputAxis> = inputs
            .iter()
            .zip(part.bounds())
            .map(|(a, &(lo, hi))| InputAxis {
                lo,
                hi,
                ..a.clone()
            })
            .collect();
        let spec = ModelSpec::from_domain(axes, OutputInfo::new("landing_mass_kg", "kg"));
        let m = RbfModel::fit(&spec, &pts, &vals, params)?;
        let pred = m.predict_many(&tp)?;
        for (a, b) in pred.iter().zip(&tv) {
            sq += (a - b) * (a - b);
            n += 1;
        }
    }
    Ok(if n > 0 {
        (sq / n as f64).sqrt()
    } else {
        f64::NAN
    })
}

/// A study-surrogate prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyPrediction {
    /// Landing mass (dry + margin), kg.
    pub landing_mass_kg: f64,
    /// Propellant required, kg.
    pub propellant_kg: f64,
    /// Feasible (margin ≥ 0 and not vetoed by a failed nearest sample).
    pub feasible: bool,
    /// Inside the sampled domain.
    pub in_domain: bool,
}

/// A study metadata number, or its default.
fn metadata_or(s: &Surrogate, key: &str, default: f64) -> f64 {
    s.metadata()
        .get(key)
        .and_then(|v| v.as_f64())
        .unwrap_or(default)
}

/// The dry mass a study surrogate was fitted with (metadata `dry_mass_kg`, default 950 kg):
/// the feasibility margin is `ŷ − m_dry`.
pub fn dry_mass_of(s: &Surrogate) -> f64 {
    metadata_or(s, "dry_mass_kg", 950.0)
}

/// Evaluate a study surrogate at `x` (velocity m/s, FPA deg, downrange or altitude km).
pub fn predict_study(s: &Surrogate, x: &[f64]) -> crate::surrogate::Result<StudyPrediction> {
    let m = s.model();
    let v = m.predict(x)?;
    let dry = dry_mass_of(s);
    let meco = metadata_or(s, "meco_mass_kg", 2000.0);
    let veto = nearest_is_failed(s, x);
    Ok(StudyPrediction {
        landing_mass_kg: v,
        propellant_kg: meco - v,
        feasible: v >= dry && !veto,
        in_domain: m.in_domain(x),
    })
}

/// Whether the design sample nearest to `x` (normalised inputs) is a failed solve.
pub fn nearest_is_failed(s: &Surrogate, x: &[f64]) -> bool {
    let Some(failed) = s.metadata().get("failed_points").and_then(|v| v.as_array()) else {
        return false;
    };
    if failed.is_empty() {
        return false;
    }
    let m = s.model();
    let z: Vec<f64> = m
        .inputs()
        .iter()
        .zip(x)
        .map(|(a, &xi)| a.normalise(xi))
        .collect();
    let d2 = |c: &[f64]| {
        c.iter()
            .zip(&z)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
    };
    let best_ok = (0..m.n_centres())
        .map(|i| d2(m.centre_normalised(i)))
        .fold(f64::INFINITY, f64::min);
    let best_failed = failed
        .iter()
        .filter_map(|p| {
            let v: Option<Vec<f64>> = p
                .as_array()
                .map(|a| a.iter().filter_map(|q| q.as_f64()).collect());
            v
        })
        .map(|c| d2(&c))
        .fold(f64::INFINITY, f64::min);
    best_failed < best_ok
}
