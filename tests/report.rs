//! The study figures and the strategy comparison on synthetic surrogates: study surrogates fitted
//! (with the real `fit_study`) to analytic margins, so that every figure function writes a PNG
//! that decodes and an SVG that is well-formed XML, and the comparison's region fractions are
//! known analytically for a constructed case.

use std::path::{Path, PathBuf};

use mecomap::aero::{AeroCoefficients, AeroModel};
use mecomap::config::{Config, LhsKind, Strategy};
use mecomap::report::{
    compare, drl_landing_map, performance_maps, sigma_maps, structure_map, trajectory_spectra,
    trim_corridor_figure, Figures, TrajectoryTrace,
};
use mecomap::study::fit::fit_study;
use mecomap::study::{SolveRecord, StudyDesign};
use mecomap::surrogate::{
    InputAxis, ModelSpec, OutputInfo, RbfModel, RbfParams, Surrogate, ValidationMetrics,
};

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join("mecomap-report-tests").join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn quick_cfg() -> Config {
    let mut cfg = Config::default();
    cfg.sampling.lhs_kind = LhsKind::Random;
    cfg.sampling.rtls.lhs_samples = 30;
    cfg.sampling.rtls.test_points = 6;
    cfg.sampling.drl.lhs_samples = 24;
    cfg.sampling.drl.test_points = 4;
    cfg.maps.resolution = 41;
    cfg
}

/// Synthetic solve records of a design: the margin from `margin`, a landing point and a phase
/// structure from simple formulas; the samples in `failed` have no solution.
fn records(
    d: &StudyDesign,
    margin: impl Fn(f64, f64, f64) -> f64,
    failed: &[usize],
) -> Vec<SolveRecord> {
    d.samples
        .iter()
        .map(|s| {
            let mut r = if failed.contains(&s.id) {
                SolveRecord::failed(s.id, "numerical_failure", "synthetic")
            } else {
                let m = margin(s.velocity_m_s, s.fpa_deg, s.third);
                let (v, g) = (s.velocity_m_s, s.fpa_deg);
                SolveRecord {
                    status: "optimal".into(),
                    feasible: m >= 0.0,
                    margin_kg: m,
                    landing_mass_kg: if m >= 0.0 { 950.0 + m } else { f64::NAN },
                    propellant_kg: 1050.0 - m,
                    structure: if v < 1800.0 {
                        "without_entry_burn".into()
                    } else {
                        "with_entry_burn".into()
                    },
                    landing_distance_from_launch_km: 300.0 + 0.25 * (v - 1400.0) - 2.0 * g,
                    landing_latitude_deg: 5.2 - 0.01 * (g - 20.0),
                    landing_longitude_deg: -51.97 + 0.002 * (v - 1400.0),
                    ..SolveRecord::failed(s.id, "optimal", "")
                }
            };
            r.kind = s.kind.to_string();
            r.velocity_m_s = s.velocity_m_s;
            r.fpa_deg = s.fpa_deg;
            r.third = s.third;
            r
        })
        .collect()
}

fn study(
    cfg: &Config,
    strategy: Strategy,
    margin: impl Fn(f64, f64, f64) -> f64,
    failed: &[usize],
) -> (Surrogate, Vec<SolveRecord>) {
    let d = StudyDesign::from_config(cfg, strategy).unwrap();
    let recs = records(&d, margin, failed);
    let (s, _) = fit_study(cfg, &d, &recs, &RbfParams::default()).unwrap();
    (s, recs)
}

/// RTLS-like margin (kg): infeasible at high speed, low FPA and long downrange.
fn rtls_margin(v: f64, g: f64, d: f64) -> f64 {
    250.0 - 0.6 * (v - 1400.0) + 8.0 * (g - 60.0) - 4.0 * (d - 20.0)
}

/// DRL-like margin (kg): feasible over the whole default domain.
fn drl_margin(v: f64, g: f64, h: f64) -> f64 {
    520.0 - 0.25 * (v - 1400.0) - 2.5 * (g - 20.0) + 0.5 * (h - 80.0)
}

/// PNG signature, a non-empty IHDR and an IEND chunk at the end.
fn check_png(path: &Path) {
    let b = std::fs::read(path).unwrap();
    assert!(b.len() > 1000, "{} is too small", path.display());
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    assert!(w >= 240 && h >= 180, "{}: {w}x{h}", path.display());
    assert_eq!(&b[b.len() - 8..b.len() - 4], b"IEND", "{}", path.display());
}

/// A minimal XML well-formedness check: every element closed in order, one `<svg>` root.
fn check_svg(path: &Path) {
    let s = std::fs::read_to_string(path).unwrap();
    let mut stack: Vec<String> = Vec::new();
    let mut roots = 0;
    let mut rest = s.as_str();
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        if let Some(r) = rest.strip_prefix("!--") {
            rest = &r[r.find("-->").expect("unclosed comment") + 3..];
            continue;
        }
        let end = rest.find('>').expect("unclosed tag");
        let tag = &rest[..end];
        rest = &rest[end + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.trim()),
                "{}",
                path.display()
            );
            continue;
        }
        let name: String = tag
            .chars()
            .take_while(|c| !c.is_whitespace() && *c != '/')
            .collect();
        if stack.is_empty() {
            roots += 1;
            assert_eq!(name, "svg", "{}", path.display());
        }
        if !tag.ends_with('/') {
            stack.push(name);
        }
    }
    assert!(stack.is_empty(), "{}: unclosed {stack:?}", path.display());
    assert_eq!(roots, 1, "{}", path.display());
}

fn check_figures(f: &Figures, expected: usize) {
    assert_eq!(f.files.len(), expected, "{:?}", f.files);
    for r in &f.files {
        check_png(&r.png);
        check_svg(&r.svg);
    }
}

#[test]
fn report_performance_maps_write_every_slice() {
    let cfg = quick_cfg();
    let (s, recs) = study(&cfg, Strategy::Rtls, rtls_margin, &[3, 11]);
    let dir = out_dir("performance");
    let f = performance_maps(&cfg, Strategy::Rtls, &s, &recs, &dir).unwrap();
    // Small multiples + one figure per downrange slice.
    check_figures(&f, 1 + cfg.maps.rtls_downrange_km.len());
    assert!(f.notes.is_empty(), "{:?}", f.notes);
    assert!(dir.join("rtls_propellant_map.png").exists());
    assert!(dir.join("rtls_propellant_downrange_35km.svg").exists());

    let (s, recs) = study(&cfg, Strategy::Drl, drl_margin, &[]);
    let f = performance_maps(&cfg, Strategy::Drl, &s, &recs, &dir).unwrap();
    check_figures(&f, 1 + cfg.maps.drl_altitude_km.len());
    assert!(dir.join("drl_propellant_altitude_85km.png").exists());
}

/// The uncertainty map: one figure of small multiples with the σ colour bar in kg, the σ's
/// calibration on the test points in the annotation, and the predicted feasibility boundary in
/// the legend when the margin changes sign over the slices (the RTLS margin here does); a
/// surrogate without an infeasible cell draws no boundary entry.
#[test]
fn report_sigma_maps_show_sigma_and_the_boundary() {
    let cfg = quick_cfg();
    let (s, recs) = study(&cfg, Strategy::Rtls, rtls_margin, &[]);
    let dir = out_dir("sigma");
    let f = sigma_maps(&cfg, Strategy::Rtls, &s, &recs, &dir).unwrap();
    check_figures(&f, 1);
    let svg = std::fs::read_to_string(dir.join("rtls_propellant_sigma_map.svg")).unwrap();
    assert!(svg.contains("1σ of the propellant prediction [kg]"));
    assert!(
        svg.contains("within 2σ"),
        "annotation without the calibration"
    );
    assert!(svg.contains("predicted feasibility boundary"));
    let (s, recs) = study(&cfg, Strategy::Rtls, |_, _, _| 300.0, &[]);
    sigma_maps(&cfg, Strategy::Rtls, &s, &recs, &dir).unwrap();
    let svg = std::fs::read_to_string(dir.join("rtls_propellant_sigma_map.svg")).unwrap();
    assert!(!svg.contains("predicted feasibility boundary"));
}

/// Samples whose re-propagated loads exceed a configured limit by more than the 1 % the
/// recovery solve accepts (here one axial load 2 % over) are ringed and named in the legend
/// and counted in the findings; loads within it (0.5 % over) are not flagged.
#[test]
fn report_performance_maps_ring_samples_over_a_load_limit() {
    let cfg = quick_cfg();
    let (s, mut recs) = study(&cfg, Strategy::Rtls, rtls_margin, &[]);
    let legend = "re-propagated loads over a limit + 1 % between the nodes";
    let nx = cfg.constraints.max_axial_load_g;
    let svg_of = |recs: &[SolveRecord], name: &str| {
        let dir = out_dir(name);
        performance_maps(&cfg, Strategy::Rtls, &s, recs, &dir).unwrap();
        std::fs::read_to_string(dir.join("rtls_propellant_map.svg")).unwrap()
    };
    for r in recs.iter_mut() {
        r.max_axial_load_g = 1.005 * nx;
    }
    assert!(!svg_of(&recs, "ring-none").contains(legend));
    let over = |recs: &[SolveRecord]| {
        mecomap::report::strategy_findings(&cfg, Strategy::Rtls, &s, recs, 5)
            .unwrap()
            .samples_over_load_limit
    };
    assert_eq!(over(&recs), 0);
    let k = recs.iter().position(|r| r.feasible).unwrap();
    recs[k].max_axial_load_g = 1.02 * nx;
    assert!((recs[k].load_limit_excess(&cfg.constraints, Strategy::Rtls) - 0.02).abs() < 1e-12);
    assert!(svg_of(&recs, "ring-one").contains(legend));
    // counted in the findings (summary.md, findings.json)
    assert_eq!(over(&recs), 1);
}

#[test]
fn report_performance_maps_reject_a_non_study_surrogate() {
    let cfg = quick_cfg();
    let spec = ModelSpec::from_domain(
        vec![
            InputAxis::new("velocity_m_s", "m/s", 1400.0, 2000.0).unwrap(),
            InputAxis::new("fpa_deg", "deg", 60.0, 80.0).unwrap(),
        ],
        OutputInfo::new("landing_mass_kg", "kg"),
    );
    let pts: Vec<Vec<f64>> = (0..12)
        .map(|i| vec![1400.0 + 50.0 * i as f64, 60.0 + (i * 7 % 20) as f64])
        .collect();
    let y: Vec<f64> = pts.iter().map(|p| 1200.0 - 0.2 * p[0]).collect();
    let mut m = RbfModel::fit(&spec, &pts, &y, &RbfParams::default()).unwrap();
    m.set_validation(Some(
        ValidationMetrics::from_predictions(&[1.0], &[1.0]).unwrap(),
    ));
    let s = Surrogate::new(m);
    let err = performance_maps(&cfg, Strategy::Rtls, &s, &[], &out_dir("bad")).unwrap_err();
    assert!(err.to_string().contains("3 inputs"), "{err}");
    let mut cfg1 = quick_cfg();
    cfg1.maps.resolution = 1;
    let (s, recs) = study(&cfg1, Strategy::Rtls, rtls_margin, &[]);
    let err = performance_maps(&cfg1, Strategy::Rtls, &s, &recs, &out_dir("bad")).unwrap_err();
    assert!(err.to_string().contains("maps.resolution"), "{err}");
}

/// Constructed case: both strategies on the same box (velocity 1400–2000 m/s, FPA 60–80°);
/// RTLS feasible exactly for v < 1700 m/s, DRL feasible everywhere and always cheaper. Then
/// 'only DRL' covers (2000 − 1700)/600 = 0.5 of the area and 'both, DRL cheaper' the other 0.5;
/// the mean DRL − RTLS propellant over v ∈ [1400, 1700] is, with u = v − 1400,
/// mean(−50 − 0.7 u) = −155 kg. Tolerances: 0.03 in fraction (about one grid step of 15 m/s
/// plus the surrogate's boundary error) and 10 kg.
#[test]
fn report_compare_constructed_case_matches_analytic_fractions() {
    let mut cfg = quick_cfg();
    cfg.domain.drl.velocity_m_s = [1400.0, 2000.0];
    cfg.domain.drl.fpa_deg = [60.0, 80.0];
    cfg.domain.drl.velocity_split_m_s = vec![1700.0];
    let (rtls, _) = study(&cfg, Strategy::Rtls, |v, _, _| 0.5 * (1700.0 - v), &[]);
    let (drl, _) = study(
        &cfg,
        Strategy::Drl,
        |v, _, _| 200.0 + 0.2 * (v - 1400.0),
        &[],
    );
    let dir = out_dir("compare");
    let sum = compare(&cfg, &rtls, &drl, &dir).unwrap();
    let f = |k: &str| sum.region_fractions[k];
    let total: f64 = sum.region_fractions.values().sum();
    assert!((total - 1.0).abs() < 1e-9, "fractions sum to {total}");
    assert!(
        (f("only_drl") - 0.5).abs() < 0.03,
        "{:?}",
        sum.region_fractions
    );
    assert!((f("both_drl_cheaper") - 0.5).abs() < 0.03);
    for k in [
        "only_rtls",
        "both_rtls_cheaper",
        "neither",
        "rtls_feasible_drl_unsampled",
        "drl_feasible_rtls_unsampled",
        "infeasible_other_unsampled",
        "outside_both",
    ] {
        assert!(f(k) < 1e-12, "{k} = {}", f(k));
    }
    let d = sum.mean_propellant_difference_drl_minus_rtls_kg.unwrap();
    assert!((d + 155.0).abs() < 10.0, "mean difference {d}");

    check_png(&dir.join("feasibility_regions.png"));
    check_svg(&dir.join("feasibility_regions.svg"));
    let csv = std::fs::read_to_string(dir.join("compare_grid.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "velocity_m_s,fpa_deg,rtls_propellant_kg,rtls_feasible,rtls_in_domain,\
         drl_propellant_kg,drl_feasible,drl_in_domain,region"
    );
    let n = cfg.maps.resolution as usize;
    assert_eq!(lines.clone().count(), n * n);
    assert!(lines.all(|l| l.split(',').count() == 9));

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for k in [
        "rtls_downrange_km",
        "drl_altitude_km",
        "grid",
        "region_fractions",
        "regions",
        "both_feasible_fraction",
        "mean_propellant_difference_drl_minus_rtls_kg",
        "rtls_surrogate",
        "drl_surrogate",
    ] {
        assert!(json.get(k).is_some(), "summary.json lacks `{k}`");
    }
    assert_eq!(json["grid"]["nx"], n);
    assert!(json["rtls_surrogate"]["test_rmse_kg"].is_number());
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("only DRL feasible") && md.contains("LOOCV"));
}

/// The default domains differ in FPA (RTLS 60–80°, DRL 20–80°) and velocity (RTLS 1400–2000,
/// DRL 1400–2400 m/s): over the union (the DRL box) RTLS was sampled on 600·20 / (1000·60) = 0.2
/// of the area; DRL is feasible everywhere, so 'DRL feasible, RTLS not sampled' is 0.8.
/// Tolerance 0.03 (grid steps of 25 m/s and 1.5°).
#[test]
fn report_compare_default_domains_marks_unsampled_area() {
    let cfg = quick_cfg();
    let (rtls, _) = study(&cfg, Strategy::Rtls, rtls_margin, &[]);
    let (drl, _) = study(&cfg, Strategy::Drl, drl_margin, &[]);
    let sum = compare(&cfg, &rtls, &drl, &out_dir("compare_default")).unwrap();
    let f = |k: &str| sum.region_fractions[k];
    let total: f64 = sum.region_fractions.values().sum();
    assert!((total - 1.0).abs() < 1e-9);
    assert!((f("drl_feasible_rtls_unsampled") - 0.8).abs() < 0.03);
    let rtls_sampled: f64 = [
        "only_rtls",
        "only_drl",
        "both_rtls_cheaper",
        "both_drl_cheaper",
        "neither",
    ]
    .iter()
    .map(|k| f(k))
    .sum();
    assert!((rtls_sampled - 0.2).abs() < 0.03, "{rtls_sampled}");
    assert!(f("outside_both") < 1e-12 && f("rtls_feasible_drl_unsampled") < 1e-12);
    assert_eq!(sum.grid.velocity_range_m_s, (1400.0, 2400.0));
    assert_eq!(sum.grid.fpa_range_deg, (20.0, 80.0));
}

#[test]
fn report_landing_and_structure_maps() {
    let cfg = quick_cfg();
    let d = StudyDesign::from_config(&cfg, Strategy::Drl).unwrap();
    let recs = records(&d, drl_margin, &[5]);
    let dir = out_dir("landing");
    let f = drl_landing_map(&cfg, &recs, &dir).unwrap();
    check_figures(&f, 2);
    assert!(dir.join("drl_landing_distance.png").exists());
    let f = structure_map(&cfg, Strategy::Drl, &recs, &dir).unwrap();
    check_figures(&f, 1);
    let r = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
    let recs = records(&r, rtls_margin, &[2]);
    check_figures(
        &structure_map(&cfg, Strategy::Rtls, &recs, &dir).unwrap(),
        1,
    );
    assert!(drl_landing_map(&cfg, &recs[..3], &dir).is_err());
}

struct ConstantDrag(f64);
impl AeroModel for ConstantDrag {
    fn coefficients(&self, _mach: f64, _cos_alpha: f64) -> AeroCoefficients {
        AeroCoefficients {
            cd: self.0,
            ..Default::default()
        }
    }
}

/// Synthetic descent profiles: speed decaying from the MECO value, altitude from 85 km to 0.
fn traces() -> Vec<TrajectoryTrace> {
    let mut t: Vec<TrajectoryTrace> = (0..8)
        .map(|k| {
            let v0 = 1400.0 + 80.0 * k as f64;
            let pts = (0..=60)
                .map(|i| {
                    let s = i as f64 / 60.0;
                    let h = 85.0 + 30.0 * (std::f64::consts::PI * s).sin() * (1.0 - s) - 85.0 * s;
                    let v = v0 * (1.0 - 0.55 * s) * (1.0 - s.powi(8)) + 2.0;
                    (v, h.max(0.0), (40.0 + 10.0 * k as f64) * s)
                })
                .collect();
            TrajectoryTrace::new(1150.0 - 20.0 * k as f64, pts)
        })
        .collect();
    t.push(TrajectoryTrace::new(
        f64::NAN,
        vec![(2000.0, 85.0, 0.0), (1500.0, 40.0, 60.0), (2.0, 0.0, 90.0)],
    ));
    t
}

#[test]
fn report_trajectory_spectra() {
    let cfg = quick_cfg();
    let dir = out_dir("spectra");
    let aero = ConstantDrag(1.1);
    let f = trajectory_spectra(&cfg, Strategy::Drl, &traces(), Some(&aero), &dir).unwrap();
    check_figures(&f, 2);
    assert!(f.notes.is_empty());
    let f = trajectory_spectra(&cfg, Strategy::Rtls, &traces(), None, &dir).unwrap();
    check_figures(&f, 2);
    assert_eq!(f.notes.len(), 1, "the omitted n_x curve is noted");
    assert!(trajectory_spectra(&cfg, Strategy::Rtls, &[], None, &dir).is_err());
}

/// The trim-corridor figure: the coast's (Mach, α) of each time history (read from the
/// `phase`, `mach` and `aoa_deg` columns of a trajectory CSV, other phases left out) over the
/// corridor's edge; an error without any aerodynamic coast.
#[test]
fn report_trim_corridor_figure() {
    let cfg = Config::default();
    let corridor = mecomap::aero::TrimCorridor::built_in().unwrap();
    let mut csv = String::from("phase,velocity_m_s,altitude_km,downrange_km,mach,aoa_deg\n");
    for i in 0..=40 {
        let m = 6.0 - 0.14 * f64::from(i);
        let phase = if i < 5 {
            "entry burn"
        } else {
            "aerodynamic coast"
        };
        let a = if i < 5 {
            2.0
        } else {
            corridor.edge_deg(m) - 0.1
        };
        csv.push_str(&format!(
            "{phase},{},{},{},{m},{a}\n",
            300.0 * m,
            60.0 - i as f64,
            i
        ));
    }
    let t = mecomap::study::trajectories::trace_of_csv(1540.0, &csv).unwrap();
    assert_eq!(t.coast_mach_aoa.len(), 36);
    assert!(t
        .coast_mach_aoa
        .iter()
        .all(|&(m, a)| a < corridor.edge_deg(m)));
    let dir = out_dir("trim_corridor");
    let f = trim_corridor_figure(&cfg, Strategy::Rtls, &[t.clone(), t], &corridor, &dir).unwrap();
    check_figures(&f, 1);
    assert!(f.files[0].png.ends_with("rtls_trim_corridor.png"));
    assert!(trim_corridor_figure(&cfg, Strategy::Rtls, &traces(), &corridor, &dir).is_err());
}

/// The corridor's axial-load curve with the configured (built-in) aerodynamics: drawn when
/// aerodynamics are on, omitted when they are off; at sea level a base-first C_D between 0.3
/// and 3 puts the n_x = 7.5 g speed between √(2·n·m·g0/(ρ0·S·C_D)) for those bounds.
#[test]
fn report_corridor_with_the_configured_aerodynamics() {
    use mecomap::report::{aero_for_corridor, entry_corridor};
    let mut cfg = Config::default();
    let aero = aero_for_corridor(&cfg)
        .unwrap()
        .expect("aerodynamics are on by default");
    let c = entry_corridor(&cfg, Some(&aero), 90.0, 10).unwrap();
    let n = c.axial_load.unwrap();
    let s = std::f64::consts::PI * 0.36;
    let v = |cd: f64| (2.0 * 7.5 * 2000.0 * 9.80665 / (1.225 * s * cd)).sqrt();
    assert_eq!(n[0].1, 0.0);
    assert!(n[0].0 < v(0.3) && n[0].0 > v(3.0), "{}", n[0].0);
    cfg.vehicle.aero.enabled = false;
    assert!(aero_for_corridor(&cfg).unwrap().is_none());
}
