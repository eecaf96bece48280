//! The findings of a run stated beside seed 001's (§5.1–5.3), for the run folder's
//! `summary.md`.
//!
//! Every claim of seed 001 §5 about the maps is turned into a measurable statement and
//! measured on this run's surrogates (the feasible part of their domain) and samples:
//!
//! - **Trends** ("propellant increases with X"): the partial slope ∂P/∂x of the predicted
//!   propellant P = m_MECO − m̂_f is taken by central differences on a regular n³ grid over the
//!   sampled domain, at every interior node whose two neighbours along x are feasible too.
//!   Reported: the median slope (kg per a readable step: 100 m/s, 10°, 10 km) and the fraction
//!   of nodes with a positive slope. A trend *agrees* when the median has the paper's sign and
//!   at least 60 % of the nodes agree with it, *disagrees* when the median has the other sign
//!   and at most 40 % of nodes follow the paper, and is *mixed* otherwise.
//! - **"Particularly at higher velocities"** (DRL FPA trend): the median ∂P/∂γ over the upper
//!   half of the velocity range against the lower half.
//! - **"No significant impact"** (DRL altitude): the median slope times the altitude range,
//!   against the spread of the predicted propellant (its 5–95 % range) — significant above
//!   10 %.
//! - **Feasibility**: the feasible fraction of the grid (the study surrogate's feasibility, i.e.
//!   predicted margin ≥ 0 and no failed nearest sample, [`crate::study::fit::predict_study`]),
//!   per map slice of the third variable, and the solved samples' outcomes.
//! - **The comparison** (§5.3): the region areas and mean difference of
//!   [`super::compare()`], and the RTLS samples whose optimum has no entry burn (the paper's
//!   "two burns" solutions, "in certain instances": agrees when some but at most half of the
//!   feasible samples have none).
//!
//! Everything here is a measurement of this run; the paper's side is its text, quoted.

use std::fmt::Write as _;

use serde::Serialize;

use crate::config::{Config, Strategy};
use crate::study::fit::predict_study;
use crate::study::record::SolveRecord;
use crate::surrogate::Surrogate;

use super::{CompareSummary, ReportError, Result, SurrogateErrors};

/// A trend of the predicted propellant along one input axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trend {
    /// Axis name (`velocity_m_s`, `fpa_deg`, `downrange_km`, `altitude_km`).
    pub axis: String,
    /// The step the slope is expressed per, in the axis unit (100 m/s, 10°, 10 km).
    pub per: f64,
    /// The axis unit.
    pub unit: String,
    /// Median slope, kg per `per` (NaN when no node qualified).
    pub median_slope_kg: f64,
    /// Fraction of the qualifying nodes with a positive slope.
    pub positive_fraction: f64,
    /// Qualifying grid nodes.
    pub nodes: usize,
}

/// What was measured for one strategy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrategyFindings {
    /// `rtls` or `drl`.
    pub strategy: String,
    /// Grid points per axis.
    pub grid_points_per_axis: usize,
    /// Feasible fraction of the grid nodes (the sampled domain's volume).
    pub feasible_fraction: f64,
    /// Feasible area fraction of the (velocity, FPA) plane at each map slice of the third
    /// variable: (value in km, fraction).
    pub slices: Vec<(f64, f64)>,
    /// Trends along velocity, FPA and the third variable.
    pub trends: Vec<Trend>,
    /// Median ∂P/∂γ (kg per 10°) over the lower and the upper half of the velocity range.
    pub fpa_slope_low_high_velocity_kg: (f64, f64),
    /// 5 % and 95 % quantiles of the predicted propellant over the feasible nodes, kg.
    pub propellant_p5_p95_kg: (f64, f64),
    /// Solved samples (records), feasible ones, and feasible ones without an entry burn.
    pub samples: usize,
    /// Feasible samples.
    pub feasible_samples: usize,
    /// Feasible samples whose optimum has no entry burn.
    pub feasible_without_entry_burn: usize,
    /// Solved samples whose re-propagated loads exceed a configured limit by more than 1 %
    /// between the nodes ([`SolveRecord::over_load_limit`]; ringed on the maps).
    pub samples_over_load_limit: usize,
    /// Solved samples whose re-propagated loads exceed a configured limit by more than SPEC
    /// §3's `constraints.path_tol_fraction` (0.1 %).
    pub samples_over_path_tolerance: usize,
    /// That tolerance, as a fraction of each limit.
    pub path_tol_fraction: f64,
    /// Largest re-propagated `peak/limit − 1` over the solved samples.
    pub max_load_limit_excess: f64,
    /// Solved samples whose re-propagated α leaves the trim corridor by more than
    /// [`TRIM_CORRIDOR_TOLERANCE_DEG`].
    pub samples_outside_trim_corridor: usize,
    /// Largest re-propagated α − α_max(M) over the solved samples, degrees (NaN: no corridor
    /// bounded).
    pub max_trim_corridor_excess_deg: f64,
    /// The smallest computed margin over the samples, kg, and its MECO inputs (speed m/s, FPA
    /// deg, third input km); NaN without one.
    pub min_margin_kg: f64,
    /// Where [`StrategyFindings::min_margin_kg`] is.
    pub min_margin_at: [f64; 3],
    /// Samples proven infeasible (the margin problem converged to a negative margin).
    pub infeasible_samples: usize,
    /// Samples without a computed margin (failed solves).
    pub failed_samples: usize,
    /// Range of the third input (downrange or altitude) of the surrogate, km.
    pub third_range_km: f64,
    /// The surrogate's errors.
    pub surrogate: SurrogateErrors,
}

/// How far outside the trim corridor a re-propagated α may be, degrees (the 0.1° by which
/// issue #18 judges the corridor; the optimiser imposes it 0.1° inside for RTLS).
pub const TRIM_CORRIDOR_TOLERANCE_DEG: f64 = 0.1;

/// How a measurement relates to the paper's statement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The measurement supports the statement.
    Agrees,
    /// The measurement contradicts it.
    Disagrees,
    /// Mixed or not measurable with this run.
    Undetermined,
}

impl Verdict {
    fn text(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Disagrees => "**disagrees**",
            Verdict::Undetermined => "undetermined",
        }
    }
}

/// One statement of seed 001 and what this run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Section of seed 001.
    pub section: &'static str,
    /// The paper's statement (paraphrased closely).
    pub paper: &'static str,
    /// What mecomap measured.
    pub mecomap: String,
    /// Agreement.
    pub verdict: Verdict,
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos - pos.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] * (1.0 - f) + sorted[j] * f
}

fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Measures the trends and feasibility of one strategy on an `n`³ grid over its surrogate's
/// domain (`n` ≥ 5), plus its solved samples.
pub fn strategy_findings(
    cfg: &Config,
    strategy: Strategy,
    surrogate: &Surrogate,
    records: &[SolveRecord],
    n: usize,
) -> Result<StrategyFindings> {
    if n < 5 {
        return Err(ReportError::Invalid(format!(
            "findings grid: expected at least 5 points per axis, got {n}"
        )));
    }
    let axes = surrogate.model().inputs();
    if axes.len() != 3 {
        return Err(ReportError::Invalid(format!(
            "findings: expected a study surrogate over 3 inputs, got {}",
            axes.len()
        )));
    }
    let grids: Vec<Vec<f64>> = axes.iter().map(|a| linspace(a.lo, a.hi, n)).collect();
    let idx = |i: usize, j: usize, k: usize| (k * n + j) * n + i;
    let mut p = vec![f64::NAN; n * n * n];
    let mut feas = vec![false; n * n * n];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let x = [grids[0][i], grids[1][j], grids[2][k]];
                let pr = predict_study(surrogate, &x).map_err(|source| ReportError::Surrogate {
                    what: format!("findings grid at {x:?}"),
                    source,
                })?;
                p[idx(i, j, k)] = pr.propellant_kg;
                feas[idx(i, j, k)] = pr.feasible && pr.in_domain;
            }
        }
    }
    let per = [100.0, 10.0, 10.0];
    let mut trends = Vec::new();
    let mut fpa_low = Vec::new();
    let mut fpa_high = Vec::new();
    for a in 0..3 {
        let h = grids[a][1] - grids[a][0];
        let mut slopes = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let c = [i, j, k];
                    if c[a] == 0 || c[a] == n - 1 {
                        continue;
                    }
                    let mut lo = c;
                    let mut hi = c;
                    lo[a] -= 1;
                    hi[a] += 1;
                    let (il, ih, ic) = (
                        idx(lo[0], lo[1], lo[2]),
                        idx(hi[0], hi[1], hi[2]),
                        idx(i, j, k),
                    );
                    if !(feas[il] && feas[ih] && feas[ic]) {
                        continue;
                    }
                    let s = (p[ih] - p[il]) / (2.0 * h) * per[a];
                    slopes.push(s);
                    if a == 1 {
                        if 2 * i < n - 1 {
                            fpa_low.push(s);
                        } else if 2 * i > n - 1 {
                            fpa_high.push(s);
                        }
                    }
                }
            }
        }
        let positive = slopes.iter().filter(|s| **s > 0.0).count();
        let nodes = slopes.len();
        trends.push(Trend {
            axis: axes[a].name.clone(),
            per: per[a],
            unit: axes[a].unit.clone(),
            median_slope_kg: median(&mut slopes),
            positive_fraction: if nodes > 0 {
                positive as f64 / nodes as f64
            } else {
                f64::NAN
            },
            nodes,
        });
    }
    let mut feasible_p: Vec<f64> = p
        .iter()
        .zip(&feas)
        .filter(|(_, f)| **f)
        .map(|(v, _)| *v)
        .collect();
    feasible_p.sort_by(|a, b| a.total_cmp(b));
    let feasible_fraction = feasible_p.len() as f64 / (n * n * n) as f64;

    let slices = slice_fractions(cfg, strategy, surrogate, &grids)?;
    let feasible_samples = records.iter().filter(|r| r.feasible).count();
    let feasible_without_entry_burn = records
        .iter()
        .filter(|r| r.feasible && r.structure == "without_entry_burn")
        .count();
    let lc = LoadChecks::of(cfg, strategy, records);
    Ok(StrategyFindings {
        strategy: strategy.name().to_string(),
        grid_points_per_axis: n,
        feasible_fraction,
        slices,
        trends,
        fpa_slope_low_high_velocity_kg: (median(&mut fpa_low), median(&mut fpa_high)),
        propellant_p5_p95_kg: (quantile(&feasible_p, 0.05), quantile(&feasible_p, 0.95)),
        samples: records.len(),
        feasible_samples,
        feasible_without_entry_burn,
        samples_over_load_limit: lc.over_load_limit,
        path_tol_fraction: cfg.constraints.path_tol_fraction,
        samples_over_path_tolerance: lc.over_path_tolerance,
        max_load_limit_excess: lc.max_load_limit_excess,
        samples_outside_trim_corridor: lc.outside_trim_corridor,
        max_trim_corridor_excess_deg: lc.max_trim_corridor_excess_deg,
        min_margin_kg: lc.min_margin_kg,
        min_margin_at: lc.min_margin_at,
        infeasible_samples: records
            .iter()
            .filter(|r| r.has_margin() && !r.feasible)
            .count(),
        failed_samples: records.iter().filter(|r| !r.has_margin()).count(),
        third_range_km: axes[2].hi - axes[2].lo,
        surrogate: SurrogateErrors::of(surrogate),
    })
}

/// The checks of the solved records behind [`StrategyFindings`]: load limits and the trim
/// corridor on the re-propagated trajectories, and the smallest margin.
struct LoadChecks {
    over_load_limit: usize,
    over_path_tolerance: usize,
    max_load_limit_excess: f64,
    outside_trim_corridor: usize,
    max_trim_corridor_excess_deg: f64,
    min_margin_kg: f64,
    min_margin_at: [f64; 3],
}

impl LoadChecks {
    fn of(cfg: &Config, strategy: Strategy, records: &[SolveRecord]) -> Self {
        let solved: Vec<&SolveRecord> = records.iter().filter(|r| r.has_margin()).collect();
        let excess: Vec<f64> = solved
            .iter()
            .map(|r| r.load_limit_excess(&cfg.constraints, strategy))
            .collect();
        let corridor: Vec<f64> = solved
            .iter()
            .map(|r| r.max_trim_corridor_excess_deg)
            .filter(|v| v.is_finite())
            .collect();
        let nan_max = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
        let tightest = solved
            .iter()
            .filter(|r| r.margin_kg.is_finite())
            .min_by(|a, b| a.margin_kg.total_cmp(&b.margin_kg));
        Self {
            over_load_limit: records
                .iter()
                .filter(|r| r.over_load_limit(&cfg.constraints, strategy))
                .count(),
            over_path_tolerance: excess
                .iter()
                .filter(|&&e| e > cfg.constraints.path_tol_fraction)
                .count(),
            max_load_limit_excess: nan_max(&excess),
            outside_trim_corridor: corridor
                .iter()
                .filter(|&&e| e > TRIM_CORRIDOR_TOLERANCE_DEG)
                .count(),
            max_trim_corridor_excess_deg: nan_max(&corridor),
            min_margin_kg: tightest.map_or(f64::NAN, |r| r.margin_kg),
            min_margin_at: tightest.map_or([f64::NAN; 3], |r| [r.velocity_m_s, r.fpa_deg, r.third]),
        }
    }
}

/// The feasible fraction of the (velocity, FPA) plane of the surrogate at each map cut of the
/// third input (`maps.rtls_downrange_km` or `maps.drl_altitude_km`), on the grids' nodes.
fn slice_fractions(
    cfg: &Config,
    strategy: Strategy,
    surrogate: &Surrogate,
    grids: &[Vec<f64>],
) -> Result<Vec<(f64, f64)>> {
    let cuts = match strategy {
        Strategy::Rtls => &cfg.maps.rtls_downrange_km,
        Strategy::Drl => &cfg.maps.drl_altitude_km,
    };
    let nodes = (grids[0].len() * grids[1].len()) as f64;
    let mut slices = Vec::new();
    for &third in cuts {
        let mut count = 0usize;
        for &g in &grids[1] {
            for &v in &grids[0] {
                let pr = predict_study(surrogate, &[v, g, third]).map_err(|source| {
                    ReportError::Surrogate {
                        what: format!("findings slice at {third} km"),
                        source,
                    }
                })?;
                if pr.feasible && pr.in_domain {
                    count += 1;
                }
            }
        }
        slices.push((third, count as f64 / nodes));
    }
    Ok(slices)
}

fn trend_claim(t: &Trend, increases: bool) -> (String, Verdict) {
    let text = format!(
        "median ∂P/∂{} = {:+.1} kg per {} {}; positive at {:.0} % of {} feasible grid nodes",
        short_axis(&t.axis),
        t.median_slope_kg,
        t.per,
        t.unit,
        100.0 * t.positive_fraction,
        t.nodes
    );
    if t.nodes == 0 || !t.median_slope_kg.is_finite() {
        return (
            format!("no feasible grid node to measure it ({text})"),
            Verdict::Undetermined,
        );
    }
    let follow = if increases {
        t.positive_fraction
    } else {
        1.0 - t.positive_fraction
    };
    let sign_ok = (t.median_slope_kg > 0.0) == increases;
    let v = if sign_ok && follow >= 0.6 {
        Verdict::Agrees
    } else if !sign_ok && follow <= 0.4 {
        Verdict::Disagrees
    } else {
        Verdict::Undetermined
    };
    (text, v)
}

fn short_axis(name: &str) -> &str {
    match name {
        "velocity_m_s" => "V",
        "fpa_deg" => "γ",
        "downrange_km" => "d",
        "altitude_km" => "h",
        other => other,
    }
}

fn trend(f: &StrategyFindings, axis: usize) -> Option<&Trend> {
    f.trends.get(axis)
}

/// The claims of seed 001 §5.1–5.3 with this run's measurements; a strategy that was not run
/// makes its claims `undetermined`.
pub fn claims(
    rtls: Option<&StrategyFindings>,
    drl: Option<&StrategyFindings>,
    compare: Option<&CompareSummary>,
) -> Vec<Claim> {
    let mut out = Vec::new();
    rtls_claims(rtls, &mut out);
    drl_claims(drl, &mut out);
    compare_claims(compare, &mut out);
    entry_burn_claim(rtls, &mut out);
    out
}

/// The measurement of a claim that this run could not make: `what` is missing.
fn missing(what: &str) -> (String, Verdict) {
    (
        format!("not measured: no {what} in this run"),
        Verdict::Undetermined,
    )
}

/// Appends the claim of `section` stating `paper`, with its measurement and verdict.
fn push(
    out: &mut Vec<Claim>,
    section: &'static str,
    paper: &'static str,
    (mecomap, verdict): (String, Verdict),
) {
    out.push(Claim {
        section,
        paper,
        mecomap,
        verdict,
    })
}

/// The claims of seed 001 §5.1 about RTLS: the three trends, the void regions and the
/// feasible area shrinking with the downrange distance.
fn rtls_claims(rtls: Option<&StrategyFindings>, out: &mut Vec<Claim>) {
    let rt = |axis: usize, inc: bool| match rtls.and_then(|f| trend(f, axis)) {
        Some(t) => trend_claim(t, inc),
        None => missing("RTLS study"),
    };
    push(
        out,
        "§5.1",
        "RTLS: the propellant increases with the downrange distance (longer boost-back).",
        rt(2, true),
    );
    push(
        out,
        "§5.1",
        "RTLS: the propellant decreases as the FPA increases (less horizontal velocity to reverse).",
        rt(1, false),
    );
    push(
        out,
        "§5.1",
        "RTLS: the propellant increases with the MECO velocity.",
        rt(0, true),
    );
    push(
        out,
        "§5.1",
        "RTLS is not feasible over the whole domain: there are void regions.",
        match rtls {
            Some(f) => {
                let [v, g, d] = f.min_margin_at;
                let text = format!(
                    "feasible on {:.1} % of the sampled volume; {} of {} samples feasible, {} \
                     proven infeasible, {} failed to converge; the smallest margin is {:+.1} kg \
                     (at {v:.0} m/s, {g:.1}°, {d:.1} km). Which assumptions would make voids \
                     (a forced entry burn, the axial-load limit, drag): `mecomap sweep` tables \
                     in docs/validation.md, \"RTLS void regions\"",
                    100.0 * f.feasible_fraction,
                    f.feasible_samples,
                    f.samples,
                    f.infeasible_samples,
                    f.failed_samples,
                    f.min_margin_kg
                );
                let v = if f.feasible_fraction < 0.99 || f.infeasible_samples > 0 {
                    Verdict::Agrees
                } else {
                    Verdict::Disagrees
                };
                (text, v)
            }
            None => missing("RTLS study"),
        },
    );
    push(
        out,
        "§5.1",
        "RTLS: the feasible region diminishes as the downrange distance increases.",
        match rtls {
            Some(f) if f.slices.len() >= 2 => {
                let text = f
                    .slices
                    .iter()
                    .map(|(d, a)| format!("{d:.0} km: {:.1} %", 100.0 * a))
                    .collect::<Vec<_>>()
                    .join(", ");
                let monotone = f.slices.windows(2).all(|w| w[1].1 <= w[0].1 + 0.01);
                let first = f.slices.first().map(|s| s.1).unwrap_or(0.0);
                let last = f.slices.last().map(|s| s.1).unwrap_or(0.0);
                let v = if monotone && last < first {
                    Verdict::Agrees
                } else if last > first + 0.01 {
                    Verdict::Disagrees
                } else {
                    Verdict::Undetermined
                };
                (format!("feasible (V, γ) area by downrange: {text}"), v)
            }
            Some(_) => missing("two RTLS map slices"),
            None => missing("RTLS study"),
        },
    );
}

/// The claims of seed 001 §5.2 about DRL: the FPA trend and its growth with velocity, the
/// velocity trend, the altitude's insignificance and feasibility over the whole domain.
fn drl_claims(drl: Option<&StrategyFindings>, out: &mut Vec<Claim>) {
    let dt = |axis: usize, inc: bool| match drl.and_then(|f| trend(f, axis)) {
        Some(t) => trend_claim(t, inc),
        None => missing("DRL study"),
    };
    push(
        out,
        "§5.2",
        "DRL: the propellant rises as the FPA increases (steeper entry, longer braking burns).",
        dt(1, true),
    );
    push(
        out,
        "§5.2",
        "DRL: … particularly at higher velocities.",
        match drl {
            Some(f) => {
                let (lo, hi) = f.fpa_slope_low_high_velocity_kg;
                let text = format!(
                    "median ∂P/∂γ {lo:+.1} kg per 10° in the lower half of the velocity range, \
                     {hi:+.1} kg per 10° in the upper half"
                );
                let v = if !(lo.is_finite() && hi.is_finite()) {
                    Verdict::Undetermined
                } else if hi > lo {
                    Verdict::Agrees
                } else {
                    Verdict::Disagrees
                };
                (text, v)
            }
            None => missing("DRL study"),
        },
    );
    push(
        out,
        "§5.2",
        "DRL: the propellant increases with the MECO velocity.",
        dt(0, true),
    );
    push(
        out,
        "§5.2",
        "DRL: the MECO altitude has no significant impact on the propellant.",
        match drl.and_then(|f| trend(f, 2).map(|t| (f, t))) {
            Some((f, t)) => {
                let (p5, p95) = f.propellant_p5_p95_kg;
                let spread = p95 - p5;
                // slope is per 10 km, over the sampled altitude range
                let range_km = f.third_range_km;
                let effect = t.median_slope_kg.abs() * range_km / 10.0;
                let ratio = effect / spread;
                let text = format!(
                    "median ∂P/∂h = {:+.1} kg per 10 km → {effect:.1} kg over {range_km:.0} km, \
                     {:.1} % of the propellant's 5–95 % spread ({spread:.0} kg)",
                    t.median_slope_kg,
                    100.0 * ratio
                );
                let v = if !ratio.is_finite() {
                    Verdict::Undetermined
                } else if ratio < 0.1 {
                    Verdict::Agrees
                } else {
                    Verdict::Disagrees
                };
                (text, v)
            }
            None => missing("DRL study"),
        },
    );
    push(
        out,
        "§5.2",
        "DRL is feasible over the complete domain.",
        match drl {
            Some(f) => {
                let [v, g, d] = f.min_margin_at;
                let text = format!(
                    "feasible on {:.1} % of the sampled volume; {} of {} samples feasible, {} \
                     proven infeasible, {} failed to converge; the smallest margin is {:+.1} kg \
                     (at {v:.0} m/s, {g:.1}°, {d:.1} km)",
                    100.0 * f.feasible_fraction,
                    f.feasible_samples,
                    f.samples,
                    f.infeasible_samples,
                    f.failed_samples,
                    f.min_margin_kg
                );
                let v = if f.feasible_fraction >= 0.99 && f.infeasible_samples == 0 {
                    Verdict::Agrees
                } else {
                    Verdict::Disagrees
                };
                (text, v)
            }
            None => missing("DRL study"),
        },
    );
}

/// The claims of seed 001 §5.3 comparing the strategies: DRL cheaper where both are
/// feasible, and DRL feasible over more of the (V, γ) plane.
fn compare_claims(compare: Option<&CompareSummary>, out: &mut Vec<Claim>) {
    let frac = |c: &CompareSummary, k: &str| c.region_fractions.get(k).copied().unwrap_or(0.0);
    push(
        out,
        "§5.3",
        "Where both are feasible, DRL needs less propellant than RTLS.",
        match compare {
            Some(c) => {
                let (dc, rc) = (frac(c, "both_drl_cheaper"), frac(c, "both_rtls_cheaper"));
                match c.mean_propellant_difference_drl_minus_rtls_kg {
                    Some(d) => (
                        format!(
                            "both feasible on {:.1} % of the compared area: DRL cheaper on {:.1} %, \
                             RTLS cheaper on {:.1} %; mean DRL − RTLS {d:+.1} kg",
                            100.0 * c.both_feasible_fraction,
                            100.0 * dc,
                            100.0 * rc
                        ),
                        if d < 0.0 && dc >= rc {
                            Verdict::Agrees
                        } else if d > 0.0 && rc > dc {
                            Verdict::Disagrees
                        } else {
                            Verdict::Undetermined
                        },
                    ),
                    None => (
                        "nowhere are both feasible on the compared slices".into(),
                        Verdict::Undetermined,
                    ),
                }
            }
            None => missing("comparison"),
        },
    );
    push(
        out,
        "§5.3",
        "DRL is more flexible: feasible over more of the (V, γ) plane than RTLS.",
        match compare {
            Some(c) => {
                let d = frac(c, "only_drl")
                    + frac(c, "both_rtls_cheaper")
                    + frac(c, "both_drl_cheaper")
                    + frac(c, "drl_feasible_rtls_unsampled");
                let r = frac(c, "only_rtls")
                    + frac(c, "both_rtls_cheaper")
                    + frac(c, "both_drl_cheaper")
                    + frac(c, "rtls_feasible_drl_unsampled");
                (
                    format!(
                        "DRL feasible on {:.1} %, RTLS on {:.1} % of the union of the two domains",
                        100.0 * d,
                        100.0 * r
                    ),
                    if d > r {
                        Verdict::Agrees
                    } else {
                        Verdict::Disagrees
                    },
                )
            }
            None => missing("comparison"),
        },
    );
}

/// The claim of seed 001 §5.1 and §5.3 that the RTLS optimum skips the entry burn only in
/// certain instances, measured on the feasible RTLS samples.
fn entry_burn_claim(rtls: Option<&StrategyFindings>, out: &mut Vec<Claim>) {
    push(
        out,
        "§5.1, §5.3",
        "In certain instances the RTLS optimum bypasses the entry burn (only the boost-back and \
         landing burns); the typical profile, as Falcon 9's, has one.",
        match rtls {
            Some(f) => {
                let (n, of) = (f.feasible_without_entry_burn, f.feasible_samples);
                let most = 2 * n > of;
                (
                    format!(
                        "{n} of {of} feasible RTLS samples have no entry burn{}",
                        if most {
                            ": the rule here, not the exception"
                        } else {
                            ""
                        }
                    ),
                    if of == 0 {
                        Verdict::Undetermined
                    } else if n > 0 && !most {
                        Verdict::Agrees
                    } else {
                        Verdict::Disagrees
                    },
                )
            }
            None => missing("RTLS study"),
        },
    );
}

/// The run folder's `summary.md`: the findings beside seed 001's, then the measured figures.
pub fn findings_markdown(
    title: &str,
    rtls: Option<&StrategyFindings>,
    drl: Option<&StrategyFindings>,
    compare: Option<&CompareSummary>,
) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# {title}: findings beside seed 001 (§5.1–5.3)\n");
    let _ = writeln!(
        m,
        "Measured on this run's surrogates (feasible part of each sampled domain, central \
         differences on a regular grid) and solved samples; see `src/report/findings.rs` for \
         the rules. P is the propellant required, kg.\n"
    );
    let _ = writeln!(
        m,
        "| seed 001 | statement | mecomap | verdict |\n|---|---|---|---|"
    );
    for c in claims(rtls, drl, compare) {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} |",
            c.section,
            c.paper,
            c.mecomap,
            c.verdict.text()
        );
    }
    for f in [rtls, drl].into_iter().flatten() {
        let _ = writeln!(m, "\n## {}\n", f.strategy.to_uppercase());
        let _ = writeln!(
            m,
            "- samples: {} records, {} feasible ({} without an entry burn), {} proven \
             infeasible, {} failed",
            f.samples,
            f.feasible_samples,
            f.feasible_without_entry_burn,
            f.infeasible_samples,
            f.failed_samples
        );
        let _ = writeln!(
            m,
            "- {} solved samples exceed a load limit by more than 1 % between the collocation \
             points on the re-propagated trajectory (ringed on the maps)",
            f.samples_over_load_limit
        );
        let _ = writeln!(
            m,
            "- {} solved samples exceed a load limit by more than {} % (SPEC §3's tolerance) on \
             the re-propagated trajectory; the largest excess is {:+.3} %",
            f.samples_over_path_tolerance,
            100.0 * f.path_tol_fraction,
            100.0 * f.max_load_limit_excess
        );
        if f.max_trim_corridor_excess_deg.is_finite() {
            let _ = writeln!(
                m,
                "- trim corridor (re-propagated α against the FQA's α_max(M) in the aerodynamic \
                 phase): {} samples outside by more than {TRIM_CORRIDOR_TOLERANCE_DEG}°, largest \
                 α − α_max {:+.3}°",
                f.samples_outside_trim_corridor, f.max_trim_corridor_excess_deg
            );
        }
        let _ = writeln!(
            m,
            "- feasible on {:.1} % of a {}³ grid over the sampled domain; predicted propellant \
             {:.0}–{:.0} kg (5–95 %)",
            100.0 * f.feasible_fraction,
            f.grid_points_per_axis,
            f.propellant_p5_p95_kg.0,
            f.propellant_p5_p95_kg.1
        );
        for t in &f.trends {
            let _ = writeln!(
                m,
                "- ∂P/∂{}: median {:+.1} kg per {} {} ({} nodes, {:.0} % positive)",
                short_axis(&t.axis),
                t.median_slope_kg,
                t.per,
                t.unit,
                t.nodes,
                100.0 * t.positive_fraction
            );
        }
        let _ = writeln!(m, "- surrogate: {}", f.surrogate.annotation());
    }
    if let Some(c) = compare {
        let _ = writeln!(
            m,
            "\n## Comparison (RTLS at {} km downrange, DRL at {} km altitude)\n",
            c.rtls_downrange_km, c.drl_altitude_km
        );
        let _ = writeln!(m, "| region | area fraction |\n|---|---:|");
        for r in &c.regions {
            let _ = writeln!(m, "| {} | {:.3} |", r.label, r.fraction);
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(trends: Vec<(f64, f64)>) -> StrategyFindings {
        StrategyFindings {
            strategy: "drl".into(),
            grid_points_per_axis: 9,
            feasible_fraction: 1.0,
            slices: vec![(80.0, 1.0), (95.0, 1.0)],
            trends: trends
                .into_iter()
                .zip(["velocity_m_s", "fpa_deg", "altitude_km"])
                .map(|((s, p), a)| Trend {
                    axis: a.into(),
                    per: 10.0,
                    unit: "x".into(),
                    median_slope_kg: s,
                    positive_fraction: p,
                    nodes: 100,
                })
                .collect(),
            fpa_slope_low_high_velocity_kg: (5.0, 20.0),
            propellant_p5_p95_kg: (300.0, 700.0),
            samples: 10,
            feasible_samples: 10,
            feasible_without_entry_burn: 0,
            samples_over_load_limit: 0,
            samples_over_path_tolerance: 0,
            path_tol_fraction: 1e-3,
            max_load_limit_excess: -0.01,
            samples_outside_trim_corridor: 0,
            max_trim_corridor_excess_deg: f64::NAN,
            min_margin_kg: 400.0,
            min_margin_at: [2000.0, 60.0, 70.0],
            infeasible_samples: 0,
            failed_samples: 0,
            third_range_km: 15.0,
            surrogate: SurrogateErrors::default(),
        }
    }

    #[test]
    fn verdicts_follow_the_measured_signs() {
        let agree = f(vec![(30.0, 0.9), (15.0, 0.8), (1.0, 0.55)]);
        let c = claims(None, Some(&agree), None);
        let by = |s: &str| c.iter().find(|c| c.paper.contains(s)).unwrap().verdict;
        assert_eq!(by("rises as the FPA"), Verdict::Agrees);
        assert_eq!(by("particularly"), Verdict::Agrees);
        assert_eq!(
            by("DRL: the propellant increases with the MECO"),
            Verdict::Agrees
        );
        // 1 kg per 10 km over 15 km against a 400 kg spread: not significant
        assert_eq!(by("no significant impact"), Verdict::Agrees);
        assert_eq!(by("complete domain"), Verdict::Agrees);
        assert_eq!(by("downrange distance (longer"), Verdict::Undetermined);

        let against = f(vec![(-30.0, 0.1), (15.0, 0.5), (60.0, 0.95)]);
        let c = claims(None, Some(&against), None);
        let by = |s: &str| c.iter().find(|c| c.paper.contains(s)).unwrap().verdict;
        assert_eq!(
            by("DRL: the propellant increases with the MECO"),
            Verdict::Disagrees
        );
        assert_eq!(by("rises as the FPA"), Verdict::Undetermined);
        assert_eq!(by("no significant impact"), Verdict::Disagrees);
    }

    /// The entry-burn claim: some samples without one agree, none or most disagree.
    #[test]
    fn entry_burn_claim_wants_a_minority_without_one() {
        let verdict = |without: usize| {
            let mut r = f(vec![(30.0, 0.9), (15.0, 0.8), (1.0, 0.55)]);
            r.strategy = "rtls".into();
            r.feasible_without_entry_burn = without;
            let c = claims(Some(&r), None, None);
            let claim = c
                .iter()
                .find(|c| c.paper.contains("bypasses the entry burn"))
                .unwrap();
            (claim.verdict, claim.mecomap.clone())
        };
        assert_eq!(verdict(0).0, Verdict::Disagrees);
        assert_eq!(verdict(3).0, Verdict::Agrees);
        assert_eq!(verdict(5).0, Verdict::Agrees);
        let (v, text) = verdict(9);
        assert_eq!(v, Verdict::Disagrees);
        assert!(
            text.contains("9 of 10") && text.contains("the rule here"),
            "{text}"
        );
    }

    #[test]
    fn markdown_has_one_row_per_claim() {
        let d = f(vec![(30.0, 0.9), (15.0, 0.8), (1.0, 0.55)]);
        let md = findings_markdown("test", None, Some(&d), None);
        let rows = md.lines().filter(|l| l.starts_with("| §")).count();
        assert_eq!(rows, claims(None, Some(&d), None).len());
        assert!(md.contains("## DRL"));
    }
}
