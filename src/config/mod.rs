//! The study configuration: one validated type for vehicle, engine, aerodynamics, environment,
//! constraints, strategies, fixed MECO values, domain, sampling, solver and maps.
//!
//! Every key has a default built into the binary (seed 001 Tables 2–3 and SPEC §2–4), so a TOML
//! file names only what it changes; `Config::default()` is the paper's study. Loading
//! ([`Config::from_file`], [`Config::from_toml_str`]) rejects unknown keys, wrong types and
//! out-of-range values with a [`ConfigError`] that names the file, the dotted key and what was
//! expected. The configuration reference (`docs/models.md`) lists every key with its unit and default.

pub mod dispersion;
mod validate;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub use validate::Violation;

/// A recovery strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Return to launch site: boost-back, ballistic, entry burn, aerodynamic, landing burn.
    Rtls,
    /// Downrange landing on a barge: ballistic, entry burn, aerodynamic, landing burn.
    Drl,
}

impl Strategy {
    /// Lower-case name (`rtls`, `drl`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Rtls => "rtls",
            Self::Drl => "drl",
        }
    }
    /// The name of the third MECO variable (the first two are velocity and FPA).
    pub fn third_input(self) -> &'static str {
        match self {
            Self::Rtls => "downrange_km",
            Self::Drl => "altitude_km",
        }
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Strategy {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "rtls" => Ok(Self::Rtls),
            "drl" => Ok(Self::Drl),
            other => Err(format!(
                "unknown strategy `{other}`, expected `rtls` or `drl`"
            )),
        }
    }
}

/// The whole study configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// `[study]`: name, strategies, seed.
    pub study: StudyConfig,
    /// `[vehicle]`: masses, geometry, engine, aerodynamics.
    pub vehicle: VehicleConfig,
    /// `[environment]`: gravity, rotation, Earth constants.
    pub environment: EnvironmentConfig,
    /// `[constraints]`: path-constraint limits and touchdown conditions.
    pub constraints: ConstraintsConfig,
    /// `[meco]`: the fixed MECO values.
    pub meco: MecoConfig,
    /// `[landing]`: the RTLS landing pad.
    pub landing: LandingConfig,
    /// `[domain]`: the varied MECO ranges per strategy.
    pub domain: DomainConfig,
    /// `[sampling]`: design-of-experiments sizes.
    pub sampling: SamplingConfig,
    /// `[solver]`: transcription and NLP settings.
    pub solver: SolverConfig,
    /// `[maps]`: where the maps are cut.
    pub maps: MapsConfig,
}

/// `[study]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StudyConfig {
    /// Study name (used in titles and folder names).
    pub name: String,
    /// Strategies studied; with both, `run` also compares them.
    pub strategies: Vec<Strategy>,
    /// Seed of every random number generator of the study.
    pub seed: u64,
}

impl Default for StudyConfig {
    fn default() -> Self {
        Self {
            name: "paper".into(),
            strategies: vec![Strategy::Rtls, Strategy::Drl],
            seed: 2024,
        }
    }
}

/// `[vehicle]`: the Electron-like first stage of seed 001 §3.4.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleConfig {
    /// Mass at MECO, kg.
    pub meco_mass_kg: f64,
    /// Dry mass (landing with no propellant left), kg.
    pub dry_mass_kg: f64,
    /// Effective nose radius for the Sutton–Graves heat flux, m (default: the base radius,
    /// conservative for a flat face).
    pub effective_nose_radius_m: f64,
    /// `[vehicle.geometry]`.
    pub geometry: GeometryConfig,
    /// `[vehicle.engine]`.
    pub engine: EngineConfig,
    /// `[vehicle.aero]`.
    pub aero: AeroConfig,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            meco_mass_kg: 2000.0,
            dry_mass_kg: 950.0,
            effective_nose_radius_m: 0.6,
            geometry: GeometryConfig::default(),
            engine: EngineConfig::default(),
            aero: AeroConfig::default(),
        }
    }
}

/// `[vehicle.geometry]`: body and fins (seed 001 §3.4–3.6). Body x runs from the nozzle base
/// plate toward the top (the interstage end).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeometryConfig {
    /// Body length, m.
    pub length_m: f64,
    /// Body diameter, m (also the FQA reference length).
    pub diameter_m: f64,
    /// Centre of gravity from the base plate, m.
    pub cog_from_base_m: f64,
    /// Fin mean aerodynamic chord, m.
    pub fin_chord_m: f64,
    /// Fin span (one fin, root to tip), m.
    pub fin_span_m: f64,
    /// Number of planar fins.
    pub fin_count: u32,
}

impl Default for GeometryConfig {
    fn default() -> Self {
        Self {
            length_m: 12.0,
            diameter_m: 1.2,
            cog_from_base_m: 4.0,
            fin_chord_m: 0.5,
            fin_span_m: 0.5,
            fin_count: 4,
        }
    }
}

impl GeometryConfig {
    /// Aerodynamic reference area π d²/4, m².
    pub fn reference_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.diameter_m * self.diameter_m / 4.0
    }
}

/// The thrust law (SPEC §2.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ThrustLaw {
    /// `F = n (τ F_vac − p_a A_e)`: mass flow and exit pressure scale with the throttle.
    Physical,
    /// Seed 000 eq. 8b: `F = τ n (F_vac − p_a A_e)`.
    Seed000,
}

/// `[vehicle.engine]`: the recovery engines (seed 001 §3.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EngineConfig {
    /// Engines used for the recovery burns.
    pub recovery_engines: u32,
    /// Sea-level thrust per engine at full throttle, N.
    pub thrust_sl_n: f64,
    /// Sea-level specific impulse, s.
    pub isp_sl_s: f64,
    /// Nozzle exit area per engine, m² (0.26 m² read as the nine-nozzle cluster, SPEC §2.3).
    pub exit_area_m2: f64,
    /// Sea-level pressure used to derive the vacuum rating, Pa.
    pub sea_level_pressure_pa: f64,
    /// Minimum throttle while burning.
    pub throttle_min: f64,
    /// Maximum throttle.
    pub throttle_max: f64,
    /// Thrust law.
    pub thrust_law: ThrustLaw,
}

impl Default for EngineConfig {
    fn default() -> Self {
        Self {
            recovery_engines: 3,
            thrust_sl_n: 25_000.0,
            isp_sl_s: 311.0,
            exit_area_m2: 0.0289,
            sea_level_pressure_pa: 101_325.0,
            throttle_min: 0.49,
            throttle_max: 1.0,
            thrust_law: ThrustLaw::Physical,
        }
    }
}

/// `[vehicle.aero]`: aerodynamic model switches.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AeroConfig {
    /// Aerodynamic forces on or off.
    pub enabled: bool,
    /// Trimmed table (CSV with `mach, alpha_deg, cl, cd`); relative paths are resolved against
    /// the config file's folder, then the working directory. Empty: the built-in model.
    pub trimmed_table: String,
    /// Plume–aerodynamics interaction, floor of the reduction factor k (SPEC §2.3).
    pub plume_k_min: f64,
    /// Plume–aerodynamics interaction, thrust-coefficient scale C_T0.
    pub plume_ct0: f64,
    /// Factor on the trimmed drag coefficient (1: the database as it is): a model-uncertainty
    /// knob for `mecomap sweep`, e.g. 0.8–1.2 for the ±20 % of engineering correlations.
    pub drag_scale: f64,
}

impl Default for AeroConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            trimmed_table: String::new(),
            plume_k_min: 0.3,
            plume_ct0: 1.0,
            drag_scale: 1.0,
        }
    }
}

/// Gravity model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GravityKind {
    /// Point mass on a sphere (seed 001).
    Spherical,
    /// WGS-84 with J2, J3, J4; altitude on the ellipsoid (seed 000).
    J2j4,
}

/// `[environment]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentConfig {
    /// `"spherical"` or `"j2j4"`.
    pub gravity: GravityKind,
    /// Earth rotation on or off.
    pub rotation: bool,
    /// Gravitational parameter of the spherical model, m³/s².
    pub mu_m3_s2: f64,
    /// Radius of the spherical model, m.
    pub earth_radius_m: f64,
    /// Rotation rate, rad/s.
    pub earth_rotation_rad_s: f64,
}

impl Default for EnvironmentConfig {
    fn default() -> Self {
        Self {
            gravity: GravityKind::Spherical,
            rotation: true,
            mu_m3_s2: 3.986e14,
            earth_radius_m: 6_378_000.0,
            earth_rotation_rad_s: 7.292_115_0e-5,
        }
    }
}

/// `[constraints]`: limits (seed 001 Table 1) and touchdown conditions (SPEC §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConstraintsConfig {
    /// Dynamic-pressure limit, Pa.
    pub max_dynamic_pressure_pa: f64,
    /// Stagnation heat-flux limit, W/m².
    pub max_heat_flux_w_m2: f64,
    /// Axial load limit, g0.
    pub max_axial_load_g: f64,
    /// Angle-of-attack limit for RTLS, degrees.
    pub max_aoa_rtls_deg: f64,
    /// Angle-of-attack limit for DRL, degrees.
    pub max_aoa_drl_deg: f64,
    /// Impose the FQA's trim corridor α ≤ α_max(M) in the aerodynamic phase (SPEC §3;
    /// [`crate::aero::corridor`]).
    pub trim_corridor: bool,
    /// Touchdown speed (vertical, downward), m/s.
    pub touchdown_speed_m_s: f64,
    /// Attitude cone about the local vertical at touchdown, degrees.
    pub touchdown_attitude_deg: f64,
    /// Touchdown altitude tolerance, m.
    pub touchdown_altitude_tol_m: f64,
    /// RTLS pad-miss tolerance, m.
    pub pad_miss_tol_m: f64,
    /// Touchdown speed tolerance, m/s.
    pub touchdown_speed_tol_m_s: f64,
    /// Path-constraint tolerance as a fraction of each limit.
    pub path_tol_fraction: f64,
}

impl Default for ConstraintsConfig {
    fn default() -> Self {
        Self {
            max_dynamic_pressure_pa: 150_000.0,
            max_heat_flux_w_m2: 200_000.0,
            max_axial_load_g: 7.5,
            max_aoa_rtls_deg: 15.0,
            max_aoa_drl_deg: 5.0,
            trim_corridor: true,
            touchdown_speed_m_s: 2.0,
            touchdown_attitude_deg: 5.0,
            touchdown_altitude_tol_m: 0.1,
            pad_miss_tol_m: 1.0,
            touchdown_speed_tol_m_s: 0.01,
            path_tol_fraction: 1e-3,
        }
    }
}

/// How the MECO velocity is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VelocityFrame {
    /// Relative to the rotating Earth (default).
    Relative,
    /// Inertial; converted with `v_rel = v − Ω × r`.
    Inertial,
}

/// `[meco]`: fixed MECO values (seed 001 Tables 2–3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MecoConfig {
    /// Frame of the MECO velocity: `"relative"` or `"inertial"`.
    pub meco_velocity_frame: VelocityFrame,
    /// MECO latitude, degrees.
    pub latitude_deg: f64,
    /// MECO heading, degrees clockwise from north.
    pub heading_deg: f64,
    /// `[meco.rtls]`.
    pub rtls: MecoRtls,
    /// `[meco.drl]`.
    pub drl: MecoDrl,
}

impl Default for MecoConfig {
    fn default() -> Self {
        Self {
            meco_velocity_frame: VelocityFrame::Relative,
            latitude_deg: 5.2,
            heading_deg: 94.64,
            rtls: MecoRtls::default(),
            drl: MecoDrl::default(),
        }
    }
}

/// `[meco.rtls]`: fixed values and the nominal point of RTLS.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MecoRtls {
    /// MECO altitude, km.
    pub altitude_km: f64,
    /// Nominal MECO speed, m/s (used by `solve` when `--velocity` is omitted).
    pub nominal_velocity_m_s: f64,
    /// Nominal flight-path angle, degrees.
    pub nominal_fpa_deg: f64,
    /// Nominal downrange to the pad, km.
    pub nominal_downrange_km: f64,
}

impl Default for MecoRtls {
    fn default() -> Self {
        Self {
            altitude_km: 85.0,
            nominal_velocity_m_s: 1700.0,
            nominal_fpa_deg: 70.0,
            nominal_downrange_km: 35.0,
        }
    }
}

/// `[meco.drl]`: fixed values and the nominal point of DRL.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MecoDrl {
    /// MECO longitude, degrees east.
    pub longitude_deg: f64,
    /// Nominal MECO speed, m/s.
    pub nominal_velocity_m_s: f64,
    /// Nominal flight-path angle, degrees.
    pub nominal_fpa_deg: f64,
    /// Nominal MECO altitude, km.
    pub nominal_altitude_km: f64,
}

impl Default for MecoDrl {
    fn default() -> Self {
        Self {
            longitude_deg: -51.974,
            nominal_velocity_m_s: 1900.0,
            nominal_fpa_deg: 50.0,
            nominal_altitude_km: 85.0,
        }
    }
}

/// `[landing]`: the RTLS pad (seed 001 Table 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LandingConfig {
    /// Pad latitude, degrees.
    pub pad_latitude_deg: f64,
    /// Pad longitude, degrees east.
    pub pad_longitude_deg: f64,
    /// Pad altitude, m.
    pub pad_altitude_m: f64,
}

impl Default for LandingConfig {
    fn default() -> Self {
        Self {
            pad_latitude_deg: 5.16889,
            pad_longitude_deg: -52.6903,
            pad_altitude_m: 0.0,
        }
    }
}

/// `[domain]`: the sampled MECO ranges.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DomainConfig {
    /// `[domain.rtls]`.
    pub rtls: RtlsDomain,
    /// `[domain.drl]`.
    pub drl: DrlDomain,
}

/// `[domain.rtls]` (seed 001 Table 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RtlsDomain {
    /// MECO speed range, m/s.
    pub velocity_m_s: [f64; 2],
    /// Flight-path angle range, degrees.
    pub fpa_deg: [f64; 2],
    /// Downrange-to-pad range, km.
    pub downrange_km: [f64; 2],
}

impl Default for RtlsDomain {
    fn default() -> Self {
        Self {
            velocity_m_s: [1400.0, 2000.0],
            fpa_deg: [60.0, 80.0],
            downrange_km: [20.0, 70.0],
        }
    }
}

/// `[domain.drl]` (seed 001 Table 3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrlDomain {
    /// MECO speed range, m/s.
    pub velocity_m_s: [f64; 2],
    /// Flight-path angle range, degrees.
    pub fpa_deg: [f64; 2],
    /// MECO altitude range, km.
    pub altitude_km: [f64; 2],
    /// Velocities at which the domain is split into parts, m/s (seed 001: one split at 1900).
    pub velocity_split_m_s: Vec<f64>,
}

impl Default for DrlDomain {
    fn default() -> Self {
        Self {
            velocity_m_s: [1400.0, 2400.0],
            fpa_deg: [20.0, 80.0],
            altitude_km: [80.0, 95.0],
            velocity_split_m_s: vec![1900.0],
        }
    }
}

/// The Latin-hypercube variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LhsKind {
    /// Random positions within the strata.
    Random,
    /// Stratum centres.
    Centred,
    /// Maximin by column swaps.
    Maximin,
    /// Enhanced stochastic evolutionary optimisation (Jin et al. 2005).
    Ese,
}

/// `[sampling]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SamplingConfig {
    /// Latin-hypercube variant.
    pub lhs_kind: LhsKind,
    /// `[sampling.rtls]`.
    pub rtls: PartSampling,
    /// `[sampling.drl]` (per part of the split domain).
    pub drl: PartSampling,
}

impl Default for SamplingConfig {
    fn default() -> Self {
        Self {
            lhs_kind: LhsKind::Ese,
            rtls: PartSampling {
                lhs_samples: 100,
                vertices: true,
                test_points: 15,
            },
            drl: PartSampling {
                lhs_samples: 100,
                vertices: true,
                test_points: 17,
            },
        }
    }
}

/// Sample counts of one domain part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PartSampling {
    /// Latin-hypercube samples.
    pub lhs_samples: u32,
    /// Include the part's hypercube vertices.
    pub vertices: bool,
    /// Held-out random test points.
    pub test_points: u32,
}

impl Default for PartSampling {
    fn default() -> Self {
        Self {
            lhs_samples: 100,
            vertices: true,
            test_points: 15,
        }
    }
}

/// `[solver]`: transcription and NLP settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverConfig {
    /// Hermite–Simpson segments per phase.
    pub segments_per_phase: u32,
    /// Hermite–Simpson segments of the aerodynamic coast (it holds the load peaks and most of
    /// the discretisation error).
    pub aero_coast_segments: u32,
    /// Passes of mesh refinement where the re-propagated loads exceed a limit by more than
    /// `refine_violation_fraction` (0: none).
    pub mesh_refinements: u32,
    /// Largest re-propagated load violation `peak/limit − 1` left unrefined.
    pub refine_violation_fraction: f64,
    /// Start each refinement pass from the previous optimum's multipliers carried onto the
    /// refined mesh (`ocp::carried_multipliers`) before the primal-only warm start. Default
    /// false (`docs/performance.md`: half the iterations on `mecomap bench drl`, no saving
    /// inside a study, other local optima at a few samples).
    pub refine_carried_multipliers: bool,
    /// Iteration limit of one NLP solve (interior point or SQP).
    pub max_iterations: u32,
    /// Scaled KKT tolerance.
    pub kkt_tolerance: f64,
    /// Retry attempts after a failure: odd attempts warm-start from the nearest solved
    /// neighbours' solutions, the others from a Latin hypercube over the first-guess
    /// parameters.
    pub multistarts: u32,
    /// First guesses solved for every sample, the best feasible optimum kept (1: the
    /// guidance-law guess only; more: also the first multistart guesses). The recovery
    /// problems have several local optima (DRL nominal: 1608.9–1629.2 kg from six guesses).
    pub starts_per_sample: u32,
    /// Wall-clock budget per sample attempt, s: a safety net against a solve that hangs, not
    /// a tuning knob. The solves are bounded by their iteration limits (`max_iterations`, the
    /// warm restarts, the refinement passes); a solve cut by the clock instead ends with
    /// whatever stage it had reached, which depends on the machine's load — the one
    /// non-deterministic input of a run. The default, 600 s (the slowest attempt of the paper
    /// study takes 72 s, `docs/performance.md`), keeps runs reproducible.
    pub time_budget_s: f64,
    /// Minimum entry-burn duration, s. 0 (default): the burn is a phase whose duration may
    /// vanish, and one problem covers the structures with and without it; > 0: both
    /// structures are solved, the better kept.
    pub entry_burn_min_s: f64,
    /// Which entry-burn structures are solved: `auto` (default: as `entry_burn_min_s` says),
    /// `with_entry_burn` (only the three-burn profile; needs `entry_burn_min_s > 0`, or the
    /// burn could vanish) or `without_entry_burn` (only the profile without the burn). A forced
    /// structure is a model assumption (`mecomap sweep --set solver.structure=…`), not a tuning
    /// knob: its optimum is the best trajectory of that profile.
    pub structure: StructureChoice,
    /// Weight of the coasting-attitude regulariser.
    pub attitude_regularisation: f64,
    /// NLP method: `sqp` (trust-region Sℓ1QP, clarabel subproblems) or `interior_point`
    /// (primal-dual interior point with a filter line search).
    pub method: NlpMethodChoice,
    /// Second derivatives of the dynamics and path constraints in the Hessian of the
    /// Lagrangian: `exact` (default: second-order dual numbers) or `finite_difference`
    /// (forward differences of the exact Jacobians).
    pub hessian: HessianChoice,
    /// Polishing pass after the batch: each sample is re-solved warm-started from this many of
    /// its nearest solved neighbours and the better optimum kept (0: no polishing).
    pub polish_neighbours: u32,
    /// Solve a study's samples along the design's warm-start tree rooted at the nominal MECO
    /// point ([`crate::batch::WarmTree`]): each sample starts from its parent's solution,
    /// cold from the guidance law when that fails. `false`: every sample cold.
    pub warm_start_tree: bool,
}

/// `solver.structure`: the entry-burn structures a solve may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StructureChoice {
    /// One problem whose burn may vanish (`entry_burn_min_s = 0`), or both structures, the
    /// better kept (`entry_burn_min_s > 0`).
    #[default]
    Auto,
    /// Only the structure with an entry burn of at least `entry_burn_min_s`.
    WithEntryBurn,
    /// Only the structure without an entry burn.
    WithoutEntryBurn,
}

/// `solver.hessian`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HessianChoice {
    /// Exact second derivatives (second-order dual numbers through the models, the tables'
    /// second derivatives).
    #[default]
    Exact,
    /// Forward differences of the exact Jacobians, one per variable of a point.
    FiniteDifference,
}

/// `solver.method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum NlpMethodChoice {
    /// Trust-region Sℓ1QP with clarabel subproblems.
    Sqp,
    /// Primal-dual interior point (Wächter & Biegler 2006) — the default: on the recovery
    /// benchmarks 10–30× faster than the SQP and optimal on all ten conditions.
    #[default]
    InteriorPoint,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            segments_per_phase: 12,
            aero_coast_segments: 24,
            mesh_refinements: 3,
            refine_violation_fraction: 0.001,
            refine_carried_multipliers: false,
            max_iterations: 500,
            kkt_tolerance: 1e-6,
            multistarts: 6,
            starts_per_sample: 1,
            time_budget_s: 600.0,
            entry_burn_min_s: 0.0,
            structure: StructureChoice::Auto,
            attitude_regularisation: 1e-3,
            method: NlpMethodChoice::InteriorPoint,
            hessian: HessianChoice::Exact,
            polish_neighbours: 0,
            warm_start_tree: true,
        }
    }
}

/// `[maps]`: where the maps are cut.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapsConfig {
    /// RTLS map slices, downrange km.
    pub rtls_downrange_km: Vec<f64>,
    /// DRL map slices, altitude km.
    pub drl_altitude_km: Vec<f64>,
    /// RTLS slice of the comparison, km.
    pub compare_downrange_km: f64,
    /// DRL slice of the comparison, km.
    pub compare_altitude_km: f64,
    /// Grid points per axis.
    pub resolution: u32,
}

impl Default for MapsConfig {
    fn default() -> Self {
        Self {
            rtls_downrange_km: vec![20.0, 35.0, 50.0, 70.0],
            drl_altitude_km: vec![80.0, 85.0, 90.0, 95.0],
            compare_downrange_km: 35.0,
            compare_altitude_km: 85.0,
            resolution: 121,
        }
    }
}

/// A configuration error: names the file, the key and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: cannot read the configuration: {source}")]
    Read {
        /// File.
        file: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// TOML syntax error.
    #[error("{file}:{line}: malformed TOML: {message}")]
    Syntax {
        /// File.
        file: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Parser message.
        message: String,
    },
    /// Unknown key or wrong type.
    #[error("{file}:{line}: key `{key}`: {message}")]
    Key {
        /// File.
        file: PathBuf,
        /// Line (1-based, 0 if unknown).
        line: usize,
        /// Dotted key path.
        key: String,
        /// What is wrong / expected.
        message: String,
    },
    /// A value out of range or inconsistent with another.
    #[error("{file}: key `{}`: {}", .violation.key, .violation.expected)]
    Invalid {
        /// File.
        file: PathBuf,
        /// The first violation found.
        violation: Violation,
    },
}

/// Result alias.
pub type Result<T> = std::result::Result<T, ConfigError>;

fn line_of(text: &str, span: Option<std::ops::Range<usize>>) -> usize {
    span.map(|s| text[..s.start.min(text.len())].lines().count().max(1))
        .unwrap_or(0)
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Deserialises TOML `text` into `T`; a syntax error or a bad key is a [`ConfigError`] naming
/// `file`, the line and the dotted key.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T> {
    let de = toml::de::Deserializer::parse(text).map_err(|e| ConfigError::Syntax {
        file: file.to_path_buf(),
        line: line_of(text, e.span()),
        message: one_line(e.message()),
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = match e.path().to_string() {
            root if root == "." => "(top level)".to_string(),
            path => path,
        };
        let inner = e.into_inner();
        ConfigError::Key {
            file: file.to_path_buf(),
            line: line_of(text, inner.span()),
            key,
            message: one_line(inner.message()),
        }
    })
}

impl Config {
    /// Read, parse and validate a configuration file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            file: path.to_path_buf(),
            source,
        })?;
        let mut cfg = Self::from_toml_str(&text, path)?;
        cfg.resolve_paths(path.parent());
        Ok(cfg)
    }

    /// Parse and validate TOML text; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self> {
        let cfg: Config = parse_toml(text, file)?;
        cfg.validate().map_err(|violation| ConfigError::Invalid {
            file: file.to_path_buf(),
            violation,
        })?;
        Ok(cfg)
    }

    fn resolve_paths(&mut self, dir: Option<&Path>) {
        let t = &mut self.vehicle.aero.trimmed_table;
        if t.is_empty() || Path::new(t.as_str()).is_absolute() {
            return;
        }
        if let Some(d) = dir {
            let cand = d.join(t.as_str());
            if cand.exists() {
                *t = cand.to_string_lossy().into_owned();
            }
        }
    }

    /// Check every range and cross-key consistency; the first violation is returned.
    pub fn validate(&self) -> std::result::Result<(), Violation> {
        validate::check(self)
    }

    /// The configuration as TOML (every key, with its value).
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// This configuration with the dotted `key` (e.g. `vehicle.dry_mass_kg`) set to `value`
    /// (TOML syntax: a number, `true`/`false`, or a string), loaded and validated as a file
    /// named `source` would be: an unknown key, a wrong type or an out-of-range value is a
    /// [`ConfigError`] naming the key.
    pub fn with_override(&self, key: &str, value: &str, source: &Path) -> Result<Self> {
        let mut doc: toml::Table =
            toml::from_str(&self.to_toml_string()).map_err(|e| ConfigError::Syntax {
                file: source.to_path_buf(),
                line: 0,
                message: one_line(e.message()),
            })?;
        let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
            Ok(mut t) => t
                .remove("v")
                .unwrap_or(toml::Value::String(value.to_string())),
            Err(_) => toml::Value::String(value.to_string()),
        };
        let parts: Vec<&str> = key.split('.').collect();
        let mut table = &mut doc;
        for p in &parts[..parts.len() - 1] {
            table = match table
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(Default::default()))
            {
                toml::Value::Table(t) => t,
                _ => {
                    return Err(ConfigError::Invalid {
                        file: source.to_path_buf(),
                        violation: Violation {
                            key: key.to_string(),
                            expected: format!("a key inside a table, but `{p}` is a value"),
                        },
                    })
                }
            };
        }
        table.insert(parts[parts.len() - 1].to_string(), parsed);
        let text = toml::to_string(&doc).unwrap_or_default();
        // the generated text's line numbers mean nothing to the user: name the key only
        Self::from_toml_str(&text, source).map_err(|e| match e {
            ConfigError::Key {
                file, key, message, ..
            } => ConfigError::Invalid {
                file,
                violation: Violation {
                    key,
                    expected: message,
                },
            },
            other => other,
        })
    }
}
