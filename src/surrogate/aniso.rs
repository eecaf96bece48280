//! One shape parameter per input, chosen by leave-one-out cross-validation.
//!
//! Kernel: `φ(‖S(z − z_i)‖) = exp(−Σ_a (ε s_a (z_a − z_ia))²)`, `S = diag(s_1..s_d)`, `s_a > 0`,
//! on the normalised inputs `z` — the Gaussian with one length scale per input (the
//! "automatic relevance determination" kernel of Gaussian-process regression, C. E. Rasmussen &
//! C. K. I. Williams, *Gaussian Processes for Machine Learning*, 2006, §5.1; for RBF
//! interpolation Fasshauer 2007, §2.2, anisotropic Gaussians). It is the isotropic Gaussian
//! in the kernel coordinates `s_a z_a`, so it stays strictly positive definite and the system,
//! its factorisation and Rippa's LOOCV errors ([`super::loocv`]) carry over unchanged; the
//! coordinates are scaled before every distance, for centres and query points alike, and unit
//! scales are the isotropic model bit for bit. The polynomial tail stays in `z`.
//!
//! Search: minimise Rippa's LOOCV RMSE (same cost and scored samples as the isotropic search)
//! over `δ_a = log₁₀(ε_a / ε*)`, `ε_a = ε s_a`, from `δ = 0` at the isotropic optimum `ε*`.
//! The cost has several basins (on the DRL study of `results/paper` at least three, with LOOCV
//! RMSEs of about 5.1, 5.3 and 7.4 kg), so the search starts globally and ends locally:
//! 1. a log grid `δ_a ∈ {k g : k = −m..m}` for every input (`g` =
//!    [`AnisotropicSearch::scan_step_decades`], `m` =
//!    [`AnisotropicSearch::scan_points_per_side`]; by default ±1 decade in 0.5-decade steps,
//!    125 points in 3-D): the full product grid if it takes at most half of
//!    [`AnisotropicSearch::max_evaluations`], else a cyclic coordinate scan (for each input in
//!    turn `δ_a` at the current value `± k g`, the best point of each line kept, sweeps
//!    repeated until one changes nothing, at most [`AnisotropicSearch::max_sweeps`]);
//! 2. from each of the [`AnisotropicSearch::local_starts`] best grid points (the end point of
//!    the coordinate scan), Nelder–Mead (J. A. Nelder & R. Mead, *Comput. J.* 7, 308–313,
//!    1965) from the simplex `δ, δ + (g/2) e_a` until the simplex is smaller than
//!    [`AnisotropicSearch::min_step_decades`] in every coordinate, then a compass (coordinate
//!    pattern) search (T. G. Kolda, R. M. Lewis & V. Torczon, *SIAM Review* 45, 385–482, 2003)
//!    from the best point so far: for each input in turn a step `+h`, else `−h`, in `δ_a`,
//!    repeated while the cost decreases, `h` halved after a sweep without improvement, from
//!    `g/8` down to the minimum step.
//!
//! All steps are deterministic; the search stops after [`AnisotropicSearch::max_evaluations`]
//! factorisations and returns the best admissible point evaluated, so its cost is at most that
//! of the isotropic optimum when that is admissible. Every `ε_a` stays inside the isotropic
//! search range (default 10⁻¹ … 10^2.5). Candidates are admitted as in the isotropic search: a
//! 1-norm condition number above [`RbfParams::max_condition`] (or a failed factorisation)
//! rejects a candidate, unless the start point itself needs a nugget or
//! [`RbfParams::regularise_ill_conditioned`] is set, in which case every candidate gets the
//! smallest admissible nugget. The model keeps `ε = ε_1` and `s_a = ε_a / ε_1`, so `s_1 = 1`.

use super::factor::{factorise, factorise_with_nugget, Factorised, Prepared};
use super::spec::{AnisotropicSearch, RbfParams, Shape, ShapeSearch};
use super::{Result, SurrogateError};

/// Outcome of the anisotropic search.
pub(crate) struct AnisoOutcome {
    /// Factorisation at the best `(ε, s)`.
    pub best: Factorised,
    /// Per-input scales of the best point (`s_1 = 1`).
    pub scales: Vec<f64>,
    /// Factorisations evaluated.
    pub evaluated: usize,
    /// Candidates rejected (ill-conditioned or not factorisable).
    pub rejected: usize,
}

/// ε and the scales of the point `δ` (decades relative to `start`): `ε = start · 10^δ_1`,
/// `s_a = 10^(δ_a − δ_1)`.
fn shape_of(start: f64, delta: &[f64]) -> (f64, Vec<f64>) {
    let eps = start * 10f64.powf(delta[0]);
    let scales = delta.iter().map(|d| 10f64.powf(d - delta[0])).collect();
    (eps, scales)
}

struct Scorer<'a> {
    data: &'a mut Prepared,
    params: &'a RbfParams,
    start: f64,
    /// Bounds of every `δ_a`.
    lo: f64,
    hi: f64,
    with_nugget: bool,
    evaluated: usize,
    rejected: usize,
    budget: usize,
    /// Best admissible point so far: `(δ, factorisation, cost)`.
    best: Option<(Vec<f64>, Factorised, f64)>,
}

impl Scorer<'_> {
    /// LOOCV RMSE at `δ` (clamped to the bounds), `+∞` if inadmissible or if the budget is
    /// spent (then nothing is evaluated); records the best point.
    fn cost(&mut self, delta: &[f64]) -> f64 {
        if self.exhausted() {
            return f64::INFINITY;
        }
        let delta: Vec<f64> = delta.iter().map(|d| d.clamp(self.lo, self.hi)).collect();
        let (eps, scales) = shape_of(self.start, &delta);
        self.data.set_scales(&scales);
        self.evaluated += 1;
        let r = if self.with_nugget {
            factorise_with_nugget(self.data, eps, self.params)
        } else {
            factorise(self.data, eps, 0.0, self.params.max_condition)
        };
        let Ok(f) = r else {
            self.rejected += 1;
            return f64::INFINITY;
        };
        let cost = f.loo_summary(&self.data.scored).0;
        if self.best.as_ref().is_none_or(|b| cost < b.2) {
            self.best = Some((delta, f, cost));
        }
        cost
    }

    fn exhausted(&self) -> bool {
        self.evaluated >= self.budget
    }
}

/// Nelder–Mead in `δ` from the simplex `x0, x0 + h e_a` (reflection 1, expansion 2,
/// contraction ½, shrink ½; J. A. Nelder & R. Mead, *Comput. J.* 7, 308–313, 1965), until the
/// simplex is smaller than `min_step` in every coordinate or the budget is spent.
fn nelder_mead(sc: &mut Scorer<'_>, x0: &[f64], h: f64, min_step: f64) {
    let d = x0.len();
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(d + 1);
    simplex.push((x0.to_vec(), sc.cost(x0)));
    for a in 0..d {
        let mut x = x0.to_vec();
        x[a] = (x[a] + h).min(sc.hi);
        if x[a] == x0[a] {
            x[a] = (x0[a] - h).max(sc.lo);
        }
        let f = sc.cost(&x);
        simplex.push((x, f));
    }
    let (lo, hi) = (sc.lo, sc.hi);
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p + t * (q - p)).clamp(lo, hi))
            .collect()
    };
    while !sc.exhausted() {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let size = simplex[1..]
            .iter()
            .flat_map(|(x, _)| x.iter().zip(&simplex[0].0).map(|(p, q)| (p - q).abs()))
            .fold(0.0, f64::max);
        if size < min_step {
            break;
        }
        let centroid: Vec<f64> = (0..d)
            .map(|a| simplex[..d].iter().map(|(x, _)| x[a]).sum::<f64>() / d as f64)
            .collect();
        let (worst, f_worst) = simplex[d].clone();
        let xr = lerp(&centroid, &worst, -1.0);
        let fr = sc.cost(&xr);
        if fr < simplex[0].1 {
            let xe = lerp(&centroid, &worst, -2.0);
            let fe = sc.cost(&xe);
            simplex[d] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[d - 1].1 {
            simplex[d] = (xr, fr);
        } else {
            let (xc, fc) = if fr < f_worst {
                let x = lerp(&centroid, &xr, 0.5);
                let f = sc.cost(&x);
                (x, f)
            } else {
                let x = lerp(&centroid, &worst, 0.5);
                let f = sc.cost(&x);
                (x, f)
            };
            if fc < fr.min(f_worst) {
                simplex[d] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for v in simplex.iter_mut().skip(1) {
                    if sc.exhausted() {
                        break;
                    }
                    v.0 = lerp(&best, &v.0, 0.5);
                    v.1 = sc.cost(&v.0);
                }
            }
        }
    }
}

/// Cyclic coordinate scan from `x0`: for each input in turn, `δ_a` on the grid
/// `δ_a + k g`, `k = ±1..±m`; the best point of each line is kept; sweeps repeat until one
/// changes nothing (at most `max_sweeps`). Returns the end point.
fn coordinate_scan(sc: &mut Scorer<'_>, x0: &[f64], g: f64, m: usize, max_sweeps: usize) {
    let mut x = x0.to_vec();
    let mut fx = sc.cost(&x);
    for _ in 0..max_sweeps {
        let mut changed = false;
        for a in 0..x.len() {
            let centre = x[a];
            for k in (1..=m).flat_map(|k| [k as f64, -(k as f64)]) {
                let v = (centre + k * g).clamp(sc.lo, sc.hi);
                if v == centre || sc.exhausted() {
                    continue;
                }
                let mut t = x.clone();
                t[a] = v;
                let ft = sc.cost(&t);
                if ft < fx {
                    (x, fx) = (t, ft);
                    changed = true;
                }
            }
        }
        if !changed || sc.exhausted() {
            break;
        }
    }
}

/// The product grid `δ_a ∈ {k g : k = −m..m}` (all inputs), each point with its cost, sorted
/// by cost (ties keep grid order).
fn product_grid(sc: &mut Scorer<'_>, d: usize, g: f64, m: usize) -> Vec<(Vec<f64>, f64)> {
    let per_axis = 2 * m + 1;
    let total = per_axis.pow(d as u32);
    let mut out = Vec::with_capacity(total);
    for idx in 0..total {
        if sc.exhausted() {
            break;
        }
        let mut rest = idx;
        let x: Vec<f64> = (0..d)
            .map(|_| {
                let k = (rest % per_axis) as f64 - m as f64;
                rest /= per_axis;
                (k * g).clamp(sc.lo, sc.hi)
            })
            .collect();
        let f = sc.cost(&x);
        out.push((x, f));
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    out
}

/// Compass search from `x0` (see the module docs) with steps from `h` down to `min_step`.
fn compass(sc: &mut Scorer<'_>, x0: &[f64], mut h: f64, min_step: f64) {
    let mut x = x0.to_vec();
    let mut fx = sc.cost(&x);
    while h >= min_step && !sc.exhausted() {
        let mut improved = false;
        for a in 0..x.len() {
            for dir in [1.0, -1.0] {
                let mut moved = false;
                loop {
                    let mut t = x.clone();
                    t[a] = (x[a] + dir * h).clamp(sc.lo, sc.hi);
                    if t[a] == x[a] || sc.exhausted() {
                        break;
                    }
                    let ft = sc.cost(&t);
                    if ft.total_cmp(&fx).is_ge() {
                        break;
                    }
                    (x, fx) = (t, ft);
                    moved = true;
                }
                if moved {
                    improved = true;
                    break;
                }
            }
        }
        if !improved {
            h /= 2.0;
        }
    }
}

/// The search of the module docs, from `ε_a = start` for every input; `data`'s scales are
/// left at the last candidate evaluated.
pub(crate) fn search(
    data: &mut Prepared,
    start: f64,
    params: &RbfParams,
    s: &AnisotropicSearch,
) -> Result<AnisoOutcome> {
    let range = match &params.shape {
        Shape::Loocv(r) => r.clone(),
        Shape::Fixed(_) => ShapeSearch::default(),
    };
    let d = data.d;
    let l0 = start.log10();
    let mut sc = Scorer {
        data,
        params,
        start,
        lo: range.log10_eps_min - l0,
        hi: range.log10_eps_max - l0,
        with_nugget: params.regularise_ill_conditioned,
        evaluated: 0,
        rejected: 0,
        budget: s.max_evaluations,
        best: None,
    };
    let zero = vec![0.0; d];
    if sc.cost(&zero).is_infinite() && !sc.with_nugget {
        sc.with_nugget = true;
        sc.cost(&zero);
    }
    let g = s.scan_step_decades;
    let m = s.scan_points_per_side;
    let grid_size = (2 * m + 1).checked_pow(d as u32).unwrap_or(usize::MAX);
    let starts: Vec<Vec<f64>> = if grid_size <= s.max_evaluations / 2 {
        product_grid(&mut sc, d, g, m)
            .into_iter()
            .filter(|(_, f)| f.is_finite())
            .take(s.local_starts)
            .map(|(x, _)| x)
            .collect()
    } else {
        coordinate_scan(&mut sc, &zero, g, m, s.max_sweeps);
        sc.best.iter().map(|b| b.0.clone()).collect()
    };
    for x in starts {
        let before = sc.evaluated;
        nelder_mead(&mut sc, &x, g / 2.0, s.min_step_decades);
        let local_best = sc.best.as_ref().map(|b| b.0.clone()).unwrap_or(x);
        compass(&mut sc, &local_best, g / 8.0, s.min_step_decades);
        debug_assert!(sc.evaluated >= before);
    }
    let (evaluated, rejected) = (sc.evaluated, sc.rejected);
    let Some((delta, best, _)) = sc.best else {
        return Err(SurrogateError::Singular {
            epsilon: start,
            reason: format!(
                "no admissible per-input shape found from ε = {start} in {evaluated} \
                 candidates (condition ≤ {:.1e}, nugget ≤ {:.1e})",
                params.max_condition, params.max_nugget
            ),
        });
    };
    Ok(AnisoOutcome {
        best,
        scales: shape_of(start, &delta).1,
        evaluated,
        rejected,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surrogate::rbf::RbfModel;
    use crate::surrogate::spec::{ModelSpec, ShapeSelection};

    fn data() -> (ModelSpec, Vec<Vec<f64>>, Vec<f64>) {
        crate::surrogate::test_design_2d(40, |p| (5.0 * p[0]).sin() + 0.2 * p[1])
    }

    #[test]
    fn shape_of_keeps_the_first_scale_at_one() {
        let (e, s) = shape_of(2.0, &[0.0, 0.0, 0.0]);
        assert_eq!((e, s), (2.0, vec![1.0; 3]));
        let (e, s) = shape_of(2.0, &[0.3, -0.2, 0.3]);
        assert!((e - 2.0 * 10f64.powf(0.3)).abs() < 1e-12);
        assert_eq!(s[0], 1.0);
        assert!((s[1] - 10f64.powf(-0.5)).abs() < 1e-12 && (s[2] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn search_improves_on_the_isotropic_optimum_and_is_deterministic() {
        let (spec, pts, vals) = data();
        let params = RbfParams::default();
        let iso = RbfModel::fit(&spec, &pts, &vals, &params).unwrap();
        let search = AnisotropicSearch::default();
        let fit =
            |start| RbfModel::fit_anisotropic(&spec, &pts, &vals, &params, start, &search).unwrap();
        let an = fit(iso.epsilon());
        assert_eq!(
            an.fit_info().shape_selection,
            ShapeSelection::LoocvAnisotropic
        );
        assert!(an.fit_info().loocv_rmse < iso.fit_info().loocv_rmse);
        assert!(an.fit_info().candidates_evaluated <= search.max_evaluations);
        assert!(an.fit_info().condition_number <= params.max_condition);
        assert_eq!(an.input_scales()[0], 1.0);
        // The second input is nearly linear: its kernel is flatter than the first's.
        assert!(an.input_scales()[1] < 1.0, "{:?}", an.input_scales());
        assert_eq!(fit(iso.epsilon()), an);
        // A one-evaluation budget keeps the start point: the isotropic model.
        let one = AnisotropicSearch {
            max_evaluations: 1,
            ..search.clone()
        };
        let start =
            RbfModel::fit_anisotropic(&spec, &pts, &vals, &params, iso.epsilon(), &one).unwrap();
        assert_eq!(start.weights(), iso.weights());
        assert!(start.is_isotropic());
    }
}
