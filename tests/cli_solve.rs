//! `mecomap solve`: the SPEC §6 JSON keys of a DRL solve and an RTLS solve with its time
//! history (expensive: `--ignored`), a bad `--trajectory` name refused, and the multistart
//! retries of a failed solve (cheap forced failures), and two DRL points once wrongly called
//! infeasible solved to feasible optima (default suite).

use std::process::Command;

fn mecomap(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mecomap"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
#[ignore = "expensive: one DRL solve (two structures), ~30 s in release"]
fn drl_solve_json_has_the_spec_keys() {
    let (code, out, err) = mecomap(&[
        "solve",
        "--strategy",
        "drl",
        "--velocity",
        "1900",
        "--fpa",
        "50",
        "--altitude",
        "85",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "status",
        "feasible",
        "landing_mass_kg",
        "propellant_kg",
        "iterations",
        "solve_time_s",
        "phases",
        "max_dynamic_pressure_pa",
        "max_heat_flux_w_m2",
        "max_axial_load_g",
        "max_aoa_deg",
    ] {
        assert!(v.get(k).is_some(), "missing {k} in {out}");
    }
    assert_eq!(v["status"], "optimal");
    let m = v["landing_mass_kg"].as_f64().unwrap();
    assert!(m > 950.0 && m < 2000.0);
    assert!((v["propellant_kg"].as_f64().unwrap() - (2000.0 - m)).abs() < 1e-6);
    let phases = v["phases"].as_array().unwrap();
    assert!(phases
        .iter()
        .all(|p| p["name"].is_string() && p["duration_s"].is_number()));
}

/// `--trajectory` with an unsupported extension is refused before any solve.
#[test]
fn trajectory_needs_csv_or_parquet() {
    let (code, _, err) = mecomap(&["solve", "--strategy", "drl", "--trajectory", "t.txt"]);
    assert_ne!(code, 0);
    assert!(
        err.contains("--trajectory") && err.contains(".csv"),
        "{err}"
    );
}

/// An RTLS solve with the time history written as CSV and the re-propagation in the JSON.
#[test]
#[ignore = "expensive: one RTLS solve (two structures), ~100 s in release"]
fn rtls_solve_json_and_trajectory() {
    let dir = std::env::temp_dir().join(format!("mecomap-solve-rtls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let traj = dir.join("rtls.csv");
    let (code, out, err) = mecomap(&[
        "solve",
        "--strategy",
        "rtls",
        "--json",
        "--trajectory",
        traj.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "optimal", "{out}");
    assert!(v["landing_distance_from_pad_m"].as_f64().unwrap() < 1.0);
    assert!(v["boostback_dv_m_s"].as_f64().unwrap() > 0.0);
    let r = &v["repropagated"];
    assert!(r["max_position_defect_m"].as_f64().unwrap() < 100.0, "{r}");
    let t = mecomap::table::Table::read(&traj).unwrap();
    for c in mecomap::verify::TRAJECTORY_COLUMNS {
        assert!(t.column(c).is_some(), "column {c}");
    }
    assert!(t.n_rows() > 100);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A solve that ends neither feasible nor with a computed margin is retried from the
/// multistart first guesses (SPEC §3: a point is called infeasible only after multistart),
/// each attempt announced on stderr and counted in the JSON; a failed solve is an outcome
/// (exit 0), not an error. Made to fail cheaply: 3 NLP iterations on 4-segment phases.
#[test]
fn failed_solve_is_retried_from_multistart_guesses() {
    let dir = std::env::temp_dir().join(format!("mecomap-multistart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (n, expect) in [(2u32, 2u64), (0, 0)] {
        let cfg = dir.join(format!("tiny{n}.toml"));
        std::fs::write(
            &cfg,
            format!(
                "[solver]\nsegments_per_phase = 4\naero_coast_segments = 4\nmax_iterations = 3\n\
                 mesh_refinements = 0\nmultistarts = {n}\n"
            ),
        )
        .unwrap();
        let (code, out, err) = mecomap(&[
            "solve",
            "--config",
            cfg.to_str().unwrap(),
            "--strategy",
            "drl",
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["feasible"], false, "{out}");
        assert_eq!(v["multistart_attempts"].as_u64(), Some(expect), "{out}");
        for k in 1..=n {
            assert!(
                err.contains(&format!("multistart attempt {k} of {n}")),
                "{err}"
            );
        }
        if n == 0 {
            assert!(!err.contains("multistart attempt"), "{err}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue #18: two DRL points once reported "infeasible" although the domain is feasible
/// throughout — 2300 m/s, 75°, 95 km (a failed margin problem had replaced the main problem's
/// optimum) and the corner 2150 m/s, 65°, 85 km of `mecomap bench drl` (both structures failed
/// from the guidance-law guess). Both are feasible optima of `mecomap solve` with the default
/// configuration: status optimal, a positive margin, and the tightened final phase measured
/// (what the first stop left on the table, under 0.1 kg).
#[test]
fn drl_points_once_called_infeasible_are_feasible_optima() {
    for (v, fpa, h, lo, hi) in [
        ("2300", "75", "95", 1300.0, 1420.0),
        ("2150", "65", "85", 1400.0, 1500.0),
    ] {
        let (code, out, err) = mecomap(&[
            "solve",
            "--strategy",
            "drl",
            "--velocity",
            v,
            "--fpa",
            fpa,
            "--altitude",
            h,
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(j["status"], "optimal", "{v}/{fpa}/{h}: {out}");
        assert_eq!(j["feasible"], true, "{out}");
        assert!(j["margin_kg"].as_f64().unwrap() > 0.0, "{out}");
        let m = j["landing_mass_kg"].as_f64().unwrap();
        assert!(m > lo && m < hi, "{v}/{fpa}/{h}: {m} kg");
        let gain = j["tightening_gain_kg"].as_f64().unwrap();
        assert!((0.0..0.1).contains(&gain), "{v}/{fpa}/{h}: gain {gain} kg");
    }
}

/// Issue #18: neither the verdict nor the landing mass hangs on the KKT tolerance. The DRL
/// nominal point and the bench point 2150 m/s, 65°, 85 km solved with `solver.kkt_tolerance`
/// a hundredfold tighter (1e-8) and looser (1e-4) than the default keep their verdict
/// (optimal, feasible) and their landing mass within 0.5 kg. The tight stop relies on the
/// interior point's acceptable level (its stationarity stalls between 1e-8 and 1e-6 on some
/// points), the loose one on the tightened final phase's steps down to 1e-8 with their
/// re-centred retry (from 1e-4 the second point first stops 3.4 kg short, and the primal-dual
/// step stalls at its iteration limit). All 13 bench points: `docs/validation.md`.
#[test]
fn kkt_tolerance_hundredfold_keeps_verdict_and_landing_mass() {
    let dir = std::env::temp_dir().join(format!("mecomap-kkt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (v, fpa, h) in [("1900", "50", "85"), ("2150", "65", "85")] {
        let mut masses = Vec::new();
        for tol in ["1e-6", "1e-8", "1e-4"] {
            let cfg = dir.join(format!("kkt{tol}.toml"));
            std::fs::write(&cfg, format!("[solver]\nkkt_tolerance = {tol}\n")).unwrap();
            let (code, out, err) = mecomap(&[
                "solve",
                "--config",
                cfg.to_str().unwrap(),
                "--strategy",
                "drl",
                "--velocity",
                v,
                "--fpa",
                fpa,
                "--altitude",
                h,
                "--json",
            ]);
            assert_eq!(code, 0, "{err}");
            let j: serde_json::Value = serde_json::from_str(&out).unwrap();
            assert_eq!(j["status"], "optimal", "{v}/{fpa}/{h} at {tol}: {out}");
            assert_eq!(j["feasible"], true, "{v}/{fpa}/{h} at {tol}: {out}");
            masses.push(j["landing_mass_kg"].as_f64().unwrap());
        }
        for (m, tol) in masses[1..].iter().zip(["1e-8", "1e-4"]) {
            assert!(
                (m - masses[0]).abs() <= 0.5,
                "{v}/{fpa}/{h} at kkt_tolerance {tol}: {m} kg against {} kg at 1e-6",
                masses[0]
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `mecomap sweep` (#18): the DRL nominal point at two dry masses. The dry mass enters the
/// problem only through the landing-mass floor, which is not active at this point, so the
/// optimum is the same trajectory: the propellant agrees within 0.05 kg (twice the solver's
/// termination figure in kilograms, `tightening_gain_kg` ≈ 0.02 kg) and the margin moves by
/// exactly the 100 kg of dry mass. The table and the figure are written; a bad key, a bad value
/// and a malformed `--set` are refused in one line before anything is solved.
#[test]
fn sweep_of_the_dry_mass_moves_the_margin_only() {
    let out = std::env::temp_dir().join(format!("mecomap-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = out.to_str().unwrap();
    let (c, stdout, e) = mecomap(&[
        "sweep",
        "--strategy",
        "drl",
        "--velocity",
        "1900",
        "--fpa",
        "50",
        "--altitude",
        "85",
        "--set",
        "vehicle.dry_mass_kg=900,1000",
        "--out",
        o,
    ]);
    assert_eq!(c, 0, "{stdout}\n{e}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert!(csv.starts_with("vehicle.dry_mass_kg,status,feasible,landing_mass_kg,propellant_kg"));
    let num = |r: &[&str], i: usize| r[i].parse::<f64>().unwrap();
    assert!(
        rows.iter().all(|r| r[1] == "optimal" && r[2] == "true"),
        "{csv}"
    );
    assert!((num(&rows[0], 4) - num(&rows[1], 4)).abs() < 0.05, "{csv}");
    assert!(
        (num(&rows[0], 5) - num(&rows[1], 5) - 100.0).abs() < 0.05,
        "{csv}"
    );
    assert!(out.join("sweep.png").exists() && out.join("sweep.svg").exists());
    for (set, needle) in [
        ("vehicle.bogus=1", "vehicle.bogus"),
        ("vehicle.dry_mass_kg=-5", "vehicle.dry_mass_kg"),
        ("nonsense", "--set"),
    ] {
        let (c, _, e) = mecomap(&["sweep", "--strategy", "drl", "--set", set, "--out", o]);
        assert_eq!(c, 2, "{set}: {e}");
        assert_eq!(e.lines().count(), 1, "{set}: {e}");
        assert!(e.contains(needle), "{set}: {e}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// A forced structure (`solver.structure`, issue #18's forced three-burn RTLS profile): at the
/// RTLS nominal point, whose optimum has no entry burn, forcing a burn of at least 3 s and then
/// 6 s gives three-burn trajectories, feasible, whose propellant grows with the burn. Forcing the
/// burn without a minimum duration is refused, naming the key.
#[test]
fn sweep_of_the_forced_structure_prices_the_entry_burn() {
    let out = std::env::temp_dir().join(format!("mecomap-sweep-structure-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let cfg = out.join("burn.toml");
    std::fs::write(
        &cfg,
        "[solver]\nstructure = \"with_entry_burn\"\nentry_burn_min_s = 3.0\n",
    )
    .unwrap();
    let (c, stdout, e) = mecomap(&[
        "sweep",
        "--config",
        cfg.to_str().unwrap(),
        "--strategy",
        "rtls",
        "--set",
        "solver.entry_burn_min_s=3,6",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{stdout}\n{e}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2, "{csv}");
    for r in &rows {
        assert_eq!(r[col("status")], "optimal", "{csv}");
        assert_eq!(r[col("feasible")], "true", "{csv}");
        assert_eq!(r[col("structure")], "with_entry_burn", "{csv}");
    }
    let p = |r: &[&str]| r[col("propellant_kg")].parse::<f64>().unwrap();
    assert!(p(&rows[1]) > p(&rows[0]) + 1.0, "{csv}");
    let (c, _, e) = mecomap(&[
        "sweep",
        "--strategy",
        "rtls",
        "--set",
        "solver.structure=with_entry_burn",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(c, 2, "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("solver.structure"), "{e}");
    let _ = std::fs::remove_dir_all(&out);
}
