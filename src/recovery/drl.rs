//! The downrange-landing (DRL) optimal-control problem (SPEC §3; seed 001 §4.1, Table 1).
//!
//! Phases (burning ones marked *): ballistic arc, entry burn*, aerodynamic coast, landing
//! burn*. With `solver.entry_burn_min_s = 0` (default) the entry burn is a phase whose duration
//! may vanish and one problem covers both structures; with a minimum burn the "without entry
//! burn" structure (the entry burn dropped) is solved as well and the better kept (SPEC §3,
//! "Phases that may vanish"); the report says which structure was flown.
//!
//! ```text
//!   maximise   m(t_f)
//!   subject to ẋ = f(x, u, τ)                          (seed 001 eq. 1, crate::dynamics)
//!              x(0) = x_MECO, m(0) = 2000 kg            (fixed MECO state)
//!              ‖u‖ = 1, τ ∈ [τ_min, τ_max] while burning, m ≥ m_dry
//!              h(r) ≥ 0 everywhere
//!              q ≤ q_max, q̇ ≤ q̇_max, n_x ≤ n_x,max, α ≤ α_max   (all phases but the ballistic arc)
//!              h(r_f) = 0,  v_f = −v_td r̂_f,  u_f · r̂_f ≥ cos 5°   (touchdown)
//!              T_entry burn ≥ solver.entry_burn_min_s, other durations ≥ 0
//! ```
//!
//! The seed penalised the touchdown altitude and speed in the cost; here they are hard event
//! constraints (SPEC §3), with a vertical touchdown velocity (a documented, stricter choice).
//! `r̂_f = r_f/‖r_f‖` is the geocentric radial direction (the local vertical of the default
//! spherical Earth). In the ballistic arc the attitude is prescribed, u = −v̂
//! ([`AttitudeMode::BaseFirst`]); elsewhere the attitude changes between nodes carry the small
//! regulariser `solver.attitude_regularisation`. Attitude changes between phases are
//! instantaneous (3-DoF model).
//!
//! Scaling (SPEC §3): positions relative to the guessed landing point in units of 10 km,
//! velocities in 1 km/s, mass relative to the MECO mass in 1000 kg, durations in units of
//! their guessed value (at least 10 s), the objective −m_f / 1000 kg; every constraint row is
//! divided by its physical scale (path rows by their limits, the touchdown altitude by 100 m,
//! the touchdown velocity by 1 m/s).
//!
//! Solve: the NLP solver of `solver.method` (default the interior-point method of
//! [`crate::nlp`]) from the guidance-law guess of [`super::guess`], started with the
//! interior-point warm-start settings ([`DrlOptions::guess_barrier_small`]: the problem has
//! several local optima and a cold start's first steps leave the basin of the guess); when
//! nothing ends feasible nor with a computed margin, once more from the cold settings, the
//! better kept. A solve ended by a numerical failure is warm-started from its last iterate
//! ([`DrlOptions::warm_restarts`]).

use std::sync::Arc;

use crate::config::{Config, Strategy};
use crate::dynamics::{RecoveryDynamics, NX};
use crate::meco::MecoInputs;
use crate::ocp::OcpGuess;

pub use super::assess::{PeakLoads, TouchdownReport};
use super::guess::{propagate_guidance, GuidedTrajectory};
pub use super::options::{DrlOptions, RecoveryOptions};
use super::phase::{AttitudeMode, PathLimits, RecoveryPhase};
use super::pipeline::solve_structures;
use super::problem::{assemble, PhaseSpec};
pub use super::problem::{DrlProblem, RecoveryProblem};
use super::solution::better_result;
pub use super::solution::{Attempt, RecoveryError, RecoverySolution, Result, Structure};

/// Builds the DRL problem of `structure` from the MECO state `x0` and a guidance trajectory.
pub fn build_drl(
    cfg: &Config,
    dynm: &Arc<RecoveryDynamics>,
    x0: &[f64; NX],
    guided: &GuidedTrajectory,
    structure: Structure,
    opts: &DrlOptions,
) -> DrlProblem {
    build_drl_from(cfg, dynm, x0, GuessSource::Guided(guided), structure, opts)
}

/// Builds the DRL problem of `structure` with a given first guess (a warm start,
/// [`super::warm`]); positions are scaled about the guess's final position. The guess must
/// have the structure's phase count (checked by the transcription when solved).
pub fn build_drl_warm(
    cfg: &Config,
    dynm: &Arc<RecoveryDynamics>,
    x0: &[f64; NX],
    guess: OcpGuess,
    structure: Structure,
    opts: &DrlOptions,
) -> DrlProblem {
    build_drl_from(cfg, dynm, x0, GuessSource::Given(guess), structure, opts)
}

/// Where the first guess of a problem comes from: the guidance law, or given (warm start).
pub(crate) enum GuessSource<'a, G> {
    /// Built from a guidance-law trajectory.
    Guided(&'a G),
    /// Given as is.
    Given(OcpGuess),
}

fn build_drl_from(
    cfg: &Config,
    dynm: &Arc<RecoveryDynamics>,
    x0: &[f64; NX],
    source: GuessSource<'_, GuidedTrajectory>,
    structure: Structure,
    opts: &DrlOptions,
) -> DrlProblem {
    let c = &cfg.constraints;
    let limits = PathLimits {
        max_dynamic_pressure_pa: c.max_dynamic_pressure_pa,
        max_heat_flux_w_m2: c.max_heat_flux_w_m2,
        max_axial_load_g: c.max_axial_load_g,
        max_aoa_deg: c.max_aoa_drl_deg - opts.aoa_margin_deg,
    };
    let ballistic_limits = opts.loads_in_ballistic_arc.then_some(limits);
    let mk = |burning, att, lim| {
        let mut p = RecoveryPhase::new(dynm.clone(), burning, att, lim);
        p.unit_band = opts.unit_band;
        p
    };
    let ballistic = mk(false, AttitudeMode::BaseFirst, ballistic_limits);
    let entry = mk(true, AttitudeMode::Free, Some(limits));
    let mut aero = mk(false, AttitudeMode::Free, Some(limits));
    aero.trim_corridor = super::phase::corridor_for_limit(dynm, &limits, opts.aoa_margin_deg);
    let landing = mk(true, AttitudeMode::Free, Some(limits));
    let spec = match structure {
        Structure::WithEntryBurn => {
            let ph = [ballistic, entry, aero, landing];
            let guess = match &source {
                GuessSource::Guided(g) => g.ocp_guess_with_entry_burn(&ph, opts.entry_burn_min_s),
                GuessSource::Given(g) => g.clone(),
            };
            PhaseSpec {
                phases: ph.to_vec(),
                guess,
                names: vec![
                    "ballistic arc",
                    super::problem::ENTRY_BURN_PHASE,
                    "aerodynamic coast",
                    "landing burn",
                ],
                structure,
                duration_min_s: vec![0.0, opts.entry_burn_min_s, 0.0, 0.0],
            }
        }
        Structure::WithoutEntryBurn => {
            let ph = [ballistic, aero, landing];
            let guess = match &source {
                GuessSource::Guided(g) => g.ocp_guess_without_entry_burn(&ph),
                GuessSource::Given(g) => g.clone(),
            };
            PhaseSpec {
                phases: ph.to_vec(),
                guess,
                names: vec!["ballistic arc", "aerodynamic coast", "landing burn"],
                structure,
                duration_min_s: vec![0.0, 0.0, 0.0],
            }
        }
    };
    let center = match &source {
        GuessSource::Guided(g) => {
            let rf = g.phases[3].final_state();
            [rf[0], rf[1], rf[2]]
        }
        // the given guess's landing point (the MECO position if it has no samples)
        GuessSource::Given(g) => g
            .phases
            .last()
            .and_then(|p| p.states.last())
            .filter(|x| x.len() >= 3)
            .map_or([x0[0], x0[1], x0[2]], |x| [x[0], x[1], x[2]]),
    };
    assemble(cfg, dynm, x0, &center, spec, None, opts)
}

/// Solves the DRL problem for a MECO condition (both phase structures, keeping the better).
///
/// Errors only for malformed input (an invalid MECO condition, a strategy other than DRL, an
/// aerodynamic table that cannot be loaded); every numerical outcome — including a guess
/// propagation that fails — is a status in the result.
pub fn solve_drl(cfg: &Config, inputs: &MecoInputs) -> Result<RecoverySolution> {
    check_inputs(inputs)?;
    let dynm = Arc::new(crate::dynamics::RecoveryDynamics::from_config(cfg)?);
    solve_drl_with(cfg, inputs, &dynm, &DrlOptions::from_config(cfg))
}

fn check_inputs(inputs: &MecoInputs) -> Result<()> {
    if inputs.strategy != Strategy::Drl {
        return Err(RecoveryError::Strategy {
            expected: Strategy::Drl.name(),
            got: inputs.strategy.name(),
        });
    }
    inputs.check()?;
    Ok(())
}

/// [`solve_drl`] with explicit dynamics and options.
pub fn solve_drl_with(
    cfg: &Config,
    inputs: &MecoInputs,
    dynm: &Arc<RecoveryDynamics>,
    opts: &DrlOptions,
) -> Result<RecoverySolution> {
    check_inputs(inputs)?;
    let (r, v) = inputs.ecef(cfg, &dynm.earth)?;
    let m0 = cfg.vehicle.meco_mass_kg;
    let x0 = [r[0], r[1], r[2], v[0], v[1], v[2], m0];
    let solve = |opts: &DrlOptions| {
        solve_structures(cfg, dynm, Strategy::Drl, opts, |structure| {
            let mut gs = opts.guidance.clone();
            if structure == Structure::WithoutEntryBurn {
                gs.entry_burn_duration_s = Some(0.0);
            }
            let guided = propagate_guidance(dynm, &x0, &gs).map_err(|e| e.to_string())?;
            Ok(build_drl(cfg, dynm, &x0, &guided, structure, opts))
        })
        .0
    };
    let mut o = opts.clone();
    o.sqp.warm_start = opts.sqp.warm_start || opts.guess_barrier_small;
    let out = solve(&o);
    // (a caller who asked for warm-start settings gets no cold fallback)
    if !opts.guess_barrier_small
        || opts.sqp.warm_start
        || out.feasible
        || out.min_meco_mass_kg.is_finite()
    {
        return Ok(out);
    }
    // nothing from the small barrier: once more from the cold start (DrlOptions docs)
    o.sqp.warm_start = false;
    let mut cold = solve(&o);
    let time_s = out.time_s + cold.time_s;
    let mut attempts = out.attempts.clone();
    attempts.append(&mut cold.attempts);
    let mut stats = out.nlp_stats.clone();
    stats.add(&cold.nlp_stats);
    let (guess_s, verify_s) = (
        out.guess_time_s + cold.guess_time_s,
        out.verify_time_s + cold.verify_time_s,
    );
    let mut kept = if better_result(&cold, &out) {
        cold
    } else {
        out
    };
    kept.time_s = time_s;
    kept.attempts = attempts;
    kept.nlp_stats = stats;
    kept.guess_time_s = guess_s;
    kept.verify_time_s = verify_s;
    Ok(kept)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ocp::Transcription;

    fn setup() -> (Config, Arc<RecoveryDynamics>, [f64; NX]) {
        let cfg = Config::default();
        let dynm = Arc::new(crate::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
        let inputs = MecoInputs {
            strategy: Strategy::Drl,
            velocity_m_s: 1900.0,
            fpa_deg: 50.0,
            third: 85.0,
        };
        let (r, v) = inputs.ecef(&cfg, &dynm.earth).unwrap();
        (cfg, dynm, [r[0], r[1], r[2], v[0], v[1], v[2], 2000.0])
    }

    /// Both structures transcribe, and their guesses start at MECO and are finite.
    #[test]
    fn both_structures_build() {
        let (cfg, dynm, x0) = setup();
        let opts = DrlOptions::from_config(&cfg);
        for (structure, nph) in [
            (Structure::WithEntryBurn, 4),
            (Structure::WithoutEntryBurn, 3),
        ] {
            let mut gs = opts.guidance.clone();
            if structure == Structure::WithoutEntryBurn {
                gs.entry_burn_duration_s = Some(0.0);
            }
            let guided = propagate_guidance(&dynm, &x0, &gs).unwrap();
            let prob = build_drl(&cfg, &dynm, &x0, &guided, structure, &opts);
            assert_eq!(prob.ocp.phases.len(), nph);
            assert_eq!(prob.guess.phases.len(), nph);
            assert_eq!(prob.guess.phases[0].states[0], x0.to_vec());
            let tr = Transcription::new(&prob.ocp).unwrap();
            let z = tr.initial_point(&prob.guess).unwrap();
            assert!(z.iter().all(|v| v.is_finite()));
            if structure == Structure::WithEntryBurn {
                assert!(prob.guess.phases[1].duration >= opts.entry_burn_min_s);
                assert_eq!(prob.ocp.phases[1].duration_lower, opts.entry_burn_min_s);
            }
        }
    }

    /// The transcription's Hessian blocks with the exact second derivatives against those
    /// from forward differences of the exact Jacobians, on the DRL problem with its entry burn
    /// and its interior path points, at the guidance-law guess with multipliers of O(1): the
    /// scaling, the T·w weights and the block layout of the exact path. The differences'
    /// error is first order in the step: the worst entry's, relative to max(1, |H_ij|), must
    /// be below 5e-4 at a step of 1e-7 of the scaled variables and shrink at least fivefold
    /// from a step of 1e-6 (there it is about 3e-3, in the aerodynamic coast's velocity and
    /// attitude entries).
    #[test]
    fn val_exact_transcription_hessian_matches_differences() {
        use crate::nlp::Nlp;
        let (cfg, dynm, x0) = setup();
        let opts = DrlOptions::from_config(&cfg);
        let guided = propagate_guidance(&dynm, &x0, &opts.guidance).unwrap();
        let prob = build_drl(&cfg, &dynm, &x0, &guided, Structure::WithEntryBurn, &opts);
        let mut tr = Transcription::new(&prob.ocp).unwrap();
        let z = tr.initial_point(&prob.guess).unwrap();
        let lambda: Vec<f64> = (0..tr.num_constraints())
            .map(|i| (1.7 * i as f64).sin())
            .collect();
        let shapes = tr.hessian_structure();
        let mut blocks_with = |step: Option<f64>| {
            let mut b: Vec<Vec<f64>> = shapes
                .iter()
                .map(|s| vec![0.0; s.vars.len() * s.vars.len()])
                .collect();
            tr.set_finite_difference_hessian(step);
            tr.hessian(&z, 1.0, &lambda, &mut b).unwrap();
            b
        };
        let exact = blocks_with(None);
        let worst = |fd: &[Vec<f64>]| {
            exact
                .iter()
                .flatten()
                .zip(fd.iter().flatten())
                .map(|(e, f)| (e - f).abs() / f.abs().max(1.0))
                .fold(0.0_f64, f64::max)
        };
        let (coarse, fine) = (
            worst(&blocks_with(Some(1e-6))),
            worst(&blocks_with(Some(1e-7))),
        );
        assert!(
            fine < 5e-4,
            "worst relative difference {fine:e} at a step of 1e-7"
        );
        assert!(
            coarse > 5.0 * fine,
            "differences at 1e-6 {coarse:e}, at 1e-7 {fine:e}"
        );
        // not vacuous: the point blocks carry curvature
        let largest = exact.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(largest > 1e-3, "largest Hessian entry {largest:e}");
    }

    #[test]
    fn invalid_inputs_are_errors() {
        let cfg = Config::default();
        let mut inputs = MecoInputs::nominal(&cfg, Strategy::Drl);
        inputs.fpa_deg = 95.0;
        assert!(matches!(
            solve_drl(&cfg, &inputs),
            Err(RecoveryError::Meco(_))
        ));
        let rtls = MecoInputs::nominal(&cfg, Strategy::Rtls);
        assert!(matches!(
            solve_drl(&cfg, &rtls),
            Err(RecoveryError::Strategy { .. })
        ));
    }
}
