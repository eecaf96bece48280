//! The study surrogate on synthetic records: one continuous landing-mass field (dry + margin)
//! for performance and feasibility, failed solves vetoing their neighbourhood, DRL's per-part
//! alternative measured.

use mecomap::config::{Config, LhsKind, Strategy};
use mecomap::study::fit::{fit_study, nearest_is_failed, predict_study};
use mecomap::study::{SolveRecord, StudyDesign};
use mecomap::surrogate::{RbfParams, Surrogate};

/// A smooth synthetic margin (kg): decreasing with speed and FPA, zero crossing inside.
fn margin(v: f64, fpa: f64, third: f64) -> f64 {
    400.0 - 0.5 * (v - 1400.0) - 4.0 * (fpa - 40.0) + 2.0 * (third - 50.0)
}

fn records(d: &StudyDesign, failed: &[usize]) -> Vec<SolveRecord> {
    d.samples
        .iter()
        .map(|s| {
            if failed.contains(&s.id) {
                let mut r = SolveRecord::failed(s.id, "numerical_failure", "synthetic");
                r.velocity_m_s = s.velocity_m_s;
                r.fpa_deg = s.fpa_deg;
                r.third = s.third;
                return r;
            }
            let m = margin(s.velocity_m_s, s.fpa_deg, s.third);
            SolveRecord {
                id: s.id,
                kind: s.kind.to_string(),
                velocity_m_s: s.velocity_m_s,
                fpa_deg: s.fpa_deg,
                third: s.third,
                status: "optimal".into(),
                feasible: m >= 0.0,
                margin_kg: m,
                ..SolveRecord::failed(s.id, "optimal", "")
            }
        })
        .collect()
}

fn quick_cfg() -> Config {
    let mut cfg = Config::default();
    cfg.sampling.lhs_kind = LhsKind::Random;
    cfg.sampling.drl.lhs_samples = 30;
    cfg.sampling.drl.test_points = 6;
    cfg
}

#[test]
fn drl_fit_validates_and_measures_per_part() {
    let cfg = quick_cfg();
    let d = StudyDesign::from_config(&cfg, Strategy::Drl).unwrap();
    let recs = records(&d, &[]);
    let (s, rep) = fit_study(&cfg, &d, &recs, &RbfParams::default()).unwrap();
    assert_eq!(
        rep.fitted,
        d.samples.iter().filter(|x| x.kind.is_design()).count()
    );
    assert_eq!(rep.test_points, 12);
    // A linear field is reproduced to well under a kilogram on the test points.
    assert!(rep.test_rmse_kg < 1.0, "{rep:?}");
    assert!(rep.per_part_test_rmse_kg.is_some());
    // The prediction's feasibility follows the sign of the margin.
    let p = predict_study(&s, &[1500.0, 30.0, 85.0]).unwrap();
    let m = margin(1500.0, 30.0, 85.0);
    assert!((p.landing_mass_kg - (950.0 + m)).abs() < 2.0, "{p:?}");
    assert_eq!(p.feasible, m > 0.0);
    assert!((p.propellant_kg - (2000.0 - p.landing_mass_kg)).abs() < 1e-9);
    assert!(p.in_domain);
    let far = predict_study(&s, &[2390.0, 79.0, 94.0]).unwrap();
    assert!(!far.feasible, "{far:?}");
}

#[test]
fn failed_samples_veto_their_neighbourhood_and_survive_persistence() {
    let cfg = quick_cfg();
    let d = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
    let failed_id = d
        .samples
        .iter()
        .find(|s| s.kind == mecomap_sampling::PointKind::Lhs)
        .unwrap()
        .id;
    let recs = records(&d, &[failed_id]);
    let (s, rep) = fit_study(&cfg, &d, &recs, &RbfParams::default()).unwrap();
    assert_eq!(rep.failed_design_points, 1);
    let f = &d.samples[failed_id];
    let at_failed = [f.velocity_m_s, f.fpa_deg, f.third];
    assert!(nearest_is_failed(&s, &at_failed));
    assert!(!predict_study(&s, &at_failed).unwrap().feasible);
    // Persistence keeps the veto and the values.
    let path = std::env::temp_dir().join(format!("mecomap-study-fit-{}.json", std::process::id()));
    s.save(&path).unwrap();
    let back = Surrogate::load(&path).unwrap();
    assert!(nearest_is_failed(&back, &at_failed));
    let x = [1700.0, 70.0, 35.0];
    assert_eq!(
        predict_study(&s, &x).unwrap().landing_mass_kg,
        predict_study(&back, &x).unwrap().landing_mass_kg
    );
}

#[test]
fn too_few_points_is_an_error() {
    let cfg = quick_cfg();
    let d = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
    let all: Vec<usize> = (0..d.samples.len()).collect();
    let recs = records(&d, &all);
    let e = fit_study(&cfg, &d, &recs, &RbfParams::default()).unwrap_err();
    assert!(e.to_string().contains("design points have a value"), "{e}");
}

/// Issue #20: the study fingerprint covers the model files a configuration names (an edited
/// aerodynamic table changes the study), and for the built-in models it is the fingerprint the
/// committed `results/paper` folders were made with, so `mecomap run configs/paper.toml`
/// resumes them instead of refusing.
#[test]
fn fingerprint_covers_model_files_and_matches_the_paper_folders() {
    use mecomap::study::run::study_fingerprint_of;
    use mecomap::study::StudyDesign;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let cfg = mecomap::config::Config::from_file(&root.join("configs/paper.toml")).unwrap();
    for strategy in [Strategy::Rtls, Strategy::Drl] {
        let design = StudyDesign::from_config(&cfg, strategy).unwrap();
        let fp = study_fingerprint_of(&cfg, strategy, &design.samples).unwrap();
        let meta = root
            .join("results/paper")
            .join(strategy.name())
            .join("study.json");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&meta).unwrap()).unwrap();
        assert_eq!(v["fingerprint"].as_str().unwrap(), fp, "{}", meta.display());
    }
    // a trimmed table named by the configuration: its bytes are part of the fingerprint
    let dir = std::env::temp_dir().join(format!("mecomap-fp-table-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let table = dir.join("trimmed.csv");
    std::fs::write(&table, "mach,alpha_deg,cl,cd\n0.5,0,0,0.5\n").unwrap();
    let mut c = cfg.clone();
    c.vehicle.aero.trimmed_table = table.to_string_lossy().into_owned();
    let design = StudyDesign::from_config(&c, Strategy::Drl).unwrap();
    let a = study_fingerprint_of(&c, Strategy::Drl, &design.samples).unwrap();
    std::fs::write(&table, "mach,alpha_deg,cl,cd\n0.5,0,0,0.6\n").unwrap();
    let b = study_fingerprint_of(&c, Strategy::Drl, &design.samples).unwrap();
    assert_ne!(a, b, "an edited table changes the fingerprint");
    std::fs::remove_file(&table).unwrap();
    let err = study_fingerprint_of(&c, Strategy::Drl, &design.samples).unwrap_err();
    assert!(format!("{err:#}").contains("trimmed_table"), "{err:#}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue #19 item 0: the study fit makes the isotropic surrogate and, from its optimum, the
/// one with a shape parameter per input; it reports both, keeps the anisotropic one only when
/// its LOOCV RMSE is lower, and the unprefixed figures and the saved model are the kept fit's.
#[test]
fn fit_reports_isotropic_and_anisotropic_shapes_and_keeps_the_better_loocv() {
    let mut cfg = quick_cfg();
    cfg.sampling.rtls.lhs_samples = 40;
    cfg.sampling.rtls.test_points = 10;
    let d = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
    let mut recs = records(&d, &[]);
    // A field much sharper in velocity than in the other inputs.
    for r in &mut recs {
        let z = (r.velocity_m_s - 1400.0) / 600.0;
        r.margin_kg = 200.0 * (5.0 * z).sin() + 0.5 * (r.fpa_deg - 70.0) + 0.1 * r.third;
    }
    let (s, rep) = fit_study(&cfg, &d, &recs, &RbfParams::default()).unwrap();
    let an_loocv = rep.anisotropic_loocv_rmse_kg.expect("anisotropic fit made");
    let an_test = rep.anisotropic_test_rmse_kg.unwrap();
    let scales = rep.anisotropic_input_scales.clone().unwrap();
    let eps = rep.anisotropic_epsilon.unwrap();
    assert_eq!(scales.len(), 3);
    assert_eq!(scales[0], 1.0);
    let per_input = rep.anisotropic_epsilon_per_input.clone().unwrap();
    for (e, s) in per_input.iter().zip(&scales) {
        assert!((e - eps * s).abs() <= 1e-12 * e.abs());
    }
    assert!(rep.isotropic_loocv_rmse_kg.is_finite() && rep.isotropic_test_rmse_kg.is_finite());
    let kept_aniso = an_loocv < rep.isotropic_loocv_rmse_kg;
    assert_eq!(
        rep.shape_kept,
        if kept_aniso {
            "anisotropic"
        } else {
            "isotropic"
        }
    );
    assert!(kept_aniso, "{rep:?}");
    assert_eq!(rep.loocv_rmse_kg, an_loocv);
    assert_eq!(rep.test_rmse_kg, an_test);
    assert_eq!(rep.epsilon, eps);
    assert_eq!(rep.input_scales, scales);
    assert_eq!(s.model().input_scales(), scales.as_slice());
    assert_eq!(s.model().validation().unwrap().rmse, an_test);
    // fit.json keeps its keys and adds both fits.
    let v = serde_json::to_value(&rep).unwrap();
    for k in [
        "epsilon",
        "loocv_rmse_kg",
        "test_rmse_kg",
        "test_max_error_kg",
        "condition_number",
        "nugget",
        "per_part_test_rmse_kg",
        "shape_kept",
        "input_scales",
        "isotropic_epsilon",
        "isotropic_loocv_rmse_kg",
        "isotropic_test_rmse_kg",
        "anisotropic_epsilon",
        "anisotropic_input_scales",
        "anisotropic_epsilon_per_input",
        "anisotropic_loocv_rmse_kg",
        "anisotropic_test_rmse_kg",
    ] {
        assert!(v.get(k).is_some(), "fit.json lacks `{k}`");
    }
    let summary = rep.shape_summary();
    assert!(summary.contains("isotropic:") && summary.contains("kept: anisotropic"));
    // A fixed ε is fitted isotropic only.
    let (s, rep) = fit_study(&cfg, &d, &recs, &RbfParams::fixed(2.0)).unwrap();
    assert!(rep.anisotropic_loocv_rmse_kg.is_none());
    assert_eq!(rep.shape_kept, "isotropic");
    assert!(s.model().is_isotropic());
    assert_eq!(rep.loocv_rmse_kg, rep.isotropic_loocv_rmse_kg);
}

/// The outlier pass's detection (#18): on a smooth field with a little solver-like noise, one
/// interior design sample moved 40 kg below its neighbours' optimum (a worse local optimum) is
/// flagged, first; the unperturbed field flags at most 2 of its 64 samples (a false flag costs
/// a few warm re-solves and keeps the better optimum, it changes no result). The surrogate's
/// own leave-one-out errors would mask it: its nearest neighbour's is as large. A test point
/// moved 40 kg off is flagged too (the detector covers every solved sample).
#[test]
fn loo_outliers_flag_a_sample_off_its_neighbours_optimum() {
    let mut cfg = quick_cfg();
    cfg.sampling.rtls.lhs_samples = 60;
    cfg.sampling.rtls.test_points = 6;
    let d = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
    let mut recs = records(&d, &[]);
    for r in &mut recs {
        // deterministic 0.2 kg "solver noise"
        r.margin_kg += 0.2 * ((r.id as f64) * 2.399).sin();
    }
    let clean = mecomap::study::fit::loo_outliers(&d, &recs, 3.0);
    assert!(clean.len() <= 2, "{clean:?}");
    // the LHS sample nearest the centre of the domain
    let centre = |x: f64, lo: f64, hi: f64| ((x - lo) / (hi - lo) - 0.5).powi(2);
    let bounds = d.domain.bounds().to_vec();
    let victim = d
        .samples
        .iter()
        .filter(|s| s.kind.is_design() && s.kind.as_str() == "lhs")
        .min_by(|a, b| {
            let da = centre(a.velocity_m_s, bounds[0].0, bounds[0].1)
                + centre(a.fpa_deg, bounds[1].0, bounds[1].1)
                + centre(a.third, bounds[2].0, bounds[2].1);
            let db = centre(b.velocity_m_s, bounds[0].0, bounds[0].1)
                + centre(b.fpa_deg, bounds[1].0, bounds[1].1)
                + centre(b.third, bounds[2].0, bounds[2].1);
            da.total_cmp(&db)
        })
        .unwrap()
        .id;
    recs[victim].margin_kg -= 40.0;
    let flagged = mecomap::study::fit::loo_outliers(&d, &recs, 3.0);
    // the surrogate's leave-one-out errors: a neighbour's is as large as the victim's
    let (s, _) = fit_study(&cfg, &d, &recs, &RbfParams::default()).unwrap();
    let loo = s.model().loo_errors_with_sigma().unwrap();
    let worst = loo.iter().map(|l| l.1.abs()).fold(0.0, f64::max);
    let fitted = mecomap::study::fit::fitted_records(&d, &recs);
    let at_victim = loo
        .iter()
        .find(|l| fitted[l.0].id == victim)
        .map(|l| l.1.abs())
        .unwrap();
    assert!(worst > 0.9 * at_victim, "{worst} vs {at_victim}");
    assert_eq!(flagged.first().map(|f| f.0), Some(victim), "{flagged:?}");
    assert!(flagged[0].1 < -20.0, "{flagged:?}");
    assert!(
        flagged.len() <= clean.len() + 1,
        "{flagged:?} against {clean:?}"
    );
    recs[victim].margin_kg += 40.0;
    let test = d
        .samples
        .iter()
        .filter(|s| !s.kind.is_design())
        .map(|s| s.id)
        .nth(2)
        .unwrap();
    recs[test].margin_kg -= 40.0;
    let flagged = mecomap::study::fit::loo_outliers(&d, &recs, 3.0);
    assert_eq!(flagged.first().map(|f| f.0), Some(test), "{flagged:?}");
}
