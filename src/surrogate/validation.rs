//! Held-out validation of a surrogate (SPEC §4: test points are held out of the fit).
//!
//! With truths `y_k`, predictions `ŷ_k`, residuals `e_k = ŷ_k − y_k`, `k = 1..M`:
//!
//! ```text
//! RMSE = sqrt(Σ e_k² / M),   max error = max |e_k|,   MAE = Σ |e_k| / M,
//! R²   = 1 − Σ e_k² / Σ (y_k − ȳ)²        (undefined, `None`, when all y_k are equal)
//! ```
//!
//! all in the output's units (R² dimensionless). With the predictive standard deviations
//! `σ_k` of the surrogate ([`super::RbfModel::predict_with_sigma`]) the calibration is checked
//! too: the fractions of points with `|e_k| ≤ σ_k` and `|e_k| ≤ 2σ_k` (0.683 and 0.954 for
//! Gaussian errors of the stated σ) and the mean `σ_k`; a calibrated σ also keeps the mean 2σ
//! within a small multiple of the RMSE (wide error bars cover trivially).

use super::spec::check_values;
use super::{Result, SurrogateError};
use serde::{Deserialize, Serialize};

/// Error metrics on held-out points, in the output's units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidationMetrics {
    /// Number of held-out points.
    pub n_points: usize,
    /// Root-mean-square error.
    pub rmse: f64,
    /// Largest absolute error.
    pub max_abs_error: f64,
    /// Mean absolute error.
    pub mean_abs_error: f64,
    /// Coefficient of determination (`None` when the truths have no variance).
    pub r_squared: Option<f64>,
    /// Fraction of the points with `|e_k| ≤ σ_k` (absent when σ was not evaluated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within_1_sigma: Option<f64>,
    /// Fraction of the points with `|e_k| ≤ 2σ_k`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within_2_sigma: Option<f64>,
    /// Mean predictive standard deviation `Σ σ_k / M`, output units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_sigma: Option<f64>,
}

impl ValidationMetrics {
    /// Metrics from predictions and truths of equal, non-zero length (finite values).
    pub fn from_predictions(predicted: &[f64], truth: &[f64]) -> Result<Self> {
        if truth.is_empty() {
            return Err(SurrogateError::Empty);
        }
        check_values(truth, truth.len(), "test-point truth")?;
        check_values(predicted, truth.len(), "prediction")?;
        let m = truth.len() as f64;
        let mean = truth.iter().sum::<f64>() / m;
        let (mut ss_res, mut ss_tot, mut max, mut sum_abs) = (0.0, 0.0, 0.0f64, 0.0);
        for (p, y) in predicted.iter().zip(truth) {
            let e = p - y;
            ss_res += e * e;
            ss_tot += (y - mean) * (y - mean);
            max = max.max(e.abs());
            sum_abs += e.abs();
        }
        Ok(Self {
            n_points: truth.len(),
            rmse: (ss_res / m).sqrt(),
            max_abs_error: max,
            mean_abs_error: sum_abs / m,
            r_squared: (ss_tot > 0.0).then(|| 1.0 - ss_res / ss_tot),
            within_1_sigma: None,
            within_2_sigma: None,
            mean_sigma: None,
        })
    }

    /// Adds the σ calibration from the predictive standard deviations `sigma` (one per point,
    /// finite and ≥ 0) of the same `predicted` values and `truth`.
    pub fn with_sigma(mut self, predicted: &[f64], truth: &[f64], sigma: &[f64]) -> Result<Self> {
        check_values(sigma, truth.len(), "predictive σ")?;
        check_values(predicted, truth.len(), "prediction")?;
        let m = truth.len() as f64;
        let within = |k: f64| {
            predicted
                .iter()
                .zip(truth)
                .zip(sigma)
                .filter(|((p, y), s)| (*p - *y).abs() <= k * **s)
                .count() as f64
                / m
        };
        self.within_1_sigma = Some(within(1.0));
        self.within_2_sigma = Some(within(2.0));
        self.mean_sigma = Some(sigma.iter().sum::<f64>() / m);
        Ok(self)
    }

    /// Checks that the values are finite and consistent (used when loading).
    pub fn check(&self) -> std::result::Result<(), String> {
        if self.n_points == 0 {
            return Err("n_points is 0".into());
        }
        for (name, v) in [
            ("rmse", self.rmse),
            ("max_abs_error", self.max_abs_error),
            ("mean_abs_error", self.mean_abs_error),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v} must be finite and ≥ 0"));
            }
        }
        for (name, v) in [
            ("within_1_sigma", self.within_1_sigma),
            ("within_2_sigma", self.within_2_sigma),
        ] {
            if let Some(v) = v {
                if !(0.0..=1.0).contains(&v) {
                    return Err(format!("{name} = {v} must be a fraction in [0, 1]"));
                }
            }
        }
        if let Some(v) = self.mean_sigma {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("mean_sigma = {v} must be finite and ≥ 0"));
            }
        }
        if let Some(r) = self.r_squared {
            if !(r.is_finite() && r <= 1.0) {
                return Err(format!("r_squared = {r} must be finite and ≤ 1"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_by_hand() {
        // Truth (1, 2, 3, 6), prediction (1, 3, 2, 6): e = (0, 1, −1, 0);
        // RMSE = sqrt(2/4), max 1, MAE 0.5, ȳ = 3, SS_tot = 4+1+0+9 = 14, R² = 1 − 2/14.
        let m = ValidationMetrics::from_predictions(&[1.0, 3.0, 2.0, 6.0], &[1.0, 2.0, 3.0, 6.0])
            .unwrap();
        assert_eq!(m.n_points, 4);
        assert!((m.rmse - 0.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(m.max_abs_error, 1.0);
        assert!((m.mean_abs_error - 0.5).abs() < 1e-15);
        assert!((m.r_squared.unwrap() - (1.0 - 2.0 / 14.0)).abs() < 1e-15);
        let c = ValidationMetrics::from_predictions(&[1.0, 2.0], &[2.0, 2.0]).unwrap();
        assert_eq!(c.r_squared, None);
        assert!(ValidationMetrics::from_predictions(&[], &[]).is_err());
        assert!(ValidationMetrics::from_predictions(&[1.0], &[f64::NAN]).is_err());
        assert!(ValidationMetrics::from_predictions(&[1.0], &[1.0, 2.0]).is_err());
        // σ = (0.5, 0.5, 0.6, 1): |e| ≤ σ at points 1 and 4, ≤ 2σ at all four.
        let (p, y) = ([1.0, 3.0, 2.0, 6.0], [1.0, 2.0, 3.0, 6.0]);
        let s = ValidationMetrics::from_predictions(&p, &y)
            .unwrap()
            .with_sigma(&p, &y, &[0.5, 0.5, 0.6, 1.0])
            .unwrap();
        assert_eq!(s.within_1_sigma, Some(0.5));
        assert_eq!(s.within_2_sigma, Some(1.0));
        assert!((s.mean_sigma.unwrap() - 0.65).abs() < 1e-15);
        assert!(s.check().is_ok());
    }
}
