//! Space-filling metrics of point sets in the unit cube [0, 1]^d.
//!
//! * Centred L2 discrepancy (Hickernell 1998, "A generalized discrepancy and quadrature
//!   error bound", Math. Comp. 67, eq. 5.1c), for n points x_i in [0, 1]^d and
//!   z_ik = |x_ik − ½|:
//!
//!   ```text
//!   CD² = (13/12)^d − (2/n) Σ_i Π_k (1 + ½ z_ik − ½ z_ik²)
//!       + (1/n²) Σ_i Σ_j Π_k (1 + ½ z_ik + ½ z_jk − ½ |x_ik − x_jk|)
//!   ```
//!
//!   It equals Σ_{u ≠ ∅} ∫_{[0, 1]^u} (vol J_u(x) − #{x_i ∈ J_u(x)}/n)² dx, J_u(x) being the
//!   box between x and its nearest vertex in the projection u. Lower is more uniform.
//!   [`centred_l2_discrepancy_squared`] returns CD² (what `scipy.stats.qmc.discrepancy`
//!   reports with `method="CD"`), [`centred_l2_discrepancy`] its square root.
//! * Minimum pairwise Euclidean distance (the maximin criterion; Johnson, Moore & Ylvisaker
//!   1990). Higher is better.
//! * φ_p = (Σ_{i<j} d_ij^(−p))^(1/p) (Morris & Mitchell 1995, "Exploratory designs for
//!   computational experiments", J. Stat. Plan. Inference 43), which tends to
//!   1 / min d_ij as p → ∞. Lower is better.
//! * The Latin-hypercube property (McKay, Beckman & Conover 1979): on every axis each of
//!   the n strata [j/n, (j+1)/n) holds exactly one point.

use crate::domain::check_unit_points;
use crate::error::{Result, SamplingError};

/// CD² of a design in the unit cube (Hickernell 1998); see the module docs.
///
/// Errors if the set is empty, the dimensions differ, or a coordinate is not finite or
/// lies outside [0, 1].
pub fn centred_l2_discrepancy_squared(points_unit: &[Vec<f64>]) -> Result<f64> {
    let d = check_unit_points("centred L2 discrepancy", points_unit)?;
    Ok(cd2_unchecked(points_unit, d))
}

/// Centred L2 discrepancy CD = √CD² (Hickernell 1998); see the module docs.
pub fn centred_l2_discrepancy(points_unit: &[Vec<f64>]) -> Result<f64> {
    // Rounding can leave a tiny negative CD² for near-perfect designs; clamp at zero.
    centred_l2_discrepancy_squared(points_unit).map(|v| v.max(0.0).sqrt())
}

pub(crate) fn cd2_unchecked(points: &[Vec<f64>], d: usize) -> f64 {
    let n = points.len() as f64;
    let mut single = 0.0;
    for p in points {
        single += p
            .iter()
            .map(|&x| {
                let z = (x - 0.5).abs();
                1.0 + 0.5 * z - 0.5 * z * z
            })
            .product::<f64>();
    }
    let mut pair = 0.0;
    for (i, p) in points.iter().enumerate() {
        // Diagonal term, then twice the strict upper triangle.
        pair += p.iter().map(|&x| 1.0 + (x - 0.5).abs()).product::<f64>();
        for q in &points[..i] {
            pair += 2.0
                * p.iter()
                    .zip(q)
                    .map(|(&x, &y)| {
                        1.0 + 0.5 * (x - 0.5).abs() + 0.5 * (y - 0.5).abs() - 0.5 * (x - y).abs()
                    })
                    .product::<f64>();
        }
    }
    (13.0f64 / 12.0).powi(d as i32) - 2.0 / n * single + pair / (n * n)
}

/// Smallest Euclidean distance between two points of the set.
///
/// Works in whatever units the points are in (no [0, 1] check). Errors for fewer than two
/// points, mixed dimensions or non-finite coordinates.
pub fn min_distance(points: &[Vec<f64>]) -> Result<f64> {
    check_pairs("minimum distance", points)?;
    let mut best = f64::INFINITY;
    for (i, p) in points.iter().enumerate() {
        for q in &points[..i] {
            best = best.min(dist2(p, q));
        }
    }
    Ok(best.sqrt())
}

/// Root-mean-square distance from each point to its nearest other point,
/// `√((1/N) Σ_i min_{j≠i} ‖x_i − x_j‖²)`: the typical sample spacing of a design.
///
/// Errors as [`min_distance`].
pub fn rms_nearest_neighbour_distance(points: &[Vec<f64>]) -> Result<f64> {
    check_pairs("nearest-neighbour distance", points)?;
    let sum: f64 = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            points
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, q)| dist2(p, q))
                .fold(f64::INFINITY, f64::min)
        })
        .sum();
    Ok((sum / points.len() as f64).sqrt())
}

/// Morris–Mitchell criterion φ_p = (Σ_{i<j} d_ij^(−p))^(1/p) for `p` > 0.
///
/// Evaluated as d_min (Σ (d_min/d_ij)^p)^(1/p) so that large p does not overflow; a pair of
/// coincident points gives +∞. Errors for fewer than two points, mixed dimensions,
/// non-finite coordinates or an invalid `p`.
pub fn phi_p(points: &[Vec<f64>], p: f64) -> Result<f64> {
    check_exponent(p)?;
    let dmin = min_distance(points)?;
    if dmin == 0.0 {
        return Ok(f64::INFINITY);
    }
    let mut sum = 0.0;
    for (i, a) in points.iter().enumerate() {
        for b in &points[..i] {
            sum += (dmin / dist2(a, b).sqrt()).powf(p);
        }
    }
    Ok(sum.powf(1.0 / p) / dmin)
}

/// Stratum ⌊n x⌋ of a unit coordinate, with x = 1 counted in the last stratum.
pub fn stratum(x: f64, n: usize) -> usize {
    ((x * n as f64).floor().max(0.0) as usize).min(n.saturating_sub(1))
}

/// Whether the unit-cube points form a Latin hypercube: on every axis, each of the n strata
/// [j/n, (j+1)/n) (the last one closed) holds exactly one of the n points.
///
/// False for an empty set, mixed dimensions, or coordinates outside [0, 1] or not finite.
pub fn is_latin_hypercube(points_unit: &[Vec<f64>]) -> bool {
    let Ok(d) = check_unit_points("Latin hypercube check", points_unit) else {
        return false;
    };
    let n = points_unit.len();
    (0..d).all(|k| {
        let mut seen = vec![false; n];
        points_unit.iter().all(|p| {
            let s = stratum(p[k], n);
            !std::mem::replace(&mut seen[s], true)
        })
    })
}

pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

pub(crate) fn check_exponent(p: f64) -> Result<()> {
    if !p.is_finite() || p <= 0.0 {
        return Err(SamplingError::InvalidParameter {
            name: "p",
            value: p,
            expected: "a finite exponent > 0",
        });
    }
    Ok(())
}

fn check_pairs(what: &'static str, points: &[Vec<f64>]) -> Result<()> {
    if points.len() < 2 {
        return Err(SamplingError::TooFew {
            what: "number of points for a pairwise distance",
            min: 2,
            got: points.len(),
        });
    }
    crate::domain::check_points(what, points, points[0].len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_nearest_neighbour_by_hand() {
        // 0, 1, 3 on a line: nearest distances 1, 1, 2 → √((1 + 1 + 4)/3) = √2.
        let pts = vec![vec![0.0], vec![1.0], vec![3.0]];
        let d = rms_nearest_neighbour_distance(&pts).unwrap();
        assert!((d - 2f64.sqrt()).abs() < 1e-15);
        assert!(rms_nearest_neighbour_distance(&pts[..1]).is_err());
    }

    #[test]
    fn one_point_in_one_dimension() {
        // CD² of the single point x in [0, 1] is 1/12 + (x − ½)² (hand algebra of the
        // closed form: 13/12 − 2(1 + a/2 − a²/2) + (1 + a), a = |x − ½|).
        for x in [0.0, 0.1, 0.5, 0.75, 1.0] {
            let got = centred_l2_discrepancy_squared(&[vec![x]]).unwrap();
            let want = 1.0 / 12.0 + (x - 0.5) * (x - 0.5);
            assert!((got - want).abs() < 1e-15, "x={x}: {got} vs {want}");
        }
    }

    #[test]
    fn distances() {
        let pts = vec![vec![0.0, 0.0], vec![3.0, 4.0], vec![0.0, 1.0]];
        assert!((min_distance(&pts).unwrap() - 1.0).abs() < 1e-15);
        // φ_p by hand: distances 5, 1, √18.
        let p = 2.0;
        let want = (5.0f64.powf(-p) + 1.0 + 18.0f64.powf(-p / 2.0)).powf(1.0 / p);
        assert!((phi_p(&pts, p).unwrap() - want).abs() < 1e-14);
        // Large p approaches 1/d_min without overflow.
        assert!((phi_p(&pts, 400.0).unwrap() - 1.0).abs() < 1e-3);
        let dup = vec![vec![0.2], vec![0.2]];
        assert_eq!(phi_p(&dup, 10.0).unwrap(), f64::INFINITY);
    }

    #[test]
    fn metric_errors() {
        assert!(min_distance(&[vec![0.0]]).is_err());
        assert!(phi_p(&[vec![0.0], vec![1.0]], 0.0).is_err());
        assert!(phi_p(&[vec![0.0], vec![1.0]], f64::NAN).is_err());
        assert!(min_distance(&[vec![0.0], vec![f64::NAN]]).is_err());
        assert!(centred_l2_discrepancy(&[]).is_err());
        assert!(centred_l2_discrepancy(&[vec![1.2]]).is_err());
        assert!(centred_l2_discrepancy(&[vec![0.2], vec![0.2, 0.1]]).is_err());
    }

    #[test]
    fn latin_hypercube_check() {
        assert!(is_latin_hypercube(&[vec![0.1, 0.9], vec![0.6, 0.2]]));
        assert!(is_latin_hypercube(&[vec![1.0, 0.0], vec![0.0, 1.0]]));
        assert!(!is_latin_hypercube(&[vec![0.1, 0.9], vec![0.3, 0.2]]));
        assert!(!is_latin_hypercube(&[]));
        assert!(!is_latin_hypercube(&[vec![0.1], vec![1.5]]));
        assert_eq!(stratum(0.999_999, 10), 9);
        assert_eq!(stratum(1.0, 10), 9);
        assert_eq!(stratum(0.3, 10), 3);
    }
}
