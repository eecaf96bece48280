//! Evaluation-throughput benchmark of the surrogate (exposed as `mecomap bench surrogate`).
//!
//! Fits a 3-D model at fixed ε to `n_centres` pseudo-random centres (SplitMix64 stream from
//! `seed`; Steele, Lea & Flood, OOPSLA 2014) of a smooth function, then times
//! [`RbfModel::predict_batch`] on `n_points` pseudo-random points on one thread, and checks the
//! fast path against [`RbfModel::predict_reference`] (library `exp`) on a subset.

use super::rbf::RbfModel;
use super::spec::{InputAxis, ModelSpec, OutputInfo, RbfParams};
use super::{Result, SurrogateError};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Result of [`eval_throughput`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThroughputReport {
    /// Number of RBF centres.
    pub n_centres: usize,
    /// Number of inputs (3).
    pub n_dims: usize,
    /// Number of points evaluated in the timed loop.
    pub n_points: usize,
    /// Wall time of the timed loop, s.
    pub elapsed_s: f64,
    /// Points evaluated per second (one thread).
    pub points_per_s: f64,
    /// Kernel evaluations (points × centres) per second.
    pub kernels_per_s: f64,
    /// Nanoseconds per point.
    pub ns_per_point: f64,
    /// Largest |fast − reference| / (1 + |reference|) on the checked subset.
    pub max_rel_deviation: f64,
    /// Sum of all predictions (defeats dead-code elimination; reproducible for a seed).
    pub checksum: f64,
}

struct SplitMix64(u64);

impl SplitMix64 {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Times the evaluation of a 3-D surrogate with `n_centres` centres at `n_points` points (one
/// thread). Building the model costs O(n_centres³) and is not timed; keep `n_centres` to a few
/// thousand.
pub fn eval_throughput(n_centres: usize, n_points: usize, seed: u64) -> Result<ThroughputReport> {
    if n_centres == 0 || n_points == 0 {
        return Err(SurrogateError::BadOption {
            option: "bench surrogate",
            reason: format!("n_centres = {n_centres} and n_points = {n_points} must be ≥ 1"),
        });
    }
    let mut rng = SplitMix64(seed);
    let spec = ModelSpec::from_domain(
        vec![
            InputAxis::new("velocity_m_s", "m/s", 1400.0, 2400.0)?,
            InputAxis::new("fpa_deg", "deg", 10.0, 50.0)?,
            InputAxis::new("downrange_km", "km", 10.0, 80.0)?,
        ],
        OutputInfo::new("landing_mass_kg", "kg"),
    );
    let to_phys = |u: [f64; 3]| {
        vec![
            1400.0 + 1000.0 * u[0],
            10.0 + 40.0 * u[1],
            10.0 + 70.0 * u[2],
        ]
    };
    let centres: Vec<Vec<f64>> = (0..n_centres)
        .map(|_| to_phys([rng.next_f64(), rng.next_f64(), rng.next_f64()]))
        .collect();
    let values: Vec<f64> = centres
        .iter()
        .map(|p| 5000.0 - 1.2 * (p[0] - 1400.0) + 8.0 * p[1] - 0.02 * p[2] * p[2])
        .collect();
    // ε = 6 keeps random centres well conditioned; the nugget ladder covers near-duplicates.
    let model = RbfModel::fit(&spec, &centres, &values, &RbfParams::fixed(6.0))?;
    let mut points = Vec::with_capacity(n_points * 3);
    for _ in 0..n_points {
        points.extend(to_phys([rng.next_f64(), rng.next_f64(), rng.next_f64()]));
    }
    let mut out = vec![0.0; n_points];
    // Warm-up on a slice, then the timed loop.
    let warm = n_points.min(1000);
    model.predict_batch(&points[..warm * 3], &mut out[..warm])?;
    let t0 = Instant::now();
    model.predict_batch(&points, &mut out)?;
    let elapsed_s = t0.elapsed().as_secs_f64().max(1e-9);
    let checksum: f64 = out.iter().sum();
    let mut max_rel_deviation = 0.0f64;
    for k in 0..n_points.min(2000) {
        let r = model.predict_reference(&points[3 * k..3 * k + 3])?;
        max_rel_deviation = max_rel_deviation.max((out[k] - r).abs() / (1.0 + r.abs()));
    }
    let pps = n_points as f64 / elapsed_s;
    Ok(ThroughputReport {
        n_centres,
        n_dims: 3,
        n_points,
        elapsed_s,
        points_per_s: pps,
        kernels_per_s: pps * n_centres as f64,
        ns_per_point: 1e9 / pps,
        max_rel_deviation,
        checksum,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_benchmark_runs_and_is_accurate() {
        let r = eval_throughput(40, 500, 7).unwrap();
        assert_eq!(r.n_points, 500);
        assert!(r.points_per_s > 0.0 && r.checksum.is_finite());
        assert!(r.max_rel_deviation < 1e-12, "{}", r.max_rel_deviation);
        assert!(eval_throughput(0, 10, 1).is_err());
    }
}
