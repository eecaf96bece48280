//! Command implementations.

use anyhow::{bail, Context, Result};
use std::path::Path;

use super::args::{Command, MecoArgs};
use super::meco_input::{load_config, meco_from_args, solve_with_multistart};
use crate::atmosphere;
use crate::config::Config;
use crate::meco::MecoInputs;
use crate::propagate::{propagate_unpowered, Attitude, TrajectoryPoint};

/// Run one command.
pub fn dispatch(cmd: super::Cli) -> Result<()> {
    match cmd.command {
        Command::Atmosphere { altitude_km, json } => atmosphere_cmd(&altitude_km, json),
        Command::Propagate {
            meco,
            attitude,
            json,
            trajectory,
        } => propagate_cmd(&meco, &attitude, json, trajectory.as_deref()),
        Command::Run {
            config,
            out,
            jobs,
            shard,
            quiet,
            resume_anyway,
            no_outlier_pass,
        } => super::study_cmds::run_cmd(
            config.as_deref(),
            out.as_deref(),
            jobs,
            shard,
            (quiet, resume_anyway, no_outlier_pass),
        ),
        Command::Solve {
            meco,
            json,
            trajectory,
        } => solve_cmd(&meco, json, trajectory.as_deref()),
        Command::Sample { config, out } => sample_cmd(&config, &out),
        Command::Fit {
            study: None,
            samples: Some(samples),
            inputs,
            output,
            shape,
            per_input_shape,
            out,
        } => {
            let output = output
                .context("--output: name the column to fit, e.g. --output landing_mass_kg")?;
            let out = out.context("--out: name the model file to write, e.g. --out model.json")?;
            let shape = match (shape, per_input_shape) {
                (Some(e), _) => super::surrogate_cmds::ShapeChoice::Fixed(e),
                (None, false) => super::surrogate_cmds::ShapeChoice::Loocv,
                (None, true) => super::surrogate_cmds::ShapeChoice::PerInput,
            };
            super::surrogate_cmds::fit_cmd(&samples, &inputs, &output, shape, &out)
        }
        Command::Fit {
            study: Some(study),
            samples: None,
            ..
        } => super::study_cmds::fit_study_cmd(&study),
        Command::Fit { .. } => {
            bail!("fit: name a STUDY folder, or --samples FILE with --inputs, --output and --out")
        }
        Command::Query {
            model,
            velocity,
            fpa,
            downrange,
            altitude,
            json,
            input,
            output,
        } => super::surrogate_cmds::query_cmd(
            &model,
            velocity,
            fpa,
            downrange,
            altitude,
            json,
            input.as_deref(),
            output.as_deref(),
        ),
        Command::Map { dir } => super::study_cmds::map_cmd(&dir),
        Command::Compare {
            rtls_dir,
            drl_dir,
            out,
        } => super::study_cmds::compare_cmd(&rtls_dir, &drl_dir, &out).map(|_| ()),
        Command::Merge { dirs, out } => merge_cmd(&dirs, &out),
        Command::Sweep { meco, set, out } => {
            super::sweep_cmd::sweep_cmd(&meco, &set, out.as_deref())
        }
        Command::Refine {
            study,
            rounds,
            points,
            candidates,
            jobs,
            quiet,
        } => super::study_cmds::refine_cmd(
            &study,
            &crate::study::refine::RefineOptions {
                rounds,
                points_per_round: points,
                candidates,
            },
            jobs,
            quiet,
        ),
        Command::Dispersion {
            config,
            out,
            jobs,
            quiet,
        } => super::study_cmds::dispersion_cmd(&config, out.as_deref(), jobs, quiet),
        Command::Fqa { config, out } => fqa_cmd(config.as_deref(), &out),
        Command::Bench {
            what,
            config,
            samples,
            tree,
            jobs,
        } => bench_cmd(what.as_deref(), config.as_deref(), samples, tree, jobs),
    }
}

fn atmosphere_cmd(altitudes_km: &[f64], json: bool) -> Result<()> {
    let mut rows = Vec::with_capacity(altitudes_km.len());
    for &h in altitudes_km {
        if !(0.0..=1000.0).contains(&h) {
            bail!("--altitude-km: expected altitudes from 0 to 1000 km, got {h}");
        }
        rows.push(atmosphere::us76(h * 1e3));
    }
    if json {
        let list: Vec<_> = rows
            .iter()
            .map(|s| {
                serde_json::json!({
                    "altitude_km": s.altitude_m / 1e3,
                    "temperature_k": s.temperature_k,
                    "pressure_pa": s.pressure_pa,
                    "density_kg_m3": s.density_kg_m3,
                    "speed_of_sound_m_s": s.speed_of_sound_m_s,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&list).context("serialising the atmosphere")?
        );
    } else {
        println!(
            "{:>12} {:>14} {:>14} {:>16} {:>18}",
            "altitude_km", "temperature_K", "pressure_Pa", "density_kg_m3", "speed_of_sound_m_s"
        );
        for s in &rows {
            println!(
                "{:>12.3} {:>14.3} {:>14.6e} {:>16.6e} {:>18.3}",
                s.altitude_m / 1e3,
                s.temperature_k,
                s.pressure_pa,
                s.density_kg_m3,
                s.speed_of_sound_m_s
            );
        }
    }
    Ok(())
}

fn propagate_cmd(
    a: &MecoArgs,
    attitude: &str,
    json: bool,
    trajectory: Option<&Path>,
) -> Result<()> {
    let law = if attitude.eq_ignore_ascii_case("ballistic") {
        Attitude::Ballistic
    } else {
        let deg: f64 = attitude.parse().ok().filter(|d: &f64| d.is_finite()).with_context(|| {
            format!("--attitude: expected `ballistic` or an angle of attack in degrees, got `{attitude}`")
        })?;
        if !(0.0..=90.0).contains(&deg) {
            bail!("--attitude: expected an angle of attack from 0 to 90 degrees, got {deg}");
        }
        Attitude::FixedAoa(deg)
    };
    let (cfg, inputs) = meco_from_args(a)?;
    let dynm = crate::dynamics::RecoveryDynamics::from_config(&cfg)?;
    let (r0, v0) = inputs.ecef(&cfg, &dynm.earth)?;
    let p = propagate_unpowered(&dynm, r0, v0, cfg.vehicle.meco_mass_kg, law, 3600.0, 0.5)?;
    let pad_distance_km = crate::earth::geodesy::great_circle_distance_m(
        p.impact.position.latitude_deg,
        p.impact.position.longitude_deg,
        cfg.landing.pad_latitude_deg,
        cfg.landing.pad_longitude_deg,
        dynm.earth.mean_radius_m(),
    ) / 1e3;
    if let Some(path) = trajectory {
        write_points_csv(path, &p.samples)?;
    }
    if json {
        let o = serde_json::json!({
            "strategy": inputs.strategy.name(),
            "reached_ground": p.reached_ground(),
            "status": format!("{:?}", p.status),
            "time_of_flight_s": p.time_of_flight_s,
            "impact_latitude_deg": p.impact.position.latitude_deg,
            "impact_longitude_deg": p.impact.position.longitude_deg,
            "impact_speed_m_s": p.impact.speed_m_s,
            "ground_range_km": p.ground_range_m / 1e3,
            "impact_distance_to_pad_km": pad_distance_km,
            "max_dynamic_pressure_pa": p.max_dynamic_pressure.0,
            "max_dynamic_pressure_time_s": p.max_dynamic_pressure.1,
            "max_heat_flux_w_m2": p.max_heat_flux.0,
            "max_heat_flux_time_s": p.max_heat_flux.1,
            "max_axial_load_g": p.max_axial_load.0,
            "max_axial_load_time_s": p.max_axial_load.1,
        });
        println!("{}", serde_json::to_string_pretty(&o)?);
    } else {
        println!(
            "unpowered descent ({}) from MECO: V = {} m/s, FPA = {}°, {} = {}",
            match law {
                Attitude::Ballistic => "base-first, α = 0".to_string(),
                Attitude::FixedAoa(d) => format!("fixed α = {d}°"),
            },
            inputs.velocity_m_s,
            inputs.fpa_deg,
            inputs.strategy.third_input(),
            inputs.third
        );
        if !p.reached_ground() {
            println!("  did not reach the ground: {:?}", p.status);
        }
        println!("  time of flight      {:10.1} s", p.time_of_flight_s);
        println!(
            "  impact point        {:10.5}° N {:10.5}° E, {:.1} m/s",
            p.impact.position.latitude_deg, p.impact.position.longitude_deg, p.impact.speed_m_s
        );
        println!(
            "  ground range        {:10.2} km from the MECO ground point",
            p.ground_range_m / 1e3
        );
        println!("  distance to pad     {:10.2} km", pad_distance_km);
        println!(
            "  peak dynamic press. {:10.1} kPa at t = {:.1} s (limit {} kPa)",
            p.max_dynamic_pressure.0 / 1e3,
            p.max_dynamic_pressure.1,
            cfg.constraints.max_dynamic_pressure_pa / 1e3
        );
        println!(
            "  peak heat flux      {:10.1} kW/m² at t = {:.1} s (limit {} kW/m²)",
            p.max_heat_flux.0 / 1e3,
            p.max_heat_flux.1,
            cfg.constraints.max_heat_flux_w_m2 / 1e3
        );
        println!(
            "  peak axial load     {:10.2} g at t = {:.1} s (limit {} g)",
            p.max_axial_load.0, p.max_axial_load.1, cfg.constraints.max_axial_load_g
        );
    }
    Ok(())
}

/// Write trajectory points as CSV with units in the header.
pub fn write_points_csv(path: &Path, pts: &[TrajectoryPoint]) -> Result<()> {
    let mut out = String::from(
        "time_s,latitude_deg,longitude_deg,altitude_km,velocity_m_s,fpa_deg,heading_deg,mass_kg,mach,dynamic_pressure_pa,heat_flux_w_m2,axial_load_g,aoa_deg\n",
    );
    for p in pts {
        out.push_str(&format!(
            "{:.4},{:.7},{:.7},{:.5},{:.4},{:.5},{:.5},{:.4},{:.5},{:.3},{:.3},{:.5},{:.4}\n",
            p.time_s,
            p.position.latitude_deg,
            p.position.longitude_deg,
            p.position.altitude_m / 1e3,
            p.speed_m_s,
            p.fpa_deg,
            p.heading_deg,
            p.state[6],
            p.mach,
            p.dynamic_pressure_pa,
            p.heat_flux_w_m2,
            p.axial_load_g,
            p.aoa_deg
        ));
    }
    crate::table::write_atomic(path, out.as_bytes())
        .with_context(|| format!("--trajectory: cannot write {}", path.display()))?;
    Ok(())
}

fn sample_cmd(config: &Path, out: &Path) -> Result<()> {
    let cfg = Config::from_file(config)?;
    let several = cfg.study.strategies.len() > 1;
    for &s in &cfg.study.strategies {
        let d = crate::study::StudyDesign::from_config(&cfg, s)?;
        let dir = if several {
            out.join(s.name())
        } else {
            out.to_path_buf()
        };
        d.write(&dir)?;
        println!(
            "{}: {} samples ({} LHS, {} vertices, {} test) in {} part(s) → {}",
            s,
            d.samples.len(),
            d.count(mecomap_sampling::PointKind::Lhs),
            d.count(mecomap_sampling::PointKind::Vertex),
            d.count(mecomap_sampling::PointKind::Test),
            d.parts.len(),
            dir.join("samples.csv").display()
        );
    }
    Ok(())
}

fn fqa_cmd(config: Option<&Path>, out: &Path) -> Result<()> {
    let cfg = load_config(config)?;
    let o = crate::aero::fqa_maps::write_fqa(&cfg, out)
        .with_context(|| format!("--out {}", out.display()))?;
    let s = o.fqa.summary();
    println!(
        "flying-qualities analysis: {} Mach × α points, {} trimmable, {} stable, {} in the corridor; \
         trimmed L/D from {:.2} to {:.2}; max |δ_trim| {:.1}°",
        s.points,
        s.trimmable,
        s.stable,
        s.corridor,
        s.lift_to_drag_range.0,
        s.lift_to_drag_range.1,
        s.max_abs_trim_deflection_deg
    );
    for p in o.tables.iter().chain(&o.figures) {
        println!("  {}", p.display());
    }
    Ok(())
}

fn bench_cmd(
    what: Option<&str>,
    config: Option<&Path>,
    samples: usize,
    tree: bool,
    jobs: usize,
) -> Result<()> {
    let what = what.unwrap_or("all");
    if samples < 13 {
        bail!("--samples: expected at least 13 MECO conditions (the fixed set), got {samples}");
    }
    if jobs == 0 {
        bail!("--jobs: expected at least 1 worker, got 0");
    }
    if what == "solver" {
        bail!(
            "bench: the solver benchmark on the reference problems is `cargo bench --bench solver`"
        );
    }
    let known = ["all", "surrogate", "batch", "recovery", "drl", "rtls"];
    if !known.contains(&what) {
        bail!("bench: expected one of {known:?}, got `{what}`");
    }
    if cfg!(debug_assertions) {
        eprintln!("warning: a debug build; benchmark with `cargo run --release -- bench`");
    }
    if what == "all" || what == "surrogate" {
        let r = crate::surrogate::bench::eval_throughput(250, 2_000_000, 1)?;
        println!(
            "surrogate: {} centres, {}-D, {} points on one thread: {:.3} s, {:.3e} points/s ({:.0} ns/point)",
            r.n_centres,
            r.n_dims,
            r.n_points,
            r.elapsed_s,
            r.points_per_s,
            1e9 / r.points_per_s
        );
    }
    if what == "all" || what == "batch" {
        let pts = crate::batch::bench_scaling(200, 3_000_000, &[1, 2])?;
        println!("batch scaling (CPU-bound stand-in solves):");
        print!("{}", crate::batch::format_scaling(&pts));
    }
    // the recovery problems (minutes): not part of `all`
    use crate::config::Strategy;
    let strategies: &[Strategy] = match what {
        "recovery" => &[Strategy::Drl, Strategy::Rtls],
        "drl" => &[Strategy::Drl],
        "rtls" => &[Strategy::Rtls],
        _ => &[],
    };
    let cfg = match config {
        Some(p) => Config::from_file(p)?,
        None => Config::default(),
    };
    for &s in strategies {
        let b = crate::study::bench::bench_recovery(&cfg, s, jobs, samples, tree)?;
        print!("{}", crate::study::bench::format_recovery_bench(&b));
    }
    Ok(())
}

fn merge_cmd(dirs: &[std::path::PathBuf], out: &Path) -> Result<()> {
    use crate::study::record::{DrlTag, RtlsTag, Tagged};
    let first = dirs
        .first()
        .context("merge: name at least one shard folder")?;
    let samples = first.join("samples.csv");
    let header = std::fs::read_to_string(&samples)
        .with_context(|| format!("{}: cannot read the shard's samples", samples.display()))?;
    let head = header.lines().next().unwrap_or("");
    let summary = if head.contains("downrange_km") {
        crate::batch::merge::<Tagged<RtlsTag>>(dirs, out)?
    } else if head.contains("altitude_km") {
        crate::batch::merge::<Tagged<DrlTag>>(dirs, out)?
    } else {
        bail!(
            "{}: expected a downrange_km or altitude_km column",
            samples.display()
        );
    };
    // the design and the effective configuration, which `fit` and `map` read from the folder
    for f in [
        "samples.csv",
        "samples.parquet",
        crate::study::run::CONFIG_FILE,
    ] {
        let src = first.join(f);
        if src.exists() {
            std::fs::copy(&src, out.join(f))
                .with_context(|| format!("copying {} to {}", src.display(), out.display()))?;
        }
    }
    println!("{summary:?}");
    Ok(())
}

fn solve_cmd(a: &MecoArgs, json: bool, trajectory: Option<&Path>) -> Result<()> {
    let (cfg, inputs) = meco_from_args(a)?;
    if let Some(p) = trajectory {
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "csv" | "parquet") {
            bail!(
                "--trajectory {}: expected a .csv or .parquet file name",
                p.display()
            );
        }
    }
    let (sol, multistarts) = solve_with_multistart(&cfg, &inputs)?;
    // re-propagation of the kept solution: defects, and the loads between the nodes
    let ver = sol
        .solution
        .as_ref()
        .map(|s| crate::verify::verify_solution(&sol.phases, s, &Default::default()));
    if let (Some(p), Some(s)) = (trajectory, sol.solution.as_ref()) {
        let t = crate::verify::trajectory_table(&sol.phases, s, 1.0)?;
        if p.extension().and_then(|e| e.to_str()) == Some("parquet") {
            t.write_parquet(p)?;
        } else {
            t.write_csv(p)?;
        }
    }
    let ver = match ver {
        Some(Ok(v)) => Some(v),
        Some(Err(e)) => {
            eprintln!("warning: re-propagation failed: {e}");
            None
        }
        None => None,
    };
    if json {
        return print_solve_json(&inputs, &sol, multistarts, ver.as_ref());
    }
    print_solve_text(&cfg, &inputs, &sol, ver.as_ref(), trajectory);
    Ok(())
}

/// Prints the result of `mecomap solve --json`: the MECO inputs, the verdict, masses, phases,
/// the peak loads and touchdown at the nodes, and the re-propagation `ver` if it ran
/// (non-finite numbers as `null`).
fn print_solve_json(
    inputs: &MecoInputs,
    sol: &crate::recovery::RecoverySolution,
    multistarts: usize,
    ver: Option<&crate::verify::Verification>,
) -> Result<()> {
    let phases: Vec<_> = sol
        .phase_names
        .iter()
        .zip(&sol.phase_durations_s)
        .map(|(n, d)| serde_json::json!({ "name": n, "duration_s": d }))
        .collect();
    let num = |v: f64| {
        if v.is_finite() {
            serde_json::json!(v)
        } else {
            serde_json::Value::Null
        }
    };
    let o = serde_json::json!({
        "strategy": inputs.strategy.name(),
        "velocity_m_s": inputs.velocity_m_s,
        "fpa_deg": inputs.fpa_deg,
        inputs.strategy.third_input(): inputs.third,
        "status": sol.verdict(),
        "solver_status": sol.status.as_str(),
        "message": sol.message,
        "feasible": sol.feasible,
        "landing_mass_kg": num(if sol.feasible { sol.landing_mass_kg } else { f64::NAN }),
        "propellant_kg": num(if sol.feasible || sol.min_meco_mass_kg.is_finite() {
            sol.propellant_kg
        } else {
            f64::NAN
        }),
        "margin_kg": num(if sol.feasible || sol.min_meco_mass_kg.is_finite() {
            sol.margin_kg
        } else {
            f64::NAN
        }),
        "min_meco_mass_kg": num(sol.min_meco_mass_kg),
        "structure": sol.flown_structure().map(|s| s.as_str()),
        "iterations": sol.iterations,
        "tightening_gain_kg": num(sol.tightening_gain_kg),
        "solve_time_s": sol.time_s,
        "multistart_attempts": multistarts,
        "phases": phases,
        "max_dynamic_pressure_pa": num(sol.peak_loads.dynamic_pressure_pa),
        "max_heat_flux_w_m2": num(sol.peak_loads.heat_flux_w_m2),
        "max_axial_load_g": num(sol.peak_loads.axial_load_g),
        "max_aoa_deg": num(sol.peak_loads.aoa_deg),
        "landing_latitude_deg": num(sol.touchdown.latitude_deg),
        "landing_longitude_deg": num(sol.touchdown.longitude_deg),
        "landing_distance_from_pad_m": num(sol.touchdown.distance_from_pad_m),
        "boostback_dv_m_s": num(sol.boostback_dv_m_s),
        "peaks_evaluated_at": "collocation nodes",
        "repropagated": ver.map(|v| serde_json::json!({
            "max_position_defect_m": num(v.max_defects.position_m),
            "max_velocity_defect_m_s": num(v.max_defects.velocity_m_s),
            "max_mass_defect_kg": num(v.max_defects.mass_kg),
            "max_dynamic_pressure_pa": num(v.peaks_constrained.dynamic_pressure_pa.value),
            "max_heat_flux_w_m2": num(v.peaks_constrained.heat_flux_w_m2.value),
            "max_axial_load_g": num(v.peaks_constrained.axial_load_g.value),
            "max_aoa_deg": num(v.peaks_constrained.aoa_deg.value),
            "max_trim_corridor_excess_deg": num(v.peaks_constrained.trim_corridor_excess_deg.value),
            "max_violation_fraction": num(v.max_violation_fraction),
            "heat_load_j_m2": num(v.heat_load_j_m2),
        })),
    });
    println!("{}", serde_json::to_string_pretty(&o)?);
    Ok(())
}

/// Prints the result of `mecomap solve` as text: the verdict, masses, phases, the peak loads at
/// the nodes against their limits, touchdown, the re-propagation `ver` if it ran, where the time
/// history was written, and every attempt.
fn print_solve_text(
    cfg: &Config,
    inputs: &MecoInputs,
    sol: &crate::recovery::RecoverySolution,
    ver: Option<&crate::verify::Verification>,
    trajectory: Option<&Path>,
) {
    println!(
        "{} from MECO V = {} m/s, FPA = {}°, {} = {}: {}{}",
        inputs.strategy,
        inputs.velocity_m_s,
        inputs.fpa_deg,
        inputs.strategy.third_input(),
        inputs.third,
        sol.verdict(),
        if sol.feasible {
            ", feasible".to_string()
        } else {
            format!(", NOT feasible (solver: {})", sol.status.as_str())
        }
    );
    if !sol.message.is_empty() {
        println!("  {}", sol.message);
    }
    if sol.feasible {
        println!(
            "  landing mass {:.2} kg, propellant {:.2} kg (margin {:.2} kg), structure {}",
            sol.landing_mass_kg,
            sol.propellant_kg,
            sol.margin_kg,
            sol.flown_structure().map_or("none", |s| s.as_str())
        );
    } else {
        println!(
            "  no feasible landing found (the values below are those of the last iterate of the {} structure)",
            sol.structure.map_or("none", |s| s.as_str())
        );
    }
    if sol.min_meco_mass_kg.is_finite() {
        println!(
            "  infeasible from {} kg: the minimum MECO mass to land dry is {:.2} kg (margin {:.2} kg)",
            cfg.vehicle.meco_mass_kg, sol.min_meco_mass_kg, sol.margin_kg
        );
    }
    for (n, d) in sol.phase_names.iter().zip(&sol.phase_durations_s) {
        println!("  phase {n:<14} {d:9.2} s");
    }
    let c = &cfg.constraints;
    println!(
        "  peaks at the nodes: q {:.1} kPa (≤ {}), heat flux {:.1} kW/m² (≤ {}), n_x {:.2} g (≤ {}), α {:.2}° (≤ {})",
        sol.peak_loads.dynamic_pressure_pa / 1e3,
        c.max_dynamic_pressure_pa / 1e3,
        sol.peak_loads.heat_flux_w_m2 / 1e3,
        c.max_heat_flux_w_m2 / 1e3,
        sol.peak_loads.axial_load_g,
        c.max_axial_load_g,
        sol.peak_loads.aoa_deg,
        match inputs.strategy {
            crate::config::Strategy::Rtls => c.max_aoa_rtls_deg,
            crate::config::Strategy::Drl => c.max_aoa_drl_deg,
        }
    );
    println!(
        "  touchdown {:.5}° N {:.5}° E, altitude {:.3} m, speed {:.3} m/s, attitude {:.2}° from vertical",
        sol.touchdown.latitude_deg,
        sol.touchdown.longitude_deg,
        sol.touchdown.altitude_m,
        sol.touchdown.speed_m_s,
        sol.touchdown.attitude_deg
    );
    if sol.boostback_dv_m_s.is_finite() {
        println!(
            "  boost-back Δv {:.1} m/s; pad miss {:.3} m",
            sol.boostback_dv_m_s, sol.touchdown.distance_from_pad_m
        );
    }
    if let Some(v) = ver {
        let p = &v.peaks_constrained;
        println!(
            "  re-propagated (Dormand–Prince, per segment): defects ≤ {:.3} m, {:.4} m/s, {:.2e} kg; \
             peaks q {:.1} kPa, heat flux {:.1} kW/m², n_x {:.2} g, α {:.2}°; worst limit {:+.2} %; heat load {:.2} MJ/m²",
            v.max_defects.position_m,
            v.max_defects.velocity_m_s,
            v.max_defects.mass_kg,
            p.dynamic_pressure_pa.value / 1e3,
            p.heat_flux_w_m2.value / 1e3,
            p.axial_load_g.value,
            p.aoa_deg.value,
            100.0 * v.max_violation_fraction,
            v.heat_load_j_m2 / 1e6
        );
    }
    if let Some(p) = trajectory {
        println!("  time history → {}", p.display());
    }
    for a in &sol.attempts {
        println!(
            "  attempt {}: {}{}, m_f {:.2} kg, {} iterations, {:.2} s — {}",
            a.structure.as_str(),
            a.status,
            if a.feasible { ", feasible" } else { "" },
            a.landing_mass_kg,
            a.iterations,
            a.time_s,
            a.message
        );
    }
    println!("  {} SQP iterations, {:.2} s", sol.iterations, sol.time_s);
}
