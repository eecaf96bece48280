//! The MECO point and configuration of the single-point commands (`solve`, `propagate`,
//! `sweep`): the configuration file or the built-in defaults, the MECO flags checked against
//! the strategy, and the recovery solve with its multistart retries.

use anyhow::{bail, Context, Result};
use std::path::Path;

use super::args::MecoArgs;
use crate::config::Config;
use crate::meco::MecoInputs;

/// Load a configuration file, or the built-in defaults without one.
pub fn load_config(path: Option<&Path>) -> Result<Config> {
    match path {
        Some(p) => Ok(Config::from_file(p)?),
        None => Ok(Config::default()),
    }
}

/// The configuration, strategy and MECO inputs named by the common flags.
pub fn meco_from_args(a: &MecoArgs) -> Result<(Config, MecoInputs)> {
    let cfg = load_config(a.config.as_deref())?;
    let strategy = match a.strategy {
        Some(s) => s,
        None => *cfg
            .study
            .strategies
            .first()
            .context("the configuration names no strategy")?,
    };
    let mut inputs = MecoInputs::nominal(&cfg, strategy);
    if let Some(v) = a.velocity {
        if v <= 0.0 {
            bail!("--velocity: expected a positive speed in m/s, got {v}");
        }
        inputs.velocity_m_s = v;
    }
    if let Some(f) = a.fpa {
        if !(-90.0 < f && f < 90.0) {
            bail!("--fpa: expected an angle strictly between -90 and 90 degrees, got {f}");
        }
        inputs.fpa_deg = f;
    }
    match strategy {
        crate::config::Strategy::Rtls => {
            if a.altitude.is_some() {
                bail!("--altitude: RTLS fixes the MECO altitude ([meco.rtls] altitude_km); vary --downrange");
            }
            if let Some(d) = a.downrange {
                if d <= 0.0 {
                    bail!("--downrange: expected a positive distance in km, got {d}");
                }
                inputs.third = d;
            }
        }
        crate::config::Strategy::Drl => {
            if a.downrange.is_some() {
                bail!("--downrange: DRL fixes the MECO longitude ([meco.drl] longitude_deg); vary --altitude");
            }
            if let Some(h) = a.altitude {
                if !(0.0 < h && h <= 1000.0) {
                    bail!("--altitude: expected a MECO altitude in (0, 1000] km, got {h}");
                }
                inputs.third = h;
            }
        }
    }
    Ok((cfg, inputs))
}

/// The recovery solve of `mecomap solve`: from the guidance-law guess, then — when that ends
/// neither feasible nor with a computed margin (SPEC §3: a point is called infeasible only
/// after multistart) — from up to `solver.multistarts` other first guesses, the guidance-law
/// parameters of the study's seeded Latin hypercube ([`crate::study::solve::multistart_options`];
/// `mecomap solve` has no solved neighbours to warm-start from). Stops at the first feasible
/// or margin-computed result; keeps the best of all
/// ([`crate::recovery::solution::better_result`]), with every attempt listed and the iterations
/// and times added up. Returns it with the number of multistart attempts run.
pub(crate) fn solve_with_multistart(
    cfg: &Config,
    inputs: &MecoInputs,
) -> Result<(crate::recovery::RecoverySolution, usize)> {
    use crate::recovery::solution::better_result;
    let mut best = crate::recovery::solve_recovery(cfg, inputs)?;
    let settled =
        |s: &crate::recovery::RecoverySolution| s.feasible || s.min_meco_mass_kg.is_finite();
    let n = cfg.solver.multistarts as usize;
    if settled(&best) || n == 0 {
        return Ok((best, 0));
    }
    let dynm = std::sync::Arc::new(crate::dynamics::RecoveryDynamics::from_config(cfg)?);
    let (mut iterations, mut time_s) = (best.iterations, best.time_s);
    let mut attempts = std::mem::take(&mut best.attempts);
    let mut run = 0;
    for k in 1..=n {
        let opts = crate::study::solve::multistart_options(cfg, inputs.strategy, k);
        eprintln!(
            "{} (no margin): multistart attempt {k} of {n} (guidance law: entry burn from \
             {:.0} km, landing thrust fraction {:.2})",
            best.status.as_str(),
            opts.guidance.entry_burn_start_altitude_m / 1000.0,
            opts.guidance.landing_thrust_fraction
        );
        run = k;
        // a retry that cannot start is reported; the results so far are kept
        let mut s = match crate::recovery::solve_recovery_with(cfg, inputs, &dynm, &opts) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("multistart attempt {k}: {e}");
                continue;
            }
        };
        iterations += s.iterations;
        time_s += s.time_s;
        for a in &mut s.attempts {
            a.message = format!("multistart attempt {k}: {}", a.message);
        }
        attempts.append(&mut s.attempts);
        let done = settled(&s);
        if better_result(&s, &best) {
            best = s;
        }
        if done {
            break;
        }
    }
    best.attempts = attempts;
    best.iterations = iterations;
    best.time_s = time_s;
    Ok((best, run))
}
