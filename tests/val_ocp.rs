//! Validation of the Hermite–Simpson transcription and the SQP solver on optimal control
//! problems with independent references:
//! - the 1-D fuel-optimal vertical landing (Meditch 1964: free fall, then full thrust), the
//!   reference computed here by accurate shooting on the ignition altitude;
//! - the brachistochrone (analytic cycloid);
//! - the minimum initial mass for a landing (static parameter), by shooting and bisection.
//!
//! Plus finite-difference checks of every constraint block and mesh-refinement checks.

use std::sync::Arc;

use crate::fixtures::ocp_examples::{
    brachistochrone, landing_3d_four_phase, VerticalDynamics, VerticalLanding, G0_M_S2,
};
use mecomap::nlp::{check::check_derivatives, EvalError, Nlp, SqpSettings, Status};
use mecomap::ocp::{
    self, EventConstraint, EventFunction, EventVar, LinearEvent, Ocp, OcpGuess, Parameter, Phase,
    PhaseDynamics, PhaseGuess, Scaling, Transcription,
};

/// Full-thrust burn from (h, v, m) to the touchdown velocity, integrated with the velocity as
/// independent variable (v̇ = −g + T/m > 0): dh/dv = v/a, dm/dv = −ṁ/a; classical RK4 with
/// 4000 steps (error ≪ 1e-6 m, kg). Returns (h_f, m_f).
fn burn_to_touchdown(vl: &VerticalLanding, h: f64, v: f64, m: f64) -> (f64, f64) {
    let mdot = vl.thrust_n / (G0_M_S2 * vl.isp_s);
    let rhs = |v: f64, m: f64| {
        let a = -vl.gravity_m_s2 + vl.thrust_n / m;
        (v / a, -mdot / a)
    };
    let n = 4000;
    let dv = (vl.touchdown_velocity_m_s - v) / n as f64;
    let (mut h, mut m, mut v) = (h, m, v);
    for _ in 0..n {
        let (k1h, k1m) = rhs(v, m);
        let (k2h, k2m) = rhs(v + 0.5 * dv, m + 0.5 * dv * k1m);
        let (k3h, k3m) = rhs(v + 0.5 * dv, m + 0.5 * dv * k2m);
        let (k4h, k4m) = rhs(v + dv, m + dv * k3m);
        h += dv / 6.0 * (k1h + 2.0 * k2h + 2.0 * k3h + k4h);
        m += dv / 6.0 * (k1m + 2.0 * k2m + 2.0 * k3m + k4m);
        v += dv;
    }
    (h, m)
}

/// Shooting on the ignition altitude: free fall from (h0, v0) to h_i, then full thrust; the
/// ignition altitude is found by bisection such that the touchdown altitude is 0.
/// Returns (ignition altitude m, final mass kg).
pub(crate) fn meditch_reference(vl: &VerticalLanding, m0: f64) -> (f64, f64) {
    let g = vl.gravity_m_s2;
    let hf = |hi: f64| {
        let vi = -(vl.velocity_m_s.powi(2) + 2.0 * g * (vl.altitude_m - hi)).sqrt();
        burn_to_touchdown(vl, hi, vi, m0)
    };
    let (mut lo, mut hi) = (0.0, vl.altitude_m);
    assert!(hf(lo).0 < 0.0 && hf(hi).0 > 0.0, "reference bracket");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hf(mid).0 > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let h_ign = 0.5 * (lo + hi);
    (h_ign, hf(h_ign).1)
}

fn settings() -> SqpSettings {
    SqpSettings::default()
}

/// Two-phase (coast, burn) vertical landing, touchdown at −2 m/s and at 0 m/s: final mass
/// within 0.01 kg of the shooting reference and ignition altitude within 0.5 m (the
/// Hermite–Simpson error of this smooth-per-phase problem at 10 segments per phase is
/// ~1e-6 kg, see val_mesh_refinement); status optimal with the burn at full thrust.
#[test]
fn val_vertical_landing_meditch() {
    for vf in [-2.0, 0.0] {
        let vl = VerticalLanding {
            touchdown_velocity_m_s: vf,
            ..Default::default()
        };
        let (h_ign, mf_ref) = meditch_reference(&vl, vl.mass_kg);
        let (problem, guess) = vl.two_phase(10);
        let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
        let mf = sol.phases[1].final_state()[2];
        let h_i = sol.phases[1].states[0][0];
        eprintln!(
            "vf={vf}: {} mf={mf:.6} ref={mf_ref:.6} h_ign={h_i:.3} ref={h_ign:.3} it={} time={:.3}s",
            sol.status, sol.iterations, sol.stats.time_total_s
        );
        assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
        assert!((mf - mf_ref).abs() < 0.01, "final mass {mf} vs {mf_ref}");
        assert!(
            (h_i - h_ign).abs() < 0.5,
            "ignition altitude {h_i} vs {h_ign}"
        );
        // full thrust at every point (the first point's control, weakly determined by
        // Hermite–Simpson and held by the regulariser, within 1e-3)
        let tau_min = sol.phases[1]
            .controls
            .iter()
            .map(|u| u[0])
            .fold(f64::INFINITY, f64::min);
        assert!(
            tau_min > 1.0 - 1e-3,
            "burn not at full thrust: min throttle {tau_min}"
        );
        let xf = sol.phases[1].final_state();
        assert!(xf[0].abs() < 1e-6 && (xf[1] - vf).abs() < 1e-6);
    }
}

/// A leading burn of free duration (≥ 0) that the optimum removes: the phase vanishes
/// (duration < 1e-3 s), the solve stays optimal and the final mass matches the two-phase
/// reference within 0.01 kg.
#[test]
fn val_vanishing_phase() {
    let vl = VerticalLanding::default();
    let (_, mf_ref) = meditch_reference(&vl, vl.mass_kg);
    let (problem, guess) = vl.three_phase(10);
    let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
    let mf = sol.phases[2].final_state()[2];
    eprintln!(
        "vanishing: {} mf={mf:.6} ref={mf_ref:.6} T1={:.2e} it={}",
        sol.status, sol.phases[0].duration, sol.iterations
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    assert!(sol.phases[0].duration < 1e-3);
    assert!((mf - mf_ref).abs() < 0.01);
}

/// Doubling the segments (5 → 10 → 20 per phase) changes the optimum by less than the stated
/// Hermite–Simpson discretisation error: for the vertical landing (smooth within each phase,
/// 4th order; the error is ~1e-6 kg at N = 5) |m_f(N) − m_f(2N)| < 1e-4 kg at N = 5 and
/// < 1e-5 kg at N = 10, and the error against the reference decreases with N. For the
/// brachistochrone (error ~3e-7 s at 10 segments) doubling 10 → 20 changes T by < 1e-5 s.
#[test]
fn val_mesh_refinement() {
    let vl = VerticalLanding::default();
    let (_, mf_ref) = meditch_reference(&vl, vl.mass_kg);
    let mut mfs = Vec::new();
    for n in [5, 10, 20] {
        let (problem, guess) = vl.two_phase(n);
        let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
        assert_eq!(sol.status, Status::Optimal);
        mfs.push(sol.phases[1].final_state()[2]);
    }
    let errs: Vec<f64> = mfs.iter().map(|m| (m - mf_ref).abs()).collect();
    eprintln!("mesh: mf={mfs:?} errors={errs:?}");
    assert!((mfs[0] - mfs[1]).abs() < 1e-4);
    assert!((mfs[1] - mfs[2]).abs() < 1e-5);
    assert!(errs[2] <= errs[0] + 1e-9);

    let (t10, t20) = (brach_time(10), brach_time(20));
    let tref = cycloid(2.0, 1.0, 9.81).0;
    eprintln!("brachistochrone: T10={t10:.9} T20={t20:.9} ref={tref:.9}");
    assert!((t10 - t20).abs() < 1e-5);
}

fn brach_time(n: usize) -> f64 {
    let (problem, guess) = brachistochrone(2.0, 1.0, 9.81, n);
    let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
    assert_eq!(sol.status, Status::Optimal);
    sol.phases[0].duration
}

/// Cycloid through the origin and (xf, yf) (y downward): x = R(φ − sin φ), y = R(1 − cos φ),
/// t = φ √(R/g). Returns (time, R).
fn cycloid(xf: f64, yf: f64, g: f64) -> (f64, f64) {
    let ratio = |p: f64| (p - p.sin()) / (1.0 - p.cos()) - xf / yf;
    let (mut lo, mut hi) = (1e-6, 2.0 * std::f64::consts::PI - 1e-6);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let phi = 0.5 * (lo + hi);
    let r = yf / (1.0 - phi.cos());
    (phi * (r / g).sqrt(), r)
}

/// Brachistochrone to (2, 1) m: time within 1e-6 s of the cycloid's; the interpolated state
/// within 1e-3 m of the cycloid and the interpolated control within 1e-2 rad of θ = φ/2 at
/// 50 times (20 segments).
#[test]
fn val_brachistochrone() {
    let (xf, yf, g) = (2.0, 1.0, 9.81);
    let (tref, r) = cycloid(xf, yf, g);
    let (problem, guess) = brachistochrone(xf, yf, g, 20);
    let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
    let ph = &sol.phases[0];
    eprintln!(
        "brachistochrone: {} T={:.9} ref={tref:.9} it={}",
        sol.status, ph.duration, sol.iterations
    );
    assert_eq!(sol.status, Status::Optimal);
    assert!((ph.duration - tref).abs() < 1e-6);
    let mut ex: f64 = 0.0;
    let mut eu: f64 = 0.0;
    for k in 0..=50 {
        let t = tref * k as f64 / 50.0;
        let phi = t * (g / r).sqrt();
        let x = ph.state_at(t);
        ex = ex
            .max((x[0] - r * (phi - phi.sin())).abs())
            .max((x[1] - r * (1.0 - phi.cos())).abs());
        eu = eu.max((ph.control_at(t)[0] - 0.5 * phi).abs());
    }
    eprintln!("interpolant errors: state {ex:.2e} m, control {eu:.2e} rad");
    assert!(ex < 1e-3 && eu < 1e-2);
}

/// Vertical dynamics with a path constraint on the thrust acceleration T τ / m (m/s²).
struct AccelLimited(VerticalDynamics);

impl PhaseDynamics for AccelLimited {
    fn nx(&self) -> usize {
        3
    }
    fn nu(&self) -> usize {
        self.0.nu()
    }
    fn eval(
        &self,
        x: &[f64],
        u: &[f64],
        f: &mut [f64],
        a: &mut [f64],
        b: &mut [f64],
    ) -> Result<(), EvalError> {
        self.0.eval(x, u, f, a, b)
    }
    fn dynamics_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        self.0.dynamics_sparsity()
    }
    fn num_path(&self) -> usize {
        1
    }
    fn path(
        &self,
        x: &[f64],
        u: &[f64],
        c: &mut [f64],
        cx: &mut [f64],
        cu: &mut [f64],
    ) -> Result<(), EvalError> {
        let t = self.0.thrust_n;
        c[0] = t * u[0] / x[2];
        cx.copy_from_slice(&[0.0, 0.0, -t * u[0] / (x[2] * x[2])]);
        cu[0] = t / x[2];
        Ok(())
    }
    fn path_sparsity(&self) -> (Vec<bool>, Vec<bool>) {
        (vec![false, false, true], vec![true])
    }
}

/// A nonlinear event: (v_f² of the last phase, m₀ − p) for the final velocity and the
/// initial mass against the parameter.
struct TouchdownEvent;

impl EventFunction for TouchdownEvent {
    fn vars(&self) -> Vec<EventVar> {
        vec![
            EventVar::FinalState { phase: 1, index: 1 },
            EventVar::InitialState { phase: 0, index: 2 },
            EventVar::Parameter { index: 0 },
        ]
    }
    fn num_outputs(&self) -> usize {
        2
    }
    fn eval(&self, v: &[f64], out: &mut [f64], jac: &mut [f64]) -> Result<(), EvalError> {
        out[0] = v[0] * v[0];
        out[1] = v[1] - v[2];
        jac.copy_from_slice(&[2.0 * v[0], 0.0, 0.0, 0.0, 1.0, -1.0]);
        Ok(())
    }
}

/// Minimum initial mass (a static parameter) to land with m_f = m_dry, touchdown speed 2 m/s
/// as v_f² = 4 (a nonlinear event constraint) — built with the public API the rocket problem
/// uses. `accel_limit` adds the path constraint T τ/m ≤ limit.
fn min_mass_problem(
    vl: &VerticalLanding,
    segments: usize,
    accel_limit: Option<f64>,
) -> (Ocp, OcpGuess) {
    let dynamics = |burning: bool| VerticalDynamics {
        thrust_n: vl.thrust_n,
        isp_s: vl.isp_s,
        gravity_m_s2: vl.gravity_m_s2,
        burning,
    };
    let scaling = vec![
        Scaling::new(0.0, 1000.0),
        Scaling::new(0.0, 100.0),
        Scaling::new(1000.0, 100.0),
    ];
    let mut coast = Phase::new("coast", Arc::new(dynamics(false)), segments)
        .with_state_scaling(scaling.clone());
    coast.initial_state_lower = vec![vl.altitude_m, vl.velocity_m_s, vl.dry_mass_kg];
    coast.initial_state_upper = vec![vl.altitude_m, vl.velocity_m_s, 3000.0];
    coast.duration_scaling = Scaling::new(0.0, 10.0);
    let burn_dyn: Arc<dyn PhaseDynamics> = match accel_limit {
        Some(_) => Arc::new(AccelLimited(dynamics(true))),
        None => Arc::new(dynamics(true)),
    };
    let mut burn = Phase::new("burn", burn_dyn, segments).with_state_scaling(scaling);
    burn.control_lower = vec![vl.min_throttle];
    burn.control_upper = vec![1.0];
    burn.final_state_lower = vec![0.0, -10.0, vl.dry_mass_kg];
    burn.final_state_upper = vec![0.0, 0.0, vl.dry_mass_kg];
    burn.duration_scaling = Scaling::new(0.0, 10.0);
    if let Some(a) = accel_limit {
        burn.path_upper = vec![a];
        burn.path_scale = vec![10.0];
    }
    let vf = vl.touchdown_velocity_m_s;
    let problem = Ocp {
        phases: vec![coast, burn],
        parameters: vec![Parameter {
            name: "initial mass".into(),
            lower: vl.dry_mass_kg,
            upper: 3000.0,
            scaling: Scaling::new(1000.0, 100.0),
        }],
        events: vec![EventConstraint {
            name: "touchdown speed and initial mass".into(),
            function: Arc::new(TouchdownEvent),
            lower: vec![vf * vf, 0.0],
            upper: vec![vf * vf, 0.0],
            scale: vec![1.0, 1.0],
        }],
        objective: Arc::new(LinearEvent {
            terms: vec![(EventVar::Parameter { index: 0 }, 1.0)],
            constant: 0.0,
        }),
        objective_scale: 100.0,
    };
    let m0 = 1100.0;
    let guess = OcpGuess {
        phases: vec![
            PhaseGuess::linear(
                7.0,
                &[vl.altitude_m, vl.velocity_m_s, m0],
                &[1200.0, -300.0, m0],
                &[],
                &[],
            ),
            PhaseGuess::linear(
                6.0,
                &[1200.0, -300.0, m0],
                &[0.0, vf, vl.dry_mass_kg],
                &[0.9],
                &[0.9],
            ),
        ],
        parameters: vec![m0],
        multipliers: None,
    };
    (problem, guess)
}

/// Minimum initial mass: the reference is the m₀ whose full-thrust Meditch landing ends at the
/// dry mass (bisection on m₀ over the shooting reference); the parameter optimum is within
/// 0.05 kg.
#[test]
fn val_min_initial_mass_parameter() {
    let vl = VerticalLanding::default();
    let (mut lo, mut hi) = (vl.dry_mass_kg + 1.0, 2000.0);
    let excess = |m0: f64| meditch_reference(&vl, m0).1 - vl.dry_mass_kg;
    assert!(excess(lo) < 0.0 && excess(hi) > 0.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let m0_ref = 0.5 * (lo + hi);
    let (problem, guess) = min_mass_problem(&vl, 10, None);
    let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
    eprintln!(
        "min m0: {} m0={:.6} ref={m0_ref:.6} it={}",
        sol.status, sol.parameters[0], sol.iterations
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    assert!((sol.parameters[0] - m0_ref).abs() < 0.05);
}

/// The path-constrained variant converges and meets its acceleration limit within the scaled
/// tolerance (1e-6 × 10 m/s²) at every point.
#[test]
fn val_path_constraint_active() {
    let vl = VerticalLanding::default();
    let limit = 6.0 * 9.81;
    let (problem, guess) = min_mass_problem(&vl, 10, Some(limit));
    let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
    eprintln!(
        "accel-limited: {} m0={:.4} it={}",
        sol.status, sol.parameters[0], sol.iterations
    );
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    let ph = &sol.phases[1];
    let amax = ph
        .states
        .iter()
        .zip(&ph.controls)
        .map(|(x, u)| vl.thrust_n * u[0] / x[2])
        .fold(0.0, f64::max);
    assert!(
        amax <= limit + 1e-5 && amax >= limit - 1e-3,
        "max acceleration {amax} vs limit {limit}"
    );
}

/// Central finite differences (step 1e-6 in scaled variables) of every constraint block —
/// defects, path constraints, linkage, events — and of the objective (with the regulariser)
/// match the analytic Jacobian within 1e-6 (relative to max(1, |value|)), and no structurally
/// missing entry exceeds 1e-7. Checked at a perturbed guess of each reference problem.
#[test]
fn val_finite_difference_derivatives() {
    let vl = VerticalLanding::default();
    let problems: Vec<(&str, (Ocp, OcpGuess))> = vec![
        ("two-phase landing", vl.two_phase(4)),
        ("three-phase landing", vl.three_phase(3)),
        ("brachistochrone", brachistochrone(2.0, 1.0, 9.81, 4)),
        (
            "min mass, path and events",
            min_mass_problem(&vl, 3, Some(50.0)),
        ),
    ];
    for (name, (problem, guess)) in problems {
        let mut tr = Transcription::new(&problem).unwrap();
        let mut x = tr.initial_point(&guess).unwrap();
        for (j, v) in x.iter_mut().enumerate() {
            *v += 0.01 * ((j as f64) * 1.7).sin();
        }
        let rep = check_derivatives(&mut tr, &x, 1e-6, 1e-7).unwrap();
        eprintln!(
            "{name}: n={} m={} {rep:?}",
            tr.num_variables(),
            tr.num_constraints()
        );
        assert!(rep.jacobian_max_error < 1e-6, "{name}: {rep:?}");
        assert!(rep.gradient_max_error < 1e-6, "{name}: {rep:?}");
        assert!(rep.missing_entries.is_empty(), "{name}: {rep:?}");
    }
}

/// Rocket-sized problem (4 phases, 7 states, 4 controls, drag, ‖u‖² = 1): converges to an
/// optimum from a straight-line guess, and a warm start from it on a neighbouring problem
/// (initial position +200 m, vertical velocity −10 m/s) converges within 40 iterations to the
/// same optimum as a cold start of that problem (final mass within 0.01 kg). Slow in debug
/// builds: run with `--ignored` (release: ~3 s cold, ~0.3 s warm).
#[test]
#[ignore]
fn val_landing_3d_warm_start() {
    let (problem, guess) = landing_3d_four_phase(&[5, 5, 5, 5]);
    let cold = ocp::solve(&problem, &guess, &settings()).unwrap();
    assert_eq!(cold.status, Status::Optimal, "{}", cold.message);
    let mut neighbour = problem.clone();
    let ph0 = &mut neighbour.phases[0];
    for b in [&mut ph0.initial_state_lower, &mut ph0.initial_state_upper] {
        b[0] += 200.0;
        b[5] -= 10.0;
    }
    let warm = ocp::solve(&neighbour, &cold.to_guess(), &settings()).unwrap();
    let cold2 = ocp::solve(&neighbour, &guess, &settings()).unwrap();
    eprintln!(
        "3-D: cold it={} warm it={} m_f warm={:.4} cold={:.4}",
        cold.iterations,
        warm.iterations,
        warm.phases[3].final_state()[6],
        cold2.phases[3].final_state()[6]
    );
    assert_eq!(warm.status, Status::Optimal, "{}", warm.message);
    assert!(warm.iterations <= 40);
    assert_eq!(cold2.status, Status::Optimal, "{}", cold2.message);
    assert!((warm.phases[3].final_state()[6] - cold2.phases[3].final_state()[6]).abs() < 0.01);
}

/// Dense Hessian of the Lagrangian assembled from the transcription's blocks.
fn dense_hessian(tr: &mut Transcription, x: &[f64], sigma: f64, lambda: &[f64]) -> Vec<f64> {
    let n = tr.num_variables();
    let shapes = tr.hessian_structure();
    let mut blocks: Vec<Vec<f64>> = shapes
        .iter()
        .map(|s| vec![0.0; s.vars.len() * s.vars.len()])
        .collect();
    tr.hessian(x, sigma, lambda, &mut blocks).unwrap();
    let mut h = vec![0.0; n * n];
    for (s, b) in shapes.iter().zip(&blocks) {
        let k = s.vars.len();
        for (a, &i) in s.vars.iter().enumerate() {
            for (c, &j) in s.vars.iter().enumerate() {
                h[i * n + j] += b[a * k + c];
            }
        }
    }
    h
}

/// σ∇f + Jᵀλ of a transcription.
fn lagrangian_gradient(tr: &mut Transcription, x: &[f64], sigma: f64, lambda: &[f64]) -> Vec<f64> {
    let n = tr.num_variables();
    let st = tr.jacobian_structure();
    let mut g = vec![0.0; n];
    tr.gradient(x, &mut g).unwrap();
    let mut jac = vec![0.0; st.len()];
    tr.jacobian(x, &mut jac).unwrap();
    let mut out: Vec<f64> = g.iter().map(|v| sigma * v).collect();
    for (&(r, c), v) in st.iter().zip(&jac) {
        out[c] += lambda[r] * v;
    }
    out
}

/// Interior path points (quadratic interpolants at θ = 1/4, 3/4 of every segment): the
/// Jacobian matches central differences within 1e-6 (as `val_finite_difference_derivatives`)
/// and the block Hessian of the Lagrangian, with pseudo-random multipliers on every row,
/// matches central differences of σ∇f + Jᵀλ within 2e-4 · max(1, |H_ij|) (the blocks are
/// forward differences of exact Jacobians with step 1e-6: error O(1e-6·|∇³|) plus round-off
/// ~1e-16/1e-6 relative to the gradient). The acceleration constraint thrust·u/m is
/// nonlinear in (u, m), so its interior-point Hessian blocks are not zero.
#[test]
fn val_interior_path_point_derivatives() {
    let vl = VerticalLanding::default();
    let (mut problem, guess) = min_mass_problem(&vl, 3, Some(50.0));
    problem.phases[1].path_interior_fractions = vec![0.25, 0.75];
    let (plain, _) = min_mass_problem(&vl, 3, Some(50.0));
    let m_plain = Transcription::new(&plain).unwrap().num_constraints();
    let mut tr = Transcription::new(&problem).unwrap();
    assert_eq!(
        tr.num_constraints(),
        m_plain + 3 * 2,
        "one row per interior point"
    );
    let mut x = tr.initial_point(&guess).unwrap();
    for (j, v) in x.iter_mut().enumerate() {
        *v += 0.01 * ((j as f64) * 1.7).sin();
    }
    let rep = check_derivatives(&mut tr, &x, 1e-6, 1e-7).unwrap();
    assert!(rep.jacobian_max_error < 1e-6, "{rep:?}");
    assert!(rep.missing_entries.is_empty(), "{rep:?}");

    let n = tr.num_variables();
    let m = tr.num_constraints();
    let lambda: Vec<f64> = (0..m).map(|i| ((i as f64) * 0.77).cos()).collect();
    let sigma = 0.7;
    let h = dense_hessian(&mut tr, &x, sigma, &lambda);
    let eps = 1e-5;
    let mut worst = 0.0f64;
    for j in 0..n {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[j] += eps;
        xm[j] -= eps;
        let gp = lagrangian_gradient(&mut tr, &xp, sigma, &lambda);
        let gm = lagrangian_gradient(&mut tr, &xm, sigma, &lambda);
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * eps);
            let e = (fd - h[i * n + j]).abs() / h[i * n + j].abs().max(1.0);
            worst = worst.max(e);
        }
    }
    assert!(
        worst < 2e-4,
        "Hessian vs central differences: worst relative error {worst:e}"
    );
}

/// The interior-point rows are the path constraint evaluated on the quadratic interpolants:
/// with the burn phase's node values set to known numbers, each row equals
/// thrust·u(θ)/m(θ)/scale computed here by hand from the Lagrange weights (1e-12 relative).
/// Rows of a phase are ordered defects, path at the collocation points, interior points,
/// linkage (the transcription's documented layout).
#[test]
fn val_interior_path_point_values() {
    let vl = VerticalLanding::default();
    let (mut problem, mut guess) = min_mass_problem(&vl, 3, Some(50.0));
    problem.phases[1].path_interior_fractions = vec![0.25, 0.75];
    // burn phase samples exactly at its 7 collocation points, mass and throttle non-linear in τ
    let taus: Vec<f64> = (0..7).map(|j| j as f64 / 6.0).collect();
    let mass = |t: f64| 1000.0 - 80.0 * t + 30.0 * (3.0 * t).sin();
    let thr = |t: f64| 0.6 + 0.3 * (5.0 * t).cos();
    let g1 = &mut guess.phases[1];
    g1.tau = taus.clone();
    g1.states = taus
        .iter()
        .map(|&t| vec![500.0 * (1.0 - t), -50.0, mass(t)])
        .collect();
    g1.controls = taus.iter().map(|&t| vec![thr(t)]).collect();
    let mut tr = Transcription::new(&problem).unwrap();
    let x = tr.initial_point(&guess).unwrap();
    let mut g = vec![0.0; tr.num_constraints()];
    tr.constraints(&x, &mut g).unwrap();
    // phase 0 (coast): 3 segments × 2 × 3 states defects, no path constraints;
    // phase 1: 18 defects, 7 path rows, then the 6 interior rows
    let first = 18 + 18 + 7;
    let mut row = first;
    for k in 0..3 {
        for t in [0.25f64, 0.75] {
            let w = [
                (1.0 - t) * (1.0 - 2.0 * t),
                4.0 * t * (1.0 - t),
                t * (2.0 * t - 1.0),
            ];
            let pts = [taus[2 * k], taus[2 * k + 1], taus[2 * k + 2]];
            let m: f64 = (0..3).map(|q| w[q] * mass(pts[q])).sum();
            let u: f64 = (0..3).map(|q| w[q] * thr(pts[q])).sum();
            let want = vl.thrust_n * u / m / 10.0;
            assert!(
                (g[row] - want).abs() <= 1e-12 * want.abs(),
                "segment {k}, θ {t}: row {row} = {} vs {want}",
                g[row]
            );
            row += 1;
        }
    }
    // the rows are bounded like the path constraint: (−∞, 50/10]
    let (mut lo, mut hi) = (vec![0.0; g.len()], vec![0.0; g.len()]);
    tr.constraint_bounds(&mut lo, &mut hi);
    for r in first..row {
        assert_eq!((lo[r], hi[r]), (f64::NEG_INFINITY, 5.0), "row {r}");
    }
}

/// With interior path points the acceleration limit also holds on the interpolants between
/// the collocation points (θ = 1/4, 3/4 of every burn segment, within 1e-6 of the limit), and
/// the minimum initial mass cannot be below that of the node-only transcription (the
/// interior points only add constraints; reference: the same problem without them, 1e-6 kg).
#[test]
fn val_interior_path_points_bound_the_interpolant() {
    let vl = VerticalLanding::default();
    let limit = 6.0 * 9.81;
    let (plain, guess) = min_mass_problem(&vl, 6, Some(limit));
    let (mut problem, _) = min_mass_problem(&vl, 6, Some(limit));
    problem.phases[1].path_interior_fractions = vec![0.25, 0.75];
    let a = ocp::solve(&plain, &guess, &settings()).unwrap();
    let b = ocp::solve(&problem, &guess, &settings()).unwrap();
    assert_eq!(a.status, Status::Optimal, "{}", a.message);
    assert_eq!(b.status, Status::Optimal, "{}", b.message);
    assert!(
        b.parameters[0] >= a.parameters[0] - 1e-6,
        "{} < {}",
        b.parameters[0],
        a.parameters[0]
    );
    let ph = &b.phases[1];
    let segs = (ph.states.len() - 1) / 2;
    for k in 0..segs {
        for t in [0.25f64, 0.75] {
            let w = [
                (1.0 - t) * (1.0 - 2.0 * t),
                4.0 * t * (1.0 - t),
                t * (2.0 * t - 1.0),
            ];
            let m: f64 = (0..3).map(|q| w[q] * ph.states[2 * k + q][2]).sum();
            let u: f64 = (0..3).map(|q| w[q] * ph.controls[2 * k + q][0]).sum();
            let acc = vl.thrust_n * u / m;
            assert!(
                acc <= limit * (1.0 + 1e-6),
                "segment {k}, θ {t}: {acc} > {limit}"
            );
        }
    }
}

/// A non-uniform mesh (segments halved where [`mecomap::recovery::refine`] would split them)
/// solves the brachistochrone to the cycloid's time within 1e-5 s (the Hermite–Simpson error
/// at 10 segments is ~3e-7 s, `val_mesh_refinement`); its [`ocp::OcpSolution::to_guess`] is
/// exact on the non-uniform mesh (τ from the collocation times: the initial point of the
/// guess is the solution's scaled point within 1e-12); and the solution carried onto a finer
/// non-uniform mesh by [`mecomap::recovery::refine::guess_on_meshes`] converges to the same
/// time.
#[test]
fn val_non_uniform_mesh_and_its_guess() {
    let tref = cycloid(2.0, 1.0, 9.81).0;
    let (mut problem, guess) = brachistochrone(2.0, 1.0, 9.81, 10);
    let mesh = vec![0.05, 0.05, 0.1, 0.2, 0.2, 0.1, 0.1, 0.05, 0.05, 0.1];
    assert!((mesh.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    problem.phases[0].mesh = mesh;
    let sol = ocp::solve(&problem, &guess, &settings()).unwrap();
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    let t = sol.phases[0].duration;
    eprintln!("non-uniform mesh: T={t:.9} ref={tref:.9}");
    assert!((t - tref).abs() < 1e-5, "{t} vs {tref}");
    let tr = Transcription::new(&problem).unwrap();
    let x = tr.initial_point(&sol.to_guess()).unwrap();
    let dmax = x
        .iter()
        .zip(&sol.nlp.x)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(dmax < 1e-12, "round trip of the guess: {dmax}");
    // onto a finer mesh (the 0.2 segments split in four)
    let finer: Vec<f64> = problem.phases[0]
        .mesh
        .iter()
        .flat_map(|&s| if s > 0.15 { vec![s / 4.0; 4] } else { vec![s] })
        .collect();
    let g2 = mecomap::recovery::refine::guess_on_meshes(&sol, std::slice::from_ref(&finer));
    problem.phases[0].mesh = finer;
    let sol2 = ocp::solve(&problem, &g2, &settings()).unwrap();
    assert_eq!(sol2.status, Status::Optimal, "{}", sol2.message);
    eprintln!(
        "finer: T={:.9} in {} iterations (cold: {})",
        sol2.phases[0].duration, sol2.iterations, sol.iterations
    );
    assert!((sol2.phases[0].duration - tref).abs() < 1e-5);
}

/// The largest difference of `a` and `b` over the largest |b| (0 when b vanishes).
fn relative_gap(a: &[Vec<f64>], b: &[Vec<f64>], pick: impl Fn(&[f64]) -> Vec<f64>) -> f64 {
    let (mut gap, mut size) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        for (p, q) in pick(x).iter().zip(pick(y)) {
            gap = gap.max((p - q).abs());
            size = size.max(q.abs());
        }
    }
    if size > 0.0 {
        gap / size
    } else {
        gap
    }
}

/// The multipliers of an optimum carried onto a refined mesh
/// ([`ocp::carried_multipliers`]: the Simpson defects' multipliers are costates, the Hermite
/// defects', the path rows' and the bounds' scale with the segment lengths) against the
/// multipliers of the refined problem's own optimum, on the acceleration-limited landing
/// with interior path points (the limit active along the burn, the throttle at a bound, an
/// event row and a static parameter): burn segments halved, the first coast segment split in
/// four. The reference is the refined optimum solved from the same primal guess without any
/// multipliers. Tolerances: the Hermite–Simpson costate estimates converge as O(h²) (Betts
/// 2010, §4.11), so halving the segments moves them by a fraction of their size at six
/// segments (observed 0.5 % for both kinds of defect rows; without the h scaling of the
/// Hermite rows their error would be 50 % on the halved segments): 2 % of the largest |β|,
/// event multipliers 1 % (observed 5e-10). And the carried start
/// converges in fewer interior-point iterations than the start from the least-squares
/// multipliers at the same barrier (μ₀ = 1e-7).
#[test]
fn val_carried_multipliers_on_a_refined_mesh() {
    let vl = VerticalLanding::default();
    let (mut problem, guess) = min_mass_problem(&vl, 6, Some(6.0 * 9.81));
    problem.phases[1].path_interior_fractions = vec![0.25, 0.75];
    let mut st = settings();
    st.method = mecomap::nlp::NlpMethod::InteriorPoint;
    st.tol_optimality = 1e-9;
    let sol = ocp::solve(&problem, &guess, &st).unwrap();
    assert_eq!(sol.status, Status::Optimal, "{}", sol.message);
    let old = problem.clone();
    let meshes: Vec<Vec<f64>> = vec![
        problem.phases[0]
            .mesh
            .iter()
            .enumerate()
            .flat_map(|(k, &s)| if k == 0 { vec![s / 4.0; 4] } else { vec![s] })
            .collect(),
        problem.phases[1]
            .mesh
            .iter()
            .flat_map(|&s| [s / 2.0, s / 2.0])
            .collect(),
    ];
    let primal = mecomap::recovery::refine::guess_on_meshes(&sol, &meshes);
    for (ph, m) in problem.phases.iter_mut().zip(meshes) {
        ph.mesh = m;
    }
    let carried = ocp::carried_multipliers(&old, &sol, &problem).expect("carried");
    let reference = ocp::solve(&problem, &primal, &st).unwrap();
    assert_eq!(reference.status, Status::Optimal, "{}", reference.message);
    // the carried vector read through the refined layout
    let mut as_solution = reference.nlp.clone();
    as_solution.multipliers = carried.constraints.clone();
    let mut tr = Transcription::new(&problem).unwrap();
    let c = tr.extract(&as_solution);
    let nx = 3;
    for (p, (cp, rp)) in c.phases.iter().zip(&reference.phases).enumerate() {
        let simpson = relative_gap(&cp.defect_multipliers, &rp.defect_multipliers, |d| {
            d[nx..].to_vec()
        });
        let hermite = relative_gap(&cp.defect_multipliers, &rp.defect_multipliers, |d| {
            d[..nx].to_vec()
        });
        eprintln!("phase {p}: Simpson rows {simpson:.2e}, Hermite rows {hermite:.2e} (relative)");
        assert!(
            simpson < 0.02,
            "phase {p} Simpson multipliers off by {simpson}"
        );
        assert!(
            hermite < 0.02,
            "phase {p} Hermite multipliers off by {hermite}"
        );
    }
    let events = relative_gap(&c.event_multipliers, &reference.event_multipliers, |e| {
        e.to_vec()
    });
    eprintln!("events {events:.2e}");
    assert!(events < 0.01, "event multipliers off by {events}");
    // the warm starts: the same primal point and barrier, with and without the carried duals
    let mut warm = st.clone();
    warm.warm_start = true;
    warm.central_bound_multipliers = true;
    warm.warm_start_mu = 1e-7;
    warm.warm_dual_mu_min = 1e-7;
    let without = ocp::solve(&problem, &primal, &warm).unwrap();
    let mut with_duals = primal.clone();
    with_duals.multipliers = Some(carried);
    let with = ocp::solve(&problem, &with_duals, &warm).unwrap();
    eprintln!(
        "warm start: {} iterations with the carried multipliers, {} without",
        with.iterations, without.iterations
    );
    assert_eq!(with.status, Status::Optimal, "{}", with.message);
    assert!((with.parameters[0] - reference.parameters[0]).abs() < 1e-6);
    assert!(with.iterations < without.iterations);
}
