//! The multipliers of a solution carried onto another mesh of the same problem, for a
//! primal-dual warm start of the interior-point method after mesh refinement.
//!
//! Each multiplier of the Hermite–Simpson NLP is a discrete sample of a continuous adjoint
//! quantity, scaled by how much of the phase its row or variable stands for. From the
//! stationarity of the Lagrangian with respect to the collocated states and controls
//! (Betts 2010, *Practical Methods for Optimal Control and Estimation Using Nonlinear
//! Programming*, §4.11, the costate estimates of the collocation methods; the segment length
//! h = σ T):
//!
//! - the Simpson defect's multiplier β_k is the costate at the segment, independent of h
//!   (stationarity in x_k: β_{k−1} − β_k = O(h));
//! - the Hermite (midpoint) defect's multiplier α_k is O(h): in x_m,
//!   α_k = (2h/3) (∂f/∂x)ᵀ β_k − (path and bound terms of the midpoint), each O(h);
//! - a path row's multiplier at a point and a bound multiplier of a point's state or control
//!   are a density times the point's quadrature weight: Simpson's (h_{k−1} + h_k)/6 at a
//!   segment end point and 4h_k/6 at a midpoint (trapezoid (h_{k−1} + h_k)/2 for path rows
//!   bounded at the end points only); an interior path point's (θ of a segment) weighs h_k.
//!
//! So on the new mesh: β of the old segment containing the new one, α scaled by the ratio of
//! the lengths, and the point quantities as the old densities (multiplier / weight),
//! interpolated linearly in τ, times the new weights. The rows and variables that do not
//! depend on the mesh (events, phase links, durations, parameters) keep their multipliers.
//! The interior-point method takes the result as its starting duals
//! ([`crate::nlp::IpmSettings::warm_multipliers`]).

use super::{PhaseLayout, Transcription};
use crate::nlp::{NlpSolution, WarmMultipliers};

/// Linear interpolation of the samples `(tau, value)` (increasing τ) at `t`, constant beyond
/// the ends; 0 without samples.
fn interpolate(samples: &[(f64, f64)], t: f64) -> f64 {
    let Some(first) = samples.first() else {
        return 0.0;
    };
    let k = samples.partition_point(|s| s.0 <= t);
    if k == 0 {
        return first.1;
    }
    if k == samples.len() {
        return samples[k - 1].1;
    }
    let (a, b) = (samples[k - 1], samples[k]);
    if b.0 > a.0 {
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    } else {
        a.1
    }
}

/// Quadrature weight (in τ) of point `j` of a phase: Simpson's, or the trapezoid's over the
/// end points when `ends_only`.
fn point_weight(l: &PhaseLayout, j: usize, ends_only: bool) -> f64 {
    let seg = |k: usize| l.sigma.get(k).copied().unwrap_or(0.0);
    let k = j / 2;
    if j % 2 == 1 {
        4.0 * seg(k) / 6.0
    } else {
        let around = if k > 0 { seg(k - 1) } else { 0.0 } + seg(k);
        if ends_only {
            around / 2.0
        } else {
            around / 6.0
        }
    }
}

/// The old segment containing the middle of new segment `k`.
fn containing_segment(old: &PhaseLayout, new: &PhaseLayout, k: usize) -> usize {
    let mid = 0.5 * (new.tau[2 * k] + new.tau[2 * k + 2]);
    (0..old.sigma.len())
        .find(|&s| mid < old.tau[2 * s + 2])
        .unwrap_or(old.sigma.len() - 1)
}

impl Transcription<'_> {
    /// The multipliers of `sol`, a solution of `old` (the same problem on another mesh),
    /// carried onto this transcription's rows and variables (module docs); `None` when the
    /// problems differ in anything but their meshes, or when `sol` has no multipliers.
    pub fn carried_multipliers(
        &self,
        old: &Transcription<'_>,
        sol: &NlpSolution,
    ) -> Option<WarmMultipliers> {
        let same = old.layout.len() == self.layout.len()
            && old.events.len() == self.events.len()
            && old.n - old.param_off == self.n - self.param_off
            && old.layout.iter().zip(&self.layout).all(|(a, b)| {
                (a.nx, a.nu, a.np, a.qrows.len(), a.link_row.is_some())
                    == (b.nx, b.nu, b.np, b.qrows.len(), b.link_row.is_some())
                    && (a.path_pts.len() == a.npts) == (b.path_pts.len() == b.npts)
                    && a.qpts.len() * b.sigma.len() == b.qpts.len() * a.sigma.len()
            })
            && old
                .events
                .iter()
                .zip(&self.events)
                .all(|(a, b)| a.nout == b.nout);
        if !same || sol.multipliers.len() != old.m || sol.bound_multipliers.len() != old.n {
            return None;
        }
        let (lam, z) = (&sol.multipliers, &sol.bound_multipliers);
        let mut out_lam = vec![0.0; self.m];
        let mut out_z = vec![0.0; self.n];
        for (lo, ln) in old.layout.iter().zip(&self.layout) {
            carry_phase(lo, ln, lam, z, &mut out_lam, &mut out_z);
        }
        for (eo, en) in old.events.iter().zip(&self.events) {
            out_lam[en.row..en.row + en.nout].copy_from_slice(&lam[eo.row..eo.row + eo.nout]);
        }
        let np = self.n - self.param_off;
        out_z[self.param_off..].copy_from_slice(&z[old.param_off..old.param_off + np]);
        Some(WarmMultipliers {
            constraints: out_lam,
            bounds: out_z,
            barrier: WarmMultipliers::of(sol).barrier,
        })
    }
}

/// One phase of [`Transcription::carried_multipliers`].
fn carry_phase(
    lo: &PhaseLayout,
    ln: &PhaseLayout,
    lam: &[f64],
    z: &[f64],
    out_lam: &mut [f64],
    out_z: &mut [f64],
) {
    let nx = lo.nx;
    // defects: β (Simpson) as it is, α (Hermite) scaled by the segment lengths
    for k in 0..ln.sigma.len() {
        let s = containing_segment(lo, ln, k);
        let ratio = ln.sigma[k] / lo.sigma[s];
        let (ro, rn) = (lo.defect_row + 2 * s * nx, ln.defect_row + 2 * k * nx);
        for i in 0..nx {
            out_lam[rn + i] = ratio * lam[ro + i];
            out_lam[rn + nx + i] = lam[ro + nx + i];
        }
    }
    // path rows at the collocation points: densities over the trapezoid or Simpson weights
    let ends_only = lo.path_pts.len() < lo.npts;
    for i in 0..lo.np {
        let samples: Vec<(f64, f64)> = lo
            .path_pts
            .iter()
            .enumerate()
            .map(|(pi, &j)| {
                let w = point_weight(lo, j, ends_only);
                (lo.tau[j], lam[lo.path_row + pi * lo.np + i] / w)
            })
            .collect();
        for (pi, &j) in ln.path_pts.iter().enumerate() {
            let w = point_weight(ln, j, ends_only);
            out_lam[ln.path_row + pi * ln.np + i] = w * interpolate(&samples, ln.tau[j]);
        }
    }
    // path rows at the interior points: densities over the segment lengths
    let nq = lo.qrows.len();
    let at = |l: &PhaseLayout, q: usize| {
        let (k, w) = l.qpts[q];
        // θ from the point's Lagrange weights: w₁ − w₀ = 2θ − 1
        let theta = 0.5 * (1.0 + w[2] - w[0]);
        (k, l.tau[2 * k] + theta * l.sigma[k])
    };
    for ii in 0..nq {
        let samples: Vec<(f64, f64)> = (0..lo.qpts.len())
            .map(|q| {
                let (k, t) = at(lo, q);
                (t, lam[lo.qpath_row + q * nq + ii] / lo.sigma[k])
            })
            .collect();
        for q in 0..ln.qpts.len() {
            let (k, t) = at(ln, q);
            out_lam[ln.qpath_row + q * nq + ii] = ln.sigma[k] * interpolate(&samples, t);
        }
    }
    if let (Some(ro), Some(rn)) = (lo.link_row, ln.link_row) {
        out_lam[rn..rn + nx].copy_from_slice(&lam[ro..ro + nx]);
    }
    // bound multipliers of the points' states and controls: densities over Simpson's weights
    for v in 0..lo.nv {
        let samples: Vec<(f64, f64)> = (0..lo.npts)
            .map(|j| {
                (
                    lo.tau[j],
                    z[lo.off + j * lo.nv + v] / point_weight(lo, j, false),
                )
            })
            .collect();
        for j in 0..ln.npts {
            out_z[ln.off + j * ln.nv + v] =
                point_weight(ln, j, false) * interpolate(&samples, ln.tau[j]);
        }
    }
    out_z[ln.t_var] = z[lo.t_var];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_inside_and_constant_outside() {
        let s = [(0.0, 1.0), (0.5, 3.0), (1.0, 3.0)];
        assert_eq!(interpolate(&s, -1.0), 1.0);
        assert_eq!(interpolate(&s, 0.25), 2.0);
        assert_eq!(interpolate(&s, 0.75), 3.0);
        assert_eq!(interpolate(&s, 2.0), 3.0);
        assert_eq!(interpolate(&[], 0.3), 0.0);
    }
}
