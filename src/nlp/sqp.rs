//! Sℓ1QP: a trust-region SQP method on the ℓ1 exact penalty function, with convexified exact
//! Hessians and clarabel subproblems.
//!
//! Merit function φ(x) = f(x) + ν Σ viol_i(g(x)), viol_i = max(cl_i − g_i, 0) + max(g_i − cu_i, 0).
//! Each iteration solves the elastic subproblem of [`super::qp`] (always feasible), computes the
//! predicted reduction pred = φ(x) − [f + ∇fᵀd + ½dᵀHd + ν Σ viol_i(g + Jd)] and the actual
//! reduction ared = φ(x) − φ(x + d), accepts the step if ρ = ared/pred ≥ η and adapts the
//! ∞-norm trust region Δ (Fletcher 1985; Nocedal & Wright 2006, Alg. 18.4 and §18.5).
//! A rejected step is retried once with a second-order correction (the constraint values at
//! x + d in the constant term of the same subproblem), which avoids the Maratos effect.
//! The penalty is steered (Byrd, Nocedal & Waltz 2008): when the elastic slacks are active, ν is
//! raised tenfold as long as that lowers the linearised violation by ≥ 10 %.
//!
//! H is the exact Hessian of the Lagrangian supplied block-wise by the problem, each non-convex
//! block made positive semi-definite by eigenvalue clipping (or mirroring).
//!
//! Termination is on the scaled KKT conditions of the original NLP only: constraint violation
//! ≤ tol_feasibility, ‖∇f + Jᵀλ + z‖∞ ≤ tol_optimality, complementarity ≤ tol_complementarity,
//! with λ, z the duals of clarabel's last subproblem (the step size never terminates a solve).

// Index loops mirror the equations (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use nalgebra::DMatrix;

use super::problem::{HessianBlockShape, Nlp, SocConstraint};
use super::qp::{ConRows, QpResult, Subproblem};
use super::settings::{Convexification, SqpSettings};
use super::solution::{NlpSolution, SolveStats, Status};
use super::{NlpError, Result};

/// Sℓ1QP solver (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct SqpSolver {
    /// Settings.
    pub settings: SqpSettings,
}

/// ∞-norm and 1-norm of the violation of cl ≤ g ≤ cu.
/// The status of a run that can make no more progress: `infeasible` while the constraints are
/// still violated beyond the tolerance, otherwise `numerical_failure`.
fn stalled_status(violation_max: f64, tol_feasibility: f64) -> Status {
    if violation_max > tol_feasibility {
        Status::Infeasible
    } else {
        Status::NumericalFailure
    }
}

fn violation(g: &[f64], cl: &[f64], cu: &[f64]) -> (f64, f64) {
    let mut mx: f64 = 0.0;
    let mut sum = 0.0;
    for i in 0..g.len() {
        let v = (cl[i] - g[i]).max(0.0) + (g[i] - cu[i]).max(0.0);
        mx = mx.max(v);
        sum += v;
    }
    (mx, sum)
}

fn is_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Makes a dense symmetric k×k block positive semi-definite in place.
fn convexify(block: &mut [f64], k: usize, floor: f64, mode: Convexification) {
    if k == 0 {
        return;
    }
    if k == 1 {
        let v = block[0];
        block[0] = match mode {
            Convexification::Clip => v.max(floor),
            Convexification::Mirror => v.abs().max(floor),
        };
        return;
    }
    let m = DMatrix::from_row_slice(k, k, block);
    let eig = m.symmetric_eigen();
    let mut vals = eig.eigenvalues.clone();
    let mut changed = false;
    for v in vals.iter_mut() {
        let nv = match mode {
            Convexification::Clip => v.max(floor),
            Convexification::Mirror => v.abs().max(floor),
        };
        if nv != *v {
            changed = true;
            *v = nv;
        }
    }
    if !changed {
        return;
    }
    let q = &eig.eigenvectors;
    for i in 0..k {
        for j in 0..k {
            let mut s = 0.0;
            for l in 0..k {
                s += q[(i, l)] * vals[l] * q[(j, l)];
            }
            block[i * k + j] = s;
        }
    }
}

struct Kkt {
    stationarity: f64,
    complementarity: f64,
}

/// Problem data fixed for a solve.
struct Data {
    n: usize,
    m: usize,
    lb: Vec<f64>,
    ub: Vec<f64>,
    cl: Vec<f64>,
    cu: Vec<f64>,
    jac: Vec<(usize, usize)>,
    shapes: Vec<HessianBlockShape>,
    socs: Vec<SocConstraint>,
}

impl Data {
    fn jd(&self, jac_vals: &[f64], d_full: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for (&(r, c), v) in self.jac.iter().zip(jac_vals) {
            out[r] += v * d_full[c];
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn kkt(
        &self,
        sub: &Subproblem,
        x: &[f64],
        g: &[f64],
        grad: &[f64],
        jac_vals: &[f64],
        qp: &QpResult,
        zb: &[f64],
        z_out: &mut [f64],
    ) -> Kkt {
        let mut r = grad.to_vec();
        for (&(ri, c), v) in self.jac.iter().zip(jac_vals) {
            r[c] += qp.lambda[ri] * v;
        }
        sub.add_soc_gradient(&qp.soc_duals, &mut r);
        let mut stat: f64 = 0.0;
        let mut compl: f64 = 0.0;
        z_out.iter_mut().for_each(|v| *v = 0.0);
        for (q, &j) in sub.free.iter().enumerate() {
            let z = zb[q];
            z_out[j] = z;
            stat = stat.max((r[j] + z).abs());
            let dist = if z > 0.0 {
                self.ub[j] - x[j]
            } else {
                x[j] - self.lb[j]
            };
            if z != 0.0 {
                compl = compl.max(z.abs() * if dist.is_finite() { dist.abs() } else { 1.0 });
            }
        }
        for (i, cr) in sub.con_rows.iter().enumerate() {
            if let ConRows::Ineq { .. } = cr {
                let l = qp.lambda[i];
                let dist = if l > 0.0 {
                    self.cu[i] - g[i]
                } else {
                    g[i] - self.cl[i]
                };
                if l != 0.0 {
                    compl = compl.max(l.abs() * if dist.is_finite() { dist.abs() } else { 1.0 });
                }
            }
        }
        Kkt {
            stationarity: stat,
            complementarity: compl,
        }
    }
}

/// Values at an iterate.
struct Point {
    x: Vec<f64>,
    f: f64,
    g: Vec<f64>,
}

impl SqpSolver {
    /// A solver with the given settings.
    pub fn new(settings: SqpSettings) -> Self {
        Self { settings }
    }

    /// Solves the NLP from the starting point `x0` (projected onto the bounds).
    ///
    /// Returns an error only for a malformed problem (dimensions, NaN or crossed bounds,
    /// structure indices out of range); every numerical outcome is a [`Status`].
    pub fn solve<P: Nlp + ?Sized>(&self, nlp: &mut P, x0: &[f64]) -> Result<NlpSolution> {
        let t_start = Instant::now();
        let st = &self.settings;
        let data = Self::validate(nlp, x0)?;
        let (n, m) = (data.n, data.m);
        let mut stats = SolveStats::default();
        let mut t_eval = 0.0;
        let mut t_qp = 0.0;

        let fixed: Vec<bool> = (0..n).map(|j| data.lb[j] == data.ub[j]).collect();
        let mut x: Vec<f64> = (0..n)
            .map(|j| x0[j].max(data.lb[j]).min(data.ub[j]))
            .collect();
        for s in &data.socs {
            project_soc(s, &mut x, &fixed);
        }
        let block_vars: Vec<Vec<usize>> = data.shapes.iter().map(|s| s.vars.clone()).collect();
        let mut sub = Subproblem::new(
            &fixed,
            &data.cl,
            &data.cu,
            &data.jac,
            &block_vars,
            &data.socs,
            st.qp_max_iterations,
            st.qp_tolerance,
            st.qp_iterative_refinement,
        );
        let nf = sub.num_free();
        let free = sub.free.clone();

        let mut g = vec![0.0; m];
        let mut grad = vec![0.0; n];
        let mut jac_vals = vec![0.0; data.jac.len()];
        let mut blocks: Vec<Vec<f64>> = data
            .shapes
            .iter()
            .map(|s| vec![0.0; s.vars.len().pow(2)])
            .collect();
        let mut cblocks = blocks.clone();
        let mut lambda = vec![0.0; m];
        let mut z_bounds = vec![0.0; n];

        let finish = |status: Status,
                      message: String,
                      pt: &Point,
                      lambda: &[f64],
                      z: &[f64],
                      kkt: (f64, f64),
                      nu: f64,
                      mut stats: SolveStats,
                      t_eval: f64,
                      t_qp: f64| {
            stats.time_total_s = t_start.elapsed().as_secs_f64();
            stats.time_eval_s = t_eval;
            stats.time_qp_s = t_qp;
            if st.verbose {
                eprintln!(
                    "sqp end: {:?} after {} iterations, {:.2} s ({:.2} s evaluations, {:.2} s subproblems, {} QP iterations)",
                    status, stats.iterations, stats.time_total_s, t_eval, t_qp, stats.qp_iterations
                );
            }
            NlpSolution {
                status,
                message,
                x: pt.x.clone(),
                objective: pt.f,
                constraints: pt.g.clone(),
                multipliers: lambda.to_vec(),
                bound_multipliers: z.to_vec(),
                constraint_violation: if pt.g.is_empty() {
                    0.0
                } else {
                    violation(&pt.g, &data.cl, &data.cu).0
                },
                kkt_residual: kkt.0,
                complementarity: kkt.1,
                penalty: nu,
                stats,
            }
        };

        // initial evaluation
        let te = Instant::now();
        let f0 = nlp.objective(&x);
        let c0 = nlp.constraints(&x, &mut g);
        let d0 = nlp
            .gradient(&x, &mut grad)
            .and_then(|_| nlp.jacobian(&x, &mut jac_vals));
        let h0 = nlp.hessian(&x, 1.0, &lambda, &mut blocks);
        t_eval += te.elapsed().as_secs_f64();
        let f = match (f0, c0, d0, h0) {
            (Ok(f), Ok(()), Ok(()), Ok(()))
                if f.is_finite()
                    && is_finite(&g)
                    && is_finite(&grad)
                    && is_finite(&jac_vals)
                    && blocks.iter().all(|b| is_finite(b)) =>
            {
                f
            }
            (f0, c0, d0, h0) => {
                let why = [f0.err(), c0.err(), d0.err(), h0.err()]
                    .into_iter()
                    .flatten()
                    .map(|e| e.to_string())
                    .next()
                    .unwrap_or_else(|| "non-finite value at the starting point".into());
                let pt = Point { x, f: f64::NAN, g };
                return Ok(finish(
                    Status::NumericalFailure,
                    why,
                    &pt,
                    &lambda,
                    &z_bounds,
                    (f64::NAN, f64::NAN),
                    st.penalty_init,
                    stats,
                    t_eval,
                    t_qp,
                ));
            }
        };
        let mut pt = Point { x, f, g };
        let mut nu = st.penalty_init;
        let mut radius = st.trust_radius_init;
        let mut last_qp: Option<QpResult> = None;
        let mut last_zb = vec![0.0; nf];
        let mut kkt_now = (f64::INFINITY, f64::INFINITY);
        let mut qp_failures = 0usize;
        let mut stalls = 0usize;
        let mut infeasible_count = 0usize;
        let mut d_full = vec![0.0; n];
        let mut jd = vec![0.0; m];
        let mut lin = vec![0.0; m];
        let mut gt = vec![0.0; m];
        let mut gc = vec![0.0; m];

        for iter in 0..st.max_iterations {
            stats.iterations = iter;
            if st.deadline.is_some_and(|d| Instant::now() >= d) {
                return Ok(finish(
                    Status::IterationLimit,
                    "time budget reached".into(),
                    &pt,
                    &lambda,
                    &z_bounds,
                    kkt_now,
                    nu,
                    stats,
                    t_eval,
                    t_qp,
                ));
            }
            let (viol_max, viol1) = violation(&pt.g, &data.cl, &data.cu);
            if let Some(qp) = &last_qp {
                let k = data.kkt(
                    &sub,
                    &pt.x,
                    &pt.g,
                    &grad,
                    &jac_vals,
                    qp,
                    &last_zb,
                    &mut z_bounds,
                );
                kkt_now = (k.stationarity, k.complementarity);
                if viol_max <= st.tol_feasibility
                    && k.stationarity <= st.tol_optimality
                    && k.complementarity <= st.tol_complementarity
                {
                    return Ok(finish(
                        Status::Optimal,
                        "KKT conditions satisfied".into(),
                        &pt,
                        &lambda,
                        &z_bounds,
                        kkt_now,
                        nu,
                        stats,
                        t_eval,
                        t_qp,
                    ));
                }
            }

            // subproblem data
            let tq = Instant::now();
            for (cb, (b, s)) in cblocks.iter_mut().zip(blocks.iter().zip(&data.shapes)) {
                cb.copy_from_slice(b);
                if !s.convex {
                    convexify(
                        cb,
                        s.vars.len(),
                        st.hessian_min_eigenvalue,
                        st.convexification,
                    );
                }
            }
            sub.set_hessian(&cblocks, st.proximal_regularisation);
            sub.set_jacobian(&jac_vals);
            sub.set_gradient(&grad, nu);
            sub.set_rhs(&pt.g, &data.cl, &data.cu, &pt.x, &data.lb, &data.ub, radius);
            let mut qp = sub.solve(m);
            stats.qp_solves += 1;
            t_qp += tq.elapsed().as_secs_f64();
            let Some(mut qpr) = qp.take() else {
                qp_failures += 1;
                radius *= 0.25;
                if qp_failures > 5 || radius < st.trust_radius_min {
                    return Ok(finish(
                        Status::NumericalFailure,
                        "subproblem solver failed repeatedly".into(),
                        &pt,
                        &lambda,
                        &z_bounds,
                        kkt_now,
                        nu,
                        stats,
                        t_eval,
                        t_qp,
                    ));
                }
                continue;
            };
            qp_failures = 0;
            stats.qp_iterations += qpr.iterations as usize;
            let lin_viol =
                |qpr: &QpResult, d_full: &mut Vec<f64>, jd: &mut Vec<f64>, lin: &mut Vec<f64>| {
                    d_full.iter_mut().for_each(|v| *v = 0.0);
                    for (q, &j) in free.iter().enumerate() {
                        d_full[j] = qpr.d[q];
                    }
                    data.jd(&jac_vals, d_full, jd);
                    for i in 0..m {
                        lin[i] = pt.g[i] + jd[i];
                    }
                    violation(lin, &data.cl, &data.cu).1
                };
            let mut lin1 = lin_viol(&qpr, &mut d_full, &mut jd, &mut lin);
            // penalty steering, only when the linearisation is meaningfully inconsistent
            let lin_max = |lin: &[f64]| violation(lin, &data.cl, &data.cu).0;
            let mut tries = 0;
            while lin_max(&lin) > 0.1 * st.tol_feasibility
                && lin1 > 1e-6 * viol1
                && nu < st.penalty_max
                && tries < 2
            {
                tries += 1;
                let nu_try = (10.0 * nu).min(st.penalty_max);
                let tq = Instant::now();
                sub.set_penalty(nu_try);
                let alt = sub.solve(m);
                stats.qp_solves += 1;
                stats.penalty_resolves += 1;
                t_qp += tq.elapsed().as_secs_f64();
                let Some(alt) = alt else { break };
                stats.qp_iterations += alt.iterations as usize;
                let alt_lin = lin_viol(&alt, &mut d_full, &mut jd, &mut lin);
                if alt_lin < 0.9 * lin1 {
                    nu = nu_try;
                    qpr = alt;
                    lin1 = alt_lin;
                } else {
                    break;
                }
            }
            // restore d_full/jd for the chosen step
            lin1 = lin_viol(&qpr, &mut d_full, &mut jd, &mut lin);
            if lin_max(&lin) > 0.1 * st.tol_feasibility && lin1 > 1e-6 * viol1 {
                stats.elastic_subproblems += 1;
            }
            let gd: f64 = sub
                .free
                .iter()
                .enumerate()
                .map(|(q, &j)| grad[j] * qpr.d[q])
                .sum();
            let quad = sub.quad_form(&qpr.d);
            let phi = pt.f + nu * viol1;
            let pred = -(gd + quad) + nu * (viol1 - lin1);
            let dnorm = qpr.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));

            // bound duals of the subproblem
            let zb = qpr.bound_duals.clone();
            if viol_max > st.tol_feasibility && viol1 - lin1 <= 1e-8 * viol1 {
                infeasible_count += 1;
                if infeasible_count >= 3 {
                    lambda.copy_from_slice(&qpr.lambda);
                    return Ok(finish(Status::Infeasible, "constraint violation cannot be reduced (stationary point of the ℓ1 violation)".into(), &pt, &lambda, &z_bounds, kkt_now, nu, stats, t_eval, t_qp));
                }
            } else {
                infeasible_count = 0;
            }

            if st.verbose {
                eprintln!(
                    "sqp {iter:4} f {:+.8e} viol {viol_max:.2e} stat {:.2e} |d| {dnorm:.2e} Δ {radius:.2e} ν {nu:.1e} pred {pred:.2e} qp_it {}",
                    pt.f, kkt_now.0, qpr.iterations
                );
            }

            if pred <= 1e-14 * (1.0 + phi.abs()) {
                // the model predicts no decrease: x is stationary for the model
                let k = data.kkt(
                    &sub,
                    &pt.x,
                    &pt.g,
                    &grad,
                    &jac_vals,
                    &qpr,
                    &zb,
                    &mut z_bounds,
                );
                lambda.copy_from_slice(&qpr.lambda);
                kkt_now = (k.stationarity, k.complementarity);
                if viol_max <= st.tol_feasibility
                    && k.stationarity <= st.tol_optimality
                    && k.complementarity <= st.tol_complementarity
                {
                    return Ok(finish(
                        Status::Optimal,
                        "KKT conditions satisfied".into(),
                        &pt,
                        &lambda,
                        &z_bounds,
                        kkt_now,
                        nu,
                        stats,
                        t_eval,
                        t_qp,
                    ));
                }
                stalls += 1;
                radius *= 0.5;
                if stalls > 5 || radius < st.trust_radius_min {
                    let status = stalled_status(viol_max, st.tol_feasibility);
                    return Ok(finish(
                        status,
                        "no predicted decrease of the merit function".into(),
                        &pt,
                        &lambda,
                        &z_bounds,
                        kkt_now,
                        nu,
                        stats,
                        t_eval,
                        t_qp,
                    ));
                }
                last_qp = Some(qpr);
                last_zb = zb;
                continue;
            }
            stalls = 0;

            // trial point
            let trial = |nlp: &mut P,
                         d: &[f64],
                         gt: &mut Vec<f64>,
                         t_eval: &mut f64|
             -> Option<(Vec<f64>, f64)> {
                let mut xt = pt.x.clone();
                for (q, &j) in free.iter().enumerate() {
                    xt[j] = (pt.x[j] + d[q]).max(data.lb[j]).min(data.ub[j]);
                }
                let te = Instant::now();
                let ft = nlp.objective(&xt);
                let ct = nlp.constraints(&xt, gt);
                *t_eval += te.elapsed().as_secs_f64();
                match (ft, ct) {
                    (Ok(ft), Ok(())) if ft.is_finite() && is_finite(gt) => Some((xt, ft)),
                    _ => None,
                }
            };
            let eta = 1e-4;
            let mut accepted: Option<(Vec<f64>, f64, f64, f64)> = None; // x, f, rho, step norm
            if let Some((xt, ft)) = trial(nlp, &qpr.d, &mut gt, &mut t_eval) {
                let (vmax_t, v1_t) = violation(&gt, &data.cl, &data.cu);
                let phit = ft + nu * v1_t;
                let rho = (phi - phit) / pred;
                let obj_pred = -(gd + quad);
                if rho >= eta {
                    accepted = Some((xt, ft, rho, dnorm));
                } else if vmax_t <= 0.1 * st.tol_feasibility
                    && obj_pred > 0.0
                    && pt.f - ft >= eta * obj_pred
                {
                    // inside the feasibility band: accept on the objective alone
                    accepted = Some((xt, ft, (pt.f - ft) / obj_pred, dnorm));
                } else if st.second_order_correction {
                    // second-order correction: constant term g(x+d) − J d
                    for i in 0..m {
                        gc[i] = gt[i] - jd[i];
                    }
                    let tq = Instant::now();
                    sub.set_rhs(&gc, &data.cl, &data.cu, &pt.x, &data.lb, &data.ub, radius);
                    let soc = sub.solve(m);
                    stats.qp_solves += 1;
                    stats.second_order_attempts += 1;
                    t_qp += tq.elapsed().as_secs_f64();
                    if let Some(soc) = soc {
                        stats.qp_iterations += soc.iterations as usize;
                        let mut gs = vec![0.0; m];
                        if let Some((xs, fs)) = trial(nlp, &soc.d, &mut gs, &mut t_eval) {
                            let phis = fs + nu * violation(&gs, &data.cl, &data.cu).1;
                            let rhos = (phi - phis) / pred;
                            if rhos >= eta {
                                stats.second_order_corrections += 1;
                                let sn = soc.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                                gt.copy_from_slice(&gs);
                                accepted = Some((xs, fs, rhos, sn));
                            }
                        }
                    }
                }
            }
            lambda.copy_from_slice(&qpr.lambda);
            if st.verbose {
                match &accepted {
                    Some((_, ft, rho, sn)) => {
                        eprintln!(
                            "      accepted ρ {rho:.3} |s| {sn:.2e} Δf {:.2e}",
                            ft - pt.f
                        )
                    }
                    None => eprintln!("      rejected"),
                }
            }
            match accepted {
                Some((xt, ft, rho, sn)) => {
                    let te = Instant::now();
                    let mut grad_t = vec![0.0; n];
                    let mut jac_t = vec![0.0; jac_vals.len()];
                    let ok = nlp.gradient(&xt, &mut grad_t).is_ok()
                        && nlp.jacobian(&xt, &mut jac_t).is_ok()
                        && is_finite(&grad_t)
                        && is_finite(&jac_t);
                    t_eval += te.elapsed().as_secs_f64();
                    if !ok {
                        radius = 0.25 * dnorm.min(radius);
                    } else {
                        stats.accepted_steps += 1;
                        grad = grad_t;
                        jac_vals = jac_t;
                        pt = Point {
                            x: xt,
                            f: ft,
                            g: gt.clone(),
                        };
                        let te = Instant::now();
                        let mut nb = blocks.clone();
                        if nlp.hessian(&pt.x, 1.0, &lambda, &mut nb).is_ok()
                            && nb.iter().all(|b| is_finite(b))
                        {
                            blocks = nb;
                        }
                        t_eval += te.elapsed().as_secs_f64();
                        if rho > 0.75 && sn >= 0.8 * radius {
                            radius = (2.0 * radius).min(st.trust_radius_max);
                        } else if rho < 0.25 {
                            radius = 0.5 * sn.min(radius).max(st.trust_radius_min);
                        }
                    }
                }
                None => {
                    radius = 0.25 * dnorm.min(radius);
                }
            }
            last_qp = Some(qpr);
            last_zb = zb;
            if radius < st.trust_radius_min {
                let (viol_max, _) = violation(&pt.g, &data.cl, &data.cu);
                let status = stalled_status(viol_max, st.tol_feasibility);
                return Ok(finish(
                    status,
                    "trust region collapsed".into(),
                    &pt,
                    &lambda,
                    &z_bounds,
                    kkt_now,
                    nu,
                    stats,
                    t_eval,
                    t_qp,
                ));
            }
        }
        stats.iterations = st.max_iterations;
        // final KKT check
        if let Some(qp) = &last_qp {
            let k = data.kkt(
                &sub,
                &pt.x,
                &pt.g,
                &grad,
                &jac_vals,
                qp,
                &last_zb,
                &mut z_bounds,
            );
            kkt_now = (k.stationarity, k.complementarity);
            let (viol_max, _) = violation(&pt.g, &data.cl, &data.cu);
            if viol_max <= st.tol_feasibility
                && k.stationarity <= st.tol_optimality
                && k.complementarity <= st.tol_complementarity
            {
                return Ok(finish(
                    Status::Optimal,
                    "KKT conditions satisfied".into(),
                    &pt,
                    &lambda,
                    &z_bounds,
                    kkt_now,
                    nu,
                    stats,
                    t_eval,
                    t_qp,
                ));
            }
        }
        Ok(finish(
            Status::IterationLimit,
            "iteration limit reached".into(),
            &pt,
            &lambda,
            &z_bounds,
            kkt_now,
            nu,
            stats,
            t_eval,
            t_qp,
        ))
    }

    fn validate<P: Nlp + ?Sized>(nlp: &P, x0: &[f64]) -> Result<Data> {
        let super::problem::CheckedProblem {
            n,
            m,
            lb,
            ub,
            cl,
            cu,
            jac,
            shapes,
        } = super::problem::check_problem(nlp, x0)?;
        let socs = nlp.soc_constraints();
        for s in &socs {
            if s.vars.len() != s.factor.len() || s.vars.len() != s.offset.len() || s.vars.is_empty()
            {
                return Err(NlpError::Dimension {
                    what: "SOC factor/offset",
                    expected: s.vars.len(),
                    got: s.factor.len().min(s.offset.len()),
                });
            }
            if let Some(&v) = s.vars.iter().find(|&&v| v >= n) {
                return Err(NlpError::Structure {
                    what: "SOC",
                    row: v,
                    col: v,
                });
            }
            if !(s.radius > 0.0 && s.radius.is_finite()) {
                return Err(NlpError::Bounds {
                    what: "SOC radius",
                    index: 0,
                    lower: 0.0,
                    upper: s.radius,
                });
            }
        }
        Ok(Data {
            n,
            m,
            lb,
            ub,
            cl,
            cu,
            jac,
            shapes,
            socs,
        })
    }
}

/// Scales the free part of an SOC block towards its centre until it holds.
fn project_soc(s: &SocConstraint, x: &mut [f64], fixed: &[bool]) {
    let norm: f64 = s
        .vars
        .iter()
        .enumerate()
        .map(|(l, &v)| (s.factor[l] * x[v] + s.offset[l]).powi(2))
        .sum::<f64>()
        .sqrt();
    if norm <= s.radius * (1.0 - 1e-9) {
        return;
    }
    let k = s.radius * 0.999 / norm;
    for (l, &v) in s.vars.iter().enumerate() {
        if !fixed[v] && s.factor[l] != 0.0 {
            let y = (s.factor[l] * x[v] + s.offset[l]) * k;
            x[v] = (y - s.offset[l]) / s.factor[l];
        }
    }
}
