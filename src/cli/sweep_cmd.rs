//! `mecomap sweep`: one MECO point solved while one configuration key varies.
//!
//! `mecomap sweep [MECO flags as solve] --set KEY=V1,V2,.. [--out DIR]` loads the
//! configuration (file or built-in defaults), and for each value sets the dotted key
//! ([`crate::config::Config::with_override`]: the value is validated as in a file, so a bad key
//! or value is reported before anything is solved) and solves the point as `mecomap solve`
//! does (multistart included). It writes `DIR/sweep.csv` (one row per value: status,
//! feasibility, landing mass, propellant, margin, structure, phase durations, node peak loads,
//! iterations, solve time) and, for numeric values, `DIR/sweep.png|.svg` (propellant required
//! against the value, with the propellant budget m_MECO − m_dry: a value above it is
//! infeasible). Use it for the sensitivity of a verdict to one
//! model assumption: drag scale, Isp, minimum throttle, dry mass, a load limit, the minimum
//! entry-burn duration.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::args::MecoArgs;
use crate::config::Config;

/// One solved value of the sweep.
struct Row {
    value: String,
    status: String,
    feasible: bool,
    landing_mass_kg: f64,
    propellant_kg: f64,
    margin_kg: f64,
    structure: String,
    phases: String,
    peaks: [f64; 4],
    iterations: usize,
    time_s: f64,
    /// The propellant budget m_MECO − m_dry of this value's configuration, kg.
    budget_kg: f64,
}

/// `KEY=V1,V2,..` → (key, values).
fn parse_set(set: &str) -> Result<(String, Vec<String>)> {
    let Some((key, values)) = set.split_once('=') else {
        bail!("--set: expected KEY=V1,V2,.. (e.g. vehicle.dry_mass_kg=900,950,1000), got `{set}`");
    };
    let key = key.trim();
    let values: Vec<String> = values
        .split(',')
        .map(|v| v.trim().to_string())
        .filter(|v| !v.is_empty())
        .collect();
    if key.is_empty() || values.is_empty() {
        bail!("--set: expected KEY=V1,V2,.. with at least one value, got `{set}`");
    }
    Ok((key.to_string(), values))
}

/// `mecomap sweep`.
pub fn sweep_cmd(a: &MecoArgs, set: &str, out: Option<&Path>) -> Result<()> {
    let (key, values) = parse_set(set)?;
    let (cfg, inputs) = super::meco_input::meco_from_args(a)?;
    let source = PathBuf::from("--set");
    // every value is checked before the first solve
    let cfgs: Vec<Config> = values
        .iter()
        .map(|v| cfg.with_override(&key, v, &source))
        .collect::<std::result::Result<_, _>>()?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("results").join("sweep"));
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create the folder `{}`", out.display()))?;
    eprintln!(
        "mecomap sweep {key} over {} value(s) at {} m/s, {}°, {} km ({})",
        values.len(),
        inputs.velocity_m_s,
        inputs.fpa_deg,
        inputs.third,
        inputs.strategy
    );
    let mut rows = Vec::with_capacity(values.len());
    for (v, c) in values.iter().zip(&cfgs) {
        let (sol, _) = super::meco_input::solve_with_multistart(c, &inputs)?;
        let p = &sol.peak_loads;
        let row = Row {
            value: v.clone(),
            status: sol.verdict().to_string(),
            feasible: sol.feasible,
            landing_mass_kg: sol.landing_mass_kg,
            propellant_kg: sol.propellant_kg,
            margin_kg: sol.margin_kg,
            structure: sol
                .flown_structure()
                .map_or("none", |s| s.as_str())
                .to_string(),
            phases: sol
                .phase_names
                .iter()
                .zip(&sol.phase_durations_s)
                .map(|(n, d)| format!("{n}:{d:.2}"))
                .collect::<Vec<_>>()
                .join(" "),
            peaks: [
                p.dynamic_pressure_pa,
                p.heat_flux_w_m2,
                p.axial_load_g,
                p.aoa_deg,
            ],
            iterations: sol.iterations,
            time_s: sol.time_s,
            budget_kg: c.vehicle.meco_mass_kg - c.vehicle.dry_mass_kg,
        };
        println!(
            "{key} = {:>10}: {:<10} propellant {:>9.2} kg, margin {:>9.2} kg, {}",
            row.value, row.status, row.propellant_kg, row.margin_kg, row.structure
        );
        rows.push(row);
    }
    let csv = out.join("sweep.csv");
    crate::table::write_atomic(&csv, table_text(&key, &rows).as_bytes())
        .with_context(|| format!("cannot write `{}`", csv.display()))?;
    println!("wrote {}", csv.display());
    match figure(&key, &inputs, &rows, &out) {
        Ok(Some(f)) => println!("wrote {} and {}", f.png.display(), f.svg.display()),
        Ok(None) => println!("no figure: the values of {key} are not all numbers"),
        Err(e) => println!("no figure: {e}"),
    }
    Ok(())
}

fn table_text(key: &str, rows: &[Row]) -> String {
    let mut t = format!(
        "{key},status,feasible,landing_mass_kg,propellant_kg,margin_kg,structure,phases_s,\
         node_max_dynamic_pressure_pa,node_max_heat_flux_w_m2,node_max_axial_load_g,\
         node_max_aoa_deg,iterations,solve_time_s\n"
    );
    for r in rows {
        let _ = writeln!(
            t,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.value,
            r.status,
            r.feasible,
            r.landing_mass_kg,
            r.propellant_kg,
            r.margin_kg,
            r.structure,
            r.phases,
            r.peaks[0],
            r.peaks[1],
            r.peaks[2],
            r.peaks[3],
            r.iterations,
            r.time_s
        );
    }
    t
}

/// Propellant required against the value (numeric values only).
fn figure(
    key: &str,
    inputs: &crate::meco::MecoInputs,
    rows: &[Row],
    out: &Path,
) -> Result<Option<mecomap_maps::RenderedFiles>> {
    use mecomap_maps::{
        Axis, Dash, LimitLine, LimitShape, LinePlot, LineStyle, Rgb, Series, SeriesColour,
    };
    let xs: Option<Vec<f64>> = rows.iter().map(|r| r.value.parse::<f64>().ok()).collect();
    let Some(xs) = xs else { return Ok(None) };
    let pts: Vec<(f64, f64)> = xs
        .iter()
        .zip(rows)
        .filter(|(_, r)| r.propellant_kg.is_finite())
        .map(|(x, r)| (*x, r.propellant_kg))
        .collect();
    let unit = crate::cli::surrogate_cmds::unit_of(key);
    let mut fig = LinePlot::new(
        format!(
            "propellant required against {key} ({} at {} m/s, {}°, {} km)",
            inputs.strategy, inputs.velocity_m_s, inputs.fpa_deg, inputs.third
        ),
        Axis::new(key, unit),
        Axis::new("propellant required", "kg"),
    )
    .with_series(
        Series::new(pts, SeriesColour::Fixed(Rgb(0, 114, 178)))
            .named("propellant required (infeasible values: m0,min − m_dry of the margin problem)"),
    );
    let budget: Vec<(f64, f64)> = xs
        .iter()
        .zip(rows)
        .map(|(x, r)| (*x, r.budget_kg))
        .collect();
    fig = fig.with_limit(LimitLine::new(
        "propellant budget m_MECO − m_dry (above it: infeasible)",
        LimitShape::Curve(budget),
        LineStyle::new(Rgb(0, 0, 0), 1.8, Dash::Dashed),
    ));
    let stem = out.join("sweep");
    Ok(Some(mecomap_maps::render(&fig, &stem)?))
}
