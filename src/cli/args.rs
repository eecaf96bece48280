//! Command-line arguments.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

use crate::config::Strategy;

/// mecomap — propellant maps and feasibility regions for the recovery of a reusable first stage
/// (return to launch site or downrange landing) over the MECO conditions.
#[derive(Debug, Parser)]
#[command(name = "mecomap", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// A finite floating-point number (rejects NaN and infinities).
pub fn finite_f64(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a number, got `{s}`"))?;
    if !v.is_finite() {
        return Err(format!("expected a finite number, got `{s}`"));
    }
    Ok(v)
}

/// The MECO condition given on the command line.
#[derive(Debug, Args, Clone)]
pub struct MecoArgs {
    /// Configuration file (TOML); omitted keys take their defaults.
    #[arg(long, value_name = "CONFIG")]
    pub config: Option<PathBuf>,
    /// Recovery strategy (overrides the configuration's).
    #[arg(long, value_name = "rtls|drl")]
    pub strategy: Option<Strategy>,
    /// MECO speed, m/s (default: the strategy's nominal value).
    #[arg(long, value_name = "M_S", value_parser = finite_f64)]
    pub velocity: Option<f64>,
    /// MECO flight-path angle, degrees (default: nominal).
    #[arg(long, value_name = "DEG", value_parser = finite_f64, allow_hyphen_values = true)]
    pub fpa: Option<f64>,
    /// RTLS: great-circle distance from the MECO ground point to the pad, km.
    #[arg(long, value_name = "KM", value_parser = finite_f64, allow_hyphen_values = true)]
    pub downrange: Option<f64>,
    /// DRL: MECO altitude, km.
    #[arg(long, value_name = "KM", value_parser = finite_f64, allow_hyphen_values = true)]
    pub altitude: Option<f64>,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Whole study: sample → solve → fit → maps (→ compare when both strategies are present).
    Run {
        /// Configuration file (default: configs/paper.toml).
        config: Option<PathBuf>,
        /// Output folder (default: a folder under results/).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Parallel solves.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Solve only share K of N of the samples (ids with id mod N = K − 1) into DIR, for
        /// a cluster array job; combine the shard folders with `mecomap merge`, then
        /// `mecomap fit` and `mecomap map` the merged folder.
        #[arg(long, value_name = "K/N")]
        shard: Option<crate::batch::Shard>,
        /// No progress bar (it is drawn only when stderr is a terminal anyway).
        #[arg(long)]
        quiet: bool,
        /// Resume an output folder made by another version of mecomap: its journal is kept
        /// aside (journal.<version>.jsonl) and every sample is solved again with this version.
        #[arg(long)]
        resume_anyway: bool,
        /// No outlier pass: do not re-solve the samples whose leave-one-out error exceeds 3σ
        /// from their nearest neighbours' solutions.
        #[arg(long)]
        no_outlier_pass: bool,
    },
    /// Solve one recovery problem from a MECO condition.
    Solve {
        /// The MECO condition.
        #[command(flatten)]
        meco: MecoArgs,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Write the time history (CSV or Parquet by extension).
        #[arg(long, value_name = "FILE")]
        trajectory: Option<PathBuf>,
    },
    /// Propagate a ballistic or fixed-attitude descent from a MECO condition to the ground and
    /// print the impact point, time of flight and peak loads.
    Propagate {
        /// The MECO condition.
        #[command(flatten)]
        meco: MecoArgs,
        /// Attitude: `ballistic` (base-first, u = −v̂) or a fixed angle of attack in degrees.
        #[arg(long, value_name = "ballistic|DEG", default_value = "ballistic")]
        attitude: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Write the time history as CSV.
        #[arg(long, value_name = "FILE")]
        trajectory: Option<PathBuf>,
    },
    /// Write the design of experiments of a study.
    Sample {
        /// Configuration file.
        config: PathBuf,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Fit a Gaussian RBF surrogate.
    Fit {
        /// A study folder (with samples.csv and solutions.csv).
        study: Option<PathBuf>,
        /// A table of samples (CSV or Parquet) instead of a study.
        #[arg(long, value_name = "FILE")]
        samples: Option<PathBuf>,
        /// Input columns.
        #[arg(long, value_name = "COL,COL,..", value_delimiter = ',')]
        inputs: Vec<String>,
        /// Output column.
        #[arg(long, value_name = "COL")]
        output: Option<String>,
        /// Fixed shape parameter ε (default: chosen by LOOCV).
        #[arg(long, value_name = "EPS", value_parser = finite_f64)]
        shape: Option<f64>,
        /// With --samples: also search one shape parameter per input (from the LOOCV
        /// optimum) and keep it when its LOOCV error is lower (a study folder always does).
        #[arg(long, conflicts_with = "shape")]
        per_input_shape: bool,
        /// Model file to write.
        #[arg(long, value_name = "MODEL.json")]
        out: Option<PathBuf>,
    },
    /// Evaluate a surrogate.
    Query {
        /// Model file.
        model: PathBuf,
        /// MECO speed, m/s.
        #[arg(long, value_parser = finite_f64)]
        velocity: Option<f64>,
        /// Flight-path angle, degrees.
        #[arg(long, value_parser = finite_f64, allow_hyphen_values = true)]
        fpa: Option<f64>,
        /// Downrange, km (RTLS models).
        #[arg(long, value_parser = finite_f64, allow_hyphen_values = true)]
        downrange: Option<f64>,
        /// Altitude, km (DRL models).
        #[arg(long, value_parser = finite_f64, allow_hyphen_values = true)]
        altitude: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Points to evaluate (CSV).
        #[arg(long, value_name = "POINTS.csv")]
        input: Option<PathBuf>,
        /// Where to write the evaluated points (CSV).
        #[arg(long, value_name = "OUT.csv")]
        output: Option<PathBuf>,
    },
    /// Redo the maps of a saved study.
    Map {
        /// Study folder.
        dir: PathBuf,
    },
    /// Compare two saved studies (RTLS and DRL).
    Compare {
        /// RTLS study folder.
        rtls_dir: PathBuf,
        /// DRL study folder.
        drl_dir: PathBuf,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Dispersion of the MECO state about a nominal point of a saved study: probability of a
    /// feasible landing, propellant percentiles, a re-solved subsample, figures.
    Dispersion {
        /// Dispersion file (TOML, e.g. configs/dispersion.toml).
        config: PathBuf,
        /// Output folder (default: results/<config name>).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Worker threads of the verification solves (default: all cores).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Adaptive infill of a saved study: new points where σ is largest or the feasibility
    /// verdict is uncertain, solved, refitted, for a number of rounds (resumable).
    Refine {
        /// Study folder (from `mecomap run`).
        study: PathBuf,
        /// Infill rounds.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
        /// New points per round.
        #[arg(long, default_value_t = 10)]
        points: usize,
        /// Candidates drawn per round.
        #[arg(long, default_value_t = 2000)]
        candidates: usize,
        /// Worker threads (default: all cores).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// One MECO point solved while one configuration key varies (a model assumption's
    /// effect on the optimum and the verdict): a table and a figure.
    Sweep {
        /// The MECO point and configuration, as for `solve`.
        #[command(flatten)]
        meco: MecoArgs,
        /// The key and its values, e.g. vehicle.dry_mass_kg=900,950,1000.
        #[arg(long, value_name = "KEY=V1,V2,..")]
        set: String,
        /// Output folder (default: results/sweep).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Merge sharded study folders.
    Merge {
        /// Shard folders.
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Aerodynamic database and flying-qualities maps.
    Fqa {
        /// Configuration file.
        config: Option<PathBuf>,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// US Standard Atmosphere 1976 at given geometric altitudes.
    Atmosphere {
        /// Geometric altitudes, km (0 to 1000), comma-separated.
        #[arg(long = "altitude-km", value_name = "H[,H..]", value_delimiter = ',',
              required = true, value_parser = finite_f64, allow_hyphen_values = true)]
        altitude_km: Vec<f64>,
        /// Print a JSON list.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks (surrogate, batch, recovery problems). The solver benchmark on the reference
    /// problems is `cargo bench --bench solver`.
    Bench {
        /// What to benchmark: all (surrogate, batch), surrogate, batch, or the recovery
        /// problems (minutes): recovery, drl, rtls.
        what: Option<String>,
        /// Recovery benchmarks: configuration (TOML) whose models and `[solver]` settings are
        /// used (default: the built-in defaults).
        #[arg(long, value_name = "CONFIG")]
        config: Option<PathBuf>,
        /// Recovery benchmarks: number of MECO conditions per strategy (the 13 fixed ones —
        /// nominal, four interior points, the domain's eight vertices — then a seeded Latin
        /// hypercube over velocity and FPA).
        #[arg(long, value_name = "N", default_value_t = 13)]
        samples: usize,
        /// Recovery benchmarks: solve the points along the design's warm-start tree rooted at
        /// the nominal point, as a study does (default: each point cold).
        #[arg(long)]
        tree: bool,
        /// Recovery benchmarks: also solve the set with this many workers and report the
        /// throughput (1: one thread only).
        #[arg(long, value_name = "N", default_value_t = 2)]
        jobs: usize,
    },
}
