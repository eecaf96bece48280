//! Bad input: every case gets one clear line on stderr naming the file, key or flag, exit code 2,
//! and no panic.

use std::path::PathBuf;
use std::process::Command;

fn mecomap(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mecomap"))
        .args(args)
        .output()
        .expect("run mecomap");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn temp_config(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mecomap-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Run `propagate` with a config and check the error line.
fn config_error(name: &str, text: &str, needles: &[&str]) {
    let p = temp_config(name, text);
    let (code, _, err) = mecomap(&["propagate", "--config", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{name}: exit code, stderr: {err}");
    let line = err.trim();
    assert_eq!(
        line.lines().count(),
        1,
        "{name}: one line expected, got {line:?}"
    );
    assert!(!line.contains("panicked"), "{name}: {line}");
    assert!(
        line.contains(name),
        "{name}: the file must be named: {line}"
    );
    for n in needles {
        assert!(line.contains(n), "{name}: expected `{n}` in {line:?}");
    }
}

#[test]
fn malformed_toml() {
    config_error(
        "malformed.toml",
        "[vehicle\nmeco_mass_kg = 2000\n",
        &["malformed TOML", ":1:"],
    );
}

#[test]
fn unknown_key() {
    config_error(
        "unknown.toml",
        "[vehicle.engine]\nthrust_sl = 25000\n",
        &["vehicle.engine", "unknown field `thrust_sl`", "thrust_sl_n"],
    );
}

#[test]
fn wrong_type() {
    config_error(
        "wrongtype.toml",
        "[environment]\nrotation = \"yes\"\n",
        &["environment.rotation", "bool"],
    );
}

#[test]
fn wrong_enum_value() {
    config_error(
        "gravity.toml",
        "[environment]\ngravity = \"flat\"\n",
        &["environment.gravity", "spherical", "j2j4"],
    );
    config_error(
        "hessian.toml",
        "[solver]\nhessian = \"numeric\"\n",
        &["solver.hessian", "exact", "finite_difference"],
    );
}

#[test]
fn negative_mass() {
    config_error(
        "negmass.toml",
        "[vehicle]\nmeco_mass_kg = -5.0\n",
        &["vehicle.meco_mass_kg", "positive"],
    );
}

#[test]
fn dry_mass_not_below_gross() {
    config_error(
        "drymass.toml",
        "[vehicle]\ndry_mass_kg = 2500.0\n",
        &["vehicle.dry_mass_kg", "less than vehicle.meco_mass_kg"],
    );
}

#[test]
fn throttle_bounds_crossed() {
    config_error(
        "throttle.toml",
        "[vehicle.engine]\nthrottle_min = 0.9\nthrottle_max = 0.8\n",
        &["vehicle.engine.throttle_min", "throttle_max"],
    );
}

#[test]
fn empty_domain() {
    config_error(
        "domain.toml",
        "[domain.rtls]\nvelocity_m_s = [2000.0, 1400.0]\n",
        &["domain.rtls.velocity_m_s", "min < max"],
    );
}

#[test]
fn nan_in_config() {
    config_error(
        "nan.toml",
        "[constraints]\nmax_axial_load_g = nan\n",
        &["constraints.max_axial_load_g", "finite"],
    );
}

#[test]
fn mesh_refinement_settings_out_of_range() {
    config_error(
        "refinements.toml",
        "[solver]\nmesh_refinements = 11\n",
        &["solver.mesh_refinements", "0 to 10"],
    );
    config_error(
        "refine_tol.toml",
        "[solver]\nrefine_violation_fraction = 0.0\n",
        &["solver.refine_violation_fraction"],
    );
}

#[test]
fn missing_file() {
    let (code, _, err) = mecomap(&["propagate", "--config", "/nonexistent/mecomap.toml"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("/nonexistent/mecomap.toml") && err.contains("cannot read"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1);
}

#[test]
fn nan_and_infinite_flags() {
    for (args, flag) in [
        (vec!["atmosphere", "--altitude-km", "NaN"], "--altitude-km"),
        (vec!["propagate", "--velocity", "inf"], "--velocity"),
        (vec!["propagate", "--fpa", "nan"], "--fpa"),
        (
            vec!["solve", "--strategy", "drl", "--altitude", "-inf"],
            "--altitude",
        ),
    ] {
        let (code, _, err) = mecomap(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains(flag) && err.contains("finite"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"));
    }
}

#[test]
fn negative_altitude() {
    let (code, _, err) = mecomap(&["atmosphere", "--altitude-km", "-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--altitude-km") && err.contains("-1"), "{err}");
    let (code, _, err) = mecomap(&["propagate", "--strategy", "drl", "--altitude", "-3"]);
    assert_eq!(code, 2);
    assert!(err.contains("--altitude") && err.contains("-3"), "{err}");
}

#[test]
fn unknown_strategy_and_flag() {
    let (code, _, err) = mecomap(&["propagate", "--strategy", "moon"]);
    assert_eq!(code, 2);
    assert!(err.contains("--strategy") && err.contains("rtls"), "{err}");
    let (code, _, err) = mecomap(&["propagate", "--speed", "3"]);
    assert_eq!(code, 2);
    assert!(err.contains("--speed"), "{err}");
}

#[test]
fn atmosphere_json_has_the_spec_keys() {
    let (code, out, err) = mecomap(&["atmosphere", "--altitude-km", "0,86,1000", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 3);
    for (o, h) in list.iter().zip([0.0, 86.0, 1000.0]) {
        assert_eq!(o["altitude_km"].as_f64().unwrap(), h);
        for k in [
            "temperature_k",
            "pressure_pa",
            "density_kg_m3",
            "speed_of_sound_m_s",
        ] {
            assert!(o[k].as_f64().unwrap() > 0.0, "{k}");
        }
    }
    assert!((list[0]["pressure_pa"].as_f64().unwrap() - 101_325.0).abs() < 1.0);
}

/// The study commands on folders that are not studies, a missing config, a bad shard and
/// zero jobs: one-line errors naming the path or flag, exit code ≠ 0, no panic.
#[test]
fn study_commands_reject_bad_folders_and_flags() {
    let empty = std::env::temp_dir().join(format!("mecomap-bad-study-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let e = empty.to_str().unwrap();
    for (args, needle) in [
        (vec!["map", e], "not a study folder"),
        (vec!["fit", e], "samples.csv"),
        (vec!["compare", e, e, "--out", e], "samples.csv"),
        (
            vec!["run", "/nonexistent/study.toml"],
            "/nonexistent/study.toml",
        ),
        (vec!["run", "configs/quick.toml", "--jobs", "0"], "--jobs"),
        (vec!["run", "configs/quick.toml", "--shard", "3/2"], "3/2"),
    ] {
        let (code, out, err) = mecomap(&args);
        assert_ne!(code, 0, "{args:?}: {out}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&empty).ok();
}

/// A curated study folder (no journal; the records come from `solutions.csv`) whose table is
/// corrupt: `map` and `fit` fail with one line naming the file, row and column; the folder's
/// files are left as they were.
#[test]
fn corrupt_solutions_table_is_a_one_line_error() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("results/paper/rtls");
    let dir = std::env::temp_dir().join(format!("mecomap-bad-solutions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["config.toml", "samples.csv", "study.json", "surrogate.json"] {
        std::fs::copy(root.join(f), dir.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(root.join("solutions.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    cells[2] = "fast".into();
    lines[3] = cells.join(",");
    std::fs::write(dir.join("solutions.csv"), lines.join("\n")).unwrap();
    let d = dir.to_str().unwrap();
    for args in [vec!["map", d], vec!["fit", d]] {
        let (code, out, err) = mecomap(&args);
        assert_ne!(code, 0, "{args:?}: {out}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        for needle in ["solutions.csv", "row 4", "velocity_m_s", "fast"] {
            assert!(err.contains(needle), "{args:?}: {err}");
        }
    }
    assert!(!dir.join("maps").exists() && dir.join("surrogate.json").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn shipped_configs_load() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for f in ["rtls.toml", "drl.toml", "paper.toml", "quick.toml"] {
        let p = root.join("configs").join(f);
        mecomap::config::Config::from_file(&p).unwrap_or_else(|e| panic!("{f}: {e}"));
    }
    let paper = mecomap::config::Config::from_file(&root.join("configs/paper.toml")).unwrap();
    assert_eq!(paper.sampling.rtls.lhs_samples, 100);
    assert_eq!(paper.sampling.rtls.test_points, 15);
    assert_eq!(paper.sampling.drl.test_points, 17);
    assert_eq!(paper.study.strategies.len(), 2);
}

/// Issue #20: `run` into a folder made by another version refuses before solving anything,
/// with one line (after the progress lines) naming both versions and `--resume-anyway`.
#[test]
fn run_into_a_folder_of_another_version_is_refused() {
    let cfg = temp_config(
        "version.toml",
        "[study]\nname = \"v\"\nstrategies = [\"drl\"]\n[sampling.drl]\nlhs_samples = 2\nvertices = false\ntest_points = 1\n",
    );
    let out = cfg.parent().unwrap().join("version-out");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(out.join("drl")).unwrap();
    std::fs::write(
        out.join("drl/study.json"),
        r#"{"format": 1, "fingerprint": "0", "shard": null, "samples": 3, "created_by": "mecomap 0.0.9"}"#,
    )
    .unwrap();
    let (code, _, err) = mecomap(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    let last = err.trim().lines().last().unwrap_or("");
    for part in [
        "mecomap 0.0.9",
        env!("CARGO_PKG_VERSION"),
        "--resume-anyway",
    ] {
        assert!(last.contains(part), "{part} in: {last}");
    }
    assert!(!out.join("drl/journal.jsonl").exists(), "nothing solved");
    let _ = std::fs::remove_dir_all(&out);
}

/// The one line of a command expected to fail on a corrupt input file: exit code 2, one line
/// on stderr that names the file, no panic.
fn fails_naming(args: &[&str], file: &std::path::Path, what: &str) {
    let (code, _, err) = mecomap(args);
    assert_eq!(code, 2, "{what}: {err}");
    let line = err.trim();
    assert_eq!(line.lines().count(), 1, "{what}: one line, got {line:?}");
    assert!(!line.contains("panicked"), "{what}: {line}");
    assert!(
        line.contains(&file.display().to_string()),
        "{what}: names the file: {line}"
    );
}

/// Issue #20: files corrupted in the middle (not only truncated) — a Parquet table with bytes
/// overwritten mid-file, an aerodynamic table with a garbled row, a surrogate file with a
/// flipped byte — are each refused with one line naming the file.
#[test]
fn files_corrupted_mid_file_are_refused_naming_the_file() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("mecomap-midfile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    let mut pq = std::fs::read(root.join("results/paper/rtls/solutions.parquet")).unwrap();
    // the column chunks between a tenth and six tenths of the file: they hold the columns the
    // fit reads (a reader decodes only the columns it is asked for); the footer stays intact
    let n = pq.len();
    pq[n / 10..6 * n / 10].fill(0xA5);
    let pq_path = dir.join("solutions.parquet");
    std::fs::write(&pq_path, &pq).unwrap();
    let model = dir.join("model.json");
    fails_naming(
        &[
            "fit",
            "--samples",
            pq_path.to_str().unwrap(),
            "--inputs",
            "velocity_m_s,fpa_deg,downrange_km",
            "--output",
            "landing_mass_kg",
            "--out",
            model.to_str().unwrap(),
        ],
        &pq_path,
        "parquet",
    );

    let csv = std::fs::read_to_string(root.join("configs/aero/trimmed.csv")).unwrap();
    let mut rows: Vec<String> = csv.lines().map(str::to_string).collect();
    let k = rows.len() / 2;
    rows[k] = rows[k].replacen(',', ",x", 2);
    let aero = dir.join("trimmed.csv");
    std::fs::write(&aero, rows.join("\n") + "\n").unwrap();
    let cfg = dir.join("aero.toml");
    std::fs::write(
        &cfg,
        format!(
            "[vehicle.aero]\ntrimmed_table = {:?}\n",
            aero.display().to_string()
        ),
    )
    .unwrap();
    fails_naming(
        &["propagate", "--config", cfg.to_str().unwrap()],
        &aero,
        "aero table",
    );

    let mut json = std::fs::read(root.join("results/paper/rtls/surrogate.json")).unwrap();
    let mid = json.len() / 2;
    let at = mid + json[mid..].iter().position(|b| b.is_ascii_digit()).unwrap();
    json[at] = b'#';
    let sur = dir.join("surrogate.json");
    std::fs::write(&sur, &json).unwrap();
    fails_naming(
        &[
            "query",
            sur.to_str().unwrap(),
            "--velocity",
            "1700",
            "--fpa",
            "70",
            "--downrange",
            "35",
        ],
        &sur,
        "surrogate",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
