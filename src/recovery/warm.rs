//! Warm starts from a solved neighbour (issue #5 item 3; issue #6 items 4 and 5: the batch's
//! retries and its polishing pass).
//!
//! A [`WarmStart`] is a compact, serialisable copy of a solved recovery problem: its strategy,
//! its entry-burn structure and, per phase, the duration (s) and the collocation-point samples
//! on the normalised phase time τ ∈ [0, 1] (states `[r (m), v (m/s), m (kg)]` ECEF, controls
//! as laid out by the phase: body axis and/or throttle), i.e. an [`OcpGuess`] in physical
//! units. [`solve_recovery_warm`] solves the recovery problem of another MECO condition from
//! it.
//!
//! # Adapting the guess to the new MECO state
//!
//! The MECO state x₀ is fixed in the problem, and the neighbour's differs by
//! Δx = x₀ − x_w(0). The guess is shifted (the *decaying shift*, [`WarmStart::guess_for`]):
//!
//! ```text
//!   r, v (first phase):  x_j ← x_j + Δx (1 − τ_j)        (the ballistic arc; later phases kept)
//!   m (every phase):     m_j ← m_j + Δm                   (ṁ does not depend on m)
//! ```
//!
//! so the guess starts exactly at x₀, keeps the neighbour's touchdown and end game, and spreads
//! the defect over the ballistic arc instead of concentrating it in the first segment (without
//! the shift the SQP's bound projection puts x₀ at the first node and leaves the jump in the
//! first defect). The mass shift matters when the neighbour's solution is a minimum-MECO-mass
//! one (it starts above the MECO mass); for a feasible neighbour Δm = 0.
//!
//! Measured (DRL, 4 segments per phase, A = 1900 m/s, 50°, 85 km solved cold, four neighbours
//! B up to 100 m/s, 5° and 5 km away; `warm_start_adaptation_comparison` in
//! `tests/recovery_warm.rs`): every warm solve converged, with 908 SQP iterations in all with
//! the shift and 856 without; three neighbours reached the same optimum either way, the fourth
//! (2000 m/s, 45°, 90 km) a 46.6 kg better one with the shift (1652.17 against 1605.58 kg).
//! A cold solve of one of them took 225 iterations for its kept structure (and solves both
//! structures). The shift is kept: for polishing, the optimum reached matters more than a few
//! iterations.
//!
//! # Mesh
//!
//! The warm problem is transcribed on the neighbour's mesh, rebuilt from the τ of its
//! collocation points (segment end points at the even indices): a neighbour refined where its
//! loads needed it ([`super::refine`]) hands its refinement on, and a solution warm-started from
//! itself is its own optimum again.
//!
//! # Structures
//!
//! Only the neighbour's structure is solved (from the warm guess); the other structure is not
//! solved. Rationale: the warm start serves a retry or the polishing pass, both of which come
//! after a cold solve of the sample that already tried both structures from the guidance
//! law; the batch keeps the better record ([`crate::batch::BatchRecord::better_than`]), so a
//! second cold solve here would only repeat work (it doubles the time of a polishing attempt).
//! A warm-start solve is otherwise the cold one: warm restarts after an iteration limit, and
//! the minimum-MECO-mass problem when the main one is infeasible (its first guess is then the
//! warm guess, mass-lifted).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::config::{Config, Strategy};
use crate::dynamics::{RecoveryDynamics, NX};
use crate::meco::MecoInputs;
use crate::ocp::{OcpGuess, PhaseGuess};

use super::assess::burn_delta_v_m_s;
use super::options::RecoveryOptions;
use super::pipeline::solve_structures;
use super::solution::{RecoveryError, RecoverySolution, Result, Structure};

/// One phase of a [`WarmStart`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WarmPhase {
    /// Phase duration, s.
    pub duration_s: f64,
    /// Normalised sample times τ ∈ [0, 1], non-decreasing.
    pub tau: Vec<f64>,
    /// States `[x, y, z (m), vx, vy, vz (m/s), m (kg)]` (ECEF) at the samples.
    pub states: Vec<Vec<f64>>,
    /// Controls at the samples (the phase's layout: body axis, then throttle when burning).
    pub controls: Vec<Vec<f64>>,
}

/// A solved neighbour, as a first guess for another MECO condition (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WarmStart {
    /// Strategy of the solved problem.
    pub strategy: Strategy,
    /// Its entry-burn structure (stored as its [`Structure::as_str`] name).
    #[serde(with = "structure_name")]
    pub structure: Structure,
    /// Its phases, in order.
    pub phases: Vec<WarmPhase>,
    /// The NLP multipliers of the solution, for a primal-dual warm start of a problem on the
    /// same mesh ([`crate::ocp::OcpGuess::multipliers`]; absent in journals of older versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multipliers: Option<crate::nlp::WarmMultipliers>,
}

/// A warm start that does not fit its problem: a guess error of the transcription's kind.
fn warm_error(m: String) -> RecoveryError {
    RecoveryError::Ocp(crate::ocp::OcpError::Guess(format!("warm start: {m}")))
}

/// Serde of a [`Structure`] as its name (`with_entry_burn`, `without_entry_burn`).
mod structure_name {
    use super::Structure;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(s: &Structure, ser: S) -> Result<S::Ok, S::Error> {
        ser.serialize_str(s.as_str())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Structure, D::Error> {
        let name = String::deserialize(d)?;
        [Structure::WithEntryBurn, Structure::WithoutEntryBurn]
            .into_iter()
            .find(|s| s.as_str() == name)
            .ok_or_else(|| {
                serde::de::Error::custom(format!(
                    "unknown structure `{name}` (expected with_entry_burn or without_entry_burn)"
                ))
            })
    }
}

/// Number of phases of a strategy's structure.
pub fn phase_count(strategy: Strategy, structure: Structure) -> usize {
    let base = match strategy {
        Strategy::Drl => 3,
        Strategy::Rtls => 4,
    };
    base + usize::from(structure == Structure::WithEntryBurn)
}

impl WarmStart {
    /// The warm start of a solved recovery problem: its kept structure and solution (the
    /// collocation points at their τ; [`solve_recovery_warm`] rebuilds the mesh from them). `None` without
    /// a solution or structure, or when a value is not finite (it could not be stored in JSON).
    pub fn from_solution(sol: &RecoverySolution) -> Option<Self> {
        let structure = sol.structure?;
        let s = sol.solution.as_ref()?;
        let guess = s.to_guess();
        let phases: Vec<WarmPhase> = guess
            .phases
            .iter()
            .cloned()
            .map(|p| WarmPhase {
                duration_s: p.duration,
                tau: p.tau,
                states: p.states,
                controls: p.controls,
            })
            .collect();
        let multipliers = guess
            .multipliers
            .filter(|m| m.constraints.iter().chain(&m.bounds).all(|v| v.is_finite()));
        let w = Self {
            strategy: sol.strategy,
            structure,
            phases,
            multipliers,
        };
        w.check().ok()?;
        Some(w)
    }

    /// Checks the phase count against the structure, the sample sizes and finiteness.
    pub fn check(&self) -> Result<()> {
        let bad = |m: String| Err(warm_error(m));
        let n = phase_count(self.strategy, self.structure);
        if self.phases.len() != n {
            return bad(format!(
                "{} phases for the {} {} structure, expected {n}",
                self.phases.len(),
                self.strategy.name(),
                self.structure.as_str()
            ));
        }
        for (k, p) in self.phases.iter().enumerate() {
            if p.tau.is_empty() || p.tau.len() != p.states.len() || p.tau.len() != p.controls.len()
            {
                return bad(format!(
                    "phase {k}: tau, states and controls must be non-empty and of equal length"
                ));
            }
            if !(p.duration_s.is_finite() && p.duration_s >= 0.0) {
                return bad(format!("phase {k}: duration {} s", p.duration_s));
            }
            if p.states.iter().any(|x| x.len() != NX) {
                return bad(format!("phase {k}: a state without {NX} components"));
            }
            let nu = p.controls[0].len();
            if p.controls.iter().any(|u| u.len() != nu) {
                return bad(format!("phase {k}: controls of different sizes"));
            }
            let finite = p
                .tau
                .iter()
                .chain(p.states.iter().flatten())
                .chain(p.controls.iter().flatten())
                .all(|v| v.is_finite());
            if !finite {
                return bad(format!("phase {k}: a non-finite sample"));
            }
            if p.tau.windows(2).any(|w| w[1] < w[0]) {
                return bad(format!("phase {k}: tau is not non-decreasing"));
            }
        }
        Ok(())
    }

    /// The first guess for the MECO state `x0`: this solution with the decaying shift of the
    /// module docs (r and v of the first phase by Δx (1 − τ), the mass everywhere by Δm).
    pub fn guess_for(&self, x0: &[f64; NX]) -> Result<OcpGuess> {
        self.check()?;
        let start = &self.phases[0].states[0];
        let d: Vec<f64> = (0..NX).map(|i| x0[i] - start[i]).collect();
        let phases = self
            .phases
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let states = p
                    .states
                    .iter()
                    .zip(&p.tau)
                    .map(|(x, &t)| {
                        let mut x = x.clone();
                        if k == 0 {
                            let w = 1.0 - t.clamp(0.0, 1.0);
                            for i in 0..6 {
                                x[i] += d[i] * w;
                            }
                        }
                        x[6] += d[6];
                        x
                    })
                    .collect();
                PhaseGuess {
                    duration: p.duration_s,
                    tau: p.tau.clone(),
                    states,
                    controls: p.controls.clone(),
                }
            })
            .collect();
        Ok(OcpGuess {
            phases,
            parameters: vec![],
            multipliers: self.multipliers.clone(),
        })
    }

    /// The final mass of the stored solution, kg (its landing mass; m_dry for a
    /// minimum-MECO-mass solution).
    pub fn final_mass_kg(&self) -> f64 {
        self.phases
            .last()
            .and_then(|p| p.states.last())
            .map_or(f64::NAN, |x| x[6])
    }
}

/// Solves the recovery problem of `inputs` warm-started from `warm` (a solved neighbour, or
/// the same condition's own solution): only `warm.structure` is solved, from
/// [`WarmStart::guess_for`] the MECO state of `inputs` (see the module docs). `opts` as for
/// [`super::solve_recovery_with`] (its `structures` are ignored).
///
/// Errors for malformed input: an invalid MECO condition ([`RecoveryError::Meco`]), a warm
/// start of another strategy ([`RecoveryError::Strategy`]) or one that does not fit its
/// structure ([`RecoveryError::Ocp`] with a [`crate::ocp::OcpError::Guess`] naming what is
/// wrong). Every numerical outcome is a status in the result.
pub fn solve_recovery_warm(
    cfg: &Config,
    inputs: &MecoInputs,
    dynm: &Arc<RecoveryDynamics>,
    opts: &RecoveryOptions,
    warm: &WarmStart,
) -> Result<RecoverySolution> {
    if warm.strategy != inputs.strategy {
        return Err(RecoveryError::Strategy {
            expected: inputs.strategy.name(),
            got: warm.strategy.name(),
        });
    }
    inputs.check()?;
    if cfg.solver.structure != crate::config::StructureChoice::Auto
        && !opts.structures.contains(&warm.structure)
    {
        return Err(RecoveryError::Structure {
            allowed: opts.structures.first().map_or("none", |s| s.as_str()),
            got: warm.structure.as_str(),
        });
    }
    let (r, v) = inputs.ecef(cfg, &dynm.earth)?;
    let x0 = [r[0], r[1], r[2], v[0], v[1], v[2], cfg.vehicle.meco_mass_kg];
    let guess = warm.guess_for(&x0)?;
    let mut o = opts.clone();
    o.structures = vec![warm.structure];
    o.sqp.warm_start = true;
    o.sqp.central_bound_multipliers = true;
    let strategy = inputs.strategy;
    let (mut out, kept) = solve_structures(cfg, dynm, strategy, &o, |structure| {
        let mut prob = match strategy {
            Strategy::Drl => {
                super::drl::build_drl_warm(cfg, dynm, &x0, guess.clone(), structure, &o)
            }
            Strategy::Rtls => {
                super::rtls::build_rtls_warm(cfg, dynm, &x0, guess.clone(), structure, &o)
            }
        };
        // the neighbour's mesh (refined where its loads needed it, `super::refine`)
        for (ph, wp) in prob.ocp.phases.iter_mut().zip(&warm.phases) {
            if let Some(m) = mesh_of(&wp.tau) {
                ph.mesh = m;
            }
        }
        Ok(prob)
    });
    if strategy == Strategy::Rtls {
        if let (Some(prob), Some(sol)) = (kept, &out.solution) {
            out.boostback_dv_m_s = burn_delta_v_m_s(&prob.phases[0], &sol.phases[0]);
        }
    }
    Ok(out)
}

/// The mesh fractions of a phase from the τ of its collocation points (end points at the
/// even indices), or `None` when they do not form a mesh (even count, a non-positive
/// segment, too many segments).
fn mesh_of(tau: &[f64]) -> Option<Vec<f64>> {
    if tau.len() < 3 || tau.len().is_multiple_of(2) {
        return None;
    }
    let m: Vec<f64> = tau.windows(3).step_by(2).map(|w| w[2] - w[0]).collect();
    let total: f64 = m.iter().sum();
    let ok = m.len() <= super::refine::MAX_SEGMENTS_PER_PHASE
        && m.iter().all(|s| s.is_finite() && *s > 0.0)
        && (total - 1.0).abs() < 1e-9;
    ok.then(|| m.iter().map(|s| s / total).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phase(n: usize, nu: usize, x0: f64) -> WarmPhase {
        WarmPhase {
            duration_s: 10.0,
            tau: (0..n).map(|j| j as f64 / (n - 1) as f64).collect(),
            states: (0..n)
                .map(|j| vec![x0 + j as f64, 0.0, 0.0, 1.0, 0.0, 0.0, 2000.0 - j as f64])
                .collect(),
            controls: vec![vec![0.5; nu]; n],
        }
    }

    fn warm() -> WarmStart {
        WarmStart {
            strategy: Strategy::Drl,
            structure: Structure::WithoutEntryBurn,
            phases: vec![phase(5, 0, 0.0), phase(5, 3, 4.0), phase(5, 4, 8.0)],
            multipliers: None,
        }
    }

    /// The shifted guess starts at x0, keeps the later phases' positions, shifts the mass.
    #[test]
    fn decaying_shift_starts_at_x0_and_fades() {
        let w = warm();
        let x0 = [10.0, 1.0, -2.0, 3.0, 0.5, 0.0, 2010.0];
        let g = w.guess_for(&x0).unwrap();
        assert_eq!(g.phases[0].states[0], x0.to_vec());
        // half way: half the shift
        assert!((g.phases[0].states[2][0] - (2.0 + 5.0)).abs() < 1e-12);
        // end of the first phase and later phases: positions unchanged, mass shifted by 10 kg
        assert!((g.phases[0].states[4][0] - 4.0).abs() < 1e-12);
        assert_eq!(g.phases[1].states[3][0], w.phases[1].states[3][0]);
        assert!((g.phases[2].states[4][6] - (w.phases[2].states[4][6] + 10.0)).abs() < 1e-12);
        assert!((w.final_mass_kg() - 1996.0).abs() < 1e-12);
    }

    #[test]
    fn the_mesh_is_rebuilt_from_the_collocation_points() {
        let tau = [0.0, 0.125, 0.25, 0.375, 0.5, 0.75, 1.0];
        assert_eq!(mesh_of(&tau), Some(vec![0.25, 0.25, 0.5]));
        assert_eq!(mesh_of(&tau[..6]), None);
        assert_eq!(mesh_of(&[0.0, 0.0, 0.0, 0.5, 1.0]), None);
    }

    #[test]
    fn malformed_warm_starts_are_errors() {
        let mut w = warm();
        w.structure = Structure::WithEntryBurn;
        assert!(matches!(
            w.check(),
            Err(RecoveryError::Ocp(crate::ocp::OcpError::Guess(_)))
        ));
        let mut w = warm();
        w.phases[1].states[2][3] = f64::NAN;
        assert!(w.check().is_err());
        let mut w = warm();
        w.phases[2].states[1].pop();
        assert!(w.check().is_err());
        let mut w = warm();
        w.phases[0].tau.swap(1, 2);
        assert!(w.guess_for(&[0.0; NX]).is_err());
        // JSON round trip (the journal's format)
        let w = warm();
        let back: WarmStart = serde_json::from_str(&serde_json::to_string(&w).unwrap()).unwrap();
        assert_eq!(back, w);
    }
}
