//! `mecomap dispersion` on a small instance of the paper's DRL study: the draws evaluated on the
//! study surrogate with σ, a subsample re-solved with the optimal-control problem (the real
//! solver, in the journalled batch), the figures, and the checks of the dispersion file.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_mecomap")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir()
        .join("mecomap-dispersion-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn paper_drl() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper/drl")
}

fn config(d: &Path, body: &str) -> PathBuf {
    let p = d.join("dispersion.toml");
    std::fs::write(
        &p,
        format!("study = {:?}\n{body}", paper_drl().display().to_string()),
    )
    .unwrap();
    p
}

const SMALL: &str = "samples = 2000\nseed = 7\nverify = 4\n\
    [nominal]\nvelocity_m_s = 1900.0\nfpa_deg = 50.0\naltitude_km = 85.0\n\
    [sigma]\nvelocity_m_s = 25.0\nfpa_deg = 2.0\naltitude_km = 1.0\n\
    [map]\nresolution = 9\nsamples = 40\n";

/// Issue #19 item 2: the documented config's instance, shrunk. The verified subsample agrees
/// with the surrogate within the reported 2σ in ≥ 90 % of the re-solved draws (here 4 of 4
/// needed), the probability and its Wilson interval are consistent, the percentiles ordered,
/// every table and figure written; a second run resumes the verification batch and gives the
/// same summary.
#[test]
fn dispersion_small_instance_verifies_within_two_sigma() {
    let d = dir("small");
    let cfg = config(&d, SMALL);
    let out = d.join("out");
    let run = || {
        let o = Command::new(bin())
            .args(["dispersion", cfg.to_str().unwrap(), "--out"])
            .arg(&out)
            .args(["--jobs", "2", "--quiet"])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            o.status.success(),
            "{text}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        text
    };
    let text = run();
    assert!(
        text.contains("P(feasible)") && text.contains("verified: "),
        "{text}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("dispersion.json")).unwrap())
            .unwrap();
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    let p = num(&s["feasible_fraction"]);
    let ci = [
        num(&s["feasible_fraction_ci95"][0]),
        num(&s["feasible_fraction_ci95"][1]),
    ];
    assert!(ci[0] <= p && p <= ci[1] && (0.0..=1.0).contains(&p), "{s}");
    let (p50, p95, p99) = (
        num(&s["propellant_p50_kg"]),
        num(&s["propellant_p95_kg"]),
        num(&s["propellant_p99_kg"]),
    );
    assert!(p50 < p95 && p95 < p99, "{s}");
    // The nominal point needs ≈ 387 kg (the paper study's surrogate); a ±25 m/s, ±2° spread
    // moves the P95 by tens of kilograms, not hundreds.
    assert!((300.0..480.0).contains(&p50) && p95 - p50 < 100.0, "{s}");
    let v = &s["verified"];
    assert_eq!(v["requested"], 4);
    assert_eq!(v["solved"], 4, "{s}");
    assert!(num(&v["within_2_sigma"]) >= 0.9, "{s}");
    assert_eq!(num(&v["feasibility_agreement"]), 1.0);
    let rows = std::fs::read_to_string(out.join("dispersion.csv")).unwrap();
    assert_eq!(rows.lines().count(), 2001);
    assert!(rows.starts_with("velocity_m_s,fpa_deg,altitude_km,propellant_kg,propellant_sigma_kg"));
    let ver = std::fs::read_to_string(out.join("verified.csv")).unwrap();
    assert_eq!(ver.lines().count(), 5);
    for f in [
        "dispersion_propellant",
        "dispersion_points",
        "dispersion_feasibility_probability",
    ] {
        for ext in ["png", "svg"] {
            let p = out.join(format!("{f}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{p:?}"
            );
        }
    }
    // Resumed: nothing is solved again, the summary is the same.
    let before = std::fs::read_to_string(out.join("dispersion.json")).unwrap();
    run();
    assert_eq!(
        std::fs::read_to_string(out.join("dispersion.json")).unwrap(),
        before
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Bad dispersion files: one line naming the file and key, exit code 2, nothing written.
#[test]
fn dispersion_bad_files_name_the_key() {
    let d = dir("bad");
    let cases = [
        ("samples = 2000\nbogus = 1\n", "bogus"),
        (
            "[nominal]\nvelocity_m_s = 1900.0\nfpa_deg = 50.0\ndownrange_km = 40.0\n\
             [sigma]\nvelocity_m_s = 25.0\nfpa_deg = 2.0\naltitude_km = 1.0\n",
            "nominal.downrange_km",
        ),
        (
            "[nominal]\nvelocity_m_s = 1900.0\nfpa_deg = 50.0\naltitude_km = 85.0\n\
             [sigma]\nvelocity_m_s = -1.0\nfpa_deg = 2.0\naltitude_km = 1.0\n",
            "sigma.velocity_m_s",
        ),
        (
            "correlation = [[1, 0.9, 0.9], [0.9, 1, -0.9], [0.9, -0.9, 1]]\n\
             [nominal]\nvelocity_m_s = 1900.0\nfpa_deg = 50.0\naltitude_km = 85.0\n\
             [sigma]\nvelocity_m_s = 25.0\nfpa_deg = 2.0\naltitude_km = 1.0\n",
            "correlation",
        ),
        (
            "samples = 5\n[nominal]\nvelocity_m_s = 1900.0\nfpa_deg = 50.0\naltitude_km = 85.0\n\
             [sigma]\nvelocity_m_s = 25.0\nfpa_deg = 2.0\naltitude_km = 1.0\n",
            "samples",
        ),
        ("samples = 2000\n", "missing field `nominal`"),
    ];
    for (body, key) in cases {
        let cfg = config(&d, body);
        let out = d.join("out");
        let o = Command::new(bin())
            .args(["dispersion", cfg.to_str().unwrap(), "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let last = err.lines().last().unwrap_or("");
        assert_eq!(o.status.code(), Some(2), "{body}: {err}");
        assert!(
            last.contains(key) && last.contains("dispersion.toml"),
            "{body}: {err}"
        );
        assert!(!out.join("dispersion.json").exists());
    }
}
