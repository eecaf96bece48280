//! Aerodynamics of the base-first first stage: the untrimmed database, the flying-qualities
//! analysis (trim, static margin, AoA entry corridor), the trimmed database with its smooth
//! interpolant for the trajectory model, and the plume–aerodynamics reduction during burns
//! (SPEC §2.3–2.4; seed 001 §3.5–3.6; seed 000 §3.2).
//!
//! # Pipeline
//!
//! ```text
//! AeroGeometry ──► ComponentBuildUp (correlations, continuous in M, α, δ)
//!                    │ generate_untrimmed            │ flying_qualities (trim.rs)
//!                    ▼                               ▼
//!        untrimmed.csv (M × α × δ)        fqa.csv, trimmed.csv (M × α)
//!                                                    │ TrimmedAero::from_table / from_csv
//!                                                    ▼
//!                     AeroModel::coefficients(mach, cos α) → C_D, C_L/sin α and partials
//! ```
//!
//! # Conventions (SPEC §2.4)
//!
//! * Body axis `x` from the nozzle base plate (x = 0) toward the top (x = 12 m); in base-first
//!   flight the base plate leads, so the fins at the top are at the *aft* end.
//! * `α` is signed in the pitch plane; |α| = arccos(−u·v̂), u the body axis toward the top.
//!   For α > 0 the lift direction is k̂ = (v̂ × u) × v̂ / sin α (the component of u normal to
//!   the velocity). Tabulated `C_L` is the force along k̂ for α > 0 and is odd in α, so
//!   `C_L / sin α` is even and the force is `q S (C_L / sin α) k` for either sign of α.
//!   A negative `C_L` means the lift points where the *base plate* leans (the broadside
//!   cross-flow force of the long body dominates): that is what the correlations give.
//! * `C_N` is the normal force opposing the cross-flow (positive for α > 0), `C_A` the axial
//!   force pushing from the base plate toward the top (positive for base-first flight):
//!   `C_L = C_A sin α − C_N cos α`, `C_D = C_A cos α + C_N sin α`.
//! * `C_m` is positive in the sense that increases α ("nose-up" with the base plate as the
//!   flight nose), referred to the moment reference (the base plate centre) and `L_ref`
//!   = 1.2 m. The transport to the centre of gravity is seed 001 eq. 3,
//!   `C_m,tot = C_m + C_N ΔX + C_A ΔZ`, with ΔX = (x_CoG − x_ref)/L_ref and
//!   ΔZ = (z_CoG − z_ref)/L_ref (z opposite to the positive normal force). The seed's eq. 4
//!   writes ΔX = −(X_CoG − X_0)/L_ref with X measured toward the flight nose (DATCOM-style);
//!   with the SPEC's x measured from the base plate toward the top the sign flips, the physics
//!   is the same: a force behind the CoG in flight (larger x) is restoring.
//! * `δ` is the (all-moving) fin deflection, positive when it adds to the fins' local angle
//!   of attack. Static stability: `∂C_m,tot/∂α < 0` at the trim deflection, SM > 0 (eq. 5).
//!
//! The correlations and their sources are documented in [`correlations`]; the build-up in
//! [`database`]; trim and static margin in [`trim`]; the interpolant in [`interp`] and
//! [`model`]; the plume factor in [`plume`].

pub mod correlations;
pub mod corridor;
mod csvio;
pub mod database;
pub mod fqa_maps;
pub mod interp;
pub mod model;
pub mod plume;
pub mod trim;

use std::path::{Path, PathBuf};

pub use corridor::TrimCorridor;
pub use database::{
    generate_untrimmed, AeroGeometry, AeroGrid, BodyAxisCoefficients, ComponentBuildUp,
    MomentReference, UntrimmedDatabase, UntrimmedModel,
};
pub use model::{AeroCoefficients, AeroModel, TrimmedAero, TrimmedTable};
pub use plume::PlumeInteraction;
pub use trim::{flying_qualities, trim_point, FqaResult, FqaSettings, TrimPoint};

/// Errors of the aerodynamics module.
#[derive(Debug, thiserror::Error)]
pub enum AeroError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A CSV file is malformed.
    #[error("{path}, line {line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number (1 is the header).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// An input value is invalid (NaN, out of range, inconsistent).
    #[error("invalid {what}: {message}")]
    InvalidInput {
        /// Which input.
        what: String,
        /// What is wrong with it.
        message: String,
    },
    /// A table does not form a complete rectangular grid or is too small.
    #[error("invalid table: {0}")]
    InvalidTable(String),
}

/// Result type of the aerodynamics module.
pub type Result<T> = std::result::Result<T, AeroError>;

/// Helper: error for an invalid input.
pub(crate) fn invalid(what: &str, message: impl Into<String>) -> AeroError {
    AeroError::InvalidInput {
        what: what.to_string(),
        message: message.into(),
    }
}

/// The files written by [`generate_default_database`] and the data behind them.
#[derive(Debug, Clone)]
pub struct DefaultDatabase {
    /// Path of the untrimmed database (`untrimmed.csv`: M × α × δ).
    pub untrimmed_path: PathBuf,
    /// Path of the trimmed database (`trimmed.csv`: M × α, with trim deflection and SM).
    pub trimmed_path: PathBuf,
    /// Path of the detailed flying-qualities table (`fqa.csv`).
    pub fqa_path: PathBuf,
    /// The untrimmed database.
    pub untrimmed: UntrimmedDatabase,
    /// The flying-qualities analysis.
    pub fqa: FqaResult,
}

/// Generates the default databases of the SPEC §2.3 vehicle into `dir` (created if needed):
/// `untrimmed.csv` (columns `mach,alpha_deg,delta_deg,cl,cd,cm,cn,ca`), `trimmed.csv`
/// (`mach,alpha_deg,cl,cd,delta_trim_deg,static_margin,trimmable,stable`) and `fqa.csv`
/// (the trimmed columns plus `cn,ca,cm_tot_residual,cm_alpha_per_rad,cn_alpha_per_rad,
/// ca_alpha_per_rad`).
///
/// Uses [`AeroGeometry::default`], [`AeroGrid::default`] and [`FqaSettings::default`]; the
/// flying-qualities analysis runs on the continuous correlation model (not on the tabulated
/// δ grid), so the trim deflections are exact roots.
pub fn generate_default_database(dir: impl AsRef<Path>) -> Result<DefaultDatabase> {
    generate_database(
        dir,
        &AeroGeometry::default(),
        &AeroGrid::default(),
        &FqaSettings::default(),
    )
}

/// As [`generate_default_database`] with explicit geometry, grid and FQA settings.
pub fn generate_database(
    dir: impl AsRef<Path>,
    geometry: &AeroGeometry,
    grid: &AeroGrid,
    settings: &FqaSettings,
) -> Result<DefaultDatabase> {
    let dir = dir.as_ref();
    std::fs::create_dir_all(dir).map_err(|source| AeroError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let model = ComponentBuildUp::new(geometry.clone())?;
    let untrimmed = generate_untrimmed(&model, grid)?;
    let fqa = flying_qualities(&model, settings, &grid.mach, &grid.alpha_deg)?;
    let untrimmed_path = dir.join("untrimmed.csv");
    let trimmed_path = dir.join("trimmed.csv");
    let fqa_path = dir.join("fqa.csv");
    untrimmed.write_csv(&untrimmed_path)?;
    fqa.write_trimmed_csv(&trimmed_path)?;
    fqa.write_csv(&fqa_path)?;
    Ok(DefaultDatabase {
        untrimmed_path,
        trimmed_path,
        fqa_path,
        untrimmed,
        fqa,
    })
}

/// The flying-qualities analysis of the built-in model ([`AeroGeometry::default`],
/// [`AeroGrid::default`], [`FqaSettings::default`]), computed once per process.
pub(crate) fn built_in_fqa() -> Result<&'static FqaResult> {
    static FQA: std::sync::OnceLock<FqaResult> = std::sync::OnceLock::new();
    if let Some(f) = FQA.get() {
        return Ok(f);
    }
    let model = ComponentBuildUp::new(AeroGeometry::default())?;
    let grid = AeroGrid::default();
    let fqa = flying_qualities(&model, &FqaSettings::default(), &grid.mach, &grid.alpha_deg)?;
    Ok(FQA.get_or_init(|| fqa))
}

impl TrimCorridor {
    /// The corridor of the built-in model (the shipped `configs/aero/trimmed.csv`).
    pub fn built_in() -> Result<Self> {
        Self::from_fqa(built_in_fqa()?)
    }
}

/// The trim corridor of a configuration, from the same database as [`trimmed_model_for`]
/// ([`aero_models_for`]).
pub fn trim_corridor_for(cfg: &crate::config::Config) -> Result<TrimCorridor> {
    Ok(aero_models_for(cfg, true)?
        .1
        .expect("aero_models_for builds the corridor when asked"))
}

/// The trimmed aerodynamic model of a configuration ([`aero_models_for`] without the corridor).
pub fn trimmed_model_for(cfg: &crate::config::Config) -> Result<TrimmedAero> {
    Ok(aero_models_for(cfg, false)?.0)
}

/// The trimmed aerodynamic model of a configuration and, with `corridor`, its trim corridor,
/// both from one database:
/// - the trimmed table named by `[vehicle.aero] trimmed_table` (CSV with `mach, alpha_deg, cl,
///   cd`; for the corridor also `delta_trim_deg` and `trimmable`, fin limit
///   [`FqaSettings::max_deflection_deg`], 15°);
/// - when that is empty, the built-in model ([`TrimmedAero::built_in`]: the default database
///   computed in memory once per process);
/// - for a configured geometry, its flying-qualities analysis computed in memory, once for both.
pub fn aero_models_for(
    cfg: &crate::config::Config,
    corridor: bool,
) -> Result<(TrimmedAero, Option<TrimCorridor>)> {
    let (geometry, settings) = fqa_maps::geometry_from_config(cfg);
    let table = &cfg.vehicle.aero.trimmed_table;
    if !table.is_empty() {
        let aero = TrimmedAero::from_csv(table)?;
        let c = corridor
            .then(|| TrimCorridor::from_csv(table, settings.max_deflection_deg))
            .transpose()?;
        return Ok((aero, c));
    }
    if geometry == AeroGeometry::default() && settings == FqaSettings::default() {
        let aero = TrimmedAero::built_in()?;
        return Ok((aero, corridor.then(TrimCorridor::built_in).transpose()?));
    }
    let model = ComponentBuildUp::new(geometry)?;
    let grid = AeroGrid::default();
    let fqa = flying_qualities(&model, &settings, &grid.mach, &grid.alpha_deg)?;
    let aero = TrimmedAero::from_table(&fqa.trimmed_table()?)?;
    Ok((
        aero,
        corridor.then(|| TrimCorridor::from_fqa(&fqa)).transpose()?,
    ))
}
