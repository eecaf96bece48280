//! The options of a recovery solve ([`RecoveryOptions`]): the transcription (segments,
//! interior path points, scaling), the NLP settings, the first-guess guidance law and the mesh
//! refinement, built from the configuration with the per-strategy choices documented on
//! [`RecoveryOptions::rtls_from_config`].

use crate::config::{Config, Strategy};
use crate::nlp::SqpSettings;

use super::guess::GuidanceSettings;
use super::rtls_guess::BoostbackSettings;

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
    /// Structures to solve (the better feasible one is kept). Default: the problem with an
    /// entry burn alone when its minimum duration is 0 (the burn may vanish, so it covers both
    /// structures: [`super::pipeline`]), both structures otherwise.
    pub structures: Vec<Structure>,
    /// Minimum entry-burn duration, s (`solver.entry_burn_min_s`, default 0: the burn may
    /// vanish).
    pub entry_burn_min_s: f64,
    /// Weight of the attitude regulariser.
    pub attitude_regularisation: f64,
    /// The solver minimises −m_f / objective_scale_kg (default 1000 kg: an objective of
    /// order one, like the scaled mass).
    pub objective_scale_kg: f64,
    /// Warm restarts from the last iterate after a numerical failure (the SQP: also after an
    /// iteration limit; default 2).
    pub warm_restarts: usize,
    /// Re-centre an interior point that stops at its iteration limit once, from its last
    /// iterate at a larger barrier (`recovery::pipeline::solve_with_restarts`; default true).
    /// Measured on `mecomap bench`: DRL total 84.3 → 80.7 s, three of 13 refined optima
    /// 0.3–1.7 kg heavier; RTLS 121.4 → 136.2 s (one point +500 iterations), masses unchanged.
    pub recentre_after_iteration_limit: bool,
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
    /// Bound the path constraints also at interior points of every segment
    /// ([`Self::interior_path_fractions`]), on the interpolants
    /// ([`crate::ocp::Phase::path_interior_fractions`]): the load peaks fall between the
    /// collocation points otherwise (DRL nominal: n_x 7.75 g re-propagated against 7.5 g at
    /// the nodes). Default true.
    pub interior_path_points: bool,
    /// Include the angle-of-attack row in the interior points (default true).
    pub interior_path_aoa: bool,
    /// The fractions θ of every segment at which the interior path points are bounded
    /// ([`crate::ocp::Phase::path_interior_fractions`]). [`Self::from_config`] (the DRL
    /// problem): the eighths 1/8, 2/8, 3/8, 5/8, 6/8, 7/8. Where DRL's α ≤ 5° is active
    /// through the high-q part of the aerodynamic coast, α falls by up to 2.3° within a
    /// segment, and between two bounded points h/4 apart its interpolant bulged up to 3.9 %
    /// over the limit on the re-propagated trajectory (paper DRL sample 1790.3 m/s, 36.0°,
    /// 94.6 km); the mesh refinement's three passes then left 4 of the 24 worst paper DRL
    /// samples over SPEC's 0.1 % against none at the eighths, and `mecomap bench drl --jobs 1`
    /// went from 485 to 300 iterations (median), 85.5 to 82.3 s in all, the refinement
    /// passes no longer needed. [`Self::rtls_from_config`]: the quarters 1/4, 3/4.
    pub interior_path_fractions: Vec<f64>,
    /// Start the interior-point method from the guidance-law guess with its warm-start
    /// settings (μ₀ = 1e-4, bound pushes 1e-5, [`SqpSettings::warm_start`]) instead of the
    /// cold ones (μ₀ = 0.1, pushes 1e-2); when no structure then ends feasible nor with a
    /// computed margin, everything is solved once more cold and the better result kept.
    /// Default true (DRL); RTLS false ([`RecoveryOptions::rtls_from_config`]).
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
    /// Start each refinement pass from the carried multipliers ([`super::refine`]; config
    /// `solver.refine_carried_multipliers`, default false).
    pub refine_carried_multipliers: bool,
    /// Sℓ1QP iterations run before the interior-point method in each refinement pass (0:
    /// none; default 10). The new collocation points start off the constraints (the
    /// between-node peaks); from there the interior-point method's restoration ended locally
    /// infeasible on the RTLS nominal case (the α rows of the split glide segments), while
    /// the SQP's elastic subproblems cope with inconsistent linearisations: after 10 SQP
    /// iterations the interior-point method converged ([`super::refine`]).
    pub refine_sqp_iterations: usize,
    /// The KKT tolerance of the tightened final phase of a feasible optimum, as a factor of
    /// `sqp.tol_optimality` ([`super::tighten`]); 0 (or ≥ 1) skips it.
    pub tighten_factor: f64,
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
            exact_hessian: cfg.solver.hessian == crate::config::HessianChoice::Exact,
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
            structures: structures_of(&cfg.solver),
            entry_burn_min_s: cfg.solver.entry_burn_min_s,
            attitude_regularisation: cfg.solver.attitude_regularisation,
            duration_scale_s: 0.0,
            unit_band: (1.0, 1.0),
            pad_scale_m: 100.0,
            aoa_margin_deg: 0.0,
            objective_scale_kg: 1000.0,
            warm_restarts: 2,
            recentre_after_iteration_limit: true,
            margin_problem: true,
            loads_in_ballistic_arc: false,
            interior_path_points: true,
            interior_path_aoa: true,
            interior_path_fractions: vec![0.125, 0.25, 0.375, 0.625, 0.75, 0.875],
            guess_barrier_small: true,
            aero_coast_segments: (cfg.solver.aero_coast_segments as usize).max(2),
            mesh_refinements: cfg.solver.mesh_refinements as usize,
            refine_violation_fraction: cfg.solver.refine_violation_fraction,
            refine_carried_multipliers: cfg.solver.refine_carried_multipliers,
            refine_sqp_iterations: 10,
            tighten_factor: 1e-2,
        }
    }
}

/// The structures a solve tries (`solver.structure`, `solver.entry_burn_min_s`).
fn structures_of(s: &crate::config::SolverConfig) -> Vec<Structure> {
    use crate::config::StructureChoice;
    match s.structure {
        StructureChoice::Auto if s.entry_burn_min_s > 0.0 => {
            vec![Structure::WithEntryBurn, Structure::WithoutEntryBurn]
        }
        StructureChoice::Auto | StructureChoice::WithEntryBurn => vec![Structure::WithEntryBurn],
        StructureChoice::WithoutEntryBurn => vec![Structure::WithoutEntryBurn],
    }
}

impl RecoveryOptions {
    /// The RTLS options: [`RecoveryOptions::from_config`] with the changes that the RTLS
    /// problem needs (measured on the nominal case, 1700 m/s, 70°, 35 km):
    ///
    /// - `aoa_margin_deg = 0.1`: the built-in trimmed table ends at α = 15°, the RTLS limit;
    ///   beyond its edge the coefficients are held (a kink in their derivatives), which put
    ///   the kink on the active AoA constraint. Imposing α ≤ 14.9° keeps the iterates on the
    ///   smooth side (a stricter limit, so the SPEC limit still holds);
    /// - `duration_scale_s = 300`: one scale for every duration, so the aerodynamic coast
    ///   (whose optimal length is about twice the guessed one) can move in few iterations;
    /// - the first guess glides through the aerodynamic coast at α = α_max − 0.5° with the
    ///   lift up ([`GuidanceSettings::glide_aoa_deg`]; the guess holds it 0.5° below the trim
    ///   corridor's smallest edge when the dynamics carry a tighter corridor), as the optimum does (it roughly
    ///   doubles the coast and nearly removes the entry burn), instead of falling base-first;
    /// - the first guess hands the attitude over from the base-first ballistic arc to the free
    ///   attitude (the entry burn, which vanishes) at the DRL entry burn's 60 km. The attitude
    ///   has no effect up there, so the optimum's hand-over is only weakly determined and stays
    ///   near the guess's, and so does the landing mass, by a few kg either way: from 80–100 km
    ///   instead, six paper samples land 0.9–2.4 kg heavier (e.g. 1791 m/s, 78.2°, 42.3 km:
    ///   1613.53 against 1612.23 kg) but 2000 m/s, 80°, 20 km lands 4.9 kg lighter, and the
    ///   cold solve fails at 3 of the 13 `mecomap bench rtls` points (all at 20 km downrange)
    ///   against none. The multistart varies the hand-over over 60–110 km
    ///   (`study::solve::multistart_ranges`);
    /// - the interior-point method starts cold from the guidance law (μ₀ = 0.1;
    ///   `guess_barrier_small = false`): the guess is farther from the optimum than the DRL
    ///   one;
    /// - the interior path points at the segment quarters (θ = 1/4, 3/4) instead of the
    ///   eighths: the RTLS α rows (the trim corridor, α ≤ 15°) carry the 0.1° margin, which
    ///   takes up the bulges between the points (the paper study's re-propagated loads are
    ///   within 0.093 % of every limit, α within 0.012° of the corridor's edge), and the
    ///   eighths cost 2.4× the wall time (`mecomap bench rtls --jobs 1`: median 3.79 → 8.94 s,
    ///   total 51.7 → 126.4 s).
    pub fn rtls_from_config(cfg: &Config) -> Self {
        let mut o = Self {
            aoa_margin_deg: 0.1,
            duration_scale_s: 300.0,
            guess_barrier_small: false,
            interior_path_fractions: vec![0.25, 0.75],
            ..Self::from_config(cfg)
        };
        o.guidance.glide_aoa_deg = (cfg.constraints.max_aoa_rtls_deg - 0.5).max(0.0);
        o
    }

    /// Sets the wall-clock deadline of the whole solve: every NLP iteration
    /// ([`SqpSettings::deadline`]), the first guesses' search over entry burns
    /// ([`GuidanceSettings::deadline`]) and the stages between the NLP solves
    /// ([`Self::past_deadline`]: another structure, a mesh refinement pass, the margin problem)
    /// stop at it.
    pub fn set_deadline(&mut self, deadline: std::time::Instant) {
        self.sqp.deadline = Some(deadline);
        self.guidance.deadline = Some(deadline);
    }

    /// Whether the deadline of [`Self::set_deadline`] has passed (never without one), or the
    /// shared [`crate::nlp::IterationBudget`] of `sqp.iteration_budget` is spent: the stages
    /// between the NLP solves stop at either.
    pub fn past_deadline(&self) -> bool {
        self.sqp
            .deadline
            .is_some_and(|d| std::time::Instant::now() >= d)
            || self
                .sqp
                .iteration_budget
                .as_ref()
                .is_some_and(|b| b.spent())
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
