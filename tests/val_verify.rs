//! Validation of the re-propagation verification (`mecomap::verify`).
//!
//! The problems are built on the recovery phase models ([`RecoveryPhase`]) with the
//! aerodynamics off (a point mass in the rotating Earth frame under spherical gravity, plus
//! thrust): a 300 s ballistic arc from the nominal DRL MECO state (85 km, 1900 m/s, FPA 50°)
//! followed by a 30 s retrograde burn of fixed duration. With fixed durations and the initial
//! state fixed, the optimum of "maximise the final mass" is the minimum throttle, and the
//! collocated states are the Hermite–Simpson solution of that initial-value problem: the
//! references are the order of the scheme (Hermite–Simpson = Lobatto IIIA, local error O(h⁵);
//! Betts 2010, *Practical Methods for Optimal Control*, §4.5) and an exact trajectory
//! computed with the Dormand–Prince integrator at tight tolerances.

use std::sync::{Arc, OnceLock};

use mecomap::config::{Config, Strategy};
use mecomap::dynamics::{RecoveryDynamics, NX};
use mecomap::integrators::dopri45::{Dopri45, Dopri45Settings};
use mecomap::integrators::FnSystem;
use mecomap::meco::MecoInputs;
use mecomap::nlp::{SqpSettings, Status};
use mecomap::ocp::{
    self, EventVar, LinearEvent, Ocp, OcpGuess, OcpSolution, Phase, PhaseGuess, PhaseSolution,
    Scaling,
};
use mecomap::recovery::{AttitudeMode, RecoveryPhase};
use mecomap::table::{Column, Table};
use mecomap::verify::{
    trajectory_table, verify_solution, VerifyError, VerifySettings, TRAJECTORY_COLUMNS,
};

const BALLISTIC_S: f64 = 300.0;
const BURN_S: f64 = 30.0;

/// Dynamics without aerodynamics, and the nominal DRL MECO state.
fn setup() -> (Config, Arc<RecoveryDynamics>, [f64; NX]) {
    let cfg = Config::default();
    let dynm = Arc::new(RecoveryDynamics::new(&cfg, None));
    let inputs = MecoInputs {
        strategy: Strategy::Drl,
        velocity_m_s: 1900.0,
        fpa_deg: 50.0,
        third: 85.0,
    };
    let (r, v) = inputs.ecef(&cfg, &dynm.earth).unwrap();
    (cfg, dynm, [r[0], r[1], r[2], v[0], v[1], v[2], 2000.0])
}

fn phase_models(dynm: &Arc<RecoveryDynamics>) -> Vec<RecoveryPhase> {
    vec![
        RecoveryPhase::new(dynm.clone(), false, AttitudeMode::BaseFirst, None),
        RecoveryPhase::new(dynm.clone(), true, AttitudeMode::BaseFirst, None),
    ]
}

/// Dense reference propagation of a base-first phase under throttle law `tau(t)`.
fn reference(
    dynm: &RecoveryDynamics,
    burning: bool,
    x0: &[f64],
    t0: f64,
    t1: f64,
    tau: &dyn Fn(f64) -> f64,
) -> mecomap::integrators::Solution {
    let sys = FnSystem::new(NX, |t: f64, x: &[f64], dx: &mut [f64]| {
        let xs: [f64; NX] = x.try_into().unwrap();
        let n = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt();
        let u = [-x[3] / n, -x[4] / n, -x[5] / n];
        dx.copy_from_slice(&dynm.derivative(&xs, &u, tau(t), burning));
    });
    let solver = Dopri45::new(Dopri45Settings::with_tolerances(1e-13, 1e-9)).unwrap();
    let s = solver.integrate(&sys, t0, x0, t1).unwrap();
    assert!(s.status.is_success());
    s
}

/// The two-phase problem (ballistic arc, retrograde burn at free throttle) with `n` segments
/// per phase, fixed durations, solved from an exact propagation at τ = 0.75.
fn solve_two_phase(n: usize) -> OcpSolution {
    let (cfg, dynm, x0) = setup();
    let models = phase_models(&dynm);
    let mut scaling: Vec<Scaling> = (0..3).map(|i| Scaling::new(x0[i], 1e5)).collect();
    scaling.extend((0..3).map(|_| Scaling::new(0.0, 1e3)));
    scaling.push(Scaling::new(x0[6], 1e3));
    let p = &cfg.vehicle.engine;
    let mut phases = Vec::new();
    let mut guesses = Vec::new();
    let mut xs = x0.to_vec();
    let mut t0 = 0.0;
    for (k, (rp, dur)) in models.iter().zip([BALLISTIC_S, BURN_S]).enumerate() {
        let mut ph = Phase::new(format!("phase {k}"), Arc::new(rp.clone()), n)
            .with_state_scaling(scaling.clone());
        ph.duration_lower = dur;
        ph.duration_upper = dur;
        ph.duration_scaling = Scaling::new(0.0, dur);
        let (lo, hi, sc) = rp.path_bounds();
        ph.path_lower = lo;
        ph.path_upper = hi;
        ph.path_scale = sc;
        if rp.burning {
            ph.control_lower = vec![p.throttle_min];
            ph.control_upper = vec![p.throttle_max];
        }
        if k == 0 {
            ph = ph.with_initial_state(&x0);
        }
        phases.push(ph);
        let s = reference(&dynm, rp.burning, &xs, t0, t0 + dur, &|_| 0.75);
        let tau: Vec<f64> = (0..=2 * n).map(|j| j as f64 / (2 * n) as f64).collect();
        let states: Vec<Vec<f64>> = tau.iter().map(|f| s.eval(t0 + f * dur).unwrap()).collect();
        let controls = vec![if rp.burning { vec![0.75] } else { vec![] }; tau.len()];
        xs = s.x_final().to_vec();
        t0 += dur;
        guesses.push(PhaseGuess {
            duration: dur,
            tau,
            states,
            controls,
        });
    }
    let problem = Ocp {
        phases,
        parameters: vec![],
        events: vec![],
        objective: Arc::new(LinearEvent {
            terms: vec![(EventVar::FinalState { phase: 1, index: 6 }, -1.0)],
            constant: 0.0,
        }),
        objective_scale: 1000.0,
    };
    let guess = OcpGuess {
        phases: guesses,
        parameters: vec![],
        multipliers: None,
    };
    let sol = ocp::solve(&problem, &guess, &SqpSettings::default()).unwrap();
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    sol
}

/// Solutions at 4 and 8 segments per phase (solved once for all tests).
fn solutions() -> &'static (OcpSolution, OcpSolution) {
    static S: OnceLock<(OcpSolution, OcpSolution)> = OnceLock::new();
    S.get_or_init(|| (solve_two_phase(4), solve_two_phase(8)))
}

/// Tight integrator tolerances for the convergence study (the defects at 8 segments are
/// millimetres; the integration error must be far below).
fn tight() -> VerifySettings {
    VerifySettings {
        rtol: 1e-13,
        atol_position_m: 1e-7,
        atol_velocity_m_s: 1e-10,
        atol_mass_kg: 1e-10,
        ..VerifySettings::default()
    }
}

/// (a) Defects of a Hermite–Simpson solution are small and shrink at the order of the scheme.
/// Reference: the local error of Hermite–Simpson is O(h⁵) (Betts 2010, §4.5), so halving h
/// divides the largest segment defect by ~32; the test requires ≥ 8 (4th order with margin)
/// for the position and velocity defects, a position defect below 1 m at 8 segments, and a
/// mass defect below 1e-6 kg (the mass rate is constant at the constant optimal throttle, which
/// Hermite–Simpson integrates exactly). The end state of the solution also converges to the
/// exact (Dormand–Prince, rtol 1e-13) trajectory at ≥ 8 per halving (global error O(h⁴)).
#[test]
fn val_defects_shrink_with_segments() {
    let (s4, s8) = solutions();
    let (_, dynm, x0) = setup();
    let models = phase_models(&dynm);
    let v4 = verify_solution(&models, s4, &tight()).unwrap();
    let v8 = verify_solution(&models, s8, &tight()).unwrap();
    assert!(v4.complete() && v8.complete(), "{:?}", v8.failures);
    assert_eq!(v8.segments, 16);
    let (d4, d8) = (v4.max_defects, v8.max_defects);
    let rp = d4.position_m / d8.position_m;
    let rv = d4.velocity_m_s / d8.velocity_m_s;
    // global error against the exact trajectory at the optimal (minimum) throttle
    let tmin = Config::default().vehicle.engine.throttle_min;
    let a = reference(&dynm, false, &x0, 0.0, BALLISTIC_S, &|_| 0.0);
    let b = reference(
        &dynm,
        true,
        a.x_final(),
        BALLISTIC_S,
        BALLISTIC_S + BURN_S,
        &|_| tmin,
    );
    let xe = b.x_final();
    let gerr = |s: &OcpSolution| {
        let xf = s.phases[1].final_state();
        ((xf[0] - xe[0]).powi(2) + (xf[1] - xe[1]).powi(2) + (xf[2] - xe[2]).powi(2)).sqrt()
    };
    let (g4, g8) = (gerr(s4), gerr(s8));
    eprintln!(
        "verify convergence: defects N=4 {d4:?}, N=8 {d8:?}; ratios position {rp:.1}, velocity \
         {rv:.1}; per phase N=8 {:?}; global end-position error {g4:.3e} -> {g8:.3e} m (ratio \
         {:.1}); heat load {:.1} J/m2",
        v8.phases.iter().map(|p| p.max_defects).collect::<Vec<_>>(),
        g4 / g8,
        v8.heat_load_j_m2
    );
    assert!(d8.position_m < 1.0, "{d8:?}");
    assert!(d8.position_m > 0.0);
    assert!(rp >= 8.0, "position defect ratio {rp}");
    assert!(rv >= 8.0, "velocity defect ratio {rv}");
    assert!(d4.mass_kg < 1e-6 && d8.mass_kg < 1e-6, "{d4:?} {d8:?}");
    assert!(g4 / g8 >= 8.0, "global error ratio {}", g4 / g8);
    // the defects of the per-phase report add up to the overall maximum
    let worst = v8
        .phases
        .iter()
        .map(|p| p.max_defects.position_m)
        .fold(0.0, f64::max);
    assert_eq!(worst, d8.position_m);
}

/// (b) A node shifted by 100 m (position, along x) appears as a 100 m defect in the segment
/// that ends there (within 0.5 m: the shift plus the ≤ 1 m collocation defect) and in the one
/// that starts there (within 2 m: the shifted start propagates nearly rigidly over one
/// 37.5 s segment, gravity-gradient and Coriolis changes are ~1e-4 per m over that time),
/// while the other segments keep their sub-metre defects.
#[test]
fn val_corrupted_node_shows_up() {
    let (_, s8) = solutions();
    let (_, dynm, _) = setup();
    let models = phase_models(&dynm);
    let mut bad = s8.clone();
    let k = 3; // node k + 1 = 4 of phase 0 (collocation point 8), between segments 3 and 4
    bad.phases[0].states[2 * k + 2][0] += 100.0;
    let v = verify_solution(&models, &bad, &VerifySettings::default()).unwrap();
    let segs = &v.phases[0].segments;
    eprintln!(
        "corrupted node: defects {:?}",
        segs.iter()
            .map(|s| s.defects.position_m)
            .collect::<Vec<_>>()
    );
    assert!((segs[k].defects.position_m - 100.0).abs() < 0.5);
    assert!((segs[k + 1].defects.position_m - 100.0).abs() < 2.0);
    for s in segs.iter().filter(|s| s.segment != k && s.segment != k + 1) {
        assert!(
            s.defects.position_m < 1.0,
            "segment {}: {:?}",
            s.segment,
            s.defects
        );
    }
    assert!((v.max_defects.position_m - 100.0).abs() < 2.0);
    assert!(v.phases[1].max_defects.position_m < 1.0);
}

/// Quadratic Lagrange control of a segment through (a, m, b) at s = 0, ½, 1 (written here
/// independently of the library's interpolant).
fn quad(a: f64, m: f64, b: f64, s: f64) -> f64 {
    a * (1.0 - s) * (1.0 - 2.0 * s) + 4.0 * m * s * (1.0 - s) + b * s * (2.0 * s - 1.0)
}

/// (c) Peak loads on the dense re-propagation. A retrograde burn at 200–300 km (vacuum to
/// ~1e-10 of the thrust) over two 10 s segments with the throttle quadratic per segment
/// (0.5, 0.95, 0.8 and 0.8, 0.6, 0.55): the axial load n_x = τ n F_vac / (m g0) peaks inside
/// the first segment, between collocation points. Reference: the hand formula with
/// F_vac = F_SL + p_SL A_e and ṁ = τ n F_SL/(g0 Isp_SL) (SPEC §2.3), m(t) from the exact
/// integral of the quadratic throttle, maximised on a 1e5-point grid. Tolerances: the dense
/// peak matches within 1e-4 relative (sampling every 0.1 s about a smooth maximum) and exceeds
/// the largest collocation-point value by more than 1e-3 relative; the solution's states are
/// an exact propagation, so the defects are only the verification's own integration error at
/// its default tolerances (rtol 1e-10 of ‖r‖ ≈ 6.6e6 m, 3 km/s, 1.5 t): below 1e-4 m,
/// 1e-6 m/s and 1e-6 kg.
#[test]
fn val_dense_peaks_between_nodes() {
    let (cfg, dynm, _) = setup();
    // start: 200 km altitude over the equator, 3000 m/s east, climbing at 20°
    let re = dynm.earth.mean_radius_m();
    let (s20, c20) = 20f64.to_radians().sin_cos();
    let x0 = vec![
        re + 200e3,
        0.0,
        0.0,
        3000.0 * s20,
        3000.0 * c20,
        0.0,
        1500.0,
    ];
    let (h, nseg) = (10.0, 2);
    let tau_pts = [0.5, 0.95, 0.8, 0.6, 0.55];
    let tau_law = |t: f64| {
        let k = ((t / h).floor() as usize).min(nseg - 1);
        let s = (t - k as f64 * h) / h;
        quad(tau_pts[2 * k], tau_pts[2 * k + 1], tau_pts[2 * k + 2], s)
    };
    let exact = reference(&dynm, true, &x0, 0.0, h * nseg as f64, &tau_law);
    let rp = RecoveryPhase::new(dynm.clone(), true, AttitudeMode::BaseFirst, None);
    let times: Vec<f64> = (0..=2 * nseg).map(|j| j as f64 * h / 2.0).collect();
    let states: Vec<Vec<f64>> = times.iter().map(|&t| exact.eval(t).unwrap()).collect();
    let controls: Vec<Vec<f64>> = tau_pts.iter().map(|&t| vec![t]).collect();
    let state_rates: Vec<Vec<f64>> = states
        .iter()
        .zip(&controls)
        .map(|(x, u)| {
            let e = rp.evaluate(x, u).unwrap();
            e.f.iter().map(|d| d.re).collect()
        })
        .collect();
    let mut sol = solutions().0.clone();
    sol.phases = vec![PhaseSolution {
        name: "burn".into(),
        start_time: 0.0,
        duration: h * nseg as f64,
        times: times.clone(),
        states: states.clone(),
        controls: controls.clone(),
        state_rates,
        path_points: vec![],
        defect_multipliers: vec![],
        path_multipliers: vec![],
    }];
    let v = verify_solution(std::slice::from_ref(&rp), &sol, &VerifySettings::default()).unwrap();
    assert!(v.complete());
    let d = v.max_defects;
    assert!(
        d.position_m < 1e-4 && d.velocity_m_s < 1e-6 && d.mass_kg < 1e-6,
        "{d:?}"
    );

    // hand reference
    let e = &cfg.vehicle.engine;
    let n = e.recovery_engines as f64;
    let g0 = 9.80665;
    let f_vac = e.thrust_sl_n + e.sea_level_pressure_pa * e.exit_area_m2;
    let k_mdot = n * e.thrust_sl_n / (g0 * e.isp_sl_s); // kg/s at τ = 1
                                                        // ∫₀ˢ quad ds' in closed form: a(s − 3s²/2 + 2s³/3) + 4m(s²/2 − s³/3) + b(−s²/2 + 2s³/3)
    let int_quad = |a: f64, m: f64, b: f64, s: f64| {
        a * (s - 1.5 * s * s + 2.0 * s.powi(3) / 3.0)
            + 4.0 * m * (s * s / 2.0 - s.powi(3) / 3.0)
            + b * (-s * s / 2.0 + 2.0 * s.powi(3) / 3.0)
    };
    let mass = |t: f64| {
        let k = ((t / h).floor() as usize).min(nseg - 1);
        let mut burnt = 0.0;
        for j in 0..k {
            burnt += h * int_quad(tau_pts[2 * j], tau_pts[2 * j + 1], tau_pts[2 * j + 2], 1.0);
        }
        let s = (t - k as f64 * h) / h;
        burnt += h * int_quad(tau_pts[2 * k], tau_pts[2 * k + 1], tau_pts[2 * k + 2], s);
        x0[6] - k_mdot * burnt
    };
    let nx = |t: f64| tau_law(t) * n * f_vac / (mass(t) * g0);
    let m = 100_000;
    let (t_ref, nx_ref) = (0..=m)
        .map(|j| j as f64 * h * nseg as f64 / m as f64)
        .map(|t| (t, nx(t)))
        .fold(
            (0.0, f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        );
    // check the hand mass against the propagation at the end (validates the reference)
    assert!((mass(20.0) - exact.x_final()[6]).abs() < 1e-6);
    let node_max = states
        .iter()
        .zip(&controls)
        .map(|(x, u)| rp.evaluate(x, u).unwrap().axial_load_g.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let peak = v.peaks_unconstrained.axial_load_g;
    eprintln!(
        "dense peak n_x {:.6} g at {:.3} s; hand reference {nx_ref:.6} g at {t_ref:.3} s; \
         collocation-point max {node_max:.6} g",
        peak.value, peak.time_s
    );
    assert!((peak.value - nx_ref).abs() <= 1e-4 * nx_ref);
    assert!((peak.time_s - t_ref).abs() <= 0.1);
    assert!(peak.value > node_max * (1.0 + 1e-3));
    // unconstrained phase only: no limit fractions, constrained peaks absent
    assert!(v.max_violation_fraction.is_nan());
    assert!(v.peaks_constrained.axial_load_g.value.is_nan());
    // the dense altitude minimum is the start (climbing arc), 200 km
    assert!((v.min_altitude_m.value - 200e3).abs() < 1e-6);
    assert_eq!(v.min_altitude_m.time_s, 0.0);
}

/// (d) The time history: the columns named in the task (units in the names), monotone time
/// (strictly increasing within a phase), collocation points included, CSV and Parquet round
/// trips exact (CSV writes shortest round-trip decimals; Parquet stores f64). References: the
/// MECO condition (85 km, 1900 m/s, FPA 50°, heading 94.64°, downrange 0, to 1e-6) and the heat
/// load of the verification, which must match the trapezoidal integral of the table's heat flux
/// within 1e-3 relative (0.5 s sampling of a smooth flux).
#[test]
fn val_trajectory_table() {
    let (_, s8) = solutions();
    let (_, dynm, _) = setup();
    let models = phase_models(&dynm);
    let t = trajectory_table(&models, s8, 0.5).unwrap();
    assert_eq!(t.names, TRAJECTORY_COLUMNS.to_vec());
    let p = std::path::Path::new("table");
    let ts = t.f64_column("t_s", p).unwrap();
    let Some(Column::Str(ph)) = t.column("phase") else {
        panic!("phase column is not text")
    };
    assert!(ts.windows(2).all(|w| w[1] >= w[0]));
    for w in ts.windows(2).zip(ph.windows(2)) {
        if w.1[0] == w.1[1] {
            assert!(w.0[1] > w.0[0], "time not increasing within a phase");
        }
    }
    // every collocation point is a row
    for ps in &s8.phases {
        for &tc in &ps.times {
            assert!(ts.iter().any(|&x| (x - tc).abs() < 1e-9), "missing {tc}");
        }
    }
    // 330 s every 0.5 s plus collocation points, both phase ends
    assert!(t.n_rows() >= 660, "{}", t.n_rows());
    let col = |n: &str| t.f64_column(n, p).unwrap();
    assert!((col("altitude_km")[0] - 85.0).abs() < 1e-6);
    assert!((col("velocity_m_s")[0] - 1900.0).abs() < 1e-6);
    assert!((col("fpa_deg")[0] - 50.0).abs() < 1e-6);
    assert!((col("heading_deg")[0] - 94.64).abs() < 1e-6);
    assert!(col("downrange_km")[0].abs() < 1e-9);
    assert!(col("downrange_km").windows(2).all(|w| w[1] >= w[0] - 1e-9));
    let thr = col("throttle");
    let tmin = Config::default().vehicle.engine.throttle_min;
    for (x, name) in thr.iter().zip(ph) {
        let want = if name == "phase 0" { 0.0 } else { tmin };
        assert!((x - want).abs() < 1e-6, "{name}: throttle {x}");
    }
    // attitude: the angle of attack rebuilt from the body-axis angles and the velocity's FPA
    // and heading (both in the local ENU frame), cos α = −â·v̂, matches the table's α; the
    // tolerance (1e-3°) covers acos's ill-conditioning near α = 0 at round-off
    let (el, az) = (col("body_axis_elevation_deg"), col("body_axis_azimuth_deg"));
    let (fpa, hdg, aoa) = (col("fpa_deg"), col("heading_deg"), col("aoa_deg"));
    let unit = |elev: f64, azim: f64| {
        let (se, ce) = elev.to_radians().sin_cos();
        let (sa, ca) = azim.to_radians().sin_cos();
        [ce * sa, ce * ca, se]
    };
    for i in 0..ts.len() {
        assert!(
            (0.0..360.0).contains(&az[i]) && el[i].abs() <= 90.0,
            "row {i}"
        );
        let (a, v) = (unit(el[i], az[i]), unit(fpa[i], hdg[i]));
        let cos_alpha = -(a[0] * v[0] + a[1] * v[1] + a[2] * v[2]);
        let alpha = cos_alpha.clamp(-1.0, 1.0).acos().to_degrees();
        assert!(
            (alpha - aoa[i]).abs() < 1e-3,
            "row {i}: α {alpha} vs {}",
            aoa[i]
        );
    }
    // heat load: trapezoid over the table vs the verification's integrated eighth state
    let q = col("heat_flux_w_m2");
    let trap: f64 = (1..ts.len())
        .map(|i| 0.5 * (q[i] + q[i - 1]) * (ts[i] - ts[i - 1]))
        .sum();
    let v = verify_solution(&models, s8, &VerifySettings::default()).unwrap();
    eprintln!(
        "table: {} rows; heat load {:.3} J/m2 (trapezoid {trap:.3}); peak q {:?}",
        t.n_rows(),
        v.heat_load_j_m2,
        v.peaks_unconstrained.dynamic_pressure_pa
    );
    assert!(v.heat_load_j_m2 > 0.0);
    assert!((v.heat_load_j_m2 - trap).abs() <= 1e-3 * v.heat_load_j_m2);

    let dir = std::env::temp_dir().join(format!("mecomap-val-verify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ext in ["csv", "parquet"] {
        let path = dir.join(format!("trajectory.{ext}"));
        if ext == "csv" {
            t.write_csv(&path).unwrap();
        } else {
            t.write_parquet(&path).unwrap();
        }
        let back = Table::read(&path).unwrap();
        assert_eq!(back.names, t.names, "{ext}");
        assert_eq!(back.column("phase"), t.column("phase"), "{ext}");
        for name in TRAJECTORY_COLUMNS.iter().filter(|n| **n != "phase") {
            let (a, b) = (col(name), back.f64_column(name, &path).unwrap());
            assert!(
                a.iter()
                    .zip(&b)
                    .all(|(x, y)| x == y || (x.is_nan() && y.is_nan())),
                "{ext}: column {name} differs"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Malformed input is an error, not a panic: phase count, control width, settings, dt.
#[test]
fn val_verify_bad_input() {
    let (_, s8) = solutions();
    let (_, dynm, _) = setup();
    let models = phase_models(&dynm);
    assert!(matches!(
        verify_solution(&models[..1], s8, &VerifySettings::default()),
        Err(VerifyError::PhaseCount { .. })
    ));
    let swapped = vec![models[1].clone(), models[0].clone()];
    assert!(matches!(
        verify_solution(&swapped, s8, &VerifySettings::default()),
        Err(VerifyError::Shape { phase: 0, .. })
    ));
    assert!(trajectory_table(&models, s8, 0.0).is_err());
    assert!(trajectory_table(&models, s8, f64::NAN).is_err());
    let mut nan = s8.clone();
    nan.phases[1].states[4][3] = f64::NAN;
    let v = verify_solution(&models, &nan, &VerifySettings::default()).unwrap();
    assert!(!v.complete());
    assert!(v.max_defects.position_m.is_nan());
    let t = trajectory_table(&models, &nan, 1.0).unwrap();
    assert!(t
        .f64_column("altitude_km", std::path::Path::new("t"))
        .unwrap()
        .iter()
        .any(|x| x.is_nan()));
}

/// The nominal DRL solve (seed 001 Tables 2–3: 1900 m/s, FPA 50°, 85 km) verified by
/// re-propagation. Expected (SPEC §3: path constraints within 0.1 % at the nodes): every
/// segment propagates, the dense peaks are at least the node peaks of the solver's report
/// (minus 1e-9 relative), the dense violation stays below 5 % (between nodes the limits are not
/// enforced; a larger excursion would mean too coarse a mesh), position defects below 100 m.
/// Expensive (~35 s in release): `cargo test --release --test suite val_verify_drl --
/// --ignored`.
#[test]
#[ignore = "expensive: a full DRL solve"]
fn val_verify_drl_nominal() {
    use mecomap::recovery::drl::{build_drl, DrlOptions, Structure};
    use mecomap::recovery::guess::propagate_guidance;
    use mecomap::recovery::solve_drl;
    let cfg = Config::default();
    let inputs = MecoInputs {
        strategy: Strategy::Drl,
        velocity_m_s: 1900.0,
        fpa_deg: 50.0,
        third: 85.0,
    };
    let sol = solve_drl(&cfg, &inputs).unwrap();
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    let structure = sol.structure.unwrap();
    let dynm = Arc::new(mecomap::dynamics::RecoveryDynamics::from_config(&cfg).unwrap());
    let (r, v) = inputs.ecef(&cfg, &dynm.earth).unwrap();
    let x0 = [r[0], r[1], r[2], v[0], v[1], v[2], cfg.vehicle.meco_mass_kg];
    let opts = DrlOptions::from_config(&cfg);
    let mut gs = opts.guidance.clone();
    if structure == Structure::WithoutEntryBurn {
        gs.entry_burn_duration_s = Some(0.0);
    }
    let guided = propagate_guidance(&dynm, &x0, &gs).unwrap();
    let prob = build_drl(&cfg, &dynm, &x0, &guided, structure, &opts);
    let ocp_sol = sol.solution.as_ref().unwrap();
    let ver = verify_solution(&prob.phases, ocp_sol, &VerifySettings::default()).unwrap();
    eprintln!(
        "DRL verification: defects {:?}; per phase {:?}; dense peaks {:?}; node peaks {:?}; \
         violations {:?}; heat load {:.0} J/m2; failures {:?}",
        ver.max_defects,
        ver.phases.iter().map(|p| p.max_defects).collect::<Vec<_>>(),
        ver.peaks_constrained,
        sol.peak_loads,
        ver.violations,
        ver.heat_load_j_m2,
        ver.failures
    );
    assert!(ver.complete(), "{:?}", ver.failures);
    assert!(ver.max_defects.position_m < 100.0);
    let pk = &ver.peaks_constrained;
    let nd = &sol.peak_loads;
    let ge = |a: f64, b: f64| a >= b * (1.0 - 1e-9) - 1e-12;
    assert!(ge(pk.dynamic_pressure_pa.value, nd.dynamic_pressure_pa));
    assert!(ge(pk.heat_flux_w_m2.value, nd.heat_flux_w_m2));
    assert!(ge(pk.axial_load_g.value, nd.axial_load_g));
    assert!(ver.max_violation_fraction < 0.05);
    let t = trajectory_table(&prob.phases, ocp_sol, 1.0).unwrap();
    assert!(t.n_rows() > 100);
}
