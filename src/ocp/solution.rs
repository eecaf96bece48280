//! Solution of an optimal control problem in physical units, with the Hermite–Simpson
//! interpolant: per segment [t_k, t_k + h], s = (t − t_k)/h,
//!
//! ```text
//!   x(s) = (2s³ − 3s² + 1) x_k + (s³ − 2s² + s) h f_k + (−2s³ + 3s²) x_{k+1} + (s³ − s²) h f_{k+1}
//!   u(s) = (1 − s)(1 − 2s) u_k + 4s(1 − s) u_m + s(2s − 1) u_{k+1}
//! ```
//!
//! (the cubic Hermite state whose midpoint value is the collocated x_m, and the quadratic
//! control through the three collocated values; Betts 2010, §4.6.4).

// Index loops mirror the equations (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use crate::nlp::{NlpSolution, SolveStats, Status};

use super::guess::{OcpGuess, PhaseGuess};

/// One phase of a solution.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseSolution {
    /// Phase name.
    pub name: String,
    /// Start time (sum of the previous durations).
    pub start_time: f64,
    /// Duration.
    pub duration: f64,
    /// Times of the collocation points (end points and midpoints, 2N+1).
    pub times: Vec<f64>,
    /// States at the points.
    pub states: Vec<Vec<f64>>,
    /// Controls at the points.
    pub controls: Vec<Vec<f64>>,
    /// State derivatives f(x, u) at the points.
    pub state_rates: Vec<Vec<f64>>,
    /// Points where path constraints are enforced (indices into `times`).
    pub path_points: Vec<usize>,
    /// Multipliers of the defects per segment (midpoint defects, then Simpson defects), in the
    /// scaled NLP's units.
    pub defect_multipliers: Vec<Vec<f64>>,
    /// Multipliers of the path constraints at `path_points` (scaled NLP units).
    pub path_multipliers: Vec<Vec<f64>>,
}

impl PhaseSolution {
    /// Segment index and s ∈ [0, 1] for time t (clamped to the phase).
    fn locate(&self, t: f64) -> (usize, f64, f64) {
        let ns = (self.times.len() - 1) / 2;
        if ns == 0 {
            return (0, 0.0, 0.0);
        }
        let mut k = 0;
        while k + 1 < ns && t >= self.times[2 * k + 2] {
            k += 1;
        }
        let t0 = self.times[2 * k];
        let h = self.times[2 * k + 2] - t0;
        let s = if h > 0.0 {
            ((t - t0) / h).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (k, s, h)
    }

    /// Interpolated state at time t (cubic Hermite per segment).
    pub fn state_at(&self, t: f64) -> Vec<f64> {
        if self.times.len() < 3 {
            return self.states[0].clone();
        }
        let (k, s, h) = self.locate(t);
        let (x0, x1) = (&self.states[2 * k], &self.states[2 * k + 2]);
        let (f0, f1) = (&self.state_rates[2 * k], &self.state_rates[2 * k + 2]);
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        (0..x0.len())
            .map(|i| h00 * x0[i] + h10 * h * f0[i] + h01 * x1[i] + h11 * h * f1[i])
            .collect()
    }

    /// Interpolated control at time t (quadratic per segment).
    pub fn control_at(&self, t: f64) -> Vec<f64> {
        if self.times.len() < 3 {
            return self.controls[0].clone();
        }
        let (k, s, _) = self.locate(t);
        let (u0, um, u1) = (
            &self.controls[2 * k],
            &self.controls[2 * k + 1],
            &self.controls[2 * k + 2],
        );
        let l0 = (1.0 - s) * (1.0 - 2.0 * s);
        let lm = 4.0 * s * (1.0 - s);
        let l1 = s * (2.0 * s - 1.0);
        (0..u0.len())
            .map(|i| l0 * u0[i] + lm * um[i] + l1 * u1[i])
            .collect()
    }

    /// Final state.
    pub fn final_state(&self) -> &[f64] {
        &self.states[self.states.len() - 1]
    }
}

/// Solution of an [`super::Ocp`].
#[derive(Debug, Clone, PartialEq)]
pub struct OcpSolution {
    /// Solver status.
    pub status: Status,
    /// Reason for the status.
    pub message: String,
    /// Mayer objective Φ (physical, without the regulariser).
    pub objective: f64,
    /// Final scaled constraint violation (∞-norm).
    pub constraint_violation: f64,
    /// Final scaled KKT (stationarity) residual.
    pub kkt_residual: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Solver counters and timings.
    pub stats: SolveStats,
    /// Phases.
    pub phases: Vec<PhaseSolution>,
    /// Static parameters.
    pub parameters: Vec<f64>,
    /// Event function values (physical).
    pub event_values: Vec<Vec<f64>>,
    /// Event constraint multipliers (scaled NLP units).
    pub event_multipliers: Vec<Vec<f64>>,
    /// The raw NLP solution (scaled), e.g. for diagnostics.
    pub nlp: NlpSolution,
}

impl OcpSolution {
    /// This solution with the iterations and statistics of an `earlier` solve added: a
    /// restart's or a fallback's result carries the cost of what came before it.
    pub fn after(mut self, earlier: &OcpSolution) -> Self {
        self.iterations += earlier.iterations;
        self.stats.add(&earlier.stats);
        self
    }

    /// A guess reproducing this solution (warm start, possibly on another mesh).
    pub fn to_guess(&self) -> OcpGuess {
        OcpGuess {
            phases: self
                .phases
                .iter()
                .map(|p| PhaseGuess {
                    duration: p.duration,
                    // τ of every collocation point (the mesh need not be uniform)
                    tau: p
                        .times
                        .iter()
                        .enumerate()
                        .map(|(j, t)| {
                            if p.duration > 0.0 {
                                ((t - p.start_time) / p.duration).clamp(0.0, 1.0)
                            } else {
                                j as f64 / (p.times.len() - 1).max(1) as f64
                            }
                        })
                        .collect(),
                    states: p.states.clone(),
                    controls: p.controls.clone(),
                })
                .collect(),
            parameters: self.parameters.clone(),
            multipliers: Some(crate::nlp::WarmMultipliers::of(&self.nlp)),
        }
    }
}
