//! The normal distribution: its CDF, seeded draws (one variable, or a multivariate normal of a
//! given covariance), and the statistics of a Monte-Carlo sample (Wilson score interval of a
//! proportion, percentiles).
//!
//! - `Φ(x) = ½ erfc(−x/√2)`, with `erfc` by the Chebyshev fit of Press et al., *Numerical
//!   Recipes in C* (2nd ed., 1992, §6.2, `erfcc`): fractional error below 1.2e-7 everywhere,
//!   ample for probabilities reported to three decimals.
//! - Standard normal draws by the Marsaglia polar method (Marsaglia & Bray, *SIAM Review* 6,
//!   260–264, 1964) from a `ChaCha8Rng` seeded by `seed_from_u64`: a seed fixes every draw.
//! - A multivariate normal `x = μ + L u`, `u ~ N(0, I)`, `Σ = LLᵀ` (Cholesky).
//! - The Wilson score interval of `k` successes in `n` trials at `z` standard errors (Wilson,
//!   *J. Am. Stat. Assoc.* 22, 209–212, 1927):
//!   `(p̂ + z²/2n ± z √(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)`.
//! - Percentiles by linear interpolation between order statistics (Hyndman & Fan,
//!   *Am. Stat.* 50, 361–365, 1996, definition 7).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{Result, SamplingError};

/// The complementary error function `erfc(x)`, fractional error < 1.2e-7.
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let ans = t * poly.exp();
    if x >= 0.0 {
        ans
    } else {
        2.0 - ans
    }
}

/// The standard normal CDF `Φ(x)`.
pub fn cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// A seeded stream of standard normal draws.
#[derive(Debug, Clone)]
pub struct StandardNormal {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl StandardNormal {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// The next draw.
    pub fn draw(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        loop {
            let u = 2.0 * self.rng.gen::<f64>() - 1.0;
            let v = 2.0 * self.rng.gen::<f64>() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                self.spare = Some(v * f);
                return u * f;
            }
        }
    }
}

/// A multivariate normal distribution `N(μ, Σ)`.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiNormal {
    mean: Vec<f64>,
    /// Row-major lower Cholesky factor of Σ.
    chol: Vec<f64>,
}

impl MultiNormal {
    /// `N(mean, covariance)` with a row-major `d × d` covariance; errors when it is not
    /// symmetric positive semi-definite (a zero variance is allowed: that variable is fixed).
    pub fn new(mean: Vec<f64>, covariance: &[f64]) -> Result<Self> {
        let d = mean.len();
        let bad = |reason: String| SamplingError::BadDistribution {
            name: "covariance",
            reason,
        };
        if covariance.len() != d * d {
            return Err(bad(format!(
                "{} entries for {d} variables (expected {})",
                covariance.len(),
                d * d
            )));
        }
        if covariance.iter().chain(&mean).any(|v| !v.is_finite()) {
            return Err(bad("a mean or covariance entry is not finite".into()));
        }
        let mut l = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                let (a, b) = (covariance[i * d + j], covariance[j * d + i]);
                if (a - b).abs() > 1e-12 * a.abs().max(b.abs()).max(1e-300) {
                    return Err(bad(format!("not symmetric at ({i}, {j}): {a} ≠ {b}")));
                }
            }
            for j in 0..=i {
                let s: f64 = (0..j).map(|k| l[i * d + k] * l[j * d + k]).sum();
                let v = covariance[i * d + j] - s;
                if i == j {
                    let tol = 1e-12 * covariance[i * d + i].abs();
                    if v < -tol {
                        return Err(bad(format!(
                            "not positive semi-definite (pivot {i} is {v:.3e})"
                        )));
                    }
                    l[i * d + i] = v.max(0.0).sqrt();
                } else {
                    let p = l[j * d + j];
                    l[i * d + j] = if p > 0.0 { v / p } else { 0.0 };
                }
            }
        }
        Ok(Self { mean, chol: l })
    }

    /// Independent variables of standard deviations `sigma` about `mean`.
    pub fn independent(mean: Vec<f64>, sigma: &[f64]) -> Result<Self> {
        let d = mean.len();
        if sigma.len() != d {
            return Err(SamplingError::BadDistribution {
                name: "sigma",
                reason: format!("{} standard deviations for {d} variables", sigma.len()),
            });
        }
        if let Some(s) = sigma.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
            return Err(SamplingError::BadDistribution {
                name: "sigma",
                reason: format!("{s} must be finite and ≥ 0"),
            });
        }
        let mut cov = vec![0.0; d * d];
        for (i, s) in sigma.iter().enumerate() {
            cov[i * d + i] = s * s;
        }
        Self::new(mean, &cov)
    }

    /// Number of variables.
    pub fn dims(&self) -> usize {
        self.mean.len()
    }

    /// `n` draws from the stream of `seed`.
    pub fn sample(&self, n: usize, seed: u64) -> Vec<Vec<f64>> {
        let d = self.dims();
        let mut g = StandardNormal::new(seed);
        (0..n)
            .map(|_| {
                let u: Vec<f64> = (0..d).map(|_| g.draw()).collect();
                (0..d)
                    .map(|i| {
                        self.mean[i] + (0..=i).map(|k| self.chol[i * d + k] * u[k]).sum::<f64>()
                    })
                    .collect()
            })
            .collect()
    }
}

/// The Wilson score interval `(lo, hi)` of a proportion with `k` successes in `n > 0` trials at
/// `z` standard errors (1.96 for 95 %).
pub fn wilson_interval(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let nf = n as f64;
    let p = k as f64 / nf;
    let z2 = z * z;
    let centre = p + z2 / (2.0 * nf);
    let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    let den = 1.0 + z2 / nf;
    (
        ((centre - half) / den).max(0.0),
        ((centre + half) / den).min(1.0),
    )
}

/// The `q`-quantile (`0 ≤ q ≤ 1`) of `sorted` (ascending, non-empty) by linear interpolation
/// between order statistics (Hyndman & Fan definition 7); NaN for an empty slice.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
            let i = (h.floor() as usize).min(n - 2);
            sorted[i] + (h - i as f64) * (sorted[i + 1] - sorted[i])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Φ against tabulated values (Abramowitz & Stegun 1964, table 26.1), to the fit's 1.2e-7.
    #[test]
    fn val_cdf_matches_tables() {
        for (x, p) in [
            (0.0, 0.5),
            (1.0, 0.841_344_746_068_543),
            (2.0, 0.977_249_868_051_821),
            (-3.0, 0.001_349_898_031_630),
            (1.959_963_984_540_054, 0.975),
        ] {
            assert!(
                (cdf(x) - p).abs() <= 1.2e-7 * p,
                "Φ({x}) = {} ≠ {p}",
                cdf(x)
            );
        }
    }

    #[test]
    fn draws_are_seeded_and_have_the_stated_moments() {
        let mn = MultiNormal::new(vec![1.0, -2.0], &[4.0, 1.2, 1.2, 1.0]).unwrap();
        let a = mn.sample(20_000, 7);
        assert_eq!(a, mn.sample(20_000, 7));
        assert_ne!(a, mn.sample(20_000, 8));
        let n = a.len() as f64;
        let m0 = a.iter().map(|x| x[0]).sum::<f64>() / n;
        let m1 = a.iter().map(|x| x[1]).sum::<f64>() / n;
        let c = |i: usize, j: usize, mi: f64, mj: f64| {
            a.iter().map(|x| (x[i] - mi) * (x[j] - mj)).sum::<f64>() / (n - 1.0)
        };
        // Standard errors at n = 20 000: mean 2/√n = 0.014, variance ≈ 4·√(2/n) = 0.04.
        assert!((m0 - 1.0).abs() < 0.05 && (m1 + 2.0).abs() < 0.03);
        assert!((c(0, 0, m0, m0) - 4.0).abs() < 0.15);
        assert!((c(0, 1, m0, m1) - 1.2).abs() < 0.06);
        assert!((c(1, 1, m1, m1) - 1.0).abs() < 0.04);
        assert!(MultiNormal::new(vec![0.0, 0.0], &[1.0, 2.0, 2.0, 1.0]).is_err());
        assert!(MultiNormal::new(vec![0.0, 0.0], &[1.0, 0.5, 0.4, 1.0]).is_err());
        assert!(MultiNormal::independent(vec![0.0], &[f64::NAN]).is_err());
        // A zero variance fixes its variable.
        let fixed = MultiNormal::independent(vec![3.0, 0.0], &[0.0, 1.0]).unwrap();
        assert!(fixed.sample(10, 1).iter().all(|x| x[0] == 3.0));
    }

    #[test]
    fn wilson_and_quantiles_by_hand() {
        // k = 8, n = 10, z = 1.96: (0.8 + 0.19208 ± 1.96 √(0.016 + 0.0096040)) / 1.38416.
        let (lo, hi) = wilson_interval(8, 10, 1.96);
        let h = 1.96 * (0.016f64 + 0.009_604).sqrt();
        assert!((lo - (0.992_08 - h) / 1.384_16).abs() < 1e-12);
        assert!((hi - (0.992_08 + h) / 1.384_16).abs() < 1e-12);
        assert_eq!(wilson_interval(0, 0, 1.96), (0.0, 1.0));
        let s = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile_sorted(&s, 0.5), 3.0);
        assert_eq!(quantile_sorted(&s, 0.95), 4.8);
        assert_eq!(quantile_sorted(&s, 1.0), 5.0);
        assert!(quantile_sorted(&[], 0.5).is_nan());
    }
}
