//! `mecomap fit --samples` / `mecomap query` end to end (SPEC §6), running the built binary on a
//! synthetic table.
//!
//! The samples are the first 60 points of the Halton sequence (bases 2, 3, 5) mapped to
//! velocity ∈ [1400, 2400] m/s, fpa ∈ [10, 50] deg, altitude ∈ [50, 90] km, with the smooth
//! "landing mass"
//!
//! ```text
//! m(z) = 1000 + 400 (1 − z_v)² + 150 cos(π z_f) + 100 z_h z_v   [kg],  z = normalised inputs,
//! ```
//!
//! which spans ≈ 850–1650 kg. Tolerances against this exact function at interior points:
//! - ε chosen by LOOCV: 2 kg (0.25 % of the range). Set above the largest leave-one-out error
//!   that `fit` reports for these samples (≈ 1.3 kg; RMSE ≈ 0.4 kg), which bounds what an
//!   interior prediction from all 60 samples should miss by.
//! - ε fixed at 1 (exercises `--shape`; not the LOOCV optimum ≈ 0.6): 8 kg (1 % of the range),
//!   the LOOCV max error of that model being ≈ 9 kg.
//!
//! Wrong normalisation, units or column mapping give errors of hundreds of kg.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Tolerance with ε chosen by LOOCV, kg.
const TOL_KG: f64 = 2.0;
/// Tolerance with ε fixed at 1, kg.
const TOL_FIXED_KG: f64 = 8.0;

fn halton(mut i: usize, base: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r
}

fn truth_kg(v: f64, fpa: f64, h: f64) -> f64 {
    let (zv, zf, zh) = (
        (v - 1400.0) / 1000.0,
        (fpa - 10.0) / 40.0,
        (h - 50.0) / 40.0,
    );
    1000.0
        + 400.0 * (1.0 - zv).powi(2)
        + 150.0 * (std::f64::consts::PI * zf).cos()
        + 100.0 * zh * zv
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli_fit_query")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes the 60-sample table (with an unused `id` column first) and returns its path.
fn write_samples(d: &Path) -> PathBuf {
    let mut s = String::from("id,velocity_m_s,fpa_deg,altitude_km,landing_mass_kg\n");
    for i in 1..=60 {
        let v = 1400.0 + 1000.0 * halton(i, 2);
        let f = 10.0 + 40.0 * halton(i, 3);
        let h = 50.0 + 40.0 * halton(i, 5);
        s.push_str(&format!("{i},{v},{f},{h},{}\n", truth_kg(v, f, h)));
    }
    let p = d.join("samples.csv");
    std::fs::write(&p, s).unwrap();
    p
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mecomap"))
        .args(args)
        .output()
        .expect("run mecomap")
}

fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "mecomap {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// Runs a command expected to fail on bad input: exit code 2, one line on stderr, no panic.
fn fails(args: &[&str]) -> String {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "mecomap {args:?}: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    err
}

fn fit(d: &Path, extra: &[&str]) -> PathBuf {
    let samples = write_samples(d);
    let model = d.join("model.json");
    let mut args = vec![
        "fit",
        "--samples",
        samples.to_str().unwrap(),
        "--inputs",
        "velocity_m_s,fpa_deg,altitude_km",
        "--output",
        "landing_mass_kg",
        "--out",
        model.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = ok(&args);
    for key in ["ε =", "LOOCV RMSE", "condition number", "nugget"] {
        assert!(out.contains(key), "fit output lacks `{key}`: {out}");
    }
    model
}

fn model_json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn query_json(model: &Path, v: f64, f: f64, h: f64) -> serde_json::Value {
    let out = ok(&[
        "query",
        model.to_str().unwrap(),
        "--velocity",
        &v.to_string(),
        "--fpa",
        &f.to_string(),
        "--altitude",
        &h.to_string(),
        "--json",
    ]);
    serde_json::from_str(&out).unwrap()
}

#[test]
fn fit_loocv_then_query_json() {
    let d = dir("loocv");
    let model = fit(&d, &[]);
    let m = model_json(&model);
    assert_eq!(m["model"]["fit"]["shape_selection"], "loocv");
    assert_eq!(m["model"]["normalisation"], "samples");
    let units: Vec<_> = m["model"]["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["unit"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(units, ["m/s", "deg", "km"]);
    assert_eq!(m["model"]["output"]["unit"], "kg");

    for (v, f, h) in [
        (1850.0, 32.0, 68.0),
        (1600.0, 20.0, 60.0),
        (2200.0, 42.0, 80.0),
    ] {
        let q = query_json(&model, v, f, h);
        let landing = q["landing_mass_kg"].as_f64().unwrap();
        let truth = truth_kg(v, f, h);
        assert!(
            (landing - truth).abs() < TOL_KG,
            "at ({v}, {f}, {h}): {landing} vs {truth}"
        );
        let prop = q["propellant_kg"].as_f64().unwrap();
        assert!((prop - (2000.0 - landing)).abs() < 1e-9);
        assert_eq!(q["feasible"].as_bool().unwrap(), landing >= 950.0);
        assert_eq!(q["in_domain"], true);
    }
    // Outside the samples' box: still answered, flagged.
    let q = query_json(&model, 2600.0, 30.0, 70.0);
    assert_eq!(q["in_domain"], false);

    // The readable form carries the units.
    let line = ok(&[
        "query",
        model.to_str().unwrap(),
        "--velocity",
        "1850",
        "--fpa",
        "32",
        "--altitude",
        "68",
    ]);
    assert!(line.contains("landing_mass_kg = ") && line.contains(" kg") && line.contains("m/s"));
}

#[test]
fn fit_fixed_shape() {
    let d = dir("fixed");
    let model = fit(&d, &["--shape", "1"]);
    let m = model_json(&model);
    assert_eq!(m["model"]["fit"]["shape_selection"], "fixed");
    assert!((m["model"]["epsilon"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    for (v, f, h) in [
        (1850.0, 32.0, 68.0),
        (1600.0, 20.0, 60.0),
        (2200.0, 42.0, 80.0),
    ] {
        let q = query_json(&model, v, f, h);
        let landing = q["landing_mass_kg"].as_f64().unwrap();
        let truth = truth_kg(v, f, h);
        assert!(
            (landing - truth).abs() < TOL_FIXED_KG,
            "at ({v}, {f}, {h}): {landing} vs {truth}"
        );
    }
}

#[test]
fn query_table_round_trip() {
    let d = dir("table");
    let model = fit(&d, &[]);
    let pts = [
        (1500.0, 15.0, 55.0),
        (1700.0, 25.0, 65.0),
        (1850.0, 32.0, 68.0),
        (2000.0, 35.0, 75.0),
        (2300.0, 45.0, 85.0),
        (2600.0, 30.0, 70.0), // outside
    ];
    // Columns in another order, plus ignored ones.
    let mut s = String::from("kind,altitude_km,id,fpa_deg,velocity_m_s\n");
    for (i, (v, f, h)) in pts.iter().enumerate() {
        s.push_str(&format!("test,{h},{i},{f},{v}\n"));
    }
    let input = d.join("points.csv");
    let output = d.join("out").join("evaluated.csv");
    std::fs::write(&input, s).unwrap();
    ok(&[
        "query",
        model.to_str().unwrap(),
        "--input",
        input.to_str().unwrap(),
        "--output",
        output.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&output).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "velocity_m_s,fpa_deg,altitude_km,landing_mass_kg,propellant_kg,feasible,in_domain,\
         propellant_sigma_kg,feasible_probability"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), pts.len());
    for (r, (v, f, h)) in rows.iter().zip(pts) {
        assert_eq!(r.len(), 9);
        let sigma: f64 = r[7].parse().unwrap();
        let prob: f64 = r[8].parse().unwrap();
        assert!(sigma.is_finite() && sigma >= 0.0, "{r:?}");
        assert!(
            (0.0..=1.0).contains(&prob) && (prob >= 0.5) == (r[5] == "true"),
            "{r:?}"
        );
        let num = |i: usize| r[i].parse::<f64>().unwrap();
        assert_eq!((num(0), num(1), num(2)), (v, f, h));
        let inside = r[6] == "true";
        assert_eq!(inside, v <= 2400.0);
        if inside {
            assert!((num(3) - truth_kg(v, f, h)).abs() < TOL_KG, "row {r:?}");
        }
        assert!((num(4) - (2000.0 - num(3))).abs() < 1e-9);
        assert_eq!(r[5] == "true", num(3) >= 950.0);
    }
    // The table's fast path agrees with the single-point query.
    let q = query_json(&model, 1850.0, 32.0, 68.0);
    let single = q["landing_mass_kg"].as_f64().unwrap();
    let batch: f64 = rows[2][3].parse().unwrap();
    assert!((single - batch).abs() <= 1e-9 * single.abs());
}

#[test]
fn bad_inputs_exit_2_with_one_line() {
    let d = dir("bad");
    let samples = write_samples(&d);
    let s = samples.to_str().unwrap();
    let model = d.join("m.json");
    let m = model.to_str().unwrap();

    // Missing column: names the file and the column.
    let e = fails(&[
        "fit",
        "--samples",
        s,
        "--inputs",
        "velocity_m_s,mach",
        "--output",
        "landing_mass_kg",
        "--out",
        m,
    ]);
    assert!(e.contains("samples.csv") && e.contains("`mach`"), "{e}");

    // NaN cell on the 6th line: names the file, the line and the column.
    let text = std::fs::read_to_string(&samples).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[5].split(',').map(String::from).collect();
    cells[2] = "NaN".into();
    lines[5] = cells.join(",");
    let nan = d.join("nan.csv");
    std::fs::write(&nan, lines.join("\n")).unwrap();
    let e = fails(&[
        "fit",
        "--samples",
        nan.to_str().unwrap(),
        "--inputs",
        "velocity_m_s,fpa_deg,altitude_km",
        "--output",
        "landing_mass_kg",
        "--out",
        m,
    ]);
    assert!(
        e.contains("nan.csv") && e.contains("line 6") && e.contains("`fpa_deg`"),
        "{e}"
    );

    // A missing Parquet file is named.
    let e = fails(&[
        "fit",
        "--samples",
        "x.parquet",
        "--inputs",
        "a,b",
        "--output",
        "c",
        "--out",
        m,
    ]);
    assert!(e.contains("x.parquet"), "{e}");

    // A good model, then bad queries.
    ok(&[
        "fit",
        "--samples",
        s,
        "--inputs",
        "velocity_m_s,fpa_deg,altitude_km",
        "--output",
        "landing_mass_kg",
        "--out",
        m,
    ]);
    let e = fails(&["query", m, "--velocity", "1800", "--fpa", "30"]);
    assert!(e.contains("--altitude"), "{e}");
    let e = fails(&[
        "query",
        m,
        "--velocity",
        "1800",
        "--fpa",
        "30",
        "--altitude",
        "70",
        "--downrange",
        "300",
    ]);
    assert!(e.contains("--downrange"), "{e}");
    let pts = d.join("pts.csv");
    std::fs::write(&pts, "velocity_m_s,fpa_deg\n1800,30\n").unwrap();
    let e = fails(&[
        "query",
        m,
        "--input",
        pts.to_str().unwrap(),
        "--output",
        d.join("o.csv").to_str().unwrap(),
    ]);
    assert!(e.contains("pts.csv") && e.contains("`altitude_km`"), "{e}");

    // Corrupted (truncated) model file: names the file.
    let json = std::fs::read_to_string(&model).unwrap();
    let broken = d.join("broken.json");
    std::fs::write(&broken, &json[..json.len() / 2]).unwrap();
    let e = fails(&[
        "query",
        broken.to_str().unwrap(),
        "--velocity",
        "1800",
        "--fpa",
        "30",
        "--altitude",
        "70",
    ]);
    assert!(e.contains("broken.json"), "{e}");
}

/// Samples as library points and values (the same table as `write_samples`).
fn sample_points() -> (Vec<Vec<f64>>, Vec<f64>) {
    (1..=60)
        .map(|i| {
            let x = vec![
                1400.0 + 1000.0 * halton(i, 2),
                10.0 + 40.0 * halton(i, 3),
                50.0 + 40.0 * halton(i, 5),
            ];
            let y = truth_kg(x[0], x[1], x[2]);
            (x, y)
        })
        .unzip()
}

fn library_model(name: &str, values: &[f64]) -> mecomap::surrogate::RbfModel {
    use mecomap::surrogate::{ModelSpec, OutputInfo, RbfModel, RbfParams};
    let (pts, _) = sample_points();
    let spec = ModelSpec::from_samples(
        &[
            ("velocity_m_s", "m/s"),
            ("fpa_deg", "deg"),
            ("altitude_km", "km"),
        ],
        OutputInfo::new(name, "kg"),
        &pts,
    )
    .unwrap();
    RbfModel::fit(&spec, &pts, values, &RbfParams::default()).unwrap()
}

#[test]
fn study_metadata_feasibility_model_and_failed_point_veto() {
    use mecomap::surrogate::{FeasibilityModel, Surrogate};
    let d = dir("study");
    let (_, mass) = sample_points();

    // Masses from the metadata, and a failed design solve right at (1600, 20, 60).
    let model = library_model("landing_mass_kg", &mass);
    let z: Vec<f64> = model
        .inputs()
        .iter()
        .zip([1600.0, 20.0, 60.0])
        .map(|(a, x)| a.normalise(x))
        .collect();
    let mut s = Surrogate::new(model);
    s.metadata_mut()
        .insert("meco_mass_kg".into(), 2100.0.into());
    s.metadata_mut().insert("dry_mass_kg".into(), 1000.0.into());
    s.metadata_mut()
        .insert("failed_points".into(), serde_json::json!([z]));
    let p = d.join("study.json");
    s.save(&p).unwrap();
    let far = query_json(&p, 1850.0, 32.0, 68.0);
    let landing = far["landing_mass_kg"].as_f64().unwrap();
    assert!((far["propellant_kg"].as_f64().unwrap() - (2100.0 - landing)).abs() < 1e-9);
    assert_eq!(far["feasible"], landing >= 1000.0); // ≈ 1118 kg: true
    let vetoed = query_json(&p, 1600.0, 20.0, 60.0);
    assert!(vetoed["landing_mass_kg"].as_f64().unwrap() > 1000.0);
    assert_eq!(vetoed["feasible"], false);

    // A feasibility model (margin = mass − 1200 kg, threshold 0) decides `feasible`.
    let margin: Vec<f64> = mass.iter().map(|m| m - 1200.0).collect();
    let f = FeasibilityModel::new(library_model("margin_kg", &margin), 0.0).unwrap();
    let s = Surrogate::new(library_model("landing_mass_kg", &mass))
        .with_feasibility(f)
        .unwrap();
    let p = d.join("feas.json");
    s.save(&p).unwrap();
    for (v, fpa, h) in [(1850.0, 32.0, 68.0), (1600.0, 20.0, 60.0)] {
        let q = query_json(&p, v, fpa, h);
        assert_eq!(
            q["feasible"],
            truth_kg(v, fpa, h) >= 1200.0,
            "at ({v}, {fpa}, {h})"
        );
        assert!(
            (q["propellant_kg"].as_f64().unwrap()
                - (2000.0 - q["landing_mass_kg"].as_f64().unwrap()))
            .abs()
                < 1e-9
        );
    }
}

#[test]
fn query_reads_a_model_with_one_shape_per_input() {
    // A surrogate with `input_scales` (one ε per input) saved by the library: `query` predicts
    // what the library predicts (to the printed precision) and meets the LOOCV tolerance.
    use mecomap::surrogate::{AnisotropicSearch, ModelSpec, OutputInfo, RbfModel, RbfParams};
    let d = dir("aniso");
    let (pts, mass) = sample_points();
    let spec = ModelSpec::from_samples(
        &[
            ("velocity_m_s", "m/s"),
            ("fpa_deg", "deg"),
            ("altitude_km", "km"),
        ],
        OutputInfo::new("landing_mass_kg", "kg"),
        &pts,
    )
    .unwrap();
    let params = RbfParams::default();
    let iso = RbfModel::fit(&spec, &pts, &mass, &params).unwrap();
    let an = RbfModel::fit_anisotropic(
        &spec,
        &pts,
        &mass,
        &params,
        iso.epsilon(),
        &AnisotropicSearch::default(),
    )
    .unwrap();
    assert!(!an.is_isotropic());
    let p = d.join("aniso.json");
    mecomap::surrogate::Surrogate::new(an.clone())
        .save(&p)
        .unwrap();
    assert!(model_json(&p)["model"]["input_scales"].is_array());
    for (v, f, h) in [
        (1850.0, 32.0, 68.0),
        (1600.0, 20.0, 60.0),
        (2100.0, 41.0, 55.0),
    ] {
        let q = query_json(&p, v, f, h);
        let got = q["landing_mass_kg"].as_f64().unwrap();
        let lib = an.predict(&[v, f, h]).unwrap();
        assert!((got - lib).abs() <= 1e-6 * lib.abs(), "{got} vs {lib}");
        assert!(
            (got - truth_kg(v, f, h)).abs() < TOL_KG,
            "at ({v}, {f}, {h})"
        );
    }
}

/// `fit --samples … --per-input-shape` on a field that varies much faster along one input
/// than along the others (the paper's DRL table: landing mass over velocity, FPA and altitude)
/// searches one shape parameter per input from the LOOCV optimum and keeps it only with a
/// lower LOOCV error: the model file carries `input_scales`, the printed LOOCV RMSE is below
/// the isotropic one printed before it, and `query` reads the model. `--shape` and
/// `--per-input-shape` together are refused in one line.
#[test]
fn fit_per_input_shape_keeps_a_lower_loocv_error() {
    let d = dir("per_input");
    let table = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper/drl/solutions.csv");
    let model = d.join("aniso.json");
    let base = [
        "fit",
        "--samples",
        table.to_str().unwrap(),
        "--inputs",
        "velocity_m_s,fpa_deg,altitude_km",
        "--output",
        "landing_mass_kg",
        "--out",
        model.to_str().unwrap(),
    ];
    let out = ok(&[&base[..], &["--per-input-shape"]].concat());
    // "isotropic shape ε = E: LOOCV RMSE R" then "LOOCV RMSE = R kg (…)" of the kept model
    let iso_loocv: f64 = out
        .lines()
        .find(|l| l.starts_with("isotropic shape ε"))
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{out}"));
    let loocv: f64 = out
        .lines()
        .find_map(|l| l.strip_prefix("LOOCV RMSE = "))
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{out}"));
    assert!(out.contains("one per input"), "{out}");
    assert!(loocv < iso_loocv, "{loocv} against {iso_loocv}: {out}");
    let j = model_json(&model);
    let scales = j.to_string();
    assert!(scales.contains("input_scales"), "{scales}");
    let q = query_json(&model, 1900.0, 50.0, 85.0);
    let m = q["landing_mass_kg"].as_f64().unwrap();
    assert!((1500.0..1700.0).contains(&m), "{m}");
    let o = run(&[&base[..], &["--per-input-shape", "--shape", "2"]].concat());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.lines()
            .next()
            .unwrap_or("")
            .contains("--per-input-shape"),
        "{err}"
    );
}

/// Issue #19 item 1 on the paper studies: `fit STUDY` reports the predictive σ and its
/// calibration on the held-out test points, and on both paper studies at least 90 % of the
/// test errors are within 2σ while the mean 2σ stays within 3 × the test RMSE (calibrated, not
/// merely wide). The same run checks item 0: the kept anisotropic fit's test RMSE is ≤ 0.8 kg
/// for RTLS and no worse than the isotropic fit for DRL.
#[test]
fn fit_on_the_paper_studies_reports_a_calibrated_sigma() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper");
    for study in ["rtls", "drl"] {
        let d = dir(&format!("paper_sigma_{study}"));
        for f in ["config.toml", "samples.csv", "solutions.csv", "study.json"] {
            std::fs::copy(root.join(study).join(f), d.join(f)).unwrap();
        }
        let out = ok(&["fit", d.to_str().unwrap()]);
        assert!(out.contains("within 2σ"), "{out}");
        let rep: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("fit.json")).unwrap()).unwrap();
        let num = |k: &str| rep[k].as_f64().unwrap_or_else(|| panic!("{k}: {rep}"));
        let (w2, m2, rmse) = (
            num("test_within_2_sigma"),
            num("test_mean_2_sigma_kg"),
            num("test_rmse_kg"),
        );
        assert!(w2 >= 0.9, "{study}: {w2} within 2σ\n{out}");
        assert!(
            m2 <= 3.0 * rmse,
            "{study}: mean 2σ {m2} kg, RMSE {rmse} kg\n{out}"
        );
        assert!(num("sigma_coverage_factor") > 0.0);
        if study == "rtls" {
            assert!(rmse <= 0.8, "{study}: test RMSE {rmse} kg\n{out}");
        } else {
            assert!(rmse <= num("isotropic_test_rmse_kg"), "{out}");
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// `query --json` on a study surrogate gives σ with every mass (`landing_mass_sigma_kg`,
/// `propellant_sigma_kg`, equal since the two masses sum to m_MECO), the margin against the dry
/// mass with its σ, and `feasible_probability = Φ(margin / σ)`; the text answer prints ± 1σ.
/// At a solved sample σ is the local error level, between the sample's neighbourhood and far
/// from any sample it grows.
#[test]
fn query_prints_sigma_margin_and_feasible_probability() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper/drl/surrogate.json");
    let q = query_json(&model, 1900.0, 50.0, 85.0);
    let num = |k: &str| q[k].as_f64().unwrap_or_else(|| panic!("{k}: {q}"));
    let sigma = num("propellant_sigma_kg");
    assert!(sigma > 0.0 && sigma < 50.0, "{q}");
    assert_eq!(num("landing_mass_sigma_kg"), sigma);
    assert_eq!(num("margin_sigma_kg"), sigma);
    assert!(
        (num("margin_kg") - (num("landing_mass_kg") - 950.0)).abs() < 1e-9,
        "{q}"
    );
    let p = num("feasible_probability");
    let z = num("margin_kg") / sigma;
    let phi = mecomap_sampling::normal::cdf(z);
    assert!((p - phi).abs() < 1e-12, "{p} vs Φ({z}) = {phi}");
    assert_eq!(q["feasible"].as_bool().unwrap(), p >= 0.5);
    let text = ok(&[
        "query",
        model.to_str().unwrap(),
        "--velocity",
        "1900",
        "--fpa",
        "50",
        "--altitude",
        "85",
    ]);
    assert!(text.contains(" ± ") && text.contains("(± 1σ)"), "{text}");
    assert!(text.contains("probability"), "{text}");
}
