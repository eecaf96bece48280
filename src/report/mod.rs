//! The study figures and the strategy comparison: the rocket-aware glue between the studies
//! (surrogates, solve records, trajectories) and the rendering crate `mecomap-maps`, which knows
//! nothing of rockets. Every function takes in-memory data and an output directory, writes PNG +
//! SVG figures (and tables) and returns what it wrote.
//!
//! * [`performance_maps`] — propellant required over (velocity, FPA) at several values of the
//!   third MECO variable (seed 001 Figs. 6 and 8): small multiples with one colour scale and one
//!   figure per slice, infeasible cells void, contours, the samples overlaid, the surrogate's
//!   errors stated.
//! * [`sigma_maps`] — the 1σ of the propellant prediction on the same slices, with the predicted
//!   feasibility boundary over it and the σ's calibration on the test points stated.
//! * [`dispersion_figures`] — a dispersion study: the propellant histogram with its percentiles,
//!   the dispersed points over the propellant map, the probability-of-feasibility map.
//! * [`compare()`] — the feasibility-region comparison of RTLS and DRL (seed 001 Fig. 10) with a
//!   CSV grid and `summary.json` / `summary.md`.
//! * [`drl_landing_map`] — where the barge must wait: the DRL landing distance from the launch
//!   site (and the landing coordinates) over the MECO domain, from an RBF of the solved records.
//! * [`structure_map`] — which phase structure won (with / without entry burn) over the samples.
//! * [`trajectory_spectra`] — altitude–velocity with the entry corridor and altitude–downrange
//!   of all solved trajectories, coloured by landing mass (seed 001 Figs. 7 and 9).
//!
//! Prediction semantics are those of [`crate::study::fit::predict_study`]: propellant required
//! `m_MECO − ŷ` with `ŷ = m_dry + margin`, feasible where `ŷ ≥ m_dry` and the nearest design
//! sample did not fail (SPEC §3–4).
//!
//! Area fractions on a grid are integrals of indicator functions by the trapezoidal rule: each
//! node owns the cell bounded by the mid-points to its neighbours (half cells on the edges), the
//! same cells the maps draw, so the fractions of all categories sum to one.

mod compare;
mod dispersion;
mod findings;
mod landing;
mod performance;
mod spectra;

pub use compare::{compare, CompareSummary, GridInfo, Region, RegionFraction};
pub use dispersion::{dispersion_figures, DispersionPlotData};
pub use findings::{
    claims, findings_markdown, strategy_findings, Claim, StrategyFindings, Trend, Verdict,
};
pub use landing::{drl_landing_map, structure_map};
pub use performance::{performance_maps, sigma_maps};
pub use spectra::{
    aero_for_corridor, entry_corridor, trajectory_spectra, trim_corridor_figure, EntryCorridor,
    TracePoint, TrajectoryTrace,
};

use std::path::{Path, PathBuf};

use mecomap_maps::{MapsError, RenderedFiles};
use serde::Serialize;

use crate::config::Strategy;
use crate::surrogate::{Surrogate, SurrogateError};

/// Errors of the report: a figure that cannot be drawn or written, a surrogate that cannot be
/// evaluated, unusable input.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Building or rendering a figure failed.
    #[error("figure `{figure}`: {source}")]
    Render {
        /// Path stem of the figure.
        figure: String,
        /// Cause.
        source: MapsError,
    },
    /// The surrogate rejected a query or a fit.
    #[error("{what}: {source}")]
    Surrogate {
        /// What was being evaluated or fitted.
        what: String,
        /// Cause.
        source: SurrogateError,
    },
    /// Writing a table or summary failed.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The input cannot make the figure (too few usable records, wrong surrogate inputs, a bad
    /// grid resolution, …).
    #[error("{0}")]
    Invalid(String),
}

/// Result type of the report.
pub type Result<T> = std::result::Result<T, ReportError>;

/// What a figure function wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figures {
    /// The figures (PNG + SVG each), in the order drawn.
    pub files: Vec<RenderedFiles>,
    /// Remarks: slices skipped because every cell is void, curves omitted, …
    pub notes: Vec<String>,
}

impl Figures {
    /// All written paths (PNG then SVG of each figure).
    pub fn paths(&self) -> Vec<PathBuf> {
        self.files
            .iter()
            .flat_map(|f| [f.png.clone(), f.svg.clone()])
            .collect()
    }
}

/// The errors of a study surrogate as stored with it (held-out test points and Rippa's LOOCV),
/// in the output's unit (kg of landing mass = kg of propellant).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct SurrogateErrors {
    /// Number of held-out test points (`None` without validation).
    pub test_points: Option<usize>,
    /// Test RMSE, kg.
    pub test_rmse_kg: Option<f64>,
    /// Largest test error, kg.
    pub test_max_error_kg: Option<f64>,
    /// LOOCV RMSE over the scored design samples, kg.
    pub loocv_rmse_kg: f64,
    /// Shape parameter ε (normalised inputs).
    pub epsilon: f64,
    /// Number of RBF centres.
    pub centres: usize,
}

impl SurrogateErrors {
    /// Read from the surrogate's fit information and stored validation.
    pub fn of(s: &Surrogate) -> Self {
        let m = s.model();
        let v = m.validation();
        Self {
            test_points: v.map(|v| v.n_points),
            test_rmse_kg: v.map(|v| v.rmse),
            test_max_error_kg: v.map(|v| v.max_abs_error),
            loocv_rmse_kg: m.fit_info().loocv_rmse,
            epsilon: m.epsilon(),
            centres: m.n_centres(),
        }
    }

    /// One line for a figure annotation.
    pub fn annotation(&self) -> String {
        let test = match (self.test_points, self.test_rmse_kg, self.test_max_error_kg) {
            (Some(n), Some(r), Some(mx)) => {
                format!("test RMSE {} kg (max {} kg, {n} pts)", kg(r), kg(mx))
            }
            _ => "no test points".to_string(),
        };
        format!(
            "RBF surrogate, {} centres, ε = {:.2}: {test}; LOOCV RMSE {} kg",
            self.centres,
            self.epsilon,
            kg(self.loocv_rmse_kg)
        )
    }
}

/// An error in kg with about two significant digits below 10 kg, one decimal above.
fn kg(x: f64) -> String {
    if !x.is_finite() {
        "n/a".into()
    } else if x.abs() < 10.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.1}")
    }
}

/// Display name of a strategy in titles.
pub(crate) fn strategy_title(s: Strategy) -> &'static str {
    match s {
        Strategy::Rtls => "RTLS",
        Strategy::Drl => "DRL",
    }
}

/// Caption, unit and file-name tag of a strategy's third MECO variable.
pub(crate) fn third_axis(s: Strategy) -> (&'static str, &'static str, &'static str) {
    match s {
        Strategy::Rtls => ("downrange to the pad", "km", "downrange"),
        Strategy::Drl => ("MECO altitude", "km", "altitude"),
    }
}

/// A number for a file name: `35` → `35`, `37.5` → `37p5`.
pub(crate) fn file_number(x: f64) -> String {
    let s = if (x - x.round()).abs() < 1e-9 {
        format!("{x:.0}")
    } else {
        format!("{x}")
    };
    s.replace('.', "p").replace('-', "m")
}

/// `n` grid nodes per axis from the configuration (at least 2).
pub(crate) fn resolution(n: u32) -> Result<usize> {
    if n < 2 {
        return Err(ReportError::Invalid(format!(
            "maps.resolution = {n}: at least 2 grid points per axis are needed"
        )));
    }
    Ok(n as usize)
}

/// Checks that a study surrogate has the three inputs (velocity, FPA, third).
pub(crate) fn check_study_surrogate(s: &Surrogate, what: &str) -> Result<()> {
    let d = s.model().dims();
    if d != 3 {
        return Err(ReportError::Invalid(format!(
            "{what}: a study surrogate has 3 inputs (velocity_m_s, fpa_deg, downrange_km | \
             altitude_km), this one has {d}"
        )));
    }
    Ok(())
}

/// Renders a figure, mapping the error to [`ReportError::Render`].
pub(crate) fn render_fig<'a>(
    fig: impl Into<mecomap_maps::AnyFigure<'a>>,
    stem: &Path,
) -> Result<RenderedFiles> {
    mecomap_maps::render(fig, stem).map_err(|source| ReportError::Render {
        figure: stem.display().to_string(),
        source,
    })
}

/// A figure-building error (grid construction) as [`ReportError::Render`].
pub(crate) fn maps_err(stem: &Path) -> impl Fn(MapsError) -> ReportError + '_ {
    move |source| ReportError::Render {
        figure: stem.display().to_string(),
        source,
    }
}

/// Trapezoidal cell widths of grid nodes: half the distance to each neighbour.
pub(crate) fn cell_widths(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    (0..n)
        .map(|i| {
            let lo = if i == 0 {
                c[0]
            } else {
                0.5 * (c[i - 1] + c[i])
            };
            let hi = if i + 1 == n {
                c[n - 1]
            } else {
                0.5 * (c[i] + c[i + 1])
            };
            hi - lo
        })
        .collect()
}

/// Index of the value of `slices` nearest to `x`.
pub(crate) fn nearest_slice(slices: &[f64], x: f64) -> usize {
    let mut best = 0;
    for (k, s) in slices.iter().enumerate() {
        if (s - x).abs() < (slices[best] - x).abs() {
            best = k;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_widths_sum_to_extent() {
        let w = cell_widths(&[0.0, 1.0, 3.0, 4.0]);
        assert_eq!(w, vec![0.5, 1.5, 1.5, 0.5]);
        assert!((w.iter().sum::<f64>() - 4.0).abs() < 1e-12);
    }

    #[test]
    fn file_numbers() {
        assert_eq!(file_number(35.0), "35");
        assert_eq!(file_number(37.5), "37p5");
        assert_eq!(nearest_slice(&[20.0, 35.0, 50.0], 44.0), 2);
        assert_eq!(nearest_slice(&[20.0, 35.0, 50.0], 21.0), 0);
    }

    #[test]
    fn resolution_rejects_one() {
        assert!(resolution(1).is_err());
        assert_eq!(resolution(5).unwrap(), 5);
    }
}
