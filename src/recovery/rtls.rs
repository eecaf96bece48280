//! The return-to-launch-site (RTLS) optimal-control problem (SPEC §3; seed 001 §4.1, Table 1).
//!
//! Phases (burning ones marked *): boost-back burn*, ballistic arc, entry burn*, aerodynamic
//! coast, landing burn*. With `solver.entry_burn_min_s = 0` (default) the entry burn is a phase
//! whose duration may vanish and one problem covers both structures; with a minimum burn the
//! "without entry burn" structure (the entry burn dropped) is solved as well and the better kept
//! (SPEC §3, "Phases that may vanish"); the report says which structure was flown.
//!
//! ```text
//!   maximise   m(t_f)
//!   subject to ẋ = f(x, u, τ)                          (seed 001 eq. 1, crate::dynamics)
//!              x(0) = x_MECO, m(0) = 2000 kg            (fixed MECO state)
//!              ‖u‖ = 1, τ ∈ [τ_min, τ_max] while burning, m ≥ m_dry
//!              h(r) ≥ 0 everywhere
//!              q ≤ q_max, q̇ ≤ q̇_max, n_x ≤ n_x,max, α ≤ α_max,RTLS
//!                                                      (phases 2–5: all but the boost-back)
//!              r_f = r_pad,  v_f = −v_td r̂_f,  u_f · r̂_f ≥ cos 5°   (touchdown on the pad)
//!              T_entry burn ≥ solver.entry_burn_min_s, other durations ≥ 0
//! ```
//!
//! The seed imposed the RTLS final state as hard boundary conditions; here the pad position
//! (`[landing]`, altitude `pad_altitude_m`) is three equality rows of the touchdown event of
//! [`super::problem`], with the vertical 2 m/s touchdown velocity and the 5° attitude cone of
//! the DRL problem. In the ballistic arc the attitude is prescribed, u = −v̂
//! ([`AttitudeMode::BaseFirst`], so α ≡ 0 there and only q, q̇ and n_x are constrained); in the
//! other phases the attitude changes between nodes carry the small regulariser
//! `solver.attitude_regularisation`. Attitude changes between phases are instantaneous
//! (3-DoF model).
//!
//! Scaling as for DRL ([`super::problem`]), with positions relative to the pad in units of
//! 10 km. First guess: [`super::rtls_guess`]. The boost-back Δv, ∫ F/m dt over the first
//! phase, is reported in [`RecoverySolution::boostback_dv_m_s`]. [`solve_rtls`] uses
//! [`RecoveryOptions::rtls_from_config`] (AoA margin 0.1° inside the table edge, ‖u‖² band,
//! one duration scale, gliding first guess: see there why).

use std::sync::Arc;

use crate::config::{Config, Strategy};
use crate::dynamics::{RecoveryDynamics, NX};
use crate::earth::geodesy::GeoPoint;
use crate::meco::MecoInputs;

use super::assess::burn_delta_v_m_s;
use super::drl::GuessSource;
use super::guess::GuidedTrajectory;
use super::options::RecoveryOptions;
use super::phase::{AttitudeMode, PathLimits, RecoveryPhase};
use super::pipeline::solve_structures;
use super::problem::{assemble, PhaseSpec, RecoveryProblem};
use super::rtls_guess::{propagate_rtls_guidance, RtlsGuided};
use super::solution::{RecoveryError, RecoverySolution, Result, Structure};

/// Phase names of the RTLS problem with an entry burn.
pub const PHASE_NAMES: [&str; 5] = [
    "boost-back burn",
    "ballistic arc",
    super::problem::ENTRY_BURN_PHASE,
    "aerodynamic coast",
    "landing burn",
];

/// ECEF position of the pad of `[landing]`, m.
pub fn pad_ecef_m(cfg: &Config, dynm: &RecoveryDynamics) -> [f64; 3] {
    let l = &cfg.landing;
    dynm.earth.geodesy.to_ecef(&GeoPoint {
        latitude_deg: l.pad_latitude_deg,
        longitude_deg: l.pad_longitude_deg,
        altitude_m: l.pad_altitude_m,
    })
}

/// Builds the RTLS problem of `structure` from the MECO state `x0` and a guidance trajectory.
pub fn build_rtls(
    cfg: &Config,
    dynm: &Arc<RecoveryDynamics>,
    x0: &[f64; NX],
    guided: &RtlsGuided,
    structure: Structure,
    opts: &RecoveryOptions,
) -> RecoveryProblem {
    build_rtls_from(cfg, dynm, x0, GuessSource::Guided(guided), structure, opts)
}

/// Builds the RTLS problem of `structure` with a given first guess (a warm start,
/// [`super::warm`]). The guess must have the structure's phase count (checked by the
/// transcription when solved).
pub fn build_rtls_warm(
    cfg: &Config,
    dynm: &Arc<RecoveryDynamics>,
    x0: &[f64; NX],
    guess: crate::ocp::OcpGuess,
    structure: Structure,
    opts: &RecoveryOptions,
) -> RecoveryProblem {
    build_rtls_from(cfg, dynm, x0, GuessSource::Given(guess), structure, opts)
}

fn build_rtls_from(
    cfg: &Config,
    dynm: &Arc<RecoveryDynamics>,
    x0: &[f64; NX],
    source: GuessSource<'_, RtlsGuided>,
    structure: Structure,
    opts: &RecoveryOptions,
) -> RecoveryProblem {
    let c = &cfg.constraints;
    let limits = PathLimits {
        max_dynamic_pressure_pa: c.max_dynamic_pressure_pa,
        max_heat_flux_w_m2: c.max_heat_flux_w_m2,
        max_axial_load_g: c.max_axial_load_g,
        max_aoa_deg: c.max_aoa_rtls_deg - opts.aoa_margin_deg,
    };
    let mk = |burning, att, lim| {
        let mut p = RecoveryPhase::new(dynm.clone(), burning, att, lim);
        p.unit_band = opts.unit_band;
        p
    };
    let boost = mk(true, AttitudeMode::Free, None);
    let ballistic = mk(false, AttitudeMode::BaseFirst, Some(limits));
    let entry = mk(true, AttitudeMode::Free, Some(limits));
    let mut aero = mk(false, AttitudeMode::Free, Some(limits));
    aero.trim_corridor = super::phase::corridor_for_limit(dynm, &limits, opts.aoa_margin_deg);
    let landing = mk(true, AttitudeMode::Free, Some(limits));
    let spec = match structure {
        Structure::WithEntryBurn => {
            let ph = [ballistic, entry, aero, landing];
            let guess = match &source {
                GuessSource::Guided(guided) => {
                    let mut g = guided
                        .descent
                        .ocp_guess_with_entry_burn(&ph, opts.entry_burn_min_s);
                    g.phases
                        .insert(0, GuidedTrajectory::phase_guess(&guided.boostback, &boost));
                    g
                }
                GuessSource::Given(g) => g.clone(),
            };
            let mut phases = vec![boost];
            phases.extend(ph);
            PhaseSpec {
                phases,
                guess,
                names: PHASE_NAMES.to_vec(),
                structure,
                duration_min_s: vec![0.0, 0.0, opts.entry_burn_min_s, 0.0, 0.0],
            }
        }
        Structure::WithoutEntryBurn => {
            let ph = [ballistic, aero, landing];
            let guess = match &source {
                GuessSource::Guided(guided) => {
                    let mut g = guided.descent.ocp_guess_without_entry_burn(&ph);
                    g.phases
                        .insert(0, GuidedTrajectory::phase_guess(&guided.boostback, &boost));
                    g
                }
                GuessSource::Given(g) => g.clone(),
            };
            let mut phases = vec![boost];
            phases.extend(ph);
            PhaseSpec {
                phases,
                guess,
                names: vec![
                    PHASE_NAMES[0],
                    PHASE_NAMES[1],
                    PHASE_NAMES[3],
                    PHASE_NAMES[4],
                ],
                structure,
                duration_min_s: vec![0.0; 4],
            }
        }
    };
    let pad = pad_ecef_m(cfg, dynm);
    assemble(cfg, dynm, x0, &pad, spec, Some(pad), opts)
}

fn check_inputs(inputs: &MecoInputs) -> Result<()> {
    if inputs.strategy != Strategy::Rtls {
        return Err(RecoveryError::Strategy {
            expected: Strategy::Rtls.name(),
            got: inputs.strategy.name(),
        });
    }
    inputs.check()?;
    Ok(())
}

/// The MECO state `[r, v, m]` (ECEF, Earth-relative velocity, MECO mass) of RTLS inputs.
pub fn meco_state(cfg: &Config, dynm: &RecoveryDynamics, inputs: &MecoInputs) -> Result<[f64; NX]> {
    check_inputs(inputs)?;
    let (r, v) = inputs.ecef(cfg, &dynm.earth)?;
    let m0 = cfg.vehicle.meco_mass_kg;
    Ok([r[0], r[1], r[2], v[0], v[1], v[2], m0])
}

/// The first guess of `structure` for the MECO state `x0`.
pub fn rtls_guess(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    x0: &[f64; NX],
    structure: Structure,
    opts: &RecoveryOptions,
) -> super::guess::Result<RtlsGuided> {
    let mut gs = opts.guidance.clone();
    if structure == Structure::WithoutEntryBurn {
        gs.entry_burn_duration_s = Some(0.0);
    }
    propagate_rtls_guidance(dynm, x0, &pad_ecef_m(cfg, dynm), &gs, &opts.boostback)
}

/// Solves the RTLS problem for a MECO condition (both phase structures, keeping the better).
///
/// Errors only for malformed input (an invalid MECO condition, a strategy other than RTLS, an
/// aerodynamic table that cannot be loaded); every numerical outcome — including a guess
/// propagation that fails — is a status in the result.
pub fn solve_rtls(cfg: &Config, inputs: &MecoInputs) -> Result<RecoverySolution> {
    check_inputs(inputs)?;
    let dynm = Arc::new(crate::dynamics::RecoveryDynamics::from_config(cfg)?);
    solve_rtls_with(cfg, inputs, &dynm, &RecoveryOptions::rtls_from_config(cfg))
}

/// [`solve_rtls`] with explicit dynamics and options.
pub fn solve_rtls_with(
    cfg: &Config,
    inputs: &MecoInputs,
    dynm: &Arc<RecoveryDynamics>,
    opts: &RecoveryOptions,
) -> Result<RecoverySolution> {
    let x0 = meco_state(cfg, dynm, inputs)?;
    let (mut out, kept) = solve_structures(cfg, dynm, Strategy::Rtls, opts, |structure| {
        let guided = rtls_guess(cfg, dynm, &x0, structure, opts).map_err(|e| e.to_string())?;
        Ok(build_rtls(cfg, dynm, &x0, &guided, structure, opts))
    });
    if let (Some(prob), Some(sol)) = (kept, &out.solution) {
        out.boostback_dv_m_s = burn_delta_v_m_s(&prob.phases[0], &sol.phases[0]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autodiff::vec3;
    use crate::ocp::{PhaseDynamics, Transcription};

    fn setup() -> (Config, Arc<RecoveryDynamics>, [f64; NX]) {
        let cfg = Config::default();
        let dynm = Arc::new(crate::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
        let inputs = MecoInputs {
            strategy: Strategy::Rtls,
            velocity_m_s: 1700.0,
            fpa_deg: 70.0,
            third: 35.0,
        };
        let x0 = meco_state(&cfg, &dynm, &inputs).unwrap();
        (cfg, dynm, x0)
    }

    /// Both structures transcribe; their guesses start at MECO, are finite and continuous,
    /// the boost-back guess reverses the horizontal velocity and lands near the pad.
    #[test]
    fn both_structures_build() {
        let (cfg, dynm, x0) = setup();
        let opts = RecoveryOptions::rtls_from_config(&cfg);
        let pad = pad_ecef_m(&cfg, &dynm);
        for (structure, nph) in [
            (Structure::WithEntryBurn, 5),
            (Structure::WithoutEntryBurn, 4),
        ] {
            let guided = rtls_guess(&cfg, &dynm, &x0, structure, &opts).unwrap();
            eprintln!(
                "{}: boost-back {:.2} s at {:.2}°, pad miss {:.1} m, entry burn {:.2} s, m_f {:.1} kg",
                structure.as_str(),
                guided.boostback.duration_s(),
                guided.azimuth_deg,
                guided.pad_miss_m,
                guided.descent.entry_burn_duration_s,
                guided.descent.final_mass_kg
            );
            assert!(guided.pad_miss_m < 2e3, "{}", guided.pad_miss_m);
            let prob = build_rtls(&cfg, &dynm, &x0, &guided, structure, &opts);
            assert_eq!(prob.ocp.phases.len(), nph);
            assert_eq!(prob.guess.phases.len(), nph);
            assert_eq!(prob.guess.phases[0].states[0], x0.to_vec());
            assert_eq!(prob.pad_ecef_m, Some(pad));
            assert_eq!(prob.ocp.events[0].lower.len(), 7);
            // load limits in every phase but the boost-back
            assert!(prob.phases[0].limits.is_none());
            assert!(prob.phases[1..].iter().all(|p| p.limits.is_some()));
            assert_eq!(prob.phases[1].attitude, AttitudeMode::BaseFirst);
            assert!(prob.phases[0].burning && prob.phases[0].nu() == 4);
            let tr = Transcription::new(&prob.ocp).unwrap();
            let z = tr.initial_point(&prob.guess).unwrap();
            assert!(z.iter().all(|v| v.is_finite()));
            if structure == Structure::WithEntryBurn {
                assert!(prob.guess.phases[2].duration >= opts.entry_burn_min_s);
                assert_eq!(prob.ocp.phases[2].duration_lower, opts.entry_burn_min_s);
            }
            // the boost-back reverses the horizontal velocity along the MECO heading
            let g = dynm.earth.geodesy.from_ecef(&[x0[0], x0[1], x0[2]]);
            let enu = crate::earth::geodesy::Enu::at(g.latitude_deg, g.longitude_deg);
            let v0 = enu.components(&[x0[3], x0[4], x0[5]]);
            let head = [v0[0] / v0[0].hypot(v0[1]), v0[1] / v0[0].hypot(v0[1])];
            let xb = guided.boostback.final_state();
            let vb = enu.components(&[xb[3], xb[4], xb[5]]);
            assert!(v0[0] * head[0] + v0[1] * head[1] > 0.0);
            assert!(vb[0] * head[0] + vb[1] * head[1] < 0.0);
            // continuity between the boost-back and the descent
            let xd = guided.descent.phases[0].states[0];
            assert!(xb.iter().zip(&xd).all(|(a, b)| (a - b).abs() < 1e-9));
            let _ = vec3::norm(&[xb[0], xb[1], xb[2]]);
        }
    }

    #[test]
    fn invalid_inputs_are_errors() {
        let cfg = Config::default();
        let mut inputs = MecoInputs::nominal(&cfg, Strategy::Rtls);
        inputs.fpa_deg = 95.0;
        assert!(matches!(
            solve_rtls(&cfg, &inputs),
            Err(RecoveryError::Meco(_))
        ));
        inputs.fpa_deg = 70.0;
        inputs.third = -5.0;
        assert!(matches!(
            solve_rtls(&cfg, &inputs),
            Err(RecoveryError::Meco(_))
        ));
        let drl = MecoInputs::nominal(&cfg, Strategy::Drl);
        assert!(matches!(
            solve_rtls(&cfg, &drl),
            Err(RecoveryError::Strategy { .. })
        ));
    }
}
