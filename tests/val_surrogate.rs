//! Validation of the Gaussian RBF surrogate (seed 001 §4.2 eqs. 6–7; SPEC §4) against
//! independent references written here: a dense Gaussian elimination with partial pivoting of
//! the interpolation system, brute-force leave-one-out refits, a fine scan of fixed ε on
//! held-out points, the interpolation property, and corrupted `surrogate.json` files.

use mecomap::surrogate::{
    rippa_loo_errors, validate, AnisotropicSearch, InputAxis, ModelSpec, OutputInfo,
    PolynomialTail, RbfModel, RbfParams, ShapeSelection, SolverKind, Surrogate, SurrogateError,
};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Study-like 3-D domain: velocity, flight-path angle, downrange at MECO.
fn spec() -> ModelSpec {
    ModelSpec::from_domain(
        vec![
            InputAxis::new("velocity_m_s", "m/s", 1400.0, 2400.0).unwrap(),
            InputAxis::new("fpa_deg", "deg", 10.0, 50.0).unwrap(),
            InputAxis::new("downrange_km", "km", 20.0, 80.0).unwrap(),
        ],
        OutputInfo::new("landing_mass_kg", "kg"),
    )
}

fn to_phys(spec: &ModelSpec, u: &[f64]) -> Vec<f64> {
    u.iter()
        .zip(&spec.inputs)
        .map(|(u, a)| a.lo + u * (a.hi - a.lo))
        .collect()
}

/// Latin-hypercube-like design in the unit cube (one point per stratum per axis), seeded.
fn lhs_unit(n: usize, d: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let mut cols: Vec<Vec<usize>> = (0..d)
        .map(|_| {
            let mut p: Vec<usize> = (0..n).collect();
            p.shuffle(rng);
            p
        })
        .collect();
    (0..n)
        .map(|i| {
            cols.iter_mut()
                .map(|c| (c[i] as f64 + rng.gen::<f64>()) / n as f64)
                .collect()
        })
        .collect()
}

fn uniform_unit(n: usize, d: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| (0..d).map(|_| rng.gen::<f64>()).collect())
        .collect()
}

/// Smooth, landing-mass-shaped analytic field in kg (polynomial / exp / sin mix).
fn field(spec: &ModelSpec, x: &[f64]) -> f64 {
    let u: Vec<f64> = x
        .iter()
        .zip(&spec.inputs)
        .map(|(v, a)| a.normalise(*v))
        .collect();
    5200.0 - 1500.0 * u[0] * u[0] - 600.0 * u[0] * u[2]
        + 400.0 * (-((u[1] - 0.4) / 0.35).powi(2)).exp()
        - 300.0 * u[2]
        + 150.0 * (2.0 * u[1] + u[0]).sin()
}

fn design(n: usize, seed: u64) -> (ModelSpec, Vec<Vec<f64>>, Vec<f64>) {
    let s = spec();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pts: Vec<Vec<f64>> = lhs_unit(n, 3, &mut rng)
        .iter()
        .map(|u| to_phys(&s, u))
        .collect();
    let vals = pts.iter().map(|p| field(&s, p)).collect();
    (s, pts, vals)
}

/// Dense Gaussian elimination with partial pivoting (textbook, Golub & Van Loan alg. 3.4.1).
fn gauss_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap();
        a.swap(k, p);
        b.swap(k, p);
        let (top, bottom) = a.split_at_mut(k + 1);
        let pivot_row = &top[k];
        let (b_top, b_bottom) = b.split_at_mut(k + 1);
        for (row, bi) in bottom.iter_mut().zip(b_bottom.iter_mut()) {
            let f = row[k] / pivot_row[k];
            for (x, p) in row[k..].iter_mut().zip(&pivot_row[k..]) {
                *x -= f * p;
            }
            *bi -= f * b_top[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    x
}

#[test]
fn val_fixed_shape_matches_dense_gaussian_elimination() {
    // Reference: A_ij = exp(−(ε‖z_i − z_j‖)²) on z = (x − lo)/(hi − lo) built here and solved by
    // Gaussian elimination (seed 001 eq. 7). Tolerance 1e-8 relative (max-norm) on the weights
    // and on predictions at fresh points; ε = 4 gives a condition number ~1e5.
    let (s, pts, vals) = design(60, 11);
    let eps = 4.0;
    let model = RbfModel::fit(&s, &pts, &vals, &RbfParams::fixed(eps)).unwrap();
    assert_eq!(model.fit_info().nugget, 0.0);
    assert_eq!(model.fit_info().solver, SolverKind::Cholesky);
    let z: Vec<Vec<f64>> = pts
        .iter()
        .map(|p| {
            p.iter()
                .zip(&s.inputs)
                .map(|(v, a)| (v - a.lo) / (a.hi - a.lo))
                .collect()
        })
        .collect();
    let phi = |a: &[f64], b: &[f64]| {
        let r2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        (-(eps * eps) * r2).exp()
    };
    let a: Vec<Vec<f64>> = z
        .iter()
        .map(|zi| z.iter().map(|zj| phi(zi, zj)).collect())
        .collect();
    let w_ref = gauss_solve(a, vals.clone());
    let wmax = w_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let dw = model
        .weights()
        .iter()
        .zip(&w_ref)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        dw <= 1e-8 * wmax,
        "weights differ by {dw:e} (max |w| {wmax:e})"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for u in uniform_unit(50, 3, &mut rng) {
        let x = to_phys(&s, &u);
        let f_ref: f64 = z.iter().zip(&w_ref).map(|(zi, w)| w * phi(&u, zi)).sum();
        let f = model.predict(&x).unwrap();
        assert!((f - f_ref).abs() <= 1e-8 * f_ref.abs(), "{f} vs {f_ref}");
    }
}

#[test]
fn val_rippa_equals_brute_force_refits() {
    // Reference: for each k, refit without sample k at the same ε and normalisation and take
    // y_k − f⁽ᵏ⁾(x_k) (Rippa 1999 eq. for e_k). Tolerance 1e-8 relative to max |e_k| on a
    // well-conditioned case (ε = 5, no tail; ε = 4 with a constant tail).
    let (s, pts, vals) = design(40, 21);
    for (eps, tail) in [(5.0, PolynomialTail::None), (4.0, PolynomialTail::Constant)] {
        let e = rippa_loo_errors(&s, &pts, &vals, eps, tail, 0.0).unwrap();
        let scale = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.0);
        let params = RbfParams {
            tail,
            ..RbfParams::fixed(eps)
        };
        for (k, ek) in e.iter().enumerate() {
            let (mut p, mut v) = (pts.clone(), vals.clone());
            let (xk, yk) = (p.remove(k), v.remove(k));
            let m = RbfModel::fit(&s, &p, &v, &params).unwrap();
            assert_eq!(m.fit_info().nugget, 0.0);
            let bf = yk - m.predict(&xk).unwrap();
            assert!(
                (bf - ek).abs() <= 1e-8 * scale,
                "{tail:?} k={k}: brute force {bf} vs Rippa {ek}"
            );
        }
    }
}

/// The study's design (SPEC §4, seed 001 §5): `n` LHS points plus the 2³ hypervertices.
fn design_with_vertices(n: usize, seed: u64) -> (ModelSpec, Vec<Vec<f64>>, Vec<f64>) {
    let (s, mut pts, mut vals) = design(n, seed);
    for c in 0..8usize {
        let u = [(c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64];
        let p = to_phys(&s, &u);
        vals.push(field(&s, &p));
        pts.push(p);
    }
    (s, pts, vals)
}

#[test]
fn val_loocv_shape_near_best_fixed_shape_on_held_out_points() {
    // Reference: a fine scan of fixed ε (0.02 decade over the default search range) of the
    // same model class as the LOOCV candidates (interpolants, no nugget, κ₁ ≤ 1e12), each
    // validated on 400 held-out uniform points of the analytic field. Design as in the study:
    // 100 LHS points + 8 vertices. Requirement (issue "Gaussian RBF surrogate"): held-out RMSE
    // of the LOOCV choice ≤ 1.5 × the scan's best, on each of three designs.
    for seed in [31u64, 32, 33] {
        let (s, pts, vals) = design_with_vertices(100, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 1000);
        let test: Vec<Vec<f64>> = uniform_unit(400, 3, &mut rng)
            .iter()
            .map(|u| to_phys(&s, u))
            .collect();
        let truth: Vec<f64> = test.iter().map(|p| field(&s, p)).collect();
        let model = RbfModel::fit(&s, &pts, &vals, &RbfParams::default()).unwrap();
        let info = model.fit_info();
        assert_eq!(info.shape_selection, ShapeSelection::Loocv);
        assert_eq!(info.nugget, 0.0);
        assert_eq!(
            info.loocv_scored_samples, 100,
            "the 8 vertices are not scored"
        );
        let chosen = validate(&model, &test, &truth).unwrap();
        let mut best = (f64::INFINITY, 0.0);
        let mut best_any = (f64::INFINITY, 0.0);
        for i in 0..=175 {
            let eps = 10f64.powf(-1.0 + 0.02 * i as f64);
            if let Ok(m) = RbfModel::fit(&s, &pts, &vals, &RbfParams::fixed(eps)) {
                let r = validate(&m, &test, &truth).unwrap().rmse;
                if m.fit_info().nugget == 0.0 && r < best.0 {
                    best = (r, eps);
                }
                if r < best_any.0 {
                    best_any = (r, eps);
                }
            }
        }
        eprintln!(
            "seed {seed}: LOOCV ε = {:.4}, LOOCV RMSE = {:.3} kg (max {:.2}), κ₁ = {:.2e}, \
             {} candidates ({} rejected); held-out RMSE = {:.3} kg, max = {:.2} kg, R² = {:.7}; \
             best interpolant ε = {:.4}: {:.3} kg (ratio {:.3}); best incl. nugget fits \
             ε = {:.4}: {:.3} kg",
            model.epsilon(),
            info.loocv_rmse,
            info.loocv_max_abs_error,
            info.condition_number,
            info.candidates_evaluated,
            info.candidates_rejected,
            chosen.rmse,
            chosen.max_abs_error,
            chosen.r_squared.unwrap(),
            best.1,
            best.0,
            chosen.rmse / best.0,
            best_any.1,
            best_any.0
        );
        assert!(
            chosen.rmse <= 1.5 * best.0,
            "seed {seed}: LOOCV held-out RMSE {} > 1.5 × best {} (ε = {})",
            chosen.rmse,
            best.0,
            best.1
        );
        // Sanity: the field spans ~2000 kg; the surrogate must explain almost all of it.
        assert!(chosen.r_squared.unwrap() > 0.999);
    }
}

#[test]
fn val_model_interpolates_its_samples() {
    // Interpolation property of eq. 6–7: f(x_i) = y_i. Without a nugget the residual is round-
    // off only: tolerance 1e-9 × max |y| (κ₁ ≤ 1e12 by construction, backward-stable Cholesky).
    let (s, pts, vals) = design(100, 41);
    let model = RbfModel::fit(&s, &pts, &vals, &RbfParams::default()).unwrap();
    assert_eq!(model.fit_info().nugget, 0.0);
    let ymax = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = pts
        .iter()
        .zip(&vals)
        .map(|(p, y)| (model.predict(p).unwrap() - y).abs())
        .fold(0.0f64, f64::max);
    eprintln!("interpolation residual (no nugget): {worst:e} kg");
    assert!(worst <= 1e-9 * ymax, "residual {worst:e}");

    // With a nugget λ (forced by near-duplicate samples and a tiny ε), (A + λI) w = y gives
    // y_i − f(x_i) = λ w_i exactly. The weights are then large and cancel in f, so the identity
    // holds to the evaluation round-off: tolerance 1e-13 × Σ|w_j| (≈ 50 × the 2e-15 relative
    // accuracy of the kernel evaluation times the sum of the terms).
    let mut p2 = pts[..30].to_vec();
    let mut near = p2[0].clone();
    near[0] += 1e-7;
    p2.push(near);
    let v2: Vec<f64> = p2.iter().map(|p| field(&s, p)).collect();
    let m2 = RbfModel::fit(&s, &p2, &v2, &RbfParams::fixed(0.3)).unwrap();
    let lambda = m2.fit_info().nugget;
    assert!(lambda > 0.0 && lambda <= 1e-6, "nugget {lambda:e}");
    let sum_w: f64 = m2.weights().iter().map(|w| w.abs()).sum();
    let mut worst_rel = 0.0f64;
    for (i, (p, y)) in p2.iter().zip(&v2).enumerate() {
        let r = y - m2.predict(p).unwrap();
        let expect = lambda * m2.weights()[i];
        assert!(
            (r - expect).abs() <= 1e-13 * sum_w,
            "sample {i}: residual {r:e} vs λ w_i {expect:e} (Σ|w| = {sum_w:e})"
        );
        worst_rel = worst_rel.max((r - expect).abs() / sum_w);
    }
    eprintln!("nugget λ = {lambda:e}, Σ|w| = {sum_w:e}, worst |r − λw|/Σ|w| = {worst_rel:e}");
}

fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mecomap-val-surrogate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn expect_invalid(path: &std::path::Path, text: &str, needle: &str) {
    std::fs::write(path, text).unwrap();
    match Surrogate::load(path) {
        Err(SurrogateError::InvalidFile { path: p, reason }) => {
            let msg = SurrogateError::InvalidFile {
                path: p.clone(),
                reason: reason.clone(),
            }
            .to_string();
            assert!(
                p.contains(path.file_name().unwrap().to_str().unwrap()),
                "{msg}"
            );
            assert!(reason.contains(needle), "expected `{needle}` in: {msg}");
            eprintln!("{msg}");
        }
        other => panic!("expected InvalidFile containing `{needle}`, got {other:?}"),
    }
}

#[test]
fn val_load_rejects_corrupted_surrogate_json() {
    // Reference: hand-corrupted copies of a valid schema-v1 file; each must fail with an error
    // that names the file and the defect (the reasons checked are this module's messages and
    // serde_json's).
    let (s, pts, vals) = design(20, 51);
    let mut model = RbfModel::fit(&s, &pts, &vals, &RbfParams::fixed(3.0)).unwrap();
    let metrics = validate(&model, &pts[..5], &vals[..5]).unwrap();
    model.set_validation(Some(metrics));
    let good = temp_path("surrogate.json");
    Surrogate::new(model.clone()).save(&good).unwrap();
    let loaded = Surrogate::load(&good).unwrap();
    assert_eq!(loaded.model(), &model, "round trip must be exact");
    let text = std::fs::read_to_string(&good).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let bad = temp_path("bad.json");
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = json.clone();
        f(&mut v);
        serde_json::to_string_pretty(&v).unwrap()
    };

    expect_invalid(&bad, &text[..text.len() / 2], "truncated");
    expect_invalid(&bad, "", "truncated");
    expect_invalid(
        &bad,
        &text.replacen("\"epsilon\": 3.0", "\"epsilon\": NaN", 1),
        "malformed",
    );
    expect_invalid(
        &bad,
        &edit(&|v| v["model"]["weights"][3] = serde_json::Value::Null),
        "at `model.weights[3]`: invalid type: null",
    );
    expect_invalid(
        &bad,
        &edit(&|v| {
            v["model"]["weights"].as_array_mut().unwrap().pop();
        }),
        "19 weights for 20 centres",
    );
    expect_invalid(
        &bad,
        &edit(&|v| {
            v["model"]["centres_normalised"][7]
                .as_array_mut()
                .unwrap()
                .pop();
        }),
        "centres[7] has 2 coordinates, expected 3",
    );
    expect_invalid(
        &bad,
        &edit(&|v| v["schema_version"] = 7.into()),
        "unknown schema_version 7",
    );
    expect_invalid(
        &bad,
        &edit(&|v| {
            v["model"].as_object_mut().unwrap().remove("epsilon");
        }),
        "at `model`: missing field `epsilon`",
    );
    expect_invalid(
        &bad,
        &edit(&|v| {
            v.as_object_mut().unwrap().remove("schema_version");
        }),
        "missing field `schema_version`",
    );
    expect_invalid(
        &bad,
        &edit(&|v| v["model"]["inputs"][1]["hi"] = 5.0.into()),
        "lo = 10, hi = 5",
    );
    expect_invalid(
        &bad,
        &edit(&|v| v["model"]["epsilon"] = (-1.0).into()),
        "epsilon",
    );
    expect_invalid(
        &bad,
        &edit(&|v| v["model"]["polynomial_coefficients"] = serde_json::json!([1.0])),
        "polynomial coefficients",
    );
    expect_invalid(
        &bad,
        &edit(&|v| v["model"]["validation"]["rmse"] = (-2.0).into()),
        "validation: rmse",
    );
    expect_invalid(
        &bad,
        &edit(&|v| v["model"]["extra"] = 1.into()),
        "unknown field `extra`",
    );
    expect_invalid(&bad, "[1, 2]", "not a JSON object");

    let missing = temp_path("does-not-exist.json");
    match Surrogate::load(&missing) {
        Err(e @ SurrogateError::Io { .. }) => assert!(e.to_string().contains("does-not-exist")),
        other => panic!("expected Io error, got {other:?}"),
    }
    std::fs::remove_dir_all(good.parent().unwrap()).ok();
}

/// 2-D unit domain for the anisotropic tests.
fn spec2() -> ModelSpec {
    ModelSpec::from_domain(
        vec![
            InputAxis::new("x1", "-", 0.0, 1.0).unwrap(),
            InputAxis::new("x2", "-", 0.0, 1.0).unwrap(),
        ],
        OutputInfo::new("f", "-"),
    )
}

/// An analytic anisotropic function: oscillating in x₁, nearly linear in x₂.
fn aniso_field(p: &[f64]) -> f64 {
    (6.0 * p[0]).sin() + 0.1 * p[1]
}

/// Points and their values.
type Set = (Vec<Vec<f64>>, Vec<f64>);

/// Seeded design: `n` LHS points plus the 4 corners, and 500 held-out uniform points.
fn aniso_design(n: usize, seed: u64) -> (Set, Set) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pts = lhs_unit(n, 2, &mut rng);
    pts.extend([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]].map(|c| c.to_vec()));
    let vals = pts.iter().map(|p| aniso_field(p)).collect();
    let test = uniform_unit(500, 2, &mut rng);
    let truth = test.iter().map(|p| aniso_field(p)).collect();
    ((pts, vals), (test, truth))
}

/// Independent evaluation of the anisotropic Gaussian RBF from the model's public parts:
/// `Σ_i w_i exp(−ε² Σ_a (s_a (z_a − z_ia))²)` (no tail), library `exp`.
fn hand_eval(m: &RbfModel, x: &[f64]) -> f64 {
    let z: Vec<f64> = x
        .iter()
        .zip(m.inputs())
        .map(|(v, a)| a.normalise(*v))
        .collect();
    (0..m.n_centres())
        .map(|i| {
            let r2: f64 = z
                .iter()
                .zip(m.centre_normalised(i))
                .zip(m.input_scales())
                .map(|((a, b), s)| (s * (a - b)).powi(2))
                .sum();
            m.weights()[i] * (-(m.epsilon() * m.epsilon()) * r2).exp()
        })
        .sum()
}

#[test]
fn val_anisotropic_shape_beats_isotropic_on_anisotropic_function() {
    // f(x) = sin(6 x₁) + 0.1 x₂ on [0, 1]²: the isotropic ε must resolve the oscillation in
    // x₁ and therefore interpolates the almost linear x₂ direction with needlessly narrow
    // kernels; one ε per input does not have to. Reference: the analytic function on 500
    // held-out uniform points. Requirement: held-out RMSE of the anisotropic LOOCV fit at most
    // 1/3 of the isotropic one on each of three seeded designs (60 LHS points + 4 corners).
    for seed in [51u64, 52, 53] {
        let s = spec2();
        let ((pts, vals), (test, truth)) = aniso_design(60, seed);
        let params = RbfParams::default();
        let iso = RbfModel::fit(&s, &pts, &vals, &params).unwrap();
        let an = RbfModel::fit_anisotropic(
            &s,
            &pts,
            &vals,
            &params,
            iso.epsilon(),
            &AnisotropicSearch::default(),
        )
        .unwrap();
        let ri = validate(&iso, &test, &truth).unwrap().rmse;
        let ra = validate(&an, &test, &truth).unwrap().rmse;
        eprintln!(
            "seed {seed}: isotropic ε = {:.3}, LOOCV {:.3e}, held-out {ri:.3e}; anisotropic \
             ε = {:.3}, scales {:?}, LOOCV {:.3e}, held-out {ra:.3e} (ratio {:.3}), {} \
             candidates ({} rejected), κ₁ = {:.2e}",
            iso.epsilon(),
            iso.fit_info().loocv_rmse,
            an.epsilon(),
            an.input_scales(),
            an.fit_info().loocv_rmse,
            ra / ri,
            an.fit_info().candidates_evaluated,
            an.fit_info().candidates_rejected,
            an.fit_info().condition_number,
        );
        assert_eq!(
            an.fit_info().shape_selection,
            ShapeSelection::LoocvAnisotropic
        );
        assert!(an.fit_info().loocv_rmse < iso.fit_info().loocv_rmse);
        assert!(an.fit_info().condition_number <= params.max_condition);
        assert_eq!(an.input_scales()[0], 1.0);
        assert!(an.input_scales()[1] < 1.0, "x₂ gets the flatter kernel");
        assert!(3.0 * ra <= ri, "seed {seed}: {ra:e} vs isotropic {ri:e}");
        // The model evaluates the kernel of its parts: fast path vs an independent sum, to
        // 1e-12 × Σ|w| (2e-15 relative accuracy of the fast exp, summed over the terms).
        let sum_w: f64 = an.weights().iter().map(|w| w.abs()).sum();
        for p in test.iter().take(50) {
            let (fast, slow) = (an.predict(p).unwrap(), hand_eval(&an, p));
            assert!((fast - slow).abs() <= 1e-12 * sum_w, "{fast} vs {slow}");
        }
    }
}

#[test]
fn val_unit_input_scales_reproduce_isotropic_model_exactly() {
    // s = 1: `fit_scaled` with unit scales gives the isotropic model, bit for bit (same
    // weights, same ε, same predictions), for LOOCV and fixed ε, with and without a tail.
    let s = spec2();
    let ((pts, vals), (test, _)) = aniso_design(40, 61);
    for params in [
        RbfParams::default(),
        RbfParams::fixed(2.5),
        RbfParams {
            tail: PolynomialTail::Linear,
            ..RbfParams::default()
        },
    ] {
        let iso = RbfModel::fit(&s, &pts, &vals, &params).unwrap();
        let one = RbfModel::fit_scaled(&s, &pts, &vals, &params, &[1.0, 1.0]).unwrap();
        assert_eq!(one, iso);
        assert!(one.is_isotropic());
        for p in &test {
            assert_eq!(
                one.predict(p).unwrap().to_bits(),
                iso.predict(p).unwrap().to_bits()
            );
        }
    }
    // Independent check of the scaled kernel: scales (1, s₂) equal the isotropic kernel on the
    // x₂ axis stretched by s₂ (normalisation bounds [0, 1/s₂]); same fixed ε, tolerance
    // 1e-9 (rounding of the two normalisations through a system with κ₁ ≤ 1e12).
    let s2 = 0.3;
    let stretched = ModelSpec::from_domain(
        vec![
            InputAxis::new("x1", "-", 0.0, 1.0).unwrap(),
            InputAxis::new("x2", "-", 0.0, 1.0 / s2).unwrap(),
        ],
        OutputInfo::new("f", "-"),
    );
    let params = RbfParams::fixed(3.0);
    let scaled = RbfModel::fit_scaled(&s, &pts, &vals, &params, &[1.0, s2]).unwrap();
    let reference = RbfModel::fit(&stretched, &pts, &vals, &params).unwrap();
    assert_eq!(scaled.fit_info().nugget, 0.0);
    assert_eq!(reference.fit_info().nugget, 0.0);
    for p in &test {
        let (a, b) = (scaled.predict(p).unwrap(), reference.predict(p).unwrap());
        assert!((a - b).abs() <= 1e-9, "{a} vs {b}");
    }
    assert!(RbfModel::fit_scaled(&s, &pts, &vals, &params, &[1.0, 0.0]).is_err());
    assert!(RbfModel::fit_scaled(&s, &pts, &vals, &params, &[1.0]).is_err());
}

#[test]
fn val_input_scales_round_trip_through_surrogate_json() {
    // Reference: the in-memory model. `input_scales` is written for an anisotropic model and
    // read back exactly (model equality, bit-identical predictions); it is absent for an
    // isotropic one; wrong lengths and non-positive scales are refused with the field named.
    let s = spec2();
    let ((pts, vals), (test, _)) = aniso_design(40, 71);
    let params = RbfParams::default();
    let iso = RbfModel::fit(&s, &pts, &vals, &params).unwrap();
    let an = RbfModel::fit_anisotropic(
        &s,
        &pts,
        &vals,
        &params,
        iso.epsilon(),
        &AnisotropicSearch::default(),
    )
    .unwrap();
    assert!(!an.is_isotropic());
    let json = Surrogate::new(an.clone()).to_json();
    assert!(json.contains("\"input_scales\""));
    assert!(!Surrogate::new(iso).to_json().contains("input_scales"));
    let back = Surrogate::from_json_str(&json, "mem").unwrap();
    assert_eq!(back.model(), &an);
    for p in &test {
        assert_eq!(
            back.model().predict(p).unwrap().to_bits(),
            an.predict(p).unwrap().to_bits()
        );
    }
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["model"]["input_scales"] = serde_json::json!([1.0]);
    let e = Surrogate::from_json_str(&v.to_string(), "x.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.json") && e.contains("input scales"), "{e}");
    v["model"]["input_scales"] = serde_json::json!([1.0, -2.0]);
    let e = Surrogate::from_json_str(&v.to_string(), "x.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("input scale 1"), "{e}");
}

#[test]
fn val_surrogate_json_without_input_scales_loads_isotropic() {
    // A surrogate file written before the per-input shape parameters (the paper surrogates with
    // their `input_scales` lines removed) loads as an isotropic model, predicts the isotropic
    // Gaussian sum of its stored parts (independent evaluation, tolerance 1e-12 × Σ|w|), and is
    // written back byte for byte.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("mecomap-iso-json-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for study in ["rtls", "drl"] {
        let src = root
            .join("results/paper")
            .join(study)
            .join("surrogate.json");
        let text = strip_input_scales(&std::fs::read_to_string(&src).unwrap());
        assert!(!text.contains("\"input_scales\""), "{}", src.display());
        let path = dir.join(format!("{study}.json"));
        std::fs::write(&path, &text).unwrap();
        let s = Surrogate::load(&path).unwrap();
        let m = s.model();
        assert!(m.is_isotropic());
        assert_eq!(m.input_scales(), vec![1.0; m.dims()].as_slice());
        let sum_w: f64 = m.weights().iter().map(|w| w.abs()).sum();
        for i in (0..m.n_centres()).step_by(7) {
            let mut x = m.centre(i);
            x[0] += 0.01 * (m.inputs()[0].hi - m.inputs()[0].lo);
            let (fast, slow) = (m.predict(&x).unwrap(), hand_eval(m, &x));
            assert!((fast - slow).abs() <= 1e-12 * sum_w, "{fast} vs {slow}");
        }
        assert_eq!(s.to_json(), text, "{} rewritten", path.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `text` (pretty-printed surrogate JSON) without its `"input_scales": [ … ],` entries.
fn strip_input_scales(text: &str) -> String {
    let mut out = Vec::new();
    let mut skipping = false;
    for line in text.trim_end().lines() {
        if line.trim_start().starts_with("\"input_scales\"") {
            skipping = !line.trim_end().ends_with("],");
            continue;
        }
        if skipping {
            skipping = !line.trim().starts_with(']');
            continue;
        }
        out.push(line);
    }
    out.join("\n")
}

/// The leave-one-out identity (Dubrule, *Math. Geology* 15, 1983): the kriging variance of the
/// model fitted without sample `k`, at `z_k`, is `1 / (M⁻¹)_kk` of the full model, and Rippa's
/// error is `e_k = c_k / (M⁻¹)_kk`; so `v₋ₖ(x_k) = e_k / c_k` with `e_k = y_k − f₋ₖ(x_k)` from
/// a brute-force refit. Checked with and without a linear tail at a fixed ε (no nugget), to
/// 1e-6 relative (κ ≈ 1e8 here: the difference `1 − aᵀa` loses about 8 digits).
#[test]
fn val_kriging_variance_at_a_left_out_sample_is_rippas_ratio() {
    let (s, pts, vals) = design(30, 91);
    for tail in [PolynomialTail::None, PolynomialTail::Linear] {
        let params = RbfParams {
            tail,
            ..RbfParams::fixed(2.5)
        };
        let full = RbfModel::fit(&s, &pts, &vals, &params).unwrap();
        assert_eq!(full.fit_info().nugget, 0.0);
        for k in [0, 7, 19, 29] {
            let mut p = pts.clone();
            let mut v = vals.clone();
            let xk = p.remove(k);
            let yk = v.remove(k);
            let reduced = RbfModel::fit(&s, &p, &v, &params).unwrap();
            let e = yk - reduced.predict(&xk).unwrap();
            let expected = e / full.weights()[k];
            let got = reduced
                .sigma_evaluator()
                .unwrap()
                .kriging_variance(&xk)
                .unwrap();
            assert!(
                (got - expected).abs() <= 1e-6 * expected.abs(),
                "{tail:?}, sample {k}: v = {got:e}, e/c = {expected:e}"
            );
            // At a sample of its own fit the variance vanishes.
            let at_sample = full
                .sigma_evaluator()
                .unwrap()
                .kriging_variance(&xk)
                .unwrap();
            assert!(at_sample <= 1e-6, "{at_sample:e}");
        }
    }
}

/// σ on a field with solver-like noise: a smooth landing-mass field plus seeded errors of
/// 0.5 kg in one half of the domain and 0.05 kg in the other (optimal-control answers are
/// noisier in some regions than others). On 200 held-out points the fraction of errors within
/// 2σ must be ≥ 0.9 (0.954 for a calibrated Gaussian σ; 0.9 leaves the sampling spread of 200
/// points, ±0.015, and the non-Gaussian noise) and the mean 2σ at most 3 × the RMSE (not
/// merely wide); σ grows away from the samples; σ survives `surrogate.json` bit for bit.
#[test]
fn val_sigma_is_calibrated_on_held_out_points_and_follows_the_noise() {
    let s = spec();
    let mut rng = ChaCha8Rng::seed_from_u64(2027);
    let noise = |u: &[f64], rng: &mut ChaCha8Rng| {
        let level = if u[2] < 0.5 { 0.5 } else { 0.05 };
        level * (rng.gen::<f64>() + rng.gen::<f64>() + rng.gen::<f64>() - 1.5) * 2.0
    };
    let mut pts = Vec::new();
    let mut vals = Vec::new();
    for u in lhs_unit(120, 3, &mut rng) {
        let x = to_phys(&s, &u);
        vals.push(field(&s, &x) + noise(&u, &mut rng));
        pts.push(x);
    }
    let model = RbfModel::fit(&s, &pts, &vals, &RbfParams::default()).unwrap();
    let mut test = Vec::new();
    let mut truth = Vec::new();
    for u in uniform_unit(200, 3, &mut rng) {
        let u: Vec<f64> = u.iter().map(|v| 0.05 + 0.9 * v).collect();
        let x = to_phys(&s, &u);
        truth.push(field(&s, &x) + noise(&u, &mut rng));
        test.push(x);
    }
    let m = validate(&model, &test, &truth).unwrap();
    let within = m.within_2_sigma.unwrap();
    let mean_2s = 2.0 * m.mean_sigma.unwrap();
    assert!(within >= 0.9, "{m:?}");
    assert!(mean_2s <= 3.0 * m.rmse, "{m:?}");
    let mut ev = model.sigma_evaluator().unwrap();
    // Outside the box, half a side beyond a corner, σ exceeds its mean over the test points.
    let far = to_phys(&s, &[1.5, 1.5, 1.5]);
    assert!(ev.predict(&far).unwrap().1 > m.mean_sigma.unwrap(), "{m:?}");
    let back = Surrogate::from_json_str(&Surrogate::new(model.clone()).to_json(), "m").unwrap();
    let mut ev2 = back.model().sigma_evaluator().unwrap();
    for x in test.iter().take(20) {
        assert_eq!(
            ev.predict(x).unwrap().1.to_bits(),
            ev2.predict(x).unwrap().1.to_bits()
        );
    }
}
