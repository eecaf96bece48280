//! The trim corridor `α ≤ α_max(M)` of the aerodynamic phase (seed 001 §3.6: "the AoA Entry
//! Corridor delineates specific areas within the Mach–AoA plane where a stable and static trim
//! solution can be identified"; SPEC §3: in the aerodynamic phases α stays inside the FQA's
//! corridor α_max(M)).
//!
//! # α_max at a Mach node
//!
//! Taken from the same trimmed database the trajectory model interpolates (its `delta_trim_deg`
//! and `trimmable` columns, or the in-memory FQA of the built-in model). Along α ≥ 0 at one Mach
//! node, let `k` be the last node of the run of trimmable nodes that starts at α = 0. When every
//! node is trimmable, α_max is the table's largest α (beyond it the coefficients are held).
//! Otherwise the fins saturate between `α_k` and `α_{k+1}`. α_max is then where the trim
//! deflection reaches the limit δ_max. It is found by extrapolating |δ_trim| with the quadratic
//! through the last three trimmable nodes (Newton form about α_k, linear when only two exist),
//! and kept inside `[α_k, α_{k+1}]`:
//!
//! ```text
//!   |δ|(α_k + t) = |δ_k| + b t + c t (t + h),   h = α_k − α_{k−1},
//!   b = [|δ_k|, |δ_{k−1}|],  c = [|δ_k|, |δ_{k−1}|, |δ_{k−2}|]   (divided differences)
//!   α_max = α_k + t*,  t* the smallest root ≥ 0 of |δ|(α_k + t) = δ_max
//! ```
//!
//! The saturated nodes carry a best-effort deflection, not the root, so they cannot be used.
//! On the default vehicle this reproduces the exact saturation angle of the continuous
//! correlation model within 0.05° (test `val_alpha_max_matches_the_continuous_trim_limit`).
//!
//! # Between the nodes
//!
//! `cos α_max(M)` is interpolated with the modified-Akima Hermite cubic of [`super::interp`].
//! That is C¹ in M, like the aerodynamic coefficients, and held constant outside the Mach range.
//! The path row is `cos α − cos α_max(M) ≥ 0` (SPEC §2.4: the angle enters through its cosine,
//! never through arccos).
//!
//! # What is not imposed
//!
//! The corridor's lower edge is not imposed. On the default vehicle, at M ≥ 3, the
//! statically unstable band |α| ≲ 2° about the base-first attitude is such an edge (SM < 0 at
//! α = 0 there). The ballistic arc flies α = 0 by prescription (SPEC §3), and SPEC §3 names only
//! the upper limit α_max(M).

use std::path::Path;

use super::csvio::{self, CsvTable};
use super::interp::BicubicHermite;
use super::{invalid, AeroError, FqaResult, Result};

/// The trim corridor's upper edge α_max(M) (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct TrimCorridor {
    mach: Vec<f64>,
    alpha_max_deg: Vec<f64>,
    margin_deg: f64,
    cos_alpha_max: BicubicHermite,
}

impl TrimCorridor {
    /// The corridor from nodal trim data on a complete Mach × α grid. Index `i_mach ·
    /// alpha_deg.len() + i_alpha` for `delta_trim_deg` and `trimmable`. `max_deflection_deg`
    /// is the fin limit δ_max.
    pub fn from_nodes(
        mach: &[f64],
        alpha_deg: &[f64],
        delta_trim_deg: &[f64],
        trimmable: &[bool],
        max_deflection_deg: f64,
    ) -> Result<Self> {
        super::database::check_axis("mach", mach)?;
        super::database::check_axis("alpha_deg", alpha_deg)?;
        let na = alpha_deg.len();
        let n = mach.len() * na;
        if delta_trim_deg.len() != n || trimmable.len() != n {
            return Err(AeroError::InvalidTable(format!(
                "trim corridor: {}×{} grid needs {n} deflections and flags, got {} and {}",
                mach.len(),
                na,
                delta_trim_deg.len(),
                trimmable.len()
            )));
        }
        if !(max_deflection_deg.is_finite() && max_deflection_deg > 0.0) {
            return Err(invalid(
                "max_deflection_deg",
                format!("must be finite and > 0, got {max_deflection_deg}"),
            ));
        }
        let j0 = alpha_deg.iter().position(|&a| a == 0.0).ok_or_else(|| {
            AeroError::InvalidTable("trim corridor: the table needs an α = 0 node".into())
        })?;
        let alpha = &alpha_deg[j0..];
        let mut alpha_max_deg = Vec::with_capacity(mach.len());
        for (i, &m) in mach.iter().enumerate() {
            let row = i * na + j0..(i + 1) * na;
            let d: Vec<f64> = delta_trim_deg[row.clone()]
                .iter()
                .map(|v| v.abs())
                .collect();
            let a =
                row_alpha_max(alpha, &d, &trimmable[row], max_deflection_deg).ok_or_else(|| {
                    AeroError::InvalidTable(format!(
                        "trim corridor: the vehicle cannot be trimmed at α = 0, Mach {m}"
                    ))
                })?;
            alpha_max_deg.push(a);
        }
        Self::build(mach.to_vec(), alpha_max_deg, 0.0)
    }

    /// The corridor of a flying-qualities analysis (its settings' fin limit).
    pub fn from_fqa(fqa: &FqaResult) -> Result<Self> {
        let delta: Vec<f64> = fqa.points.iter().map(|p| p.delta_trim_deg).collect();
        let trimmable: Vec<bool> = fqa.points.iter().map(|p| p.trimmable).collect();
        Self::from_nodes(
            &fqa.mach,
            &fqa.alpha_deg,
            &delta,
            &trimmable,
            fqa.settings.max_deflection_deg,
        )
    }

    /// The corridor of a trimmed CSV with the columns `mach, alpha_deg, delta_trim_deg,
    /// trimmable` (as `trimmed.csv` of `mecomap fqa`), for the fin limit `max_deflection_deg`.
    pub fn from_csv(path: impl AsRef<Path>, max_deflection_deg: f64) -> Result<Self> {
        let t = CsvTable::read(path.as_ref())?;
        let m = t.numeric_column("mach")?;
        let a = t.numeric_column("alpha_deg")?;
        let d = t.numeric_column("delta_trim_deg")?;
        let flags = t.bool_column("trimmable")?;
        let (mach, alpha, slots) = csvio::grid_slots(&t, &m, &a)?;
        let mut delta = vec![f64::NAN; slots.len()];
        let mut trimmable = vec![false; slots.len()];
        for (r, &k) in slots.iter().enumerate() {
            delta[k] = d[r];
            trimmable[k] = flags[r];
        }
        Self::from_nodes(&mach, &alpha, &delta, &trimmable, max_deflection_deg).map_err(|e| {
            AeroError::Csv {
                path: t.path().to_path_buf(),
                line: 1,
                message: e.to_string(),
            }
        })
    }

    fn build(mach: Vec<f64>, alpha_max_deg: Vec<f64>, margin_deg: f64) -> Result<Self> {
        let mut values = Vec::with_capacity(2 * mach.len());
        for a in &alpha_max_deg {
            let c = (a - margin_deg).max(0.0).to_radians().cos();
            values.extend([c, c]);
        }
        let cos_alpha_max = BicubicHermite::new(&mach, &[0.0, 1.0], &values)?;
        Ok(Self {
            mach,
            alpha_max_deg,
            margin_deg,
            cos_alpha_max,
        })
    }

    /// The same corridor narrowed by `margin_deg` (≥ 0) at every Mach node: the optimiser
    /// imposes it with a margin so that the re-propagated trajectory stays inside.
    pub fn with_margin(&self, margin_deg: f64) -> Self {
        Self::build(
            self.mach.clone(),
            self.alpha_max_deg.clone(),
            margin_deg.max(0.0),
        )
        .expect("the nodes were checked when the corridor was built")
    }

    /// The Mach nodes and α_max at each, deg (without margin).
    pub fn nodes(&self) -> (&[f64], &[f64]) {
        (&self.mach, &self.alpha_max_deg)
    }

    /// The margin this corridor is imposed with, deg.
    pub fn margin_deg(&self) -> f64 {
        self.margin_deg
    }

    /// Smallest α_max over the Mach nodes, deg (without margin): an α limit below it makes the
    /// corridor redundant.
    pub fn min_alpha_max_deg(&self) -> f64 {
        self.alpha_max_deg
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// `cos α_max(M)` (with the margin) and its first and second derivatives with respect
    /// to Mach.
    pub fn cos_alpha_max(&self, mach: f64) -> (f64, f64, f64) {
        let v = self.cos_alpha_max.eval(mach, 0.0);
        (v.value, v.d_dx, v.d2_dx2)
    }

    /// α_max(M) of the interpolant, deg (with the margin).
    pub fn alpha_max_deg(&self, mach: f64) -> f64 {
        self.cos_alpha_max(mach)
            .0
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }

    /// The corridor's edge at `mach` without the margin, deg: what a flown α is judged
    /// against.
    pub fn edge_deg(&self, mach: f64) -> f64 {
        self.alpha_max_deg(mach) + self.margin_deg
    }
}

/// α_max along one Mach row (α ≥ 0 from α = 0; |δ_trim|; trimmable flags); `None` when α = 0
/// is not trimmable.
fn row_alpha_max(alpha: &[f64], delta_abs: &[f64], trimmable: &[bool], dmax: f64) -> Option<f64> {
    if !trimmable.first().copied().unwrap_or(false) {
        return None;
    }
    let k = trimmable.iter().take_while(|&&t| t).count() - 1;
    if k + 1 == alpha.len() {
        return Some(alpha[k]);
    }
    if k == 0 {
        return Some(alpha[0]);
    }
    // Newton form about α_k: |δ|(α_k + t) = d_k + b t + c t (t + h), h = α_k − α_{k−1}.
    let h = alpha[k] - alpha[k - 1];
    let b = (delta_abs[k] - delta_abs[k - 1]) / h;
    let c = if k >= 2 {
        let b_prev = (delta_abs[k - 1] - delta_abs[k - 2]) / (alpha[k - 1] - alpha[k - 2]);
        (b - b_prev) / (alpha[k] - alpha[k - 2])
    } else {
        0.0
    };
    let gap = dmax - delta_abs[k];
    let slope = b + c * h;
    let disc = slope * slope + 4.0 * c * gap;
    let t = if disc >= 0.0 && slope + disc.sqrt() > 0.0 {
        // the root nearest α_k, in the form without cancellation
        2.0 * gap / (slope + disc.sqrt())
    } else if b > 0.0 {
        gap / b
    } else {
        0.0
    };
    Some((alpha[k] + t).clamp(alpha[k], alpha[k + 1]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::{flying_qualities, trim_point, AeroGeometry, AeroGrid, ComponentBuildUp};

    /// The angle where the continuous model's trim deflection reaches δ_max, by bisection on
    /// the `trimmable` flag of [`trim_point`] (the exact saturation of the correlation model).
    fn exact_trim_limit_deg(model: &ComponentBuildUp, mach: f64, lo: f64, hi: f64) -> f64 {
        let settings = crate::aero::FqaSettings::default();
        let trims = |a: f64| {
            trim_point(model, &settings, mach, a.to_radians())
                .unwrap()
                .trimmable
        };
        let (mut lo, mut hi) = (lo, hi);
        assert!(
            trims(lo) && !trims(hi),
            "Mach {mach}: no bracket [{lo}, {hi}]"
        );
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if trims(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// α_max of the table rule against the exact saturation angle of the continuous
    /// correlation model at every Mach node. Tolerance 0.05°: the quadratic extrapolation of
    /// |δ_trim| over the table's 1° steps misses the growth of its curvature toward the fins'
    /// stall (measured 0.04° at worst); half the 0.1° by which the corridor is judged.
    #[test]
    fn val_alpha_max_matches_the_continuous_trim_limit() {
        let model = ComponentBuildUp::new(AeroGeometry::default()).unwrap();
        let grid = AeroGrid::default();
        let fqa = flying_qualities(
            &model,
            &crate::aero::FqaSettings::default(),
            &grid.mach,
            &grid.alpha_deg,
        )
        .unwrap();
        let c = TrimCorridor::from_fqa(&fqa).unwrap();
        let (mach, amax) = c.nodes();
        let mut worst: f64 = 0.0;
        for (&m, &a) in mach.iter().zip(amax) {
            let exact = exact_trim_limit_deg(&model, m, a - 1.0, a + 1.0);
            worst = worst.max((a - exact).abs());
            assert!((a - exact).abs() < 0.05, "Mach {m}: {a} vs exact {exact}");
            // The interpolant reproduces the node.
            assert!((c.alpha_max_deg(m) - a).abs() < 1e-9);
        }
        assert!(worst > 0.0);
        assert!(c.min_alpha_max_deg() > 11.0 && c.min_alpha_max_deg() < 14.0);
    }

    #[test]
    fn derivative_matches_central_differences_and_margin_narrows() {
        let c = TrimCorridor::built_in().unwrap();
        for m in [0.6, 1.03, 2.2, 3.7, 6.4] {
            let (_, d, _) = c.cos_alpha_max(m);
            let h = 1e-6;
            let fd = (c.cos_alpha_max(m + h).0 - c.cos_alpha_max(m - h).0) / (2.0 * h);
            assert!(
                (d - fd).abs() < 1e-7 * (1.0 + fd.abs()),
                "Mach {m}: {d} vs {fd}"
            );
        }
        let narrow = c.with_margin(0.5);
        for m in [0.5, 2.0, 7.0] {
            assert!((c.alpha_max_deg(m) - narrow.alpha_max_deg(m) - 0.5).abs() < 1e-9);
        }
        // Held outside the Mach range.
        assert_eq!(c.cos_alpha_max(20.0).1, 0.0);
        assert_eq!(c.alpha_max_deg(20.0), c.alpha_max_deg(7.0));
    }

    #[test]
    fn rows_that_cannot_trim_at_zero_are_rejected() {
        let mach = [1.0, 2.0];
        let alpha = [0.0, 1.0, 2.0];
        let delta = [0.0, 5.0, 10.0, 0.0, 5.0, 10.0];
        let mut flags = [true, true, false, true, true, true];
        let c = TrimCorridor::from_nodes(&mach, &alpha, &delta, &flags, 12.0).unwrap();
        // Mach 1: saturates between 1° and 2°: 1 + (12 − 5)/5 clamped to 2.
        assert_eq!(c.nodes().1, &[2.0, 2.0]);
        // Two trimmable nodes only: linear, 1 + (7 − 5)/5.
        let c = TrimCorridor::from_nodes(&mach, &alpha, &delta, &flags, 7.0).unwrap();
        assert!((c.nodes().1[0] - 1.4).abs() < 1e-12);
        flags[3] = false;
        let e = TrimCorridor::from_nodes(&mach, &alpha, &delta, &flags, 7.0).unwrap_err();
        assert!(e.to_string().contains("Mach 2"), "{e}");
        assert!(TrimCorridor::from_nodes(&mach, &alpha, &delta[..5], &flags, 7.0).is_err());
    }

    #[test]
    fn csv_corridor_equals_the_in_memory_one() {
        let c = TrimCorridor::built_in().unwrap();
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/aero/trimmed.csv");
        let f = TrimCorridor::from_csv(path, 15.0).unwrap();
        for (a, b) in c.nodes().1.iter().zip(f.nodes().1) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
        let e = TrimCorridor::from_csv(
            concat!(env!("CARGO_MANIFEST_DIR"), "/configs/aero/untrimmed.csv"),
            15.0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("delta_trim_deg"), "{e}");
    }
}
