//! Leave-one-out cross-validation (LOOCV) of the RBF interpolant and the search for ε.
//!
//! Rippa's closed form (S. Rippa, "An algorithm for selecting a good value for the parameter c
//! in radial basis function interpolation", *Adv. Comput. Math.* 11, 193–210, 1999; Fasshauer
//! 2007, §17.1): for the symmetric system `M c = [y; 0]` (`M = A` without a tail, the augmented
//! matrix with one), the error of the interpolant built without sample k, at sample k, is
//!
//! ```text
//! e_k = y_k − f⁽ᵏ⁾(z_k) = c_k / (M⁻¹)_kk ,     k = 1..N,
//! ```
//!
//! so one factorisation per ε gives all N leave-one-out errors. The cost function is
//! `RMSE(ε) = sqrt(Σ e_k² / N)`.
//!
//! Cost: the RMSE is taken over the samples that are not at a corner of the normalised box
//! (all samples still enter the fit). The design's hypervertices are such corners; leaving one
//! out makes its prediction an extrapolation beyond the hull of the other samples, which the
//! fitted surrogate never has to do. Those errors dominate the cost and pull ε toward flat
//! kernels: on 30 seeded designs of 100 LHS points + 8 vertices of a smooth 3-D field, the
//! held-out RMSE of the LOOCV choice was at most 1.21 × that of the best interpolating fixed ε
//! with the corners left out of the cost, and up to 2.0 × with them in.
//! ([`RbfParams::exclude_corners_from_loocv`] switches this off.)
//!
//! Search: a log-spaced grid of ε (default 10⁻¹ … 10^2.5, 0.1 decade), candidates with a
//! 1-norm condition number above the limit (or failing Cholesky) rejected; then golden-section
//! refinement in log ε between the neighbours of the best admissible grid point. If no grid
//! point is admissible without a nugget, the grid is repeated with the smallest admissible
//! nugget per ε (see [`super::rbf`]) and that nugget is reported. With
//! [`RbfParams::regularise_ill_conditioned`] the ill-conditioned candidates are regularised in
//! the first pass instead of rejected.

use super::factor::{factorise, factorise_with_nugget, Factorised, Prepared};
use super::spec::{ModelSpec, PolynomialTail, RbfParams, ShapeSearch};
use super::{Result, SurrogateError};
use serde::{Deserialize, Serialize};

/// One ε of a LOOCV scan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeCandidate {
    /// Shape parameter (normalised units).
    pub epsilon: f64,
    /// LOOCV RMSE in output units (`None` if rejected).
    pub loocv_rmse: Option<f64>,
    /// 1-norm condition number (`None` if the factorisation failed or was rejected).
    pub condition_number: Option<f64>,
    /// Why the candidate was rejected (`None` if admissible).
    pub rejected: Option<String>,
}

/// Rippa's leave-one-out errors `e_k = y_k − f⁽ᵏ⁾(z_k)` at a given ε, tail and nugget (no
/// condition limit), in output units, one per sample.
pub fn rippa_loo_errors(
    spec: &ModelSpec,
    points: &[Vec<f64>],
    values: &[f64],
    epsilon: f64,
    tail: PolynomialTail,
    nugget: f64,
) -> Result<Vec<f64>> {
    if !(epsilon.is_finite() && epsilon > 0.0) {
        return Err(SurrogateError::BadOption {
            option: "shape",
            reason: format!("ε = {epsilon} must be finite and > 0"),
        });
    }
    if !(nugget.is_finite() && nugget >= 0.0) {
        return Err(SurrogateError::BadOption {
            option: "nugget",
            reason: format!("{nugget} must be finite and ≥ 0"),
        });
    }
    let data = Prepared::new(spec, points, values, tail, false)?;
    let f = factorise(&data, epsilon, nugget, f64::INFINITY)
        .map_err(|reason| SurrogateError::Singular { epsilon, reason })?;
    Ok(f.loo_errors())
}

/// The LOOCV curve over given ε values (no nugget), with the cost of [`super::RbfModel::fit`]
/// (`params.tail`, `params.max_condition`, `params.exclude_corners_from_loocv`), for
/// diagnostics and plots.
pub fn shape_scan(
    spec: &ModelSpec,
    points: &[Vec<f64>],
    values: &[f64],
    epsilons: &[f64],
    params: &RbfParams,
) -> Result<Vec<ShapeCandidate>> {
    params.check()?;
    let data = Prepared::new(
        spec,
        points,
        values,
        params.tail,
        params.exclude_corners_from_loocv,
    )?;
    Ok(epsilons
        .iter()
        .map(|&e| {
            let r = factorise(&data, e, 0.0, params.max_condition);
            candidate(e, r, &data.scored)
        })
        .collect())
}

fn candidate(
    epsilon: f64,
    r: std::result::Result<Factorised, String>,
    scored: &[bool],
) -> ShapeCandidate {
    match r {
        Ok(f) => ShapeCandidate {
            epsilon,
            loocv_rmse: Some(f.loo_summary(scored).0),
            condition_number: Some(f.condition),
            rejected: None,
        },
        Err(e) => ShapeCandidate {
            epsilon,
            loocv_rmse: None,
            condition_number: None,
            rejected: Some(e),
        },
    }
}

/// Outcome of the search.
pub(crate) struct SearchOutcome {
    pub best: Factorised,
    pub evaluated: usize,
    pub rejected: usize,
}

/// Grid search in log ε plus golden-section refinement (see the module docs).
pub(crate) fn search(
    data: &Prepared,
    s: &ShapeSearch,
    params: &RbfParams,
) -> Result<SearchOutcome> {
    let grid: Vec<f64> = (0..s.n_grid)
        .map(|i| {
            s.log10_eps_min + (s.log10_eps_max - s.log10_eps_min) * i as f64 / (s.n_grid - 1) as f64
        })
        .collect();
    let mut evaluated = 0usize;
    let mut rejected = 0usize;
    // Pass 1 without a nugget; pass 2 (only if nothing was admissible) with the smallest
    // admissible nugget per ε. With `regularise_ill_conditioned`, pass 1 already regularises.
    let passes: &[bool] = if params.regularise_ill_conditioned {
        &[true]
    } else {
        &[false, true]
    };
    for &with_nugget in passes {
        let eval = |log_e: f64, ev: &mut usize, rej: &mut usize| -> Option<Factorised> {
            let e = 10f64.powf(log_e);
            *ev += 1;
            let r = if with_nugget {
                factorise_with_nugget(data, e, params)
            } else {
                factorise(data, e, 0.0, params.max_condition)
            };
            match r {
                Ok(f) => Some(f),
                Err(_) => {
                    *rej += 1;
                    None
                }
            }
        };
        let results: Vec<Option<Factorised>> = grid
            .iter()
            .map(|&g| eval(g, &mut evaluated, &mut rejected))
            .collect();
        let score = |f: &Factorised| f.loo_summary(&data.scored).0;
        let best_idx = results
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.as_ref().map(|f| (i, score(f))))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i);
        let Some(bi) = best_idx else {
            continue;
        };
        let mut best = results[bi].clone().expect("admissible");
        let mut best_score = score(&best);
        // Golden-section refinement between the grid neighbours of the best point.
        let mut lo = grid[bi.saturating_sub(1)];
        let mut hi = grid[(bi + 1).min(grid.len() - 1)];
        if s.refine_iterations > 0 && hi > lo {
            let invphi = (5f64.sqrt() - 1.0) / 2.0;
            let mut x1 = hi - invphi * (hi - lo);
            let mut x2 = lo + invphi * (hi - lo);
            let mut f1 = eval(x1, &mut evaluated, &mut rejected);
            let mut f2 = eval(x2, &mut evaluated, &mut rejected);
            let sc = |f: &Option<Factorised>| f.as_ref().map_or(f64::INFINITY, score);
            for it in 0..s.refine_iterations {
                for f in [&f1, &f2].into_iter().flatten() {
                    if score(f) < best_score {
                        best_score = score(f);
                        best = f.clone();
                    }
                }
                if it + 1 == s.refine_iterations {
                    break;
                }
                if sc(&f1) <= sc(&f2) {
                    hi = x2;
                    x2 = x1;
                    f2 = f1;
                    x1 = hi - invphi * (hi - lo);
                    f1 = eval(x1, &mut evaluated, &mut rejected);
                } else {
                    lo = x1;
                    x1 = x2;
                    f1 = f2;
                    x2 = lo + invphi * (hi - lo);
                    f2 = eval(x2, &mut evaluated, &mut rejected);
                }
            }
        }
        return Ok(SearchOutcome {
            best,
            evaluated,
            rejected,
        });
    }
    Err(SurrogateError::Singular {
        epsilon: 10f64.powf(s.log10_eps_max),
        reason: format!(
            "no admissible ε in [1e{}, 1e{}] (condition ≤ {:.1e}, nugget ≤ {:.1e})",
            s.log10_eps_min, s.log10_eps_max, params.max_condition, params.max_nugget
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surrogate::rbf::RbfModel;
    use crate::surrogate::spec::{InputAxis, OutputInfo, Shape, ShapeSelection};

    fn data() -> (ModelSpec, Vec<Vec<f64>>, Vec<f64>) {
        crate::surrogate::test_design_2d(30, |p| (2.0 * p[0]).sin() + p[1] * p[1])
    }

    #[test]
    fn rippa_matches_brute_force_with_linear_tail() {
        // Reference: N refits without sample k (same normalisation), error y_k − f⁽ᵏ⁾(z_k).
        // Tolerance 1e-7 relative to max |e| (condition ~1e6 at ε = 3).
        let (spec, pts, vals) = data();
        let tail = PolynomialTail::Linear;
        let eps = 3.0;
        let e = rippa_loo_errors(&spec, &pts, &vals, eps, tail, 0.0).unwrap();
        let scale = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let params = RbfParams {
            tail,
            ..RbfParams::fixed(eps)
        };
        for (k, ek) in e.iter().enumerate() {
            let mut p = pts.clone();
            let mut v = vals.clone();
            let xk = p.remove(k);
            let yk = v.remove(k);
            let m = RbfModel::fit(&spec, &p, &v, &params).unwrap();
            assert_eq!(m.fit_info().nugget, 0.0);
            let bf = yk - m.predict(&xk).unwrap();
            assert!((bf - ek).abs() <= 1e-7 * scale, "k={k}: {bf} vs {ek}");
        }
    }

    #[test]
    fn search_finds_scan_minimum() {
        let (spec, pts, vals) = data();
        let params = RbfParams::default();
        let m = RbfModel::fit(&spec, &pts, &vals, &params).unwrap();
        assert_eq!(m.fit_info().shape_selection, ShapeSelection::Loocv);
        let Shape::Loocv(s) = &params.shape else {
            unreachable!()
        };
        let eps: Vec<f64> = (0..=140)
            .map(|i| 10f64.powf(s.log10_eps_min + 0.025 * i as f64))
            .collect();
        let scan = shape_scan(&spec, &pts, &vals, &eps, &params).unwrap();
        let best = scan
            .iter()
            .filter_map(|c| c.loocv_rmse)
            .fold(f64::INFINITY, f64::min);
        // The search (grid + golden section) should be at least as good as a 4× finer grid,
        // up to a few percent (local refinement may pick a neighbouring basin's edge).
        assert!(
            m.fit_info().loocv_rmse <= 1.05 * best,
            "{} vs {best}",
            m.fit_info().loocv_rmse
        );
        assert!(m.fit_info().condition_number <= 1e12);
        assert!(
            scan.iter().any(|c| c.rejected.is_some()),
            "small ε must be rejected"
        );
    }

    #[test]
    fn corners_are_left_out_of_the_cost_only() {
        let spec = ModelSpec::from_domain(
            vec![InputAxis::new("x", "-", 0.0, 1.0).unwrap()],
            OutputInfo::new("f", "-"),
        );
        let pts: Vec<Vec<f64>> = (0..9).map(|i| vec![i as f64 / 8.0]).collect();
        let vals: Vec<f64> = pts.iter().map(|p| (3.0 * p[0]).exp()).collect();
        let on = RbfModel::fit(&spec, &pts, &vals, &RbfParams::fixed(4.0)).unwrap();
        let off_params = RbfParams {
            exclude_corners_from_loocv: false,
            ..RbfParams::fixed(4.0)
        };
        let off = RbfModel::fit(&spec, &pts, &vals, &off_params).unwrap();
        assert_eq!(on.fit_info().loocv_scored_samples, 7);
        assert_eq!(off.fit_info().loocv_scored_samples, 9);
        assert_eq!(on.weights(), off.weights(), "the fit itself is unchanged");
        // Reference: the RMSE of Rippa's errors over the interior samples, computed here.
        let e = rippa_loo_errors(&spec, &pts, &vals, 4.0, PolynomialTail::None, 0.0).unwrap();
        let interior = (e[1..8].iter().map(|v| v * v).sum::<f64>() / 7.0).sqrt();
        assert!((on.fit_info().loocv_rmse - interior).abs() <= 1e-12 * interior);
        // Only corners: every sample is scored.
        let two = RbfModel::fit(
            &spec,
            &[vec![0.0], vec![1.0]],
            &[1.0, 2.0],
            &RbfParams::fixed(1.0),
        )
        .unwrap();
        assert_eq!(two.fit_info().loocv_scored_samples, 2);
    }
}
