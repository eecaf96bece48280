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

/// The status of a run that can make no more progress: `infeasible` while the constraints are
/// still violated beyond the tolerance, otherwise `numerical_failure`.
fn stalled_status(violation_max: f64, tol_feasibility: f64) -> Status {
    if violation_max > tol_feasibility {
        Status::Infeasible
    } else {
        Status::NumericalFailure
    }
}

/// ∞-norm and 1-norm of the violation of cl ≤ g ≤ cu.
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

/// Acceptance threshold η of the ratio ρ = ared/pred.
const ETA: f64 = 1e-4;

/// A trial point accepted by the step test: x, f, ρ and the ∞-norm of the step taken.
type Accepted = (Vec<f64>, f64, f64, f64);

/// The model's predictions for the subproblem step: the merit φ(x), the predicted reduction
/// pred, the predicted objective reduction −(∇fᵀd + ½dᵀHd) and ‖d‖∞.
struct Prediction {
    phi: f64,
    pred: f64,
    obj_pred: f64,
    dnorm: f64,
}

/// The state of one Sℓ1QP solve: the iterate with its derivatives and Hessian blocks, the
/// multipliers, the penalty ν and trust radius Δ, the subproblem of the last iteration, the
/// counters of failures and stalls, work buffers and timings.
struct SqpRun<'a> {
    st: &'a SqpSettings,
    data: Data,
    sub: Subproblem,
    t_start: Instant,
    stats: SolveStats,
    t_eval: f64,
    t_qp: f64,
    pt: Point,
    grad: Vec<f64>,
    jac_vals: Vec<f64>,
    blocks: Vec<Vec<f64>>,
    /// The convexified Hessian blocks given to the subproblem.
    cblocks: Vec<Vec<f64>>,
    lambda: Vec<f64>,
    z_bounds: Vec<f64>,
    nu: f64,
    radius: f64,
    last_qp: Option<QpResult>,
    last_zb: Vec<f64>,
    /// (stationarity, complementarity) of the last KKT evaluation.
    kkt_now: (f64, f64),
    qp_failures: usize,
    stalls: usize,
    infeasible_count: usize,
    /// The subproblem step on all variables (zero on the fixed ones).
    d_full: Vec<f64>,
    /// J d.
    jd: Vec<f64>,
    /// g + J d.
    lin: Vec<f64>,
    /// g at the trial point.
    gt: Vec<f64>,
    /// Constant term g(x + d) − J d of the second-order correction.
    gc: Vec<f64>,
}

/// f and g (into `gt`) at the trial point x + d (d on the free variables, the result projected
/// onto the bounds); None on an evaluation failure or a non-finite value.
fn trial<P: Nlp + ?Sized>(
    pt: &Point,
    free: &[usize],
    data: &Data,
    nlp: &mut P,
    d: &[f64],
    gt: &mut [f64],
    t_eval: &mut f64,
) -> Option<(Vec<f64>, f64)> {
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
}

impl<'a> SqpRun<'a> {
    /// The state at the starting point `x0` projected onto the bounds and the cones, with the
    /// subproblem structure built; nothing evaluated yet.
    fn new(st: &'a SqpSettings, data: Data, x0: &[f64], t_start: Instant) -> Self {
        let (n, m) = (data.n, data.m);
        let fixed: Vec<bool> = (0..n).map(|j| data.lb[j] == data.ub[j]).collect();
        let mut x: Vec<f64> = (0..n)
            .map(|j| x0[j].max(data.lb[j]).min(data.ub[j]))
            .collect();
        for s in &data.socs {
            project_soc(s, &mut x, &fixed);
        }
        let block_vars: Vec<Vec<usize>> = data.shapes.iter().map(|s| s.vars.clone()).collect();
        let sub = Subproblem::new(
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
        let blocks: Vec<Vec<f64>> = data
            .shapes
            .iter()
            .map(|s| vec![0.0; s.vars.len().pow(2)])
            .collect();
        Self {
            st,
            sub,
            t_start,
            stats: SolveStats::default(),
            t_eval: 0.0,
            t_qp: 0.0,
            pt: Point {
                x,
                f: f64::NAN,
                g: vec![0.0; m],
            },
            grad: vec![0.0; n],
            jac_vals: vec![0.0; data.jac.len()],
            cblocks: blocks.clone(),
            blocks,
            lambda: vec![0.0; m],
            z_bounds: vec![0.0; n],
            nu: st.penalty_init,
            radius: st.trust_radius_init,
            last_qp: None,
            last_zb: vec![0.0; nf],
            kkt_now: (f64::NAN, f64::NAN),
            qp_failures: 0,
            stalls: 0,
            infeasible_count: 0,
            d_full: vec![0.0; n],
            jd: vec![0.0; m],
            lin: vec![0.0; m],
            gt: vec![0.0; m],
            gc: vec![0.0; m],
            data,
        }
    }

    /// Evaluates f, g, ∇f, J and the Hessian blocks (λ = 0) at the starting point. Returns the
    /// reason when an evaluation fails or a value is not finite.
    fn initial_evaluation<P: Nlp + ?Sized>(&mut self, nlp: &mut P) -> Option<String> {
        let x = &self.pt.x;
        let te = Instant::now();
        let f0 = nlp.objective(x);
        let c0 = nlp.constraints(x, &mut self.pt.g);
        let d0 = nlp
            .gradient(x, &mut self.grad)
            .and_then(|_| nlp.jacobian(x, &mut self.jac_vals));
        let h0 = nlp.hessian(x, 1.0, &self.lambda, &mut self.blocks);
        self.t_eval += te.elapsed().as_secs_f64();
        match (f0, c0, d0, h0) {
            (Ok(f), Ok(()), Ok(()), Ok(()))
                if f.is_finite()
                    && is_finite(&self.pt.g)
                    && is_finite(&self.grad)
                    && is_finite(&self.jac_vals)
                    && self.blocks.iter().all(|b| is_finite(b)) =>
            {
                self.pt.f = f;
                self.kkt_now = (f64::INFINITY, f64::INFINITY);
                None
            }
            (f0, c0, d0, h0) => Some(
                [f0.err(), c0.err(), d0.err(), h0.err()]
                    .into_iter()
                    .flatten()
                    .map(|e| e.to_string())
                    .next()
                    .unwrap_or_else(|| "non-finite value at the starting point".into()),
            ),
        }
    }

    /// The solution with the current iterate, multipliers and statistics.
    fn finish(self, status: Status, message: String) -> NlpSolution {
        let mut stats = self.stats;
        stats.time_total_s = self.t_start.elapsed().as_secs_f64();
        stats.time_eval_s = self.t_eval;
        stats.time_qp_s = self.t_qp;
        if self.st.verbose {
            eprintln!(
                "sqp end: {:?} after {} iterations, {:.2} s ({:.2} s evaluations, {:.2} s subproblems, {} QP iterations)",
                status, stats.iterations, stats.time_total_s, self.t_eval, self.t_qp, stats.qp_iterations
            );
        }
        let pt = self.pt;
        NlpSolution {
            status,
            message,
            constraint_violation: if pt.g.is_empty() {
                0.0
            } else {
                violation(&pt.g, &self.data.cl, &self.data.cu).0
            },
            x: pt.x,
            objective: pt.f,
            constraints: pt.g,
            multipliers: self.lambda,
            bound_multipliers: self.z_bounds,
            kkt_residual: self.kkt_now.0,
            complementarity: self.kkt_now.1,
            penalty: self.nu,
            stats,
        }
    }

    /// The KKT test of the NLP at the current iterate with the duals of the last subproblem
    /// (module documentation): true when the violation `viol_max`, the stationarity and the
    /// complementarity are within their tolerances. Updates the bound multipliers and
    /// `kkt_now`; false before the first subproblem.
    fn last_kkt_holds(&mut self, viol_max: f64) -> bool {
        let Some(qp) = &self.last_qp else {
            return false;
        };
        let k = self.data.kkt(
            &self.sub,
            &self.pt.x,
            &self.pt.g,
            &self.grad,
            &self.jac_vals,
            qp,
            &self.last_zb,
            &mut self.z_bounds,
        );
        self.kkt_now = (k.stationarity, k.complementarity);
        viol_max <= self.st.tol_feasibility
            && k.stationarity <= self.st.tol_optimality
            && k.complementarity <= self.st.tol_complementarity
    }

    /// One iteration: the termination tests, the elastic subproblem with penalty steering, the
    /// trial step with its acceptance and the trust-region update (Nocedal & Wright 2006,
    /// Alg. 18.4). Returns the status and message that end the solve, if any.
    fn iteration<P: Nlp + ?Sized>(&mut self, nlp: &mut P, iter: usize) -> Option<(Status, String)> {
        let st = self.st;
        self.stats.iterations = iter;
        if st.deadline.is_some_and(|d| Instant::now() >= d) {
            return Some((Status::IterationLimit, "time budget reached".into()));
        }
        if st.iteration_budget.as_ref().is_some_and(|b| !b.take()) {
            return Some((
                Status::IterationLimit,
                super::settings::ITERATION_BUDGET_REACHED.into(),
            ));
        }
        let (viol_max, viol1) = violation(&self.pt.g, &self.data.cl, &self.data.cu);
        if self.last_kkt_holds(viol_max) {
            return Some((Status::Optimal, "KKT conditions satisfied".into()));
        }
        let Some(qpr) = self.solve_subproblem() else {
            self.qp_failures += 1;
            self.radius *= 0.25;
            if self.qp_failures > 5 || self.radius < st.trust_radius_min {
                return Some((
                    Status::NumericalFailure,
                    "subproblem solver failed repeatedly".into(),
                ));
            }
            return None;
        };
        self.qp_failures = 0;
        self.stats.qp_iterations += qpr.iterations as usize;
        let (qpr, lin1) = self.steer_penalty(qpr, viol1);
        let gd: f64 = self
            .sub
            .free
            .iter()
            .enumerate()
            .map(|(q, &j)| self.grad[j] * qpr.d[q])
            .sum();
        let quad = self.sub.quad_form(&qpr.d);
        let obj_pred = -(gd + quad);
        let pr = Prediction {
            phi: self.pt.f + self.nu * viol1,
            pred: obj_pred + self.nu * (viol1 - lin1),
            obj_pred,
            dnorm: qpr.d.iter().fold(0.0f64, |a, v| a.max(v.abs())),
        };

        // bound duals of the subproblem
        let zb = qpr.bound_duals.clone();
        if viol_max > st.tol_feasibility && viol1 - lin1 <= 1e-8 * viol1 {
            self.infeasible_count += 1;
            if self.infeasible_count >= 3 {
                self.lambda.copy_from_slice(&qpr.lambda);
                return Some((
                    Status::Infeasible,
                    "constraint violation cannot be reduced (stationary point of the ℓ1 violation)"
                        .into(),
                ));
            }
        } else {
            self.infeasible_count = 0;
        }

        if st.verbose {
            eprintln!(
                "sqp {iter:4} f {:+.8e} viol {viol_max:.2e} stat {:.2e} |d| {:.2e} Δ {:.2e} ν {:.1e} pred {:.2e} qp_it {}",
                self.pt.f, self.kkt_now.0, pr.dnorm, self.radius, self.nu, pr.pred, qpr.iterations
            );
        }

        if pr.pred <= 1e-14 * (1.0 + pr.phi.abs()) {
            return self.model_stationary(qpr, zb, viol_max);
        }
        self.stalls = 0;

        let accepted = self.trial_step(nlp, &qpr, &pr);
        self.lambda.copy_from_slice(&qpr.lambda);
        if st.verbose {
            match &accepted {
                Some((_, ft, rho, sn)) => {
                    eprintln!(
                        "      accepted ρ {rho:.3} |s| {sn:.2e} Δf {:.2e}",
                        ft - self.pt.f
                    )
                }
                None => eprintln!("      rejected"),
            }
        }
        self.take_step(nlp, accepted, pr.dnorm);
        self.last_qp = Some(qpr);
        self.last_zb = zb;
        if self.radius < st.trust_radius_min {
            let (viol_max, _) = violation(&self.pt.g, &self.data.cl, &self.data.cu);
            let status = stalled_status(viol_max, st.tol_feasibility);
            return Some((status, "trust region collapsed".into()));
        }
        None
    }

    /// Sets up the subproblem at the iterate (the Hessian blocks convexified, J, ∇f, ν, the
    /// constant terms and Δ) and solves it; None when clarabel fails.
    fn solve_subproblem(&mut self) -> Option<QpResult> {
        let st = self.st;
        let tq = Instant::now();
        for (cb, (b, s)) in self
            .cblocks
            .iter_mut()
            .zip(self.blocks.iter().zip(&self.data.shapes))
        {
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
        self.sub
            .set_hessian(&self.cblocks, st.proximal_regularisation);
        self.sub.set_jacobian(&self.jac_vals);
        self.sub.set_gradient(&self.grad, self.nu);
        let d = &self.data;
        self.sub.set_rhs(
            &self.pt.g,
            &d.cl,
            &d.cu,
            &self.pt.x,
            &d.lb,
            &d.ub,
            self.radius,
        );
        let qp = self.sub.solve(d.m);
        self.stats.qp_solves += 1;
        self.t_qp += tq.elapsed().as_secs_f64();
        qp
    }

    /// The ℓ1 violation of the linearised constraints g + J d at the step of `qpr`; leaves d
    /// (all variables) in `d_full`, J d in `jd` and g + J d in `lin`.
    fn lin_viol(&mut self, qpr: &QpResult) -> f64 {
        self.d_full.iter_mut().for_each(|v| *v = 0.0);
        for (q, &j) in self.sub.free.iter().enumerate() {
            self.d_full[j] = qpr.d[q];
        }
        self.data.jd(&self.jac_vals, &self.d_full, &mut self.jd);
        for i in 0..self.data.m {
            self.lin[i] = self.pt.g[i] + self.jd[i];
        }
        violation(&self.lin, &self.data.cl, &self.data.cu).1
    }

    /// Penalty steering (Byrd, Nocedal & Waltz 2008): while the linearisation is meaningfully
    /// inconsistent, the subproblem is re-solved with ν raised tenfold (at most twice), kept
    /// when that lowers the linearised ℓ1 violation by ≥ 10 %. Returns the chosen step and its
    /// linearised violation, with `d_full`, `jd` and `lin` for that step.
    fn steer_penalty(&mut self, mut qpr: QpResult, viol1: f64) -> (QpResult, f64) {
        let st = self.st;
        let m = self.data.m;
        let mut lin1 = self.lin_viol(&qpr);
        let mut tries = 0;
        while violation(&self.lin, &self.data.cl, &self.data.cu).0 > 0.1 * st.tol_feasibility
            && lin1 > 1e-6 * viol1
            && self.nu < st.penalty_max
            && tries < 2
        {
            tries += 1;
            let nu_try = (10.0 * self.nu).min(st.penalty_max);
            let tq = Instant::now();
            self.sub.set_penalty(nu_try);
            let alt = self.sub.solve(m);
            self.stats.qp_solves += 1;
            self.stats.penalty_resolves += 1;
            self.t_qp += tq.elapsed().as_secs_f64();
            let Some(alt) = alt else { break };
            self.stats.qp_iterations += alt.iterations as usize;
            let alt_lin = self.lin_viol(&alt);
            if alt_lin < 0.9 * lin1 {
                self.nu = nu_try;
                qpr = alt;
                lin1 = alt_lin;
            } else {
                break;
            }
        }
        // restore d_full/jd for the chosen step
        lin1 = self.lin_viol(&qpr);
        if violation(&self.lin, &self.data.cl, &self.data.cu).0 > 0.1 * st.tol_feasibility
            && lin1 > 1e-6 * viol1
        {
            self.stats.elastic_subproblems += 1;
        }
        (qpr, lin1)
    }

    /// The model predicts no decrease, so x is stationary for the model: the KKT test with the
    /// duals of this subproblem, otherwise Δ halved (the solve stops after more than five such
    /// stalls in a row or when Δ collapses).
    fn model_stationary(
        &mut self,
        qpr: QpResult,
        zb: Vec<f64>,
        viol_max: f64,
    ) -> Option<(Status, String)> {
        let st = self.st;
        let k = self.data.kkt(
            &self.sub,
            &self.pt.x,
            &self.pt.g,
            &self.grad,
            &self.jac_vals,
            &qpr,
            &zb,
            &mut self.z_bounds,
        );
        self.lambda.copy_from_slice(&qpr.lambda);
        self.kkt_now = (k.stationarity, k.complementarity);
        if viol_max <= st.tol_feasibility
            && k.stationarity <= st.tol_optimality
            && k.complementarity <= st.tol_complementarity
        {
            return Some((Status::Optimal, "KKT conditions satisfied".into()));
        }
        self.stalls += 1;
        self.radius *= 0.5;
        if self.stalls > 5 || self.radius < st.trust_radius_min {
            let status = stalled_status(viol_max, st.tol_feasibility);
            return Some((status, "no predicted decrease of the merit function".into()));
        }
        self.last_qp = Some(qpr);
        self.last_zb = zb;
        None
    }

    /// The trial point x + d: accepted when ρ = ared/pred ≥ η; inside the feasibility band on
    /// the objective alone (actual objective decrease ≥ η times the predicted one); otherwise,
    /// with [`SqpSettings::second_order_correction`], retried with the second-order correction.
    /// Leaves g at the accepted point in `gt`.
    fn trial_step<P: Nlp + ?Sized>(
        &mut self,
        nlp: &mut P,
        qpr: &QpResult,
        pr: &Prediction,
    ) -> Option<Accepted> {
        let st = self.st;
        let (xt, ft) = trial(
            &self.pt,
            &self.sub.free,
            &self.data,
            nlp,
            &qpr.d,
            &mut self.gt,
            &mut self.t_eval,
        )?;
        let (vmax_t, v1_t) = violation(&self.gt, &self.data.cl, &self.data.cu);
        let phit = ft + self.nu * v1_t;
        let rho = (pr.phi - phit) / pr.pred;
        let obj_pred = pr.obj_pred;
        if rho >= ETA {
            Some((xt, ft, rho, pr.dnorm))
        } else if vmax_t <= 0.1 * st.tol_feasibility
            && obj_pred > 0.0
            && self.pt.f - ft >= ETA * obj_pred
        {
            // inside the feasibility band: accept on the objective alone
            Some((xt, ft, (self.pt.f - ft) / obj_pred, pr.dnorm))
        } else if st.second_order_correction {
            self.second_order_correction(nlp, pr)
        } else {
            None
        }
    }

    /// Second-order correction (Nocedal & Wright 2006, §18.5): the subproblem re-solved with
    /// the constant term g(x + d) − J d; its step is accepted when ρ ≥ η (g at it then in
    /// `gt`).
    fn second_order_correction<P: Nlp + ?Sized>(
        &mut self,
        nlp: &mut P,
        pr: &Prediction,
    ) -> Option<Accepted> {
        let m = self.data.m;
        for i in 0..m {
            self.gc[i] = self.gt[i] - self.jd[i];
        }
        let tq = Instant::now();
        let d = &self.data;
        self.sub.set_rhs(
            &self.gc,
            &d.cl,
            &d.cu,
            &self.pt.x,
            &d.lb,
            &d.ub,
            self.radius,
        );
        let soc = self.sub.solve(m);
        self.stats.qp_solves += 1;
        self.stats.second_order_attempts += 1;
        self.t_qp += tq.elapsed().as_secs_f64();
        let soc = soc?;
        self.stats.qp_iterations += soc.iterations as usize;
        let mut gs = vec![0.0; m];
        let (xs, fs) = trial(
            &self.pt,
            &self.sub.free,
            &self.data,
            nlp,
            &soc.d,
            &mut gs,
            &mut self.t_eval,
        )?;
        let phis = fs + self.nu * violation(&gs, &self.data.cl, &self.data.cu).1;
        let rhos = (pr.phi - phis) / pr.pred;
        if rhos < ETA {
            return None;
        }
        self.stats.second_order_corrections += 1;
        let sn = soc.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.gt.copy_from_slice(&gs);
        Some((xs, fs, rhos, sn))
    }

    /// Moves to the accepted point when its derivatives evaluate (then the Hessian with the new
    /// λ, kept from the previous point on failure) and adapts Δ to ρ; a rejected step, or one
    /// whose derivatives fail, shrinks Δ to a quarter of min(‖d‖∞, Δ).
    fn take_step<P: Nlp + ?Sized>(&mut self, nlp: &mut P, accepted: Option<Accepted>, dnorm: f64) {
        let st = self.st;
        let Some((xt, ft, rho, sn)) = accepted else {
            self.radius = 0.25 * dnorm.min(self.radius);
            return;
        };
        let te = Instant::now();
        let mut grad_t = vec![0.0; self.data.n];
        let mut jac_t = vec![0.0; self.jac_vals.len()];
        let ok = nlp.gradient(&xt, &mut grad_t).is_ok()
            && nlp.jacobian(&xt, &mut jac_t).is_ok()
            && is_finite(&grad_t)
            && is_finite(&jac_t);
        self.t_eval += te.elapsed().as_secs_f64();
        if !ok {
            self.radius = 0.25 * dnorm.min(self.radius);
            return;
        }
        self.stats.accepted_steps += 1;
        self.grad = grad_t;
        self.jac_vals = jac_t;
        self.pt = Point {
            x: xt,
            f: ft,
            g: self.gt.clone(),
        };
        let te = Instant::now();
        let mut nb = self.blocks.clone();
        if nlp.hessian(&self.pt.x, 1.0, &self.lambda, &mut nb).is_ok()
            && nb.iter().all(|b| is_finite(b))
        {
            self.blocks = nb;
        }
        self.t_eval += te.elapsed().as_secs_f64();
        if rho > 0.75 && sn >= 0.8 * self.radius {
            self.radius = (2.0 * self.radius).min(st.trust_radius_max);
        } else if rho < 0.25 {
            self.radius = 0.5 * sn.min(self.radius).max(st.trust_radius_min);
        }
    }

    /// The end of a solve at the iteration limit: optimal if the KKT test holds with the duals
    /// of the last subproblem, otherwise [`Status::IterationLimit`].
    fn iteration_limit(mut self) -> NlpSolution {
        self.stats.iterations = self.st.max_iterations;
        let (viol_max, _) = violation(&self.pt.g, &self.data.cl, &self.data.cu);
        if self.last_kkt_holds(viol_max) {
            return self.finish(Status::Optimal, "KKT conditions satisfied".into());
        }
        self.finish(Status::IterationLimit, "iteration limit reached".into())
    }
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
        let data = Self::validate(nlp, x0)?;
        let mut run = SqpRun::new(&self.settings, data, x0, t_start);
        if let Some(why) = run.initial_evaluation(nlp) {
            return Ok(run.finish(Status::NumericalFailure, why));
        }
        for iter in 0..self.settings.max_iterations {
            if let Some((status, message)) = run.iteration(nlp, iter) {
                return Ok(run.finish(status, message));
            }
        }
        Ok(run.iteration_limit())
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
