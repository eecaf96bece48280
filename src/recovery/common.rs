//! Pieces shared by the recovery problems (DRL in [`super::drl`], RTLS in [`super::rtls`]):
//! options, the touchdown event, the assembly of the transcribable problem from its phases,
//! the assessment of a solution against the SPEC §3 tolerances, the warm restarts and the loop
//! over the entry-burn structures (SPEC §3, "Phases that may vanish": both structures are
//! solved and the better kept).
//!
//! Touchdown (SPEC §3), on the last phase's final r, v and u:
//!
//! ```text
//!   free landing point (DRL):  h(r_f) = 0,         v_f + v_td r̂_f = 0,  û_f · r̂_f ≥ cos 5°
//!   on the pad (RTLS):         r_f − r_pad = 0,    v_f + v_td r̂_f = 0,  û_f · r̂_f ≥ cos 5°
//! ```
//!
//! `r̂_f = r_f/‖r_f‖` is the geocentric radial direction (the local vertical of the default
//! spherical Earth). On the pad the three position rows replace the altitude row (which they
//! imply for a pad at altitude 0: keeping both would make the constraint Jacobian rank
//! deficient).
//!
//! Scaling (SPEC §3): positions relative to the landing point (the guessed one for DRL, the
//! pad for RTLS) in units of 10 km, velocities in 1 km/s, mass relative to the MECO mass in
//! 1000 kg, durations in units of their guessed value (at least 10 s), the objective
//! −m_f / 1000 kg; every constraint row is divided by its physical scale (path rows by their
//! limits, the touchdown position by 100 m, the touchdown velocity by 1 m/s).

use std::sync::Arc;
use std::time::Instant;

use crate::autodiff::{vec3, Dual, Scalar};
use crate::config::{Config, Strategy};
use crate::dynamics::{RecoveryDynamics, NX};
use crate::earth::geodesy::great_circle_distance_m;
use crate::earth::Earth;
use crate::meco::MecoError;
use crate::nlp::{EvalError, SqpSettings, Status};
use crate::ocp::{
    self, EventConstraint, EventFunction, EventVar, LinearEvent, Ocp, OcpGuess, OcpSolution, Phase,
    PhaseDynamics, Scaling,
};

use super::guess::GuidanceSettings;
use super::phase::{AttitudeMode, RecoveryPhase};
use super::rtls_guess::BoostbackSettings;

/// Errors of the recovery problems (malformed input; numerical outcomes are statuses).
#[derive(Debug, thiserror::Error)]
pub enum RecoveryError {
    /// The MECO condition is invalid.
    #[error("MECO condition: {0}")]
    Meco(#[from] MecoError),
    /// The aerodynamic model could not be built.
    #[error("aerodynamics: {0}")]
    Aero(#[from] crate::aero::AeroError),
    /// The strategy does not match the solver.
    #[error("strategy: expected {expected}, got {got}")]
    Strategy {
        /// Expected strategy.
        expected: &'static str,
        /// Given strategy.
        got: &'static str,
    },
    /// The problem description was rejected by the transcription.
    #[error("optimal control problem: {0}")]
    Ocp(#[from] crate::ocp::OcpError),
}

/// Result type of the recovery module.
pub type Result<T> = std::result::Result<T, RecoveryError>;

/// Entry-burn structure of a recovery solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Structure {
    /// With an entry burn of at least `solver.entry_burn_min_s`.
    WithEntryBurn,
    /// Without an entry burn (the aerodynamic coast follows the ballistic arc).
    WithoutEntryBurn,
}

impl Structure {
    /// Lower-case name.
    pub fn as_str(&self) -> &'static str {
        match self {
            Structure::WithEntryBurn => "with_entry_burn",
            Structure::WithoutEntryBurn => "without_entry_burn",
        }
    }
}

/// Options of a recovery solve (DRL and RTLS).
#[derive(Clone, Debug, PartialEq)]
pub struct RecoveryOptions {
    /// Hermite–Simpson segments per phase.
    pub segments_per_phase: usize,
    /// SQP settings.
    pub sqp: SqpSettings,
    /// Guidance law of the first guess.
    pub guidance: GuidanceSettings,
    /// RTLS only: targeting of the boost-back burn of the first guess.
    pub boostback: BoostbackSettings,
    /// Structures to solve (the better feasible one is kept).
    pub structures: Vec<Structure>,
    /// Minimum entry-burn duration, s.
    pub entry_burn_min_s: f64,
    /// Weight of the attitude regulariser.
    pub attitude_regularisation: f64,
    /// The solver minimises −m_f / objective_scale_kg (default 1000 kg: an objective of
    /// order one, like the scaled mass).
    pub objective_scale_kg: f64,
    /// Warm restarts from the last iterate after an iteration limit or a numerical failure
    /// (default 2).
    pub warm_restarts: usize,
    /// Solve the minimum-MECO-mass problem when no structure is feasible (SPEC §3, the
    /// feasibility margin; default true).
    pub margin_problem: bool,
    /// RTLS only: scale of the touchdown position rows r_f − r_pad, m (the DRL altitude row
    /// is scaled by 100 m).
    pub pad_scale_m: f64,
    /// The angle-of-attack limit is imposed this much inside `constraints.max_aoa_*_deg`,
    /// degrees (default 0; RTLS: 0.1°, see [`RecoveryOptions::rtls_from_config`]).
    pub aoa_margin_deg: f64,
    /// Bounds of ‖u‖² (default (1, 1)).
    pub unit_band: (f64, f64),
    /// Scale of the phase durations, s; 0 (default): each phase's guessed duration, at least
    /// 10 s.
    pub duration_scale_s: f64,
    /// DRL only: impose the load limits in the ballistic arc too (seed 001 Table 1 does not;
    /// default false). The RTLS ballistic arc always carries them (Table 1).
    pub loads_in_ballistic_arc: bool,
    /// Bound the path constraints also at the quarters of every segment, on the interpolants
    /// ([`crate::ocp::Phase::path_interior_fractions`]): the load peaks fall between the
    /// collocation points otherwise (DRL nominal: n_x 7.75 g re-propagated against 7.5 g at
    /// the nodes). Default true.
    pub interior_path_points: bool,
    /// Include the angle-of-attack row in the interior points (default true; RTLS false).
    ///
    /// RTLS uses neither (`rtls_from_config`): with interior points its with-entry-burn
    /// structure ended in numerical failure / iteration limits on the nominal case (α is held
    /// at the edge of the trimmed table there), so its between-node peaks are only measured
    /// by the re-propagation, not bounded.
    pub interior_path_aoa: bool,
    /// Start the interior-point method from the guidance-law guess with its warm-start
    /// settings (μ₀ = 1e-4, bound pushes 1e-5, [`SqpSettings::warm_start`]) instead of the
    /// cold ones (μ₀ = 0.1, pushes 1e-2); when no structure then ends feasible nor with a
    /// computed margin, everything is solved once more cold and the better result kept.
    /// Default true (DRL); RTLS false.
    ///
    /// The DRL problem has several KKT points (e.g. the entry burn at 62 km or at 106 km on
    /// the nominal case, 1616.6 vs 1556.6 kg). A cold start's large first barrier steps move
    /// far from the guess, into whichever basin the path happens to reach: rotating the
    /// problem about the polar axis (a 40° longitude shift, physically the same problem)
    /// changed the result by 60 kg. From the small barrier the iterates stay in the basin of
    /// the guess (the same 1616.04 kg with and without the shift, 12 segments) and converge
    /// in fewer iterations (median 92 instead of 215 over 20 DRL conditions, better or equal
    /// optima on 14 of the 17 solved by both; `mecomap bench drl --samples 20`). On RTLS it
    /// only cost iterations (231 vs 103 median, same optima).
    pub guess_barrier_small: bool,
    /// Hermite–Simpson segments of the aerodynamic coast (the other phases have
    /// `segments_per_phase`). The coast is the longest phase inside the atmosphere and holds
    /// the load peaks; it carries most of the discretisation error. Measured on the nominal
    /// cases (12 segments elsewhere): DRL 12 → 24 coast segments moves m_f by −2.3 kg
    /// (1616.04 → 1613.72 kg; 48: 1613.36, 96: 1613.10) and the worst re-propagated path
    /// violation from +0.66 % to +0.14 %; RTLS 1594.99 → 1582.75 kg, re-propagated defects
    /// 141 m / 38 m/s → 7.9 m / 6.9 m/s, violation +21.6 % → +6.3 %.
    pub aero_coast_segments: usize,
    /// Passes of mesh refinement on the kept optimum ([`super::refine`]): the segments whose
    /// re-propagated loads exceed a limit by more than `refine_violation_fraction` are split
    /// and the problem solved again from the optimum (config `solver.mesh_refinements`,
    /// default 3; 0: none).
    pub mesh_refinements: usize,
    /// Largest re-propagated violation `peak/limit − 1` left unrefined (config
    /// `solver.refine_violation_fraction`, default 0.001).
    pub refine_violation_fraction: f64,
    /// Sℓ1QP iterations run before the interior-point method in each refinement pass (0:
    /// none; default 10). The new collocation points start off the constraints (the
    /// between-node peaks); from there the interior-point method's restoration ended locally
    /// infeasible on the RTLS nominal case (the α rows of the split glide segments), while
    /// the SQP's elastic subproblems cope with inconsistent linearisations: after 10 SQP
    /// iterations the interior-point method converged ([`super::refine`]).
    pub refine_sqp_iterations: usize,
    /// Minimum entry-burn durations, s, through which a with-entry-burn optimum whose burn
    /// lasts its minimum is continued (solved warm at each, in order) before the burn is
    /// dropped ([`entry_burn_dropped`]); empty (the DRL default): dropped at once. RTLS:
    /// 0.3, 0.1, 0.03 s ([`RecoveryOptions::rtls_from_config`]).
    pub entry_burn_shrink_s: Vec<f64>,
}

/// The DRL options (the same type as every recovery problem's).
pub type DrlOptions = RecoveryOptions;

impl RecoveryOptions {
    /// Options from the configuration (`[solver]`, `[constraints]`).
    pub fn from_config(cfg: &Config) -> Self {
        let sqp = SqpSettings {
            max_iterations: cfg.solver.max_iterations as usize,
            tol_optimality: cfg.solver.kkt_tolerance,
            // one line per SQP iteration on stderr, for diagnosing a solve
            verbose: std::env::var_os("MECOMAP_SQP_VERBOSE").is_some(),
            method: match cfg.solver.method {
                crate::config::NlpMethodChoice::Sqp => crate::nlp::NlpMethod::Sqp,
                crate::config::NlpMethodChoice::InteriorPoint => {
                    crate::nlp::NlpMethod::InteriorPoint
                }
            },
            ..SqpSettings::default()
        };
        let guidance = GuidanceSettings {
            touchdown_speed_m_s: cfg.constraints.touchdown_speed_m_s,
            max_dynamic_pressure_pa: cfg.constraints.max_dynamic_pressure_pa,
            max_heat_flux_w_m2: cfg.constraints.max_heat_flux_w_m2,
            max_axial_load_g: cfg.constraints.max_axial_load_g,
            ..GuidanceSettings::default()
        };
        Self {
            segments_per_phase: (cfg.solver.segments_per_phase as usize).max(2),
            sqp,
            guidance,
            boostback: BoostbackSettings::default(),
            structures: vec![Structure::WithEntryBurn, Structure::WithoutEntryBurn],
            entry_burn_min_s: cfg.solver.entry_burn_min_s,
            attitude_regularisation: cfg.solver.attitude_regularisation,
            duration_scale_s: 0.0,
            unit_band: (1.0, 1.0),
            pad_scale_m: 100.0,
            aoa_margin_deg: 0.0,
            objective_scale_kg: 1000.0,
            warm_restarts: 2,
            margin_problem: true,
            loads_in_ballistic_arc: false,
            interior_path_points: true,
            interior_path_aoa: true,
            guess_barrier_small: true,
            aero_coast_segments: (cfg.solver.aero_coast_segments as usize).max(2),
            mesh_refinements: cfg.solver.mesh_refinements as usize,
            refine_violation_fraction: cfg.solver.refine_violation_fraction,
            refine_sqp_iterations: 10,
            entry_burn_shrink_s: Vec::new(),
        }
    }
}

impl RecoveryOptions {
    /// The RTLS options: [`RecoveryOptions::from_config`] with three changes that the RTLS
    /// end game needs (measured on the nominal case, 1700 m/s, 70°, 35 km):
    ///
    /// - `aoa_margin_deg = 0.1`: the built-in trimmed table ends at α = 15°, the RTLS limit;
    ///   beyond its edge the coefficients are held (a kink in their derivatives), which put
    ///   the kink on the active AoA constraint and stalled the SQP. Imposing α ≤ 14.9° keeps
    ///   the iterates on the smooth side (a stricter limit, so the SPEC limit still holds);
    /// - `unit_band = (0.7, 1.3)`: ‖u‖² in a band instead of = 1 (the dynamics, the loads and
    ///   the touchdown cone use û = u/‖u‖, so only the parametrisation changes): the equality
    ///   rows' second-order error at every node otherwise held the trust region small;
    /// - `duration_scale_s = 300`: one scale for every duration, so the aerodynamic coast
    ///   (whose optimal length is about twice the guessed one) can move in few iterations.
    /// - the first guess glides through the aerodynamic coast at α = α_max − 0.5° with the
    ///   lift up ([`GuidanceSettings::glide_aoa_deg`]), as the optimum does (it roughly
    ///   doubles the coast and nearly removes the entry burn), instead of falling base-first:
    ///   386 instead of 588 iterations on the nominal case.
    /// - `entry_burn_shrink_s = [0.3, 0.1, 0.03]`: a with-entry-burn optimum whose 1 s burn is
    ///   at its minimum is continued to a 0.03 s burn before the burn is dropped (the RTLS
    ///   optimum has none on 121 of the 123 paper samples): dropping 1 s at once made the
    ///   result depend on the last digits of the optimum (see [`entry_burn_dropped`]).
    pub fn rtls_from_config(cfg: &Config) -> Self {
        let mut o = Self {
            aoa_margin_deg: 0.1,
            unit_band: (0.7, 1.3),
            duration_scale_s: 300.0,
            interior_path_points: false,
            interior_path_aoa: false,
            guess_barrier_small: false,
            entry_burn_shrink_s: vec![0.3, 0.1, 0.03],
            ..Self::from_config(cfg)
        };
        o.guidance.glide_aoa_deg = (cfg.constraints.max_aoa_rtls_deg - 0.5).max(0.0);
        o
    }

    /// The options [`crate::recovery::solve_recovery`] uses for `strategy`:
    /// [`RecoveryOptions::rtls_from_config`] or [`RecoveryOptions::from_config`] (DRL).
    pub fn for_strategy(cfg: &Config, strategy: Strategy) -> Self {
        match strategy {
            Strategy::Rtls => Self::rtls_from_config(cfg),
            Strategy::Drl => Self::from_config(cfg),
        }
    }
}

/// Touchdown conditions as one event function of the last phase's final r, v and u:
/// `[h(r_f), v_f + v_td r̂_f (3), û_f · r̂_f]` for a free landing point, or
/// `[r_f − r_pad (3), v_f + v_td r̂_f (3), û_f · r̂_f]` on a pad.
#[derive(Clone, Debug)]
pub struct TouchdownEvent {
    /// Index of the last phase.
    pub phase: usize,
    /// Earth model (altitude of the free landing point).
    pub earth: Earth,
    /// Touchdown speed (vertical, downward), m/s.
    pub speed_m_s: f64,
    /// ECEF position of the pad, m; `None`: free landing point at altitude 0.
    pub pad_ecef_m: Option<[f64; 3]>,
}

impl TouchdownEvent {
    /// Number of position rows (1: altitude; 3: pad position).
    fn n_pos(&self) -> usize {
        if self.pad_ecef_m.is_some() {
            3
        } else {
            1
        }
    }

    /// The event constraint (bounds and scales) of this event.
    pub fn constraint(self, touchdown_attitude_deg: f64, position_scale_m: f64) -> EventConstraint {
        let np = self.n_pos();
        let cos_td = touchdown_attitude_deg.to_radians().cos();
        let mut lower = vec![0.0; np + 3];
        let mut upper = vec![0.0; np + 3];
        let mut scale = vec![position_scale_m; np];
        scale.extend([1.0, 1.0, 1.0, 1.0]);
        lower.push(cos_td);
        upper.push(1.0);
        EventConstraint {
            name: "touchdown".into(),
            function: Arc::new(self),
            lower,
            upper,
            scale,
        }
    }
}

impl EventFunction for TouchdownEvent {
    fn vars(&self) -> Vec<EventVar> {
        let p = self.phase;
        let mut v: Vec<EventVar> = (0..6)
            .map(|index| EventVar::FinalState { phase: p, index })
            .collect();
        v.extend((0..3).map(|index| EventVar::FinalControl { phase: p, index }));
        v
    }
    fn num_outputs(&self) -> usize {
        self.n_pos() + 4
    }
    fn eval(
        &self,
        v: &[f64],
        out: &mut [f64],
        jac: &mut [f64],
    ) -> std::result::Result<(), EvalError> {
        type D9 = Dual<9>;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(EvalError::new("touchdown event: non-finite input"));
        }
        let z: Vec<D9> = (0..9).map(|i| D9::variable(v[i], i)).collect();
        let r = [z[0], z[1], z[2]];
        let vel = [z[3], z[4], z[5]];
        let u = [z[6], z[7], z[8]];
        let rn = vec3::norm(&r);
        let un = vec3::norm(&u);
        if rn.re < 1.0 || un.re < 1e-9 {
            return Err(EvalError::new("touchdown event: degenerate r or u"));
        }
        let rhat = vec3::scale(&r, D9::cst(1.0) / rn);
        let mut outs: Vec<D9> = match self.pad_ecef_m {
            None => vec![self.earth.altitude(&r)],
            Some(p) => (0..3).map(|i| r[i] - p[i]).collect(),
        };
        outs.extend([
            vel[0] + rhat[0] * self.speed_m_s,
            vel[1] + rhat[1] * self.speed_m_s,
            vel[2] + rhat[2] * self.speed_m_s,
            vec3::dot(&u, &rhat) / un,
        ]);
        for (k, o) in outs.iter().enumerate() {
            out[k] = o.re;
            jac[k * 9..(k + 1) * 9].copy_from_slice(&o.eps);
        }
        Ok(())
    }
}

/// A transcribable recovery problem with its first guess.
#[derive(Clone)]
pub struct RecoveryProblem {
    /// The optimal control problem.
    pub ocp: Ocp,
    /// The first guess.
    pub guess: OcpGuess,
    /// Structure.
    pub structure: Structure,
    /// The phase dynamics, in order (for post-processing).
    pub phases: Vec<RecoveryPhase>,
    /// The pad (ECEF, m) the problem lands on; `None`: free landing point.
    pub pad_ecef_m: Option<[f64; 3]>,
}

/// The DRL problem (the same type as every recovery problem's).
pub type DrlProblem = RecoveryProblem;

/// The phases of a recovery problem before assembly.
pub(crate) struct PhaseSpec<'a> {
    /// Phase dynamics.
    pub phases: Vec<RecoveryPhase>,
    /// Phase names.
    pub names: Vec<&'a str>,
    /// Minimum durations, s.
    pub duration_min_s: Vec<f64>,
    /// The first guess.
    pub guess: OcpGuess,
    /// Entry-burn structure.
    pub structure: Structure,
}

/// Assembles the OCP of `spec`: MECO state `x0` fixed, positions scaled about `center`
/// (ECEF, m), touchdown on `pad_ecef_m` (or at a free point at altitude 0), objective −m_f.
pub(crate) fn assemble(
    cfg: &Config,
    dynm: &Arc<RecoveryDynamics>,
    x0: &[f64; NX],
    center: &[f64; 3],
    spec: PhaseSpec<'_>,
    pad_ecef_m: Option<[f64; 3]>,
    opts: &RecoveryOptions,
) -> RecoveryProblem {
    let c = &cfg.constraints;
    let PhaseSpec {
        phases,
        names,
        duration_min_s,
        guess,
        structure,
    } = spec;
    let nph = phases.len();
    let m0 = x0[6];
    let dry = cfg.vehicle.dry_mass_kg;
    let mut scaling: Vec<Scaling> = (0..3).map(|i| Scaling::new(center[i], 1e4)).collect();
    scaling.extend((0..3).map(|_| Scaling::new(0.0, 1e3)));
    scaling.push(Scaling::new(m0, 1e3));
    let p = &dynm.vehicle.propulsion;
    let inf = f64::INFINITY;
    let mut ocp_phases = Vec::with_capacity(nph);
    for (k, rp) in phases.iter().enumerate() {
        // the aerodynamic coast: unpowered, attitude free (RecoveryOptions::aero_coast_segments)
        let segments = if !rp.burning && rp.attitude == AttitudeMode::Free {
            opts.aero_coast_segments
        } else {
            opts.segments_per_phase
        };
        let mut ph = Phase::new(names[k], Arc::new(rp.clone()), segments.max(2))
            .with_state_scaling(scaling.clone());
        ph.state_lower = vec![-inf, -inf, -inf, -inf, -inf, -inf, dry];
        ph.state_upper = vec![inf, inf, inf, inf, inf, inf, m0];
        let nu = rp.nu();
        ph.control_lower = vec![-1.1; nu];
        ph.control_upper = vec![1.1; nu];
        if rp.burning {
            ph.control_lower[nu - 1] = p.throttle_min;
            ph.control_upper[nu - 1] = p.throttle_max;
        }
        if rp.attitude == AttitudeMode::Free {
            ph.control_smoothing = opts.attitude_regularisation;
        }
        let (lo, hi, sc) = rp.path_bounds();
        if !lo.is_empty() && opts.interior_path_points {
            bound_segment_quarters(&mut ph, rp, opts.interior_path_aoa);
        }
        ph.path_lower = lo;
        ph.path_upper = hi;
        ph.path_scale = sc;
        let d_scale = if opts.duration_scale_s > 0.0 {
            opts.duration_scale_s
        } else {
            guess.phases[k].duration.max(10.0)
        };
        ph.duration_scaling = Scaling::new(0.0, d_scale);
        ph.duration_lower = duration_min_s[k];
        ph.duration_upper = 3000.0;
        if k == 0 {
            ph = ph.with_initial_state(x0);
        }
        ocp_phases.push(ph);
    }
    let last = nph - 1;
    let touchdown = TouchdownEvent {
        phase: last,
        earth: dynm.earth.clone(),
        speed_m_s: c.touchdown_speed_m_s,
        pad_ecef_m,
    }
    .constraint(
        c.touchdown_attitude_deg,
        if pad_ecef_m.is_some() {
            opts.pad_scale_m
        } else {
            100.0
        },
    );
    let ocp = Ocp {
        phases: ocp_phases,
        parameters: vec![],
        events: vec![touchdown],
        objective: Arc::new(LinearEvent {
            terms: vec![(
                EventVar::FinalState {
                    phase: last,
                    index: 6,
                },
                -1.0,
            )],
            constant: 0.0,
        }),
        objective_scale: opts.objective_scale_kg,
    };
    RecoveryProblem {
        ocp,
        guess,
        structure,
        phases,
        pad_ecef_m,
    }
}

/// Peak loads at the collocation points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeakLoads {
    /// Dynamic pressure, Pa.
    pub dynamic_pressure_pa: f64,
    /// Heat flux, W/m².
    pub heat_flux_w_m2: f64,
    /// Axial load, g0.
    pub axial_load_g: f64,
    /// Angle of attack, degrees.
    pub aoa_deg: f64,
}

impl PeakLoads {
    pub(crate) fn nan() -> Self {
        Self {
            dynamic_pressure_pa: f64::NAN,
            heat_flux_w_m2: f64::NAN,
            axial_load_g: f64::NAN,
            aoa_deg: f64::NAN,
        }
    }
    pub(crate) fn zero() -> Self {
        Self {
            dynamic_pressure_pa: 0.0,
            heat_flux_w_m2: 0.0,
            axial_load_g: 0.0,
            aoa_deg: 0.0,
        }
    }
}

/// Touchdown conditions of a solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TouchdownReport {
    /// Latitude, degrees.
    pub latitude_deg: f64,
    /// Longitude, degrees.
    pub longitude_deg: f64,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// ‖v_f − (−v_td r̂_f)‖, m/s.
    pub velocity_error_m_s: f64,
    /// Angle between the body axis and the local vertical, degrees.
    pub attitude_deg: f64,
    /// Great-circle distance of the touchdown point from the pad (`[landing]`, the launch
    /// site), m: the pad miss of an RTLS landing, the barge's distance from the launch site
    /// for DRL.
    pub distance_from_pad_m: f64,
}

impl TouchdownReport {
    fn nan() -> Self {
        Self {
            latitude_deg: f64::NAN,
            longitude_deg: f64::NAN,
            altitude_m: f64::NAN,
            speed_m_s: f64::NAN,
            velocity_error_m_s: f64::NAN,
            attitude_deg: f64::NAN,
            distance_from_pad_m: f64::NAN,
        }
    }
}

/// Summary of one structure's solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Attempt {
    /// Structure.
    pub structure: Structure,
    /// Solver status.
    pub status: Status,
    /// Feasible by the SPEC §3 criteria.
    pub feasible: bool,
    /// Landing mass, kg (NaN without a solution).
    pub landing_mass_kg: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Wall time, s.
    pub time_s: f64,
    /// Status message.
    pub message: String,
}

impl Attempt {
    /// An attempt of `structure` that produced no solution (status `numerical_failure`, no
    /// landing mass, no iterations), started at `t0`.
    pub(crate) fn failed(structure: Structure, t0: Instant, message: String) -> Self {
        Self {
            structure,
            status: Status::NumericalFailure,
            feasible: false,
            landing_mass_kg: f64::NAN,
            iterations: 0,
            time_s: t0.elapsed().as_secs_f64(),
            message,
        }
    }
}

/// The result of a recovery solve.
#[derive(Clone, Debug)]
pub struct RecoverySolution {
    /// Strategy.
    pub strategy: Strategy,
    /// The structure kept (`None` when nothing was solved).
    pub structure: Option<Structure>,
    /// Solver status of the kept solve.
    pub status: Status,
    /// Reason for the status.
    pub message: String,
    /// Converged, within every tolerance (SPEC §3) and m_f ≥ dry mass.
    pub feasible: bool,
    /// Landing mass m_f, kg.
    pub landing_mass_kg: f64,
    /// Propellant used, 2000 kg − m_f, kg.
    pub propellant_kg: f64,
    /// Margin m_f − m_dry, kg.
    pub margin_kg: f64,
    /// Phase names.
    pub phase_names: Vec<String>,
    /// Phase durations, s.
    pub phase_durations_s: Vec<f64>,
    /// Peak loads at the nodes of the constrained phases.
    pub peak_loads: PeakLoads,
    /// Peak loads at the nodes of the phases without load limits (the DRL ballistic arc, the
    /// RTLS boost-back).
    pub peak_loads_ballistic: PeakLoads,
    /// Largest path-constraint violation at the nodes, as a fraction of its limit (≤ 0:
    /// satisfied).
    pub max_path_violation_fraction: f64,
    /// Lowest altitude at the nodes, m.
    pub min_altitude_m: f64,
    /// Touchdown conditions.
    pub touchdown: TouchdownReport,
    /// RTLS: Δv of the boost-back burn, ∫ F/m dt (Simpson's rule on the collocation points),
    /// m/s; NaN for DRL or without a solution.
    pub boostback_dv_m_s: f64,
    /// SQP iterations of the kept solve.
    pub iterations: usize,
    /// Wall time of all solves (guesses included), s.
    pub time_s: f64,
    /// Every structure tried.
    pub attempts: Vec<Attempt>,
    /// The kept optimal-control solution.
    pub solution: Option<OcpSolution>,
    /// Minimum MECO mass needed to land dry, kg, when the main problem is infeasible and the
    /// shortfall problem was solved (then `margin_kg` = m_MECO − this, negative); NaN
    /// otherwise.
    pub min_meco_mass_kg: f64,
    /// The phase models of the kept solution, in order (for re-propagation and the time
    /// history, [`crate::verify`]); empty without a solution.
    pub phases: Vec<RecoveryPhase>,
}

impl RecoverySolution {
    /// An empty (unsolved) result of `strategy`.
    pub(crate) fn unsolved(strategy: Strategy) -> Self {
        Self {
            strategy,
            structure: None,
            status: Status::NumericalFailure,
            message: String::new(),
            feasible: false,
            landing_mass_kg: f64::NAN,
            propellant_kg: f64::NAN,
            margin_kg: f64::NAN,
            phase_names: vec![],
            phase_durations_s: vec![],
            peak_loads: PeakLoads::nan(),
            peak_loads_ballistic: PeakLoads::nan(),
            max_path_violation_fraction: f64::NAN,
            min_altitude_m: f64::NAN,
            touchdown: TouchdownReport::nan(),
            boostback_dv_m_s: f64::NAN,
            iterations: 0,
            time_s: 0.0,
            attempts: vec![],
            solution: None,
            min_meco_mass_kg: f64::NAN,
            phases: vec![],
        }
    }
}

/// Post-processing of one OCP solution.
pub(crate) struct Assessment {
    pub feasible: bool,
    pub peak: PeakLoads,
    pub peak_ballistic: PeakLoads,
    pub violation: f64,
    pub min_altitude_m: f64,
    pub touchdown: TouchdownReport,
    pub landing_mass_kg: f64,
}

/// Assesses a solution against the SPEC §3 criteria: converged, path constraints within
/// `constraints.path_tol_fraction` of their limits at the nodes, touchdown altitude, speed
/// and attitude within tolerance, on the pad within `constraints.pad_miss_tol_m` (when the
/// problem has one), m_f ≥ dry mass.
pub(crate) fn assess(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    prob: &RecoveryProblem,
    sol: &OcpSolution,
) -> Assessment {
    let c = &cfg.constraints;
    let mut peak = PeakLoads::zero();
    let mut peak_b = PeakLoads::zero();
    let mut violation = f64::NEG_INFINITY;
    let mut min_alt = f64::INFINITY;
    let mut ok_eval = true;
    for (rp, ps) in prob.phases.iter().zip(&sol.phases) {
        for (x, u) in ps.states.iter().zip(&ps.controls) {
            let Ok(e) = rp.evaluate(x, u) else {
                ok_eval = false;
                continue;
            };
            let aoa = e.cos_alpha.re.clamp(-1.0, 1.0).acos().to_degrees();
            let h = e.altitude_m.re;
            min_alt = min_alt.min(h);
            let target = if rp.limits.is_some() {
                &mut peak
            } else {
                &mut peak_b
            };
            target.dynamic_pressure_pa = target.dynamic_pressure_pa.max(e.dynamic_pressure_pa.re);
            target.heat_flux_w_m2 = target.heat_flux_w_m2.max(e.heat_flux_w_m2.re);
            target.axial_load_g = target.axial_load_g.max(e.axial_load_g.re);
            target.aoa_deg = target.aoa_deg.max(aoa);
            if let Some(l) = rp.limits {
                for v in [
                    e.dynamic_pressure_pa.re / l.max_dynamic_pressure_pa - 1.0,
                    e.heat_flux_w_m2.re / l.max_heat_flux_w_m2 - 1.0,
                    e.axial_load_g.re / l.max_axial_load_g - 1.0,
                    aoa / l.max_aoa_deg - 1.0,
                ] {
                    violation = violation.max(v);
                }
            }
        }
    }
    let last = sol.phases.last().expect("at least one phase");
    let xf = last.final_state();
    let uf = last.controls.last().expect("controls").clone();
    let r = [xf[0], xf[1], xf[2]];
    let v = [xf[3], xf[4], xf[5]];
    let rn = vec3::norm(&r);
    let rhat = vec3::scale(&r, 1.0 / rn);
    let verr = vec3::norm(&vec3::add(&v, &vec3::scale(&rhat, c.touchdown_speed_m_s)));
    let u3 = [uf[0], uf[1], uf[2]];
    let att = (vec3::dot(&u3, &rhat) / vec3::norm(&u3).max(1e-12))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    let gp = dynm.earth.geodesy.from_ecef(&r);
    let pad = &cfg.landing;
    let touchdown = TouchdownReport {
        latitude_deg: gp.latitude_deg,
        longitude_deg: gp.longitude_deg,
        altitude_m: gp.altitude_m,
        speed_m_s: vec3::norm(&v),
        velocity_error_m_s: verr,
        attitude_deg: att,
        distance_from_pad_m: great_circle_distance_m(
            gp.latitude_deg,
            gp.longitude_deg,
            pad.pad_latitude_deg,
            pad.pad_longitude_deg,
            dynm.earth.mean_radius_m(),
        ),
    };
    // on a pad: the altitude is the pad's, and the miss is bounded
    let (target_alt, on_target) = match prob.pad_ecef_m {
        Some(p) => (
            pad.pad_altitude_m,
            vec3::norm(&vec3::sub(&r, &p)) <= c.pad_miss_tol_m,
        ),
        None => (0.0, true),
    };
    let mf = xf[6];
    let tol = c.path_tol_fraction;
    let feasible = sol.status == Status::Optimal
        && ok_eval
        && (touchdown.altitude_m - target_alt).abs() <= c.touchdown_altitude_tol_m
        && on_target
        && verr <= c.touchdown_speed_tol_m_s
        && att <= c.touchdown_attitude_deg * (1.0 + tol)
        && violation <= tol
        && min_alt >= -c.touchdown_altitude_tol_m
        && mf >= cfg.vehicle.dry_mass_kg - 1e-6;
    Assessment {
        feasible,
        peak,
        peak_ballistic: peak_b,
        violation,
        min_altitude_m: min_alt,
        touchdown,
        landing_mass_kg: mf,
    }
}

/// Solves a problem from its guess; when the SQP stops at the iteration limit or with a
/// numerical failure, it is warm-started from its last iterate up to `opts.warm_restarts`
/// times (a restart resets the trust region and the penalty, which the slow, linearly
/// convergent end game of the convexified SQP benefits from). Iterations and times add up.
///
/// With `sqp_lead` > 0 and the interior-point method chosen, that many Sℓ1QP iterations run
/// first and the interior-point method starts from their last iterate (when it is finite):
/// the SQP's elastic subproblems cope with a start far outside the constraints
/// ([`RecoveryOptions::refine_sqp_iterations`]).
pub(crate) fn solve_with_restarts(
    prob: &RecoveryProblem,
    opts: &RecoveryOptions,
    sqp_lead: usize,
) -> Result<OcpSolution> {
    let mut lead = None;
    if sqp_lead > 0 && opts.sqp.method == crate::nlp::NlpMethod::InteriorPoint {
        let mut st = opts.sqp.clone();
        st.method = crate::nlp::NlpMethod::Sqp;
        st.max_iterations = sqp_lead;
        let s = ocp::solve(&prob.ocp, &prob.guess, &st)?;
        if s.phases.iter().all(|p| {
            p.states
                .iter()
                .chain(&p.controls)
                .flatten()
                .all(|v| v.is_finite())
        }) {
            lead = Some(s);
        }
    }
    let mut sol = match &lead {
        Some(l) => {
            let mut s = ocp::solve(&prob.ocp, &l.to_guess(), &opts.sqp)?;
            s.iterations += l.iterations;
            s.stats.iterations += l.stats.iterations;
            s.stats.time_total_s += l.stats.time_total_s;
            s
        }
        None => ocp::solve(&prob.ocp, &prob.guess, &opts.sqp)?,
    };
    for _ in 0..opts.warm_restarts {
        if !matches!(
            sol.status,
            Status::IterationLimit | Status::NumericalFailure
        ) {
            break;
        }
        let mut next = ocp::solve(&prob.ocp, &sol.to_guess(), &opts.sqp)?;
        next.iterations += sol.iterations;
        next.stats.iterations += sol.stats.iterations;
        next.stats.time_total_s += sol.stats.time_total_s;
        sol = next;
    }
    Ok(sol)
}

/// True when recovery result `a` is better than `b`: feasible first, then with a computed
/// margin (infeasible side), then optimal, then the larger margin.
pub(crate) fn better_result(a: &RecoverySolution, b: &RecoverySolution) -> bool {
    let key = |s: &RecoverySolution| {
        (
            s.feasible,
            s.min_meco_mass_kg.is_finite(),
            s.status == Status::Optimal,
        )
    };
    let (ka, kb) = (key(a), key(b));
    let margin = |s: &RecoverySolution| {
        if s.margin_kg.is_finite() {
            s.margin_kg
        } else {
            f64::NEG_INFINITY
        }
    };
    ka > kb || (ka == kb && margin(a) > margin(b))
}

/// Solves every structure of `opts.structures` (each built by `build`, which propagates its
/// first guess and may fail with a message) and keeps the better: feasible first, then
/// optimal, then the heavier landing mass. Every numerical outcome is a status in the result.
pub(crate) fn solve_structures(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    strategy: Strategy,
    opts: &RecoveryOptions,
    mut build: impl FnMut(Structure) -> std::result::Result<RecoveryProblem, String>,
) -> (RecoverySolution, Option<RecoveryProblem>) {
    let start = Instant::now();
    let m0 = cfg.vehicle.meco_mass_kg;
    let mut out = RecoverySolution::unsolved(strategy);
    let mut best: Option<(RecoveryProblem, OcpSolution, Assessment)> = None;
    // every structure's problem and last iterate, for the margin problem
    let mut tried: Vec<(RecoveryProblem, crate::ocp::OcpGuess)> = Vec::new();
    let mut messages = Vec::new();
    for &structure in &opts.structures {
        let t0 = Instant::now();
        let failed = |message: String| Attempt::failed(structure, t0, message);
        let prob = match build(structure) {
            Ok(p) => p,
            Err(e) => {
                messages.push(format!("{}: first guess failed: {e}", structure.as_str()));
                out.attempts
                    .push(failed(format!("first guess failed: {e}")));
                continue;
            }
        };
        // (no SQP lead here: measured on the RTLS nominal case, 10 lead iterations cost 512
        // instead of 340 iterations)
        let sol = match solve_with_restarts(&prob, opts, 0) {
            Ok(s) => s,
            Err(e) => {
                messages.push(format!("{}: {e}", structure.as_str()));
                out.attempts.push(failed(e.to_string()));
                continue;
            }
        };
        let a = assess(cfg, dynm, &prob, &sol);
        out.attempts.push(Attempt {
            structure,
            status: sol.status,
            feasible: a.feasible,
            landing_mass_kg: a.landing_mass_kg,
            iterations: sol.iterations,
            time_s: t0.elapsed().as_secs_f64(),
            message: sol.message.clone(),
        });
        let better = best
            .as_ref()
            .is_none_or(|(_, bs, ba)| better_assessed((&sol, &a), (bs, ba)));
        if opts.margin_problem {
            tried.push((prob.clone(), sol.to_guess()));
        }
        if better {
            best = Some((prob, sol, a));
        }
    }
    let mut kept = None;
    if let Some(b) = best {
        // iterations of the kept solve and of every refinement pass
        let mut iterations = b.1.iterations;
        let (prob, sol, a) = if b.2.feasible && opts.mesh_refinements > 0 {
            let (p, s, a, mut passes) = super::refine::refine(cfg, dynm, opts, b);
            iterations += passes.iter().map(|a| a.iterations).sum::<usize>();
            out.attempts.append(&mut passes);
            (p, s, a)
        } else {
            b
        };
        let (without, mut tries) =
            entry_burn_dropped(cfg, dynm, opts, (&prob, &sol, &a), &mut build);
        iterations += tries.iter().map(|a| a.iterations).sum::<usize>();
        out.attempts.append(&mut tries);
        let (prob, sol, a) = without.unwrap_or((prob, sol, a));
        out.structure = Some(prob.structure);
        out.status = sol.status;
        out.message = sol.message.clone();
        out.feasible = a.feasible;
        out.landing_mass_kg = a.landing_mass_kg;
        out.propellant_kg = m0 - a.landing_mass_kg;
        out.margin_kg = a.landing_mass_kg - cfg.vehicle.dry_mass_kg;
        out.phase_names = sol.phases.iter().map(|p| p.name.clone()).collect();
        out.phase_durations_s = sol.phases.iter().map(|p| p.duration).collect();
        out.peak_loads = a.peak;
        out.peak_loads_ballistic = a.peak_ballistic;
        out.max_path_violation_fraction = a.violation;
        out.min_altitude_m = a.min_altitude_m;
        out.touchdown = a.touchdown;
        out.iterations = iterations;
        out.solution = Some(sol);
        out.phases = prob.phases.clone();
        if !out.feasible && opts.margin_problem {
            // the margin problem of every structure (an unbraked entry may break the load
            // limits whatever the mass: only the other structure has a shortfall then); the
            // smallest converged minimum MECO mass is the margin
            let mut found: Option<(f64, RecoverySolution, RecoveryProblem)> = None;
            let mut notes = Vec::new();
            for (p, g) in &tried {
                let mut cand = out.clone();
                shortfall(cfg, dynm, opts, p, g, &mut cand);
                out.iterations = cand.iterations;
                if cand.min_meco_mass_kg.is_finite() {
                    let better = found
                        .as_ref()
                        .is_none_or(|(m, _, _)| cand.min_meco_mass_kg < *m);
                    if better {
                        let mut c = cand;
                        c.structure = Some(p.structure);
                        c.phases = p.phases.clone();
                        found = Some((c.min_meco_mass_kg, c, p.clone()));
                    }
                } else {
                    notes.push(format!(
                        "{}: {}",
                        p.structure.as_str(),
                        cand.message.rsplit("; ").next().unwrap_or("")
                    ));
                }
            }
            match found {
                Some((_, mut c, p)) => {
                    c.iterations = out.iterations;
                    out = c;
                    kept = Some(p);
                }
                None => {
                    out.message = format!("{}; {}", out.message, notes.join("; "));
                }
            }
        }
        if kept.is_none() {
            kept = Some(prob);
        }
    } else {
        out.message = messages.join("; ");
    }
    out.time_s = start.elapsed().as_secs_f64();
    (out, kept)
}

/// The ranking of two assessed solutions of [`solve_structures`]: feasible first, then
/// converged (`optimal`), then the heavier landing mass.
fn better_assessed(new: (&OcpSolution, &Assessment), old: (&OcpSolution, &Assessment)) -> bool {
    let key = |s: &OcpSolution, a: &Assessment| (a.feasible, s.status == Status::Optimal);
    let (kn, ko) = (key(new.0, new.1), key(old.0, old.1));
    kn > ko || (kn == ko && new.1.landing_mass_kg > old.1.landing_mass_kg)
}

/// Name of the entry-burn phase in both strategies' problems.
pub const ENTRY_BURN_PHASE: &str = "entry burn";

/// Relative tolerance on "the entry burn lasts its minimum duration" in
/// [`entry_burn_dropped`].
const AT_MINIMUM_REL: f64 = 1e-3;

/// The structure without an entry burn, solved from a feasible with-entry-burn optimum whose
/// entry burn lasts its minimum duration (`solver.entry_burn_min_s`, within 0.1 %).
///
/// An entry burn held at its minimum duration is one the optimum would shorten further if it
/// could (the bound is active): the burn is not needed for the loads, and the structure
/// without it is the natural candidate — but from the guidance law its solve can end falsely
/// "locally infeasible" (the interior point's restoration). Measured on the RTLS nominal case
/// (1700 m/s, 70°, 35 km): with an entry burn of 1.00 s, 1571.47 kg; from the guidance law the
/// structure without ended locally infeasible (138 iterations), but from the with-entry-burn
/// optimum it converged to 1577.66 kg (optimal, every re-propagated limit within the
/// refinement tolerance; 332 iterations, 3.7 s). In the session-6 paper study (solved before
/// this step), 104 of the 105 RTLS samples that kept an entry burn had it at its 1 s minimum;
/// 5 of 237 DRL.
///
/// With [`RecoveryOptions::entry_burn_shrink_s`] (RTLS: 0.3, 0.1, 0.03 s) the optimum is first
/// continued to shorter burns: the same problem with the burn's minimum duration lowered to
/// each value in turn, solved warm from the last (interior point, [`SqpSettings::warm_start`];
/// the continuation stops at the first solve that does not end `optimal`). The guess is then
/// the (shrunk) optimum's own trajectory with the entry burn merged into the following coast
/// ([`merge_entry_burn`]: continuous in time and state, only the burn's thrust missing — 0.03 s
/// of it instead of 1 s), on the optimum's (refined) meshes; the solve is the interior point
/// warm, then, when that does not end `optimal`, as the refinement passes are
/// ([`RecoveryOptions::refine_sqp_iterations`] Sℓ1QP iterations, then the interior point
/// warm); when neither ends `optimal` (or without a continuation), the original optimum's 1 s
/// burn is merged instead and solved as the refinement passes are. The result is then refined
/// like any other ([`super::refine`]). (Measured on the session-10 paper study, each fallback
/// alone: without the last, sample 73's continuation stopped at 0.3 s, its solve without the
/// burn reached the iteration limit, and it kept a 1 s burn 10.8 kg lighter than the burn
/// dropped at once gives; without the middle one, sample 36 kept a 1 s burn 10.8 kg lighter
/// than the shrunk burn's Sℓ1QP-led solve without it.)
///
/// Why the continuation (measured on the six RTLS nominal solves of
/// `recovery_checks::rtls_perturbed_guesses_agree_after_refinement`, session 10): the six reach
/// the same with-entry-burn optimum (1571.4694 kg, to 1e-4 kg), but dropping its 1 s burn at
/// once and solving from there (Sℓ1QP lead, then the interior point) is sensitive to the last
/// digits of that optimum: the six ended at 1577.6588, 1577.6600 (×2), 1577.7955 and
/// 1577.7850 kg (×2), 0.137 kg apart, on the same mesh — different KKT points, the path from
/// a start 30 m/s off the dynamics deciding. Continued to 0.03 s first, the six end at
/// 1577.6032 … 1577.6585 kg (0.055 kg apart; about 5 s more per solve). (Before the session-8
/// SQP lead: the burn's phase simply removed, a 1 s gap in the guess, the interior point alone
/// converged from 4 of the 6 optima, "locally infeasible" from the other 2.) The result
/// replaces the kept one only when it is better by
/// [`better_assessed`]. The reverse (an entry burn added to an optimum without one) is not
/// tried: the with-entry-burn structure's guidance-law solve has not shown the false
/// infeasibility. Returns the result (if better) and the attempts made (none when the
/// conditions do not hold or the problem cannot be built).
#[allow(clippy::type_complexity)]
fn entry_burn_dropped(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    kept: (&RecoveryProblem, &OcpSolution, &Assessment),
    build: &mut impl FnMut(Structure) -> std::result::Result<RecoveryProblem, String>,
) -> (
    Option<(RecoveryProblem, OcpSolution, Assessment)>,
    Vec<Attempt>,
) {
    let (kprob, ksol, ka) = kept;
    let mut attempts = Vec::new();
    let at_minimum = ksol.phases.iter().position(|p| {
        p.name == ENTRY_BURN_PHASE
            && p.duration <= opts.entry_burn_min_s * (1.0 + AT_MINIMUM_REL) + 1e-9
    });
    let Some(k) = at_minimum else {
        return (None, attempts);
    };
    if kprob.structure != Structure::WithEntryBurn
        || !ka.feasible
        || !opts.structures.contains(&Structure::WithoutEntryBurn)
    {
        return (None, attempts);
    }
    let t0 = Instant::now();
    let Ok(prob) = build(Structure::WithoutEntryBurn) else {
        return (None, attempts);
    };
    if prob.ocp.phases.len() + 1 != kprob.ocp.phases.len() {
        return (None, attempts);
    }
    // continuation: the burn shrunk through `entry_burn_shrink_s` (each solve warm from the
    // last, on the same meshes), so that dropping it leaves only a small defect
    let mut o = opts.clone();
    o.sqp.warm_start = true;
    let mut shrunk: Option<(OcpSolution, f64)> = None;
    let mut shrink_iterations = 0;
    for &d in &opts.entry_burn_shrink_s {
        let mut p = kprob.clone();
        p.ocp.phases[k].duration_lower = d;
        p.guess = shrunk.as_ref().map_or(ksol, |s| &s.0).to_guess();
        match solve_with_restarts(&p, &o, 0) {
            Ok(s) => {
                shrink_iterations += s.iterations;
                if s.status != Status::Optimal {
                    break;
                }
                shrunk = Some((s, d));
            }
            Err(_) => break,
        }
    }
    // the structure without, its guess the optimum `from` with the burn merged into the coast
    let merged = |from: &OcpSolution| {
        let mut p = prob.clone();
        let (guess, coast_mesh) =
            merge_entry_burn(&from.to_guess(), k, &kprob.ocp.phases[k + 1].mesh);
        p.guess = guess;
        for (i, ph) in p.ocp.phases.iter_mut().enumerate() {
            ph.mesh = match i.cmp(&k) {
                std::cmp::Ordering::Less => kprob.ocp.phases[i].mesh.clone(),
                std::cmp::Ordering::Equal => coast_mesh.clone(),
                std::cmp::Ordering::Greater => kprob.ocp.phases[i + 1].mesh.clone(),
            };
        }
        p
    };
    let mut what = format!(
        "from the {} optimum (entry burn at its {:.2} s minimum)",
        kprob.structure.as_str(),
        opts.entry_burn_min_s
    );
    // from the shrunk burn the interior point alone, then after the refinement passes' Sℓ1QP
    // lead; when there is no shrunk burn or neither ends optimal, the burn dropped at once and
    // the lead first
    let mut extra_iterations = shrink_iterations;
    let mut solved = None;
    if let Some((from, d)) = &shrunk {
        let p = merged(from);
        for lead in [0, opts.refine_sqp_iterations] {
            match solve_with_restarts(&p, &o, lead) {
                Ok(r) if r.status == Status::Optimal => {
                    what = format!(
                        "from the {} optimum (entry burn at its {:.2} s minimum, shrunk to \
                         {d:.2} s)",
                        kprob.structure.as_str(),
                        opts.entry_burn_min_s
                    );
                    solved = Some((p, r));
                    break;
                }
                Ok(r) => extra_iterations += r.iterations,
                Err(_) => {}
            }
        }
    }
    if solved.is_none() && !opts.entry_burn_shrink_s.is_empty() {
        what = format!("{what}, dropped at once (the continuation did not converge)");
    }
    let solved = match solved {
        Some(pr) => Ok(pr),
        None => {
            let p = merged(ksol);
            solve_with_restarts(&p, &o, opts.refine_sqp_iterations).map(|r| (p, r))
        }
    };
    let (prob, sol) = match solved {
        Ok((p, mut s)) => {
            s.iterations += extra_iterations;
            (p, s)
        }
        Err(e) => {
            attempts.push(Attempt::failed(prob.structure, t0, format!("{what}: {e}")));
            return (None, attempts);
        }
    };
    let a = assess(cfg, dynm, &prob, &sol);
    attempts.push(Attempt {
        structure: prob.structure,
        status: sol.status,
        feasible: a.feasible,
        landing_mass_kg: a.landing_mass_kg,
        iterations: sol.iterations,
        time_s: t0.elapsed().as_secs_f64(),
        message: format!("{what}: {}", sol.message),
    });
    if !better_assessed((&sol, &a), (ksol, ka)) {
        return (None, attempts);
    }
    let (prob, sol, a) = if a.feasible && opts.mesh_refinements > 0 {
        let (p, s, a, passes) = super::refine::refine(cfg, dynm, opts, (prob, sol, a));
        attempts.extend(passes.into_iter().map(|mut p| {
            p.message = format!("{what}: {}", p.message);
            p
        }));
        (p, s, a)
    } else {
        (prob, sol, a)
    };
    let better = better_assessed((&sol, &a), (ksol, ka));
    (better.then_some((prob, sol, a)), attempts)
}

/// The guess of a with-entry-burn solution `g` without its entry-burn phase `k`: the burn's
/// samples become the start of the following coast (τ rescaled over the two durations, the
/// throttle dropped), so the guess stays continuous in time and state and only the burn's
/// thrust is missing (a defect in the first segment). Returns it and the coast's mesh
/// fractions: `coast_mesh` rescaled, its first segment extended over the burn.
fn merge_entry_burn(
    g: &crate::ocp::OcpGuess,
    k: usize,
    coast_mesh: &[f64],
) -> (crate::ocp::OcpGuess, Vec<f64>) {
    let mut out = g.clone();
    let burn = out.phases.remove(k);
    let coast = &mut out.phases[k];
    let total = burn.duration + coast.duration;
    let f = if total > 0.0 {
        burn.duration / total
    } else {
        0.0
    };
    let nu = coast.controls.first().map_or(0, Vec::len);
    let mut tau: Vec<f64> = burn.tau.iter().map(|t| t * f).collect();
    let mut states = burn.states.clone();
    let mut controls: Vec<Vec<f64>> = burn
        .controls
        .iter()
        .map(|u| u[..nu.min(u.len())].to_vec())
        .collect();
    tau.extend(coast.tau.iter().map(|t| f + t * (1.0 - f)));
    states.extend(coast.states.iter().cloned());
    controls.extend(coast.controls.iter().cloned());
    coast.duration = total;
    coast.tau = tau;
    coast.states = states;
    coast.controls = controls;
    let mut mesh: Vec<f64> = coast_mesh.iter().map(|s| s * (1.0 - f)).collect();
    if let Some(first) = mesh.first_mut() {
        *first += f;
    }
    (out, mesh)
}

/// Bounds the load rows of `rp` (and its angle-of-attack row when `aoa`) also at the quarters
/// of every segment of `ph`, on the interpolants: load peaks fall between the collocation
/// points, and seed 001's limits must hold on the flown trajectory.
fn bound_segment_quarters(ph: &mut crate::ocp::Phase, rp: &RecoveryPhase, aoa: bool) {
    ph.path_interior_fractions = vec![0.25, 0.75];
    ph.path_interior_rows = rp
        .rows()
        .iter()
        .map(|r| match r {
            super::phase::PathRow::UnitAttitude => false,
            super::phase::PathRow::CosAoa => aoa,
            _ => true,
        })
        .collect();
}

/// Solves one assembled problem from its own first guess through the whole pipeline of
/// [`crate::recovery::solve_recovery`] (restarts, assessment, mesh refinement, margin problem)
/// with `opts` restricted to the problem's structure; the boost-back Δv is not filled. For
/// checks that hand the solver other first guesses than the guidance law's. Returns the
/// result and the problem of its solution (its mesh is the refined one).
pub fn solve_problem(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    strategy: Strategy,
    opts: &RecoveryOptions,
    prob: &RecoveryProblem,
) -> (RecoverySolution, Option<RecoveryProblem>) {
    solve_problems(cfg, dynm, strategy, opts, std::slice::from_ref(prob))
}

/// [`solve_problem`] for several assembled problems, one per structure (in the order given):
/// solved as the structures of one recovery solve, the better kept, including the structure
/// without an entry burn solved from a with-entry-burn optimum at its minimum duration
/// ([`entry_burn_dropped`], when both structures are given).
pub fn solve_problems(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    strategy: Strategy,
    opts: &RecoveryOptions,
    probs: &[RecoveryProblem],
) -> (RecoverySolution, Option<RecoveryProblem>) {
    let mut o = opts.clone();
    o.structures = probs.iter().map(|p| p.structure).collect();
    solve_structures(cfg, dynm, strategy, &o, |structure| {
        probs
            .iter()
            .find(|p| p.structure == structure)
            .cloned()
            .ok_or_else(|| format!("no {} problem given", structure.as_str()))
    })
}

/// The feasibility margin on the infeasible side (SPEC §3): minimise the MECO mass m₀ ≥ m_MECO
/// needed to land with m_f = m_dry, from the main problem's last iterate
/// ([`crate::ocp::variants::minimum_initial_value`]). A converged, assessed-feasible shortfall
/// solution sets `min_meco_mass_kg`, the margin m_MECO − m₀ (< 0) and the propellant
/// m₀ − m_dry, with status `optimal` and `feasible` false; its trajectory replaces the main
/// one. An m₀ at its lower bound means the main problem is feasible after all (a numerical
/// failure of the main solve): nothing is changed.
fn shortfall(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    opts: &RecoveryOptions,
    prob: &RecoveryProblem,
    guess: &crate::ocp::OcpGuess,
    out: &mut RecoverySolution,
) {
    let m0 = cfg.vehicle.meco_mass_kg;
    let dry = cfg.vehicle.dry_mass_kg;
    let mut var: RecoveryProblem = prob.clone();
    var.ocp = crate::ocp::variants::minimum_initial_value(
        &prob.ocp,
        6,
        m0,
        4.0 * m0,
        dry,
        opts.objective_scale_kg,
    );
    // From the guidance-law guess first, then from the main problem's last iterate, each with
    // its mass history shifted up so that it ends at m_dry: ṁ does not depend on m, so the
    // shifted guess keeps its mass defects.
    let lift = |g: &crate::ocp::OcpGuess| {
        let mut g = g.clone();
        let end = g
            .phases
            .last()
            .and_then(|p| p.states.last())
            .map_or(dry, |x| x[6]);
        let dm = (dry - end).max(0.0);
        for p in &mut g.phases {
            for x in &mut p.states {
                x[6] += dm;
            }
        }
        g
    };
    let mut sol = None;
    for g in [lift(&prob.guess), lift(guess)] {
        var.guess = g;
        if let Ok(s) = solve_with_restarts(&var, opts, 0) {
            let ok = s.status == Status::Optimal;
            out.iterations += s.iterations;
            sol = Some(s);
            if ok {
                break;
            }
        }
    }
    let Some(sol) = sol else {
        return;
    };
    let m_start = sol.phases[0].states[0][6];
    let a = assess(cfg, dynm, &var, &sol);
    // the touchdown/path checks of `assess`, the landing mass being m_dry by construction
    if sol.status == Status::Optimal && a.feasible && m_start > m0 + 1e-3 {
        out.status = Status::Optimal;
        out.message = format!(
            "main problem infeasible from {m0} kg; minimum MECO mass to land dry {m_start:.2} kg"
        );
        out.min_meco_mass_kg = m_start;
        out.margin_kg = m0 - m_start;
        out.propellant_kg = m_start - dry;
        out.landing_mass_kg = f64::NAN;
        out.phase_durations_s = sol.phases.iter().map(|p| p.duration).collect();
        out.peak_loads = a.peak;
        out.peak_loads_ballistic = a.peak_ballistic;
        out.max_path_violation_fraction = a.violation;
        out.min_altitude_m = a.min_altitude_m;
        out.touchdown = a.touchdown;
        out.solution = Some(sol);
    } else {
        out.message = format!(
            "{}; minimum-MECO-mass problem: {} ({})",
            out.message,
            sol.status.as_str(),
            sol.message
        );
    }
}

/// Δv of a burning phase, ∫ F/m dt, by Simpson's rule on the Hermite–Simpson points
/// (end points and midpoints of each segment), m/s.
pub(crate) fn burn_delta_v_m_s(rp: &RecoveryPhase, ps: &crate::ocp::PhaseSolution) -> f64 {
    if !rp.burning || ps.times.len() < 3 {
        return 0.0;
    }
    let acc: Vec<f64> = ps
        .states
        .iter()
        .zip(&ps.controls)
        .map(|(x, u)| {
            let xs: [f64; NX] = std::array::from_fn(|i| x[i]);
            let (axis, tau) = rp.body_axis_and_throttle(x, u);
            let (_, fs) = rp.dynamics.evaluate(&xs, &axis, tau, true);
            fs.thrust_n / x[6]
        })
        .collect();
    let ns = (ps.times.len() - 1) / 2;
    (0..ns)
        .map(|k| {
            let h = ps.times[2 * k + 2] - ps.times[2 * k];
            h / 6.0 * (acc[2 * k] + 4.0 * acc[2 * k + 1] + acc[2 * k + 2])
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The touchdown event's Jacobian against central differences (relative 1e-6), free
    /// landing point and pad.
    #[test]
    fn touchdown_event_jacobian() {
        let earth = Earth::seed001();
        let v = [
            6_378_010.0,
            3000.0,
            -4000.0,
            -1.5,
            0.3,
            0.2,
            0.99,
            0.05,
            -0.02,
        ];
        for pad in [None, Some([6_378_000.0, 2990.0, -4005.0])] {
            let ev = TouchdownEvent {
                phase: 3,
                earth: earth.clone(),
                speed_m_s: 2.0,
                pad_ecef_m: pad,
            };
            let no = ev.num_outputs();
            assert_eq!(no, if pad.is_some() { 7 } else { 5 });
            let mut out = vec![0.0; no];
            let mut jac = vec![0.0; no * 9];
            ev.eval(&v, &mut out, &mut jac).unwrap();
            match pad {
                None => {
                    assert!((out[0] - (vec3::norm(&[v[0], v[1], v[2]]) - 6_378_000.0)).abs() < 1e-6)
                }
                Some(p) => {
                    for i in 0..3 {
                        assert!((out[i] - (v[i] - p[i])).abs() < 1e-9);
                    }
                }
            }
            for j in 0..9 {
                let h = if j < 3 { 1.0 } else { 1e-6 };
                let (mut vp, mut vm) = (v, v);
                vp[j] += h;
                vm[j] -= h;
                let (mut op, mut om) = (vec![0.0; no], vec![0.0; no]);
                let mut scratch = vec![0.0; no * 9];
                ev.eval(&vp, &mut op, &mut scratch).unwrap();
                ev.eval(&vm, &mut om, &mut scratch).unwrap();
                for i in 0..no {
                    let fd = (op[i] - om[i]) / (2.0 * h);
                    let an = jac[i * 9 + j];
                    assert!(
                        (fd - an).abs() <= 1e-6 * (1.0 + an.abs()),
                        "pad {pad:?}: d{i}/d{j}: {fd} vs {an}"
                    );
                }
            }
            assert!(ev.eval(&[f64::NAN; 9], &mut out, &mut jac).is_err());
            let c = ev.constraint(5.0, 100.0);
            assert_eq!(c.lower.len(), no);
            assert_eq!(c.scale.len(), no);
            assert!((c.lower[no - 1] - 5f64.to_radians().cos()).abs() < 1e-15);
        }
    }

    /// The entry burn merged into the coast: one phase fewer, the coast lasting both durations,
    /// its samples the burn's then the coast's on a non-decreasing τ (the burn's rescaled to its
    /// share), the throttle dropped, the states kept; the mesh still sums to 1, its first
    /// segment covering the burn.
    #[test]
    fn entry_burn_merges_into_the_following_coast() {
        use crate::ocp::{OcpGuess, PhaseGuess};
        let x = |v: f64| vec![v; 7];
        let phase = |d: f64, tau: Vec<f64>, nu: usize, x0: f64| PhaseGuess {
            duration: d,
            states: tau.iter().map(|t| x(x0 + t)).collect(),
            controls: tau.iter().map(|_| vec![0.5; nu]).collect(),
            tau,
        };
        let g = OcpGuess {
            phases: vec![
                phase(270.0, vec![0.0, 1.0], 3, 0.0),
                phase(2.0, vec![0.0, 0.5, 1.0], 4, 1.0),
                phase(198.0, vec![0.0, 0.5, 1.0], 3, 2.0),
                phase(3.0, vec![0.0, 1.0], 4, 3.0),
            ],
            parameters: vec![],
        };
        let (m, mesh) = merge_entry_burn(&g, 1, &[0.5, 0.25, 0.25]);
        assert_eq!(m.phases.len(), 3);
        let c = &m.phases[1];
        assert_eq!(c.duration, 200.0);
        let want = [0.0, 0.005, 0.01, 0.01, 0.505, 1.0];
        assert_eq!(c.tau.len(), want.len());
        assert!(c.tau.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12));
        assert!(c.tau.windows(2).all(|w| w[0] <= w[1]));
        assert!(c.controls.iter().all(|u| u.len() == 3));
        assert_eq!(c.states[0], x(1.0));
        assert_eq!(c.states[2], x(2.0));
        assert_eq!(c.states[5], x(3.0));
        assert_eq!(m.phases[2], g.phases[3]);
        assert!((mesh.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((mesh[0] - (0.01 + 0.99 * 0.5)).abs() < 1e-12);
        assert!((mesh[1] - 0.99 * 0.25).abs() < 1e-12);
    }
}
