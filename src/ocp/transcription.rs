//! Hermite–Simpson direct collocation (separated form) of an [`Ocp`] into a sparse [`Nlp`].
//!
//! Each phase of duration T is divided into segments of length h_k = σ_k T (σ the mesh
//! fractions); the variables are the state and control at every segment end point and
//! midpoint, and T. Per segment, with f_j = f(x_j, u_j) (Betts 2010, "Practical Methods for
//! Optimal Control and Estimation Using Nonlinear Programming", §4.6.4; Hargraves & Paris 1987):
//!
//! ```text
//!   Hermite interpolation:  x_m − (x_k + x_{k+1})/2 − h_k/8 (f_k − f_{k+1}) = 0
//!   Simpson quadrature:     x_{k+1} − x_k − h_k/6 (f_k + 4 f_m + f_{k+1}) = 0
//! ```
//!
//! each divided by the defect scale. The state between nodes is the cubic Hermite interpolant
//! of (x_k, f_k, x_{k+1}, f_{k+1}) and the control the quadratic through (u_k, u_m, u_{k+1}).
//! The sparsity pattern is built once per problem shape. The Hessian of the Lagrangian is
//! supplied block-wise: one block per collocation point over (x_j, u_j, T) — the defects are
//! linear except in the terms T·f(x_j, u_j) — exact where the dynamics supply second
//! derivatives ([`super::PhaseDynamics::lagrangian_hessian`]), else from forward differences of
//! the exact Jacobians; one block per event function (differenced) and the (convex) regulariser
//! blocks.
//!
//! Optional interior path points ([`super::Phase::path_interior_fractions`]): at a fraction θ
//! of segment k the state and control are the quadratic Lagrange interpolants through the
//! segment's three points, x(θ) = w₀ x_k + w_m x_m + w₁ x_{k+1} with
//! w₀ = (1 − θ)(1 − 2θ), w_m = 4θ(1 − θ), w₁ = θ(2θ − 1) (likewise u), and the path constraint
//! c(x(θ), u(θ)) is bounded like at the collocation points. Its Jacobian is w_a ∂c at each of
//! the three points and its Hessian block over the three points' (x, u) is
//! (w wᵀ) ⊗ ∇²(μ·c), ∇² exact or by forward differences of the exact path Jacobian, as at the
//! collocation points.

// Index loops mirror the equations (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use crate::nlp::{EvalError, HessianBlockShape, Nlp, NlpSolution};

mod remesh;

use super::guess::OcpGuess;
use super::problem::{EventVar, Ocp};
use super::solution::{OcpSolution, PhaseSolution};
use super::{OcpError, Result};

/// Layout of one phase in the NLP.
#[derive(Debug, Clone)]
struct PhaseLayout {
    nx: usize,
    nu: usize,
    np: usize,
    nv: usize,
    npts: usize,
    off: usize,
    t_var: usize,
    tau: Vec<f64>,
    sigma: Vec<f64>,
    defect_row: usize,
    path_row: usize,
    path_pts: Vec<usize>,
    /// Interior path points: (segment, interpolation weights of its points 2k, 2k+1, 2k+2).
    qpts: Vec<(usize, [f64; 3])>,
    /// Path constraints bounded at the interior points.
    qrows: Vec<usize>,
    qpath_row: usize,
    link_row: Option<usize>,
    spx: Vec<bool>,
    spu: Vec<bool>,
    cpx: Vec<bool>,
    cpu: Vec<bool>,
}

impl PhaseLayout {
    fn xv(&self, j: usize, l: usize) -> usize {
        self.off + j * self.nv + l
    }
    fn uv(&self, j: usize, l: usize) -> usize {
        self.off + j * self.nv + self.nx + l
    }
}

/// Evaluations at all points of a phase.
#[derive(Debug, Clone)]
struct PointData {
    f: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    ca: Vec<f64>,
    cb: Vec<f64>,
    /// Path constraints and their Jacobians at the interior path points.
    qc: Vec<f64>,
    qca: Vec<f64>,
    qcb: Vec<f64>,
}

/// Layout of an event function.
#[derive(Debug, Clone)]
struct EventLayout {
    vars: Vec<usize>,
    scale: Vec<f64>,
    shift: Vec<f64>,
    row: usize,
    nout: usize,
    out_scale: Vec<f64>,
}

/// The transcribed problem; implements [`Nlp`].
pub struct Transcription<'a> {
    ocp: &'a Ocp,
    layout: Vec<PhaseLayout>,
    param_off: usize,
    events: Vec<EventLayout>,
    objective: EventLayout,
    n: usize,
    m: usize,
    structure: Vec<(usize, usize)>,
    shapes: Vec<HessianBlockShape>,
    cache_x: Vec<f64>,
    cache_valid: bool,
    data: Vec<PointData>,
    ev_out: Vec<Vec<f64>>,
    ev_jac: Vec<Vec<f64>>,
    obj_out: f64,
    obj_jac: Vec<f64>,
    /// Difference the exact Jacobians for the point Hessians with this step of the scaled
    /// variables even where the dynamics supply exact second derivatives.
    fd_hessian: Option<f64>,
}

fn check_len(what: String, v: usize, expected: usize) -> Result<()> {
    if v != expected {
        return Err(OcpError::Invalid(format!(
            "{what}: length {v}, expected {expected}"
        )));
    }
    Ok(())
}

fn check_bounds(what: String, lo: &[f64], hi: &[f64]) -> Result<()> {
    for (i, (l, h)) in lo.iter().zip(hi).enumerate() {
        if l.is_nan() || h.is_nan() || l > h || *l == f64::INFINITY || *h == f64::NEG_INFINITY {
            return Err(OcpError::Invalid(format!(
                "{what}[{i}]: invalid bounds [{l}, {h}]"
            )));
        }
    }
    Ok(())
}

fn check_scale(what: String, s: &[f64]) -> Result<()> {
    if let Some(i) = s.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(OcpError::Invalid(format!(
            "{what}[{i}]: scale must be finite and > 0, got {}",
            s[i]
        )));
    }
    Ok(())
}

/// Checks one phase's description: states, mesh, the lengths of its bounds, scalings and
/// flags, the bounds themselves, and the link to the previous phase (`prev`).
fn check_phase(p: usize, ph: &super::problem::Phase, prev: Option<&PhaseLayout>) -> Result<()> {
    let d = &ph.dynamics;
    let (nx, nu, np) = (d.nx(), d.nu(), d.num_path());
    let name = |f: &str| format!("phase {p} ({}) {f}", ph.name);
    if nx == 0 {
        return Err(OcpError::Invalid(name("has no states")));
    }
    if ph.mesh.is_empty() || ph.mesh.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(OcpError::Invalid(name(
            "mesh must have positive segment fractions",
        )));
    }
    let total: f64 = ph.mesh.iter().sum();
    if (total - 1.0).abs() > 1e-9 {
        return Err(OcpError::Invalid(name(&format!(
            "mesh fractions sum to {total}, not 1"
        ))));
    }
    for (w, v, e) in [
        ("state_lower", ph.state_lower.len(), nx),
        ("state_upper", ph.state_upper.len(), nx),
        ("initial_state_lower", ph.initial_state_lower.len(), nx),
        ("initial_state_upper", ph.initial_state_upper.len(), nx),
        ("final_state_lower", ph.final_state_lower.len(), nx),
        ("final_state_upper", ph.final_state_upper.len(), nx),
        ("control_lower", ph.control_lower.len(), nu),
        ("control_upper", ph.control_upper.len(), nu),
        ("path_lower", ph.path_lower.len(), np),
        ("path_upper", ph.path_upper.len(), np),
        ("state_scaling", ph.state_scaling.len(), nx),
        ("control_scaling", ph.control_scaling.len(), nu),
        ("defect_scale", ph.defect_scale.len(), nx),
        ("path_scale", ph.path_scale.len(), np),
    ] {
        check_len(name(w), v, e)?;
    }
    check_bounds(name("state"), &ph.state_lower, &ph.state_upper)?;
    check_bounds(
        name("initial state"),
        &ph.initial_state_lower,
        &ph.initial_state_upper,
    )?;
    check_bounds(
        name("final state"),
        &ph.final_state_lower,
        &ph.final_state_upper,
    )?;
    check_bounds(name("control"), &ph.control_lower, &ph.control_upper)?;
    check_bounds(name("path"), &ph.path_lower, &ph.path_upper)?;
    check_bounds(name("duration"), &[ph.duration_lower], &[ph.duration_upper])?;
    let scales: Vec<f64> = ph
        .state_scaling
        .iter()
        .chain(&ph.control_scaling)
        .chain([&ph.duration_scaling])
        .map(|s| s.scale)
        .collect();
    check_scale(name("scaling"), &scales)?;
    if ph
        .state_scaling
        .iter()
        .chain(&ph.control_scaling)
        .chain([&ph.duration_scaling])
        .any(|s| !s.shift.is_finite())
    {
        return Err(OcpError::Invalid(name("scaling shift must be finite")));
    }
    check_scale(name("defect_scale"), &ph.defect_scale)?;
    check_scale(name("path_scale"), &ph.path_scale)?;
    if !(ph.control_smoothing.is_finite() && ph.control_smoothing >= 0.0) {
        return Err(OcpError::Invalid(name(
            "control_smoothing must be finite and ≥ 0",
        )));
    }
    if p > 0 && ph.link_to_previous && prev.map(|l| l.nx) != Some(nx) {
        return Err(OcpError::Invalid(name(
            "is linked to the previous phase but has a different number of states",
        )));
    }
    Ok(())
}

/// The NLP layout of one phase starting at variable `off` (rows are assigned later by
/// [`assign_rows`]): its points, their normalised times, the path points and the interior
/// path points with their interpolation weights, and the sparsity of its functions.
fn phase_layout(
    p: usize,
    ph: &super::problem::Phase,
    prev: Option<&PhaseLayout>,
    off: usize,
) -> Result<PhaseLayout> {
    check_phase(p, ph, prev)?;
    let d = &ph.dynamics;
    let (nx, nu, np) = (d.nx(), d.nu(), d.num_path());
    let name = |f: &str| format!("phase {p} ({}) {f}", ph.name);
    let (spx, spu) = d.dynamics_sparsity();
    let (cpx, cpu) = d.path_sparsity();
    check_len(name("dynamics_sparsity x"), spx.len(), nx * nx)?;
    check_len(name("dynamics_sparsity u"), spu.len(), nx * nu)?;
    check_len(name("path_sparsity x"), cpx.len(), np * nx)?;
    check_len(name("path_sparsity u"), cpu.len(), np * nu)?;
    let ns = ph.mesh.len();
    let npts = 2 * ns + 1;
    let nv = nx + nu;
    let mut tau = Vec::with_capacity(npts);
    let mut t = 0.0;
    for &s in &ph.mesh {
        tau.push(t);
        tau.push(t + 0.5 * s);
        t += s;
    }
    tau.push(1.0);
    if ph
        .path_interior_fractions
        .iter()
        .any(|t| !(t.is_finite() && *t > 0.0 && *t < 1.0))
    {
        return Err(OcpError::Invalid(name(
            "path_interior_fractions must lie in (0, 1)",
        )));
    }
    let qpts: Vec<(usize, [f64; 3])> = if np == 0 {
        vec![]
    } else {
        (0..ns)
            .flat_map(|k| {
                ph.path_interior_fractions.iter().map(move |&t| {
                    (
                        k,
                        [
                            (1.0 - t) * (1.0 - 2.0 * t),
                            4.0 * t * (1.0 - t),
                            t * (2.0 * t - 1.0),
                        ],
                    )
                })
            })
            .collect()
    };
    if !ph.path_interior_rows.is_empty() && ph.path_interior_rows.len() != np {
        return Err(OcpError::Invalid(name(&format!(
            "path_interior_rows has {} flags for {np} path constraints",
            ph.path_interior_rows.len()
        ))));
    }
    for (what, flags) in [
        ("path_rows_first", &ph.path_rows_first),
        ("path_rows_last", &ph.path_rows_last),
    ] {
        if !flags.is_empty() && flags.len() != np {
            return Err(OcpError::Invalid(name(&format!(
                "{what} has {} flags for {np} path constraints",
                flags.len()
            ))));
        }
    }
    let qrows: Vec<usize> = (0..np)
        .filter(|&i| ph.path_interior_rows.get(i).copied().unwrap_or(true))
        .collect();
    let qpts = if qrows.is_empty() { vec![] } else { qpts };
    let path_pts: Vec<usize> = if np == 0 {
        vec![]
    } else if ph.path_at_midpoints {
        (0..npts).collect()
    } else {
        (0..npts).step_by(2).collect()
    };
    Ok(PhaseLayout {
        nx,
        nu,
        np,
        nv,
        npts,
        off,
        t_var: off + npts * nv,
        tau,
        sigma: ph.mesh.clone(),
        defect_row: 0,
        path_row: 0,
        path_pts,
        qpts,
        qrows,
        qpath_row: 0,
        link_row: None,
        spx,
        spu,
        cpx,
        cpu,
    })
}

/// Assigns the constraint rows of every phase (defects, path rows at the points and at the
/// interior points, the link to the previous phase); returns the first row after them.
fn assign_rows(ocp: &Ocp, layout: &mut [PhaseLayout]) -> usize {
    let mut row = 0;
    for (p, l) in layout.iter_mut().enumerate() {
        l.defect_row = row;
        row += 2 * l.nx * ocp.phases[p].mesh.len();
        l.path_row = row;
        row += l.np * l.path_pts.len();
        l.qpath_row = row;
        row += l.qrows.len() * l.qpts.len();
        if p > 0 && ocp.phases[p].link_to_previous {
            l.link_row = Some(row);
            row += l.nx;
        }
    }
    row
}

impl PointData {
    /// Zeroed storage for the evaluations at every point of the phase `l`.
    fn zeros(l: &PhaseLayout) -> Self {
        PointData {
            f: vec![0.0; l.npts * l.nx],
            a: vec![0.0; l.npts * l.nx * l.nx],
            b: vec![0.0; l.npts * l.nx * l.nu],
            c: vec![0.0; l.npts * l.np],
            ca: vec![0.0; l.npts * l.np * l.nx],
            cb: vec![0.0; l.npts * l.np * l.nu],
            qc: vec![0.0; l.qpts.len() * l.np],
            qca: vec![0.0; l.qpts.len() * l.np * l.nx],
            qcb: vec![0.0; l.qpts.len() * l.np * l.nu],
        }
    }
}

impl<'a> Transcription<'a> {
    /// Validates the problem and builds the NLP layout and sparsity structure.
    pub fn new(ocp: &'a Ocp) -> Result<Self> {
        if ocp.phases.is_empty() {
            return Err(OcpError::Invalid("problem has no phases".into()));
        }
        check_scale("objective_scale".into(), &[ocp.objective_scale])?;
        let mut layout: Vec<PhaseLayout> = Vec::new();
        let mut off = 0;
        for (p, ph) in ocp.phases.iter().enumerate() {
            let l = phase_layout(p, ph, layout.last(), off)?;
            off += l.npts * l.nv + 1;
            layout.push(l);
        }
        let param_off = off;
        for (i, pa) in ocp.parameters.iter().enumerate() {
            check_bounds(
                format!("parameter {i} ({})", pa.name),
                &[pa.lower],
                &[pa.upper],
            )?;
            check_scale(
                format!("parameter {i} ({}) scaling", pa.name),
                &[pa.scaling.scale],
            )?;
        }
        let n = param_off + ocp.parameters.len();
        let mut row = assign_rows(ocp, &mut layout);
        let mut tr = Self {
            ocp,
            layout,
            param_off,
            events: Vec::new(),
            objective: EventLayout {
                vars: vec![],
                scale: vec![],
                shift: vec![],
                row: 0,
                nout: 1,
                out_scale: vec![1.0],
            },
            n,
            m: 0,
            structure: Vec::new(),
            shapes: Vec::new(),
            cache_x: vec![],
            cache_valid: false,
            data: Vec::new(),
            ev_out: Vec::new(),
            ev_jac: Vec::new(),
            obj_out: 0.0,
            obj_jac: Vec::new(),
            fd_hessian: None,
        };
        let mut events = Vec::new();
        for (e, ev) in ocp.events.iter().enumerate() {
            let nout = ev.function.num_outputs();
            let name = format!("event {e} ({})", ev.name);
            check_len(format!("{name} lower"), ev.lower.len(), nout)?;
            check_len(format!("{name} upper"), ev.upper.len(), nout)?;
            check_len(format!("{name} scale"), ev.scale.len(), nout)?;
            check_bounds(name.clone(), &ev.lower, &ev.upper)?;
            check_scale(format!("{name} scale"), &ev.scale)?;
            let mut el = tr.event_layout(&ev.function.vars(), &name)?;
            el.row = row;
            el.nout = nout;
            el.out_scale = ev.scale.clone();
            row += nout;
            events.push(el);
        }
        if ocp.objective.num_outputs() != 1 {
            return Err(OcpError::Invalid(
                "objective must have exactly one output".into(),
            ));
        }
        tr.objective = tr.event_layout(&ocp.objective.vars(), "objective")?;
        tr.ev_out = events.iter().map(|e| vec![0.0; e.nout]).collect();
        tr.ev_jac = events
            .iter()
            .map(|e| vec![0.0; e.nout * e.vars.len()])
            .collect();
        tr.obj_jac = vec![0.0; tr.objective.vars.len()];
        tr.events = events;
        tr.m = row;
        tr.data = tr.layout.iter().map(PointData::zeros).collect();
        let mut st = Vec::new();
        let zero = vec![0.0; n];
        tr.walk_jacobian(&zero, &mut |r, c, _| st.push((r, c)));
        tr.structure = st;
        tr.shapes = tr.hessian_shapes();
        Ok(tr)
    }

    /// `Some(step)`: forward differences of the exact Jacobians, with `step` of the scaled
    /// variables, for the collocation and interior path points' Hessian blocks even where the
    /// dynamics supply exact second derivatives
    /// ([`super::PhaseDynamics::lagrangian_hessian`]); `None` (the default): exact where
    /// supplied, else differences with [`HESSIAN_FD_STEP`].
    pub fn set_finite_difference_hessian(&mut self, step: Option<f64>) {
        self.fd_hessian = step;
    }

    /// The exact Hessian of `w·f + μ·c` at the physical point (`xs`, `us`) of phase `p`,
    /// scaled to the solver's variables (`sc`), into `out` (nv × nv); `false` when the
    /// dynamics do not supply it or differences are requested.
    fn exact_point_hessian(
        &self,
        p: usize,
        (xs, us): (&[f64], &[f64]),
        (w, mu): (&[f64], &[f64]),
        sc: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<bool, EvalError> {
        if self.fd_hessian.is_some()
            || !self.ocp.phases[p]
                .dynamics
                .lagrangian_hessian(xs, us, w, mu, out)?
        {
            return Ok(false);
        }
        let nv = sc.len();
        for q in 0..nv {
            for r in 0..nv {
                out[q * nv + r] *= sc[q] * sc[r];
            }
        }
        Ok(true)
    }

    /// The shapes of the Hessian blocks, in the order [`Nlp::hessian`] fills them: one per
    /// collocation point over (x_j, u_j, T), one per interior path point over its segment's
    /// three points, one per event function, the objective's, and the convex control-smoothing
    /// blocks.
    fn hessian_shapes(&self) -> Vec<HessianBlockShape> {
        let ocp = self.ocp;
        // Hessian blocks
        let mut shapes = Vec::new();
        for l in &self.layout {
            for j in 0..l.npts {
                let mut vars: Vec<usize> = (0..l.nv).map(|k| l.off + j * l.nv + k).collect();
                vars.push(l.t_var);
                shapes.push(HessianBlockShape {
                    vars,
                    convex: false,
                });
            }
            for &(k, _) in &l.qpts {
                let vars: Vec<usize> = (0..3 * l.nv).map(|q| l.off + 2 * k * l.nv + q).collect();
                shapes.push(HessianBlockShape {
                    vars,
                    convex: false,
                });
            }
        }
        for e in &self.events {
            shapes.push(HessianBlockShape {
                vars: e.vars.clone(),
                convex: false,
            });
        }
        shapes.push(HessianBlockShape {
            vars: self.objective.vars.clone(),
            convex: false,
        });
        for (p, l) in self.layout.iter().enumerate() {
            if ocp.phases[p].control_smoothing > 0.0 && l.nu > 0 {
                for j in 0..l.npts - 1 {
                    let vars = (0..l.nu)
                        .map(|k| l.uv(j, k))
                        .chain((0..l.nu).map(|k| l.uv(j + 1, k)))
                        .collect();
                    shapes.push(HessianBlockShape { vars, convex: true });
                }
            }
        }
        shapes
    }

    fn event_layout(&self, vars: &[EventVar], name: &str) -> Result<EventLayout> {
        let mut el = EventLayout {
            vars: vec![],
            scale: vec![],
            shift: vec![],
            row: 0,
            nout: 1,
            out_scale: vec![1.0],
        };
        let np = self.layout.len();
        for v in vars {
            let bad = || OcpError::Invalid(format!("{name}: event variable {v:?} out of range"));
            let (idx, sc) = match *v {
                EventVar::InitialState { phase, index } | EventVar::FinalState { phase, index } => {
                    if phase >= np || index >= self.layout[phase].nx {
                        return Err(bad());
                    }
                    let l = &self.layout[phase];
                    let j = if matches!(v, EventVar::InitialState { .. }) {
                        0
                    } else {
                        l.npts - 1
                    };
                    (l.xv(j, index), self.ocp.phases[phase].state_scaling[index])
                }
                EventVar::InitialControl { phase, index }
                | EventVar::FinalControl { phase, index } => {
                    if phase >= np || index >= self.layout[phase].nu {
                        return Err(bad());
                    }
                    let l = &self.layout[phase];
                    let j = if matches!(v, EventVar::InitialControl { .. }) {
                        0
                    } else {
                        l.npts - 1
                    };
                    (
                        l.uv(j, index),
                        self.ocp.phases[phase].control_scaling[index],
                    )
                }
                EventVar::Duration { phase } => {
                    if phase >= np {
                        return Err(bad());
                    }
                    (
                        self.layout[phase].t_var,
                        self.ocp.phases[phase].duration_scaling,
                    )
                }
                EventVar::Parameter { index } => {
                    if index >= self.ocp.parameters.len() {
                        return Err(bad());
                    }
                    (self.param_off + index, self.ocp.parameters[index].scaling)
                }
            };
            el.vars.push(idx);
            el.scale.push(sc.scale);
            el.shift.push(sc.shift);
        }
        Ok(el)
    }

    fn phys_state(&self, p: usize, x: &[f64], j: usize, out: &mut [f64]) {
        let l = &self.layout[p];
        for (k, s) in self.ocp.phases[p].state_scaling.iter().enumerate() {
            out[k] = s.to_physical(x[l.xv(j, k)]);
        }
    }

    fn phys_control(&self, p: usize, x: &[f64], j: usize, out: &mut [f64]) {
        let l = &self.layout[p];
        for (k, s) in self.ocp.phases[p].control_scaling.iter().enumerate() {
            out[k] = s.to_physical(x[l.uv(j, k)]);
        }
    }

    fn duration(&self, p: usize, x: &[f64]) -> f64 {
        self.ocp.phases[p]
            .duration_scaling
            .to_physical(x[self.layout[p].t_var])
    }

    /// Evaluates dynamics and path constraints at one point into the given slices.
    #[allow(clippy::too_many_arguments)]
    fn eval_point(
        &self,
        p: usize,
        xs: &[f64],
        us: &[f64],
        f: &mut [f64],
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
        ca: &mut [f64],
        cb: &mut [f64],
    ) -> std::result::Result<(), EvalError> {
        self.ocp.phases[p]
            .dynamics
            .eval_with_path(xs, us, (f, a, b), (c, ca, cb))?;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(f) && finite(a) && finite(b) && finite(c) && finite(ca) && finite(cb)) {
            return Err(EvalError::new(format!(
                "non-finite dynamics or path constraint in phase {p}"
            )));
        }
        Ok(())
    }

    /// Physical state and control at an interior path point of segment `k` (weights `w` of
    /// its points 2k, 2k+1, 2k+2).
    fn interpolated_point(
        &self,
        p: usize,
        x: &[f64],
        k: usize,
        w: &[f64; 3],
        xs: &mut [f64],
        us: &mut [f64],
    ) {
        let l = &self.layout[p];
        let ph = &self.ocp.phases[p];
        xs.iter_mut().for_each(|v| *v = 0.0);
        us.iter_mut().for_each(|v| *v = 0.0);
        for (a, wa) in w.iter().enumerate() {
            let j = 2 * k + a;
            for (i, s) in ph.state_scaling.iter().enumerate() {
                xs[i] += wa * s.to_physical(x[l.xv(j, i)]);
            }
            for (i, s) in ph.control_scaling.iter().enumerate() {
                us[i] += wa * s.to_physical(x[l.uv(j, i)]);
            }
        }
    }

    /// Path constraints alone at one (interpolated) point.
    fn eval_path(
        &self,
        p: usize,
        xs: &[f64],
        us: &[f64],
        c: &mut [f64],
        ca: &mut [f64],
        cb: &mut [f64],
    ) -> std::result::Result<(), EvalError> {
        self.ocp.phases[p].dynamics.path(xs, us, c, ca, cb)?;
        if !(c.iter().chain(ca.iter()).chain(cb.iter())).all(|v| v.is_finite()) {
            return Err(EvalError::new(format!(
                "non-finite path constraint at an interior point of phase {p}"
            )));
        }
        Ok(())
    }

    fn event_values(&self, el: &EventLayout, x: &[f64]) -> Vec<f64> {
        el.vars
            .iter()
            .zip(el.scale.iter().zip(&el.shift))
            .map(|(&v, (s, c))| c + s * x[v])
            .collect()
    }

    /// Evaluates everything at x (cached).
    fn ensure(&mut self, x: &[f64]) -> std::result::Result<(), EvalError> {
        if self.cache_valid && self.cache_x == x {
            return Ok(());
        }
        self.cache_valid = false;
        let mut data = std::mem::take(&mut self.data);
        let res = (|| {
            for (p, l) in self.layout.iter().enumerate() {
                let mut xs = vec![0.0; l.nx];
                let mut us = vec![0.0; l.nu];
                let dd = &mut data[p];
                let dummy_c = &mut [][..];
                for j in 0..l.npts {
                    self.phys_state(p, x, j, &mut xs);
                    self.phys_control(p, x, j, &mut us);
                    let (nx, nu, np) = (l.nx, l.nu, l.np);
                    let f = &mut dd.f[j * nx..(j + 1) * nx];
                    let a = &mut dd.a[j * nx * nx..(j + 1) * nx * nx];
                    let b = &mut dd.b[j * nx * nu..(j + 1) * nx * nu];
                    if np > 0 {
                        let c = &mut dd.c[j * np..(j + 1) * np];
                        let ca = &mut dd.ca[j * np * nx..(j + 1) * np * nx];
                        let cb = &mut dd.cb[j * np * nu..(j + 1) * np * nu];
                        self.eval_point(p, &xs, &us, f, a, b, c, ca, cb)?;
                    } else {
                        self.eval_point(p, &xs, &us, f, a, b, dummy_c, &mut [], &mut [])?;
                    }
                }
                for (qi, (k, w)) in l.qpts.iter().enumerate() {
                    self.interpolated_point(p, x, *k, w, &mut xs, &mut us);
                    let np = l.np;
                    let c = &mut dd.qc[qi * np..(qi + 1) * np];
                    let ca = &mut dd.qca[qi * np * l.nx..(qi + 1) * np * l.nx];
                    let cb = &mut dd.qcb[qi * np * l.nu..(qi + 1) * np * l.nu];
                    self.eval_path(p, &xs, &us, c, ca, cb)?;
                }
            }
            Ok(())
        })();
        self.data = data;
        res?;
        for (e, el) in self.events.iter().enumerate() {
            let v = self.event_values(el, x);
            self.ocp.events[e]
                .function
                .eval(&v, &mut self.ev_out[e], &mut self.ev_jac[e])?;
            if !self.ev_out[e]
                .iter()
                .chain(&self.ev_jac[e])
                .all(|v| v.is_finite())
            {
                return Err(EvalError::new(format!("non-finite event function {e}")));
            }
        }
        let v = self.event_values(&self.objective, x);
        let mut out = [0.0];
        self.ocp.objective.eval(&v, &mut out, &mut self.obj_jac)?;
        if !(out[0].is_finite() && self.obj_jac.iter().all(|v| v.is_finite())) {
            return Err(EvalError::new("non-finite objective"));
        }
        self.obj_out = out[0];
        self.cache_x.clear();
        self.cache_x.extend_from_slice(x);
        self.cache_valid = true;
        Ok(())
    }

    /// Walks the Hermite–Simpson defect rows of phase `p` (the interpolation rows, then the
    /// quadrature rows, segment by segment), emitting (row, col, value).
    fn walk_defect_jacobian(&self, p: usize, x: &[f64], emit: &mut dyn FnMut(usize, usize, f64)) {
        let l = &self.layout[p];
        let ph = &self.ocp.phases[p];
        let d = &self.data[p];
        let (nx, nu) = (l.nx, l.nu);
        let sx: Vec<f64> = ph.state_scaling.iter().map(|s| s.scale).collect();
        let su: Vec<f64> = ph.control_scaling.iter().map(|s| s.scale).collect();
        let st = ph.duration_scaling.scale;
        let t = self.duration(p, x);
        let a = |j: usize, i: usize, k: usize| d.a[j * nx * nx + i * nx + k];
        let b = |j: usize, i: usize, k: usize| d.b[j * nx * nu + i * nu + k];
        let f = |j: usize, i: usize| d.f[j * nx + i];
        for (k, &sig) in l.sigma.iter().enumerate() {
            let h = sig * t;
            let (j0, jm, j1) = (2 * k, 2 * k + 1, 2 * k + 2);
            let r0 = l.defect_row + 2 * k * nx;
            for i in 0..nx {
                let r = r0 + i;
                let di = ph.defect_scale[i];
                for q in 0..nx {
                    if q == i || l.spx[i * nx + q] {
                        let dl = if q == i { -0.5 } else { 0.0 };
                        emit(r, l.xv(j0, q), (dl - h / 8.0 * a(j0, i, q)) * sx[q] / di);
                    }
                }
                for q in 0..nu {
                    if l.spu[i * nu + q] {
                        emit(r, l.uv(j0, q), -h / 8.0 * b(j0, i, q) * su[q] / di);
                    }
                }
                emit(r, l.xv(jm, i), sx[i] / di);
                for q in 0..nx {
                    if q == i || l.spx[i * nx + q] {
                        let dl = if q == i { -0.5 } else { 0.0 };
                        emit(r, l.xv(j1, q), (dl + h / 8.0 * a(j1, i, q)) * sx[q] / di);
                    }
                }
                for q in 0..nu {
                    if l.spu[i * nu + q] {
                        emit(r, l.uv(j1, q), h / 8.0 * b(j1, i, q) * su[q] / di);
                    }
                }
                emit(r, l.t_var, -sig / 8.0 * (f(j0, i) - f(j1, i)) * st / di);
            }
            for i in 0..nx {
                let r = r0 + nx + i;
                let di = ph.defect_scale[i];
                for q in 0..nx {
                    if q == i || l.spx[i * nx + q] {
                        let dl = if q == i { -1.0 } else { 0.0 };
                        emit(r, l.xv(j0, q), (dl - h / 6.0 * a(j0, i, q)) * sx[q] / di);
                    }
                }
                for q in 0..nu {
                    if l.spu[i * nu + q] {
                        emit(r, l.uv(j0, q), -h / 6.0 * b(j0, i, q) * su[q] / di);
                    }
                }
                for q in 0..nx {
                    if l.spx[i * nx + q] {
                        emit(r, l.xv(jm, q), -4.0 * h / 6.0 * a(jm, i, q) * sx[q] / di);
                    }
                }
                for q in 0..nu {
                    if l.spu[i * nu + q] {
                        emit(r, l.uv(jm, q), -4.0 * h / 6.0 * b(jm, i, q) * su[q] / di);
                    }
                }
                for q in 0..nx {
                    if q == i || l.spx[i * nx + q] {
                        let dl = if q == i { 1.0 } else { 0.0 };
                        emit(r, l.xv(j1, q), (dl - h / 6.0 * a(j1, i, q)) * sx[q] / di);
                    }
                }
                for q in 0..nu {
                    if l.spu[i * nu + q] {
                        emit(r, l.uv(j1, q), -h / 6.0 * b(j1, i, q) * su[q] / di);
                    }
                }
                emit(
                    r,
                    l.t_var,
                    -sig / 6.0 * (f(j0, i) + 4.0 * f(jm, i) + f(j1, i)) * st / di,
                );
            }
        }
    }

    /// Walks the Jacobian in structure order, emitting (row, col, value) from the cached data.
    fn walk_jacobian(&self, x: &[f64], emit: &mut dyn FnMut(usize, usize, f64)) {
        for (p, l) in self.layout.iter().enumerate() {
            let ph = &self.ocp.phases[p];
            let d = &self.data[p];
            let (nx, nu) = (l.nx, l.nu);
            let sx: Vec<f64> = ph.state_scaling.iter().map(|s| s.scale).collect();
            let su: Vec<f64> = ph.control_scaling.iter().map(|s| s.scale).collect();
            self.walk_defect_jacobian(p, x, emit);
            let np = l.np;
            for (pi, &j) in l.path_pts.iter().enumerate() {
                for i in 0..np {
                    let r = l.path_row + pi * np + i;
                    let ps = ph.path_scale[i];
                    for q in 0..nx {
                        if l.cpx[i * nx + q] {
                            emit(r, l.xv(j, q), d.ca[j * np * nx + i * nx + q] * sx[q] / ps);
                        }
                    }
                    for q in 0..nu {
                        if l.cpu[i * nu + q] {
                            emit(r, l.uv(j, q), d.cb[j * np * nu + i * nu + q] * su[q] / ps);
                        }
                    }
                }
            }
            let nq = l.qrows.len();
            for (qi, (k, w)) in l.qpts.iter().enumerate() {
                for (ii, &i) in l.qrows.iter().enumerate() {
                    let r = l.qpath_row + qi * nq + ii;
                    let ps = ph.path_scale[i];
                    for (a, wa) in w.iter().enumerate() {
                        let j = 2 * k + a;
                        for q in 0..nx {
                            if l.cpx[i * nx + q] {
                                let v = d.qca[qi * np * nx + i * nx + q];
                                emit(r, l.xv(j, q), wa * v * sx[q] / ps);
                            }
                        }
                        for q in 0..nu {
                            if l.cpu[i * nu + q] {
                                let v = d.qcb[qi * np * nu + i * nu + q];
                                emit(r, l.uv(j, q), wa * v * su[q] / ps);
                            }
                        }
                    }
                }
            }
            if let Some(lr) = l.link_row {
                let prev = &self.layout[p - 1];
                let pph = &self.ocp.phases[p - 1];
                for i in 0..nx {
                    emit(lr + i, l.xv(0, i), 1.0);
                    emit(
                        lr + i,
                        prev.xv(prev.npts - 1, i),
                        -pph.state_scaling[i].scale / sx[i],
                    );
                }
            }
        }
        for (e, el) in self.events.iter().enumerate() {
            let nv = el.vars.len();
            for i in 0..el.nout {
                for (q, &v) in el.vars.iter().enumerate() {
                    emit(
                        el.row + i,
                        v,
                        self.ev_jac[e][i * nv + q] * el.scale[q] / el.out_scale[i],
                    );
                }
            }
        }
    }

    /// What variable `j` is (phase, point, state / control component or duration), for
    /// diagnostics.
    pub fn describe_var(&self, j: usize) -> String {
        for (p, l) in self.layout.iter().enumerate() {
            let ph = &self.ocp.phases[p].name;
            if j == l.t_var {
                return format!("phase {p} ({ph}) duration");
            }
            if j >= l.off && j < l.off + l.npts * l.nv {
                let (pt, q) = ((j - l.off) / l.nv, (j - l.off) % l.nv);
                return if q < l.nx {
                    format!("phase {p} ({ph}) point {pt}: state {q}")
                } else {
                    format!("phase {p} ({ph}) point {pt}: control {}", q - l.nx)
                };
            }
        }
        format!("variable {j}")
    }

    /// What constraint row `row` is (phase, segment or point, kind, component), for
    /// diagnostics.
    pub fn describe_row(&self, row: usize) -> String {
        for (p, l) in self.layout.iter().enumerate() {
            let ph = &self.ocp.phases[p].name;
            let nd = 2 * l.nx * self.ocp.phases[p].mesh.len();
            if row >= l.defect_row && row < l.defect_row + nd {
                let r = row - l.defect_row;
                let (k, kind, i) = (r / (2 * l.nx), r % (2 * l.nx) / l.nx, r % l.nx);
                let kind = if kind == 0 { "Hermite" } else { "Simpson" };
                return format!("phase {p} ({ph}) segment {k}: {kind} defect of state {i}");
            }
            let npath = l.np * l.path_pts.len();
            if row >= l.path_row && row < l.path_row + npath {
                let r = row - l.path_row;
                return format!(
                    "phase {p} ({ph}) point {}: path row {}",
                    l.path_pts[r / l.np.max(1)],
                    r % l.np.max(1)
                );
            }
            let nq = l.qrows.len();
            if nq > 0 && row >= l.qpath_row && row < l.qpath_row + nq * l.qpts.len() {
                let r = row - l.qpath_row;
                return format!(
                    "phase {p} ({ph}) interior point {} of segment {}: path row {}",
                    r / nq,
                    l.qpts[r / nq].0,
                    l.qrows[r % nq]
                );
            }
            if let Some(lr) = l.link_row {
                if row >= lr && row < lr + l.nx {
                    return format!("phase {p} ({ph}): link of state {}", row - lr);
                }
            }
        }
        for (e, el) in self.events.iter().enumerate() {
            if row >= el.row && row < el.row + el.nout {
                return format!(
                    "event {e} ({}) output {}",
                    self.ocp.events[e].name,
                    row - el.row
                );
            }
        }
        format!("row {row}")
    }

    /// The `n` constraint rows of `g` farthest outside their bounds, described
    /// ([`Transcription::describe_row`]) with their scaled violation, largest first.
    pub fn worst_rows(&self, g: &[f64], n: usize) -> Vec<(f64, String)> {
        let m = g.len();
        let (mut lo, mut hi) = (vec![0.0; m], vec![0.0; m]);
        self.constraint_bounds(&mut lo, &mut hi);
        let mut v: Vec<(f64, usize)> = (0..m)
            .map(|i| ((lo[i] - g[i]).max(g[i] - hi[i]).max(0.0), i))
            .filter(|(e, _)| *e > 0.0)
            .collect();
        v.sort_by(|a, b| b.0.total_cmp(&a.0));
        v.into_iter()
            .take(n)
            .map(|(e, i)| (e, self.describe_row(i)))
            .collect()
    }

    /// The NLP starting point of a guess (interpolated linearly onto the collocation points).
    pub fn initial_point(&self, guess: &OcpGuess) -> Result<Vec<f64>> {
        let mut x = vec![0.0; self.n];
        if guess.phases.len() != self.layout.len() {
            return Err(OcpError::Guess(format!(
                "{} phase guesses for {} phases",
                guess.phases.len(),
                self.layout.len()
            )));
        }
        if guess.parameters.len() != self.ocp.parameters.len() {
            return Err(OcpError::Guess(format!(
                "{} parameter guesses for {} parameters",
                guess.parameters.len(),
                self.ocp.parameters.len()
            )));
        }
        for (p, (l, g)) in self.layout.iter().zip(&guess.phases).enumerate() {
            let ph = &self.ocp.phases[p];
            g.validate(l.nx, l.nu)
                .map_err(|e| OcpError::Guess(format!("phase {p}: {e}")))?;
            for j in 0..l.npts {
                let (xs, us) = g.interpolate(l.tau[j]);
                for k in 0..l.nx {
                    x[l.xv(j, k)] = ph.state_scaling[k].to_scaled(xs[k]);
                }
                for k in 0..l.nu {
                    x[l.uv(j, k)] = ph.control_scaling[k].to_scaled(us[k]);
                }
            }
            x[l.t_var] = ph.duration_scaling.to_scaled(g.duration);
        }
        for (i, (pa, v)) in self
            .ocp
            .parameters
            .iter()
            .zip(&guess.parameters)
            .enumerate()
        {
            if !v.is_finite() {
                return Err(OcpError::Guess(format!(
                    "parameter {i} guess is not finite"
                )));
            }
            x[self.param_off + i] = pa.scaling.to_scaled(*v);
        }
        Ok(x)
    }

    /// Builds the solution (physical units) from an NLP solution of this transcription.
    pub fn extract(&mut self, sol: &NlpSolution) -> OcpSolution {
        let x = &sol.x;
        let ok = self.ensure(x).is_ok();
        let mut phases = Vec::new();
        let mut t0 = 0.0;
        for (p, l) in self.layout.iter().enumerate() {
            let ph = &self.ocp.phases[p];
            let dur = self.duration(p, x);
            let mut states = Vec::new();
            let mut controls = Vec::new();
            let mut rates = Vec::new();
            for j in 0..l.npts {
                let mut xs = vec![0.0; l.nx];
                let mut us = vec![0.0; l.nu];
                self.phys_state(p, x, j, &mut xs);
                self.phys_control(p, x, j, &mut us);
                states.push(xs);
                controls.push(us);
                rates.push(if ok {
                    self.data[p].f[j * l.nx..(j + 1) * l.nx].to_vec()
                } else {
                    vec![f64::NAN; l.nx]
                });
            }
            let lam = &sol.multipliers;
            let defect_multipliers = (0..ph.mesh.len())
                .map(|k| {
                    lam[l.defect_row + 2 * k * l.nx..l.defect_row + 2 * (k + 1) * l.nx].to_vec()
                })
                .collect();
            let path_multipliers = (0..l.path_pts.len())
                .map(|pi| lam[l.path_row + pi * l.np..l.path_row + (pi + 1) * l.np].to_vec())
                .collect();
            phases.push(PhaseSolution {
                name: ph.name.clone(),
                start_time: t0,
                duration: dur,
                times: l.tau.iter().map(|t| t0 + t * dur).collect(),
                states,
                controls,
                state_rates: rates,
                path_points: l.path_pts.clone(),
                defect_multipliers,
                path_multipliers,
            });
            t0 += dur;
        }
        let parameters = self
            .ocp
            .parameters
            .iter()
            .enumerate()
            .map(|(i, pa)| pa.scaling.to_physical(x[self.param_off + i]))
            .collect();
        let event_multipliers = self
            .events
            .iter()
            .map(|e| sol.multipliers[e.row..e.row + e.nout].to_vec())
            .collect();
        let event_values = self.ev_out.clone();
        OcpSolution {
            status: sol.status,
            message: sol.message.clone(),
            objective: if ok { self.obj_out } else { f64::NAN },
            constraint_violation: sol.constraint_violation,
            kkt_residual: sol.kkt_residual,
            iterations: sol.stats.iterations,
            stats: sol.stats.clone(),
            phases,
            parameters,
            event_values,
            event_multipliers,
            nlp: sol.clone(),
        }
    }

    fn regulariser(&self, x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let mut r = 0.0;
        let mut grad = grad;
        for (p, l) in self.layout.iter().enumerate() {
            let w = self.ocp.phases[p].control_smoothing;
            if w == 0.0 || l.nu == 0 {
                continue;
            }
            for j in 0..l.npts - 1 {
                for k in 0..l.nu {
                    let dlt = x[l.uv(j + 1, k)] - x[l.uv(j, k)];
                    r += w * dlt * dlt;
                    if let Some(g) = grad.as_deref_mut() {
                        g[l.uv(j + 1, k)] += 2.0 * w * dlt;
                        g[l.uv(j, k)] -= 2.0 * w * dlt;
                    }
                }
            }
        }
        r
    }

    /// FD Hessian of Σ_i w_i e_i over an event function's variables (scaled).
    fn event_hessian(
        &self,
        func: &dyn super::problem::EventFunction,
        el: &EventLayout,
        x: &[f64],
        w: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), EvalError> {
        let nv = el.vars.len();
        if nv == 0 {
            return Ok(());
        }
        let nout = el.nout;
        let mut v = self.event_values(el, x);
        let mut o = vec![0.0; nout];
        let mut j0 = vec![0.0; nout * nv];
        let mut j1 = vec![0.0; nout * nv];
        func.eval(&v, &mut o, &mut j0)?;
        let delta = HESSIAN_FD_STEP;
        for a in 0..nv {
            let v0 = v[a];
            v[a] = v0 + delta * el.scale[a];
            func.eval(&v, &mut o, &mut j1)?;
            v[a] = v0;
            for bq in 0..nv {
                let mut s = 0.0;
                for i in 0..nout {
                    s += w[i] * (j1[i * nv + bq] - j0[i * nv + bq]);
                }
                out[a * nv + bq] = s / delta * el.scale[bq];
            }
        }
        symmetrise(out, nv);
        if out.iter().any(|v| !v.is_finite()) {
            return Err(EvalError::new("non-finite event Hessian"));
        }
        Ok(())
    }

    /// Number of collocation points of phase `p`.
    pub fn num_points(&self, p: usize) -> usize {
        self.layout[p].npts
    }
}

/// Forward-difference step of the Hessian blocks (collocation points, interior path points,
/// event functions), relative to each variable's scale.
/// Forward-difference step of the Hessian blocks differenced from the exact Jacobians, in
/// scaled variables.
pub const HESSIAN_FD_STEP: f64 = 1e-6;

/// Evaluates `f` at the point (`xs`, `us`) with variable `q` of the concatenated (x, u) moved
/// by `step`, and moves it back.
fn perturbed<T>(
    xs: &mut [f64],
    us: &mut [f64],
    q: usize,
    step: f64,
    f: impl FnOnce(&[f64], &[f64]) -> T,
) -> T {
    let nx = xs.len();
    if q < nx {
        xs[q] += step;
    } else {
        us[q - nx] += step;
    }
    let r = f(xs, us);
    if q < nx {
        xs[q] -= step;
    } else {
        us[q - nx] -= step;
    }
    r
}

/// The physical-unit sizes and variable scales of one phase, and the gradient of the weighted
/// dynamics and path functions at one point in the scaled variables (x, u).
struct PointGradient<'s> {
    nx: usize,
    nu: usize,
    np: usize,
    nv: usize,
    /// Scales of the phase's states and controls.
    sc: &'s [f64],
}

impl<'s> PointGradient<'s> {
    /// The gradient of phase layout `l`'s points with its variable scales `sc`.
    fn new(l: &PhaseLayout, sc: &'s [f64]) -> Self {
        PointGradient {
            nx: l.nx,
            nu: l.nu,
            np: l.np,
            nv: l.nv,
            sc,
        }
    }

    /// `gf = ∇(wᵀ f)` and `gc = ∇(μᵀ c)` in the scaled (x, u) of one point, from the Jacobians
    /// `f_jac = (∂f/∂x, ∂f/∂u)` and `c_jac = (∂c/∂x, ∂c/∂u)` (row-major).
    fn of(
        &self,
        f_jac: (&[f64], &[f64]),
        c_jac: (&[f64], &[f64]),
        w: &[f64],
        mu: &[f64],
        out: (&mut [f64], &mut [f64]),
    ) {
        let (nx, nu, np) = (self.nx, self.nu, self.np);
        let ((a, b), (ca, cb), (gf, gc)) = (f_jac, c_jac, out);
        for q in 0..self.nv {
            let mut sf = 0.0;
            let mut scn = 0.0;
            for i in 0..nx {
                sf += w[i]
                    * if q < nx {
                        a[i * nx + q]
                    } else {
                        b[i * nu + q - nx]
                    };
            }
            for i in 0..np {
                scn += mu[i]
                    * if q < nx {
                        ca[i * nx + q]
                    } else {
                        cb[i * nu + q - nx]
                    };
            }
            gf[q] = sf * self.sc[q];
            gc[q] = scn * self.sc[q];
        }
    }
}

impl Transcription<'_> {
    /// The scales of phase `p`'s states and controls.
    fn variable_scales(&self, p: usize) -> Vec<f64> {
        let ph = &self.ocp.phases[p];
        ph.state_scaling
            .iter()
            .chain(&ph.control_scaling)
            .map(|s| s.scale)
            .collect()
    }

    /// The Hessian blocks of phase `p`'s collocation points, from block `bi` on; returns the
    /// index after them. Block j is over (x_j, u_j, T): the Lagrangian term of point j is
    /// T·Σ_i w_i f_i(x_j, u_j) + μ_j·c(x_j, u_j), with w_i the defect multipliers times the
    /// Hermite–Simpson weights; its (x, u) block is exact where the dynamics supply it, else
    /// the forward difference of the exact gradients (one Jacobian evaluation per variable);
    /// its T column is the gradient of w·f.
    fn point_hessian_blocks(
        &self,
        p: usize,
        x: &[f64],
        lambda: &[f64],
        blocks: &mut [Vec<f64>],
        mut bi: usize,
    ) -> std::result::Result<usize, EvalError> {
        let delta = self.fd_hessian.unwrap_or(HESSIAN_FD_STEP);
        let l = &self.layout[p];
        let ph = &self.ocp.phases[p];
        let (nx, nu, np, nv) = (l.nx, l.nu, l.np, l.nv);
        let t = self.duration(p, x);
        let st = ph.duration_scaling.scale;
        let sc = self.variable_scales(p);
        let grad = PointGradient::new(l, &sc);
        // weights of f at each point: Lagrangian term T·Σ_i w_i f_i(x_j, u_j)
        let mut w = vec![0.0; l.npts * nx];
        for (k, &sig) in l.sigma.iter().enumerate() {
            let r0 = l.defect_row + 2 * k * nx;
            for i in 0..nx {
                let lm = lambda[r0 + i] / ph.defect_scale[i];
                let ls = lambda[r0 + nx + i] / ph.defect_scale[i];
                w[2 * k * nx + i] += sig * (-lm / 8.0 - ls / 6.0);
                w[(2 * k + 1) * nx + i] += sig * (-4.0 * ls / 6.0);
                w[(2 * k + 2) * nx + i] += sig * (lm / 8.0 - ls / 6.0);
            }
        }
        let mut mu = vec![0.0; l.npts * np];
        for (pi, &j) in l.path_pts.iter().enumerate() {
            for i in 0..np {
                mu[j * np + i] = lambda[l.path_row + pi * np + i] / ph.path_scale[i];
            }
        }
        let mut xs = vec![0.0; nx];
        let mut us = vec![0.0; nu];
        let (mut f, mut a, mut b) = (vec![0.0; nx], vec![0.0; nx * nx], vec![0.0; nx * nu]);
        let (mut c, mut ca, mut cb) = (vec![0.0; np], vec![0.0; np * nx], vec![0.0; np * nu]);
        let d = &self.data[p];
        let (mut gf0, mut gc0) = (vec![0.0; nv], vec![0.0; nv]);
        let (mut gf1, mut gc1) = (vec![0.0; nv], vec![0.0; nv]);
        let (mut tw, mut hz) = (vec![0.0; nx], vec![0.0; nv * nv]);
        for j in 0..l.npts {
            let blk = &mut blocks[bi];
            bi += 1;
            blk.iter_mut().for_each(|v| *v = 0.0);
            let wj = &w[j * nx..(j + 1) * nx];
            let mj = &mu[j * np..(j + 1) * np];
            grad.of(
                (
                    &d.a[j * nx * nx..(j + 1) * nx * nx],
                    &d.b[j * nx * nu..(j + 1) * nx * nu],
                ),
                (
                    &d.ca[j * np * nx..(j + 1) * np * nx],
                    &d.cb[j * np * nu..(j + 1) * np * nu],
                ),
                wj,
                mj,
                (&mut gf0, &mut gc0),
            );
            let k = nv + 1;
            for q in 0..nv {
                blk[q * k + nv] = st * gf0[q];
                blk[nv * k + q] = blk[q * k + nv];
            }
            self.phys_state(p, x, j, &mut xs);
            self.phys_control(p, x, j, &mut us);
            tw.iter_mut().zip(wj).for_each(|(a, b)| *a = t * b);
            if self.exact_point_hessian(p, (&xs, &us), (&tw, mj), &sc, &mut hz)? {
                for q in 0..nv {
                    blk[q * k..q * k + nv].copy_from_slice(&hz[q * nv..(q + 1) * nv]);
                }
                continue;
            }
            for q in 0..nv {
                perturbed(&mut xs, &mut us, q, delta * sc[q], |xs, us| {
                    self.eval_point(p, xs, us, &mut f, &mut a, &mut b, &mut c, &mut ca, &mut cb)
                })?;
                grad.of((&a, &b), (&ca, &cb), wj, mj, (&mut gf1, &mut gc1));
                for r2 in 0..nv {
                    blk[q * k + r2] = (t * (gf1[r2] - gf0[r2]) + (gc1[r2] - gc0[r2])) / delta;
                }
            }
            symmetrise(blk, k);
        }
        Ok(bi)
    }

    /// The Hessian blocks of phase `p`'s interior path points, from block `bi` on; returns the
    /// index after them. The block of a point at weights w over its segment's three points is
    /// (w wᵀ) ⊗ ∇²(μ·c), ∇² exact or the forward difference of the exact path Jacobian.
    fn interior_hessian_blocks(
        &self,
        p: usize,
        x: &[f64],
        lambda: &[f64],
        blocks: &mut [Vec<f64>],
        mut bi: usize,
    ) -> std::result::Result<usize, EvalError> {
        let delta = self.fd_hessian.unwrap_or(HESSIAN_FD_STEP);
        let l = &self.layout[p];
        let ph = &self.ocp.phases[p];
        let (nx, nu, np, nv) = (l.nx, l.nu, l.np, l.nv);
        let sc = self.variable_scales(p);
        let grad = PointGradient::new(l, &sc);
        let mut xs = vec![0.0; nx];
        let mut us = vec![0.0; nu];
        // the dynamics carry no weight at an interior path point: zero Jacobians and weights
        let (a, b) = (vec![0.0; nx * nx], vec![0.0; nx * nu]);
        let (mut c, mut ca, mut cb) = (vec![0.0; np], vec![0.0; np * nx], vec![0.0; np * nu]);
        let d = &self.data[p];
        let (mut gf0, mut gc0) = (vec![0.0; nv], vec![0.0; nv]);
        let (mut gf1, mut gc1) = (vec![0.0; nv], vec![0.0; nv]);
        let zero_w = vec![0.0; nx];
        let mut hq = vec![0.0; nv * nv];
        for (qi, (seg, wq)) in l.qpts.iter().enumerate() {
            let blk = &mut blocks[bi];
            bi += 1;
            blk.iter_mut().for_each(|v| *v = 0.0);
            let nq = l.qrows.len();
            let mut mq = vec![0.0; np];
            for (ii, &i) in l.qrows.iter().enumerate() {
                mq[i] = lambda[l.qpath_row + qi * nq + ii] / ph.path_scale[i];
            }
            if mq.iter().all(|v| *v == 0.0) {
                continue;
            }
            grad.of(
                (&a, &b),
                (
                    &d.qca[qi * np * nx..(qi + 1) * np * nx],
                    &d.qcb[qi * np * nu..(qi + 1) * np * nu],
                ),
                &zero_w,
                &mq,
                (&mut gf0, &mut gc0),
            );
            self.interpolated_point(p, x, *seg, wq, &mut xs, &mut us);
            if !self.exact_point_hessian(p, (&xs, &us), (&zero_w, &mq), &sc, &mut hq)? {
                for q in 0..nv {
                    perturbed(&mut xs, &mut us, q, delta * sc[q], |xs, us| {
                        self.eval_path(p, xs, us, &mut c, &mut ca, &mut cb)
                    })?;
                    grad.of((&a, &b), (&ca, &cb), &zero_w, &mq, (&mut gf1, &mut gc1));
                    for r2 in 0..nv {
                        hq[q * nv + r2] = (gc1[r2] - gc0[r2]) / delta;
                    }
                }
            }
            let kk = 3 * nv;
            for (ia, wa) in wq.iter().enumerate() {
                for (ib, wb) in wq.iter().enumerate() {
                    for q in 0..nv {
                        for r2 in 0..nv {
                            blk[(ia * nv + q) * kk + ib * nv + r2] = wa * wb * hq[q * nv + r2];
                        }
                    }
                }
            }
            symmetrise(blk, kk);
        }
        Ok(bi)
    }
}

fn symmetrise(m: &mut [f64], k: usize) {
    for i in 0..k {
        for j in 0..i {
            let s = 0.5 * (m[i * k + j] + m[j * k + i]);
            m[i * k + j] = s;
            m[j * k + i] = s;
        }
    }
}

impl Nlp for Transcription<'_> {
    fn describe_variable(&self, j: usize) -> String {
        self.describe_var(j)
    }
    fn describe_constraint(&self, i: usize) -> String {
        self.describe_row(i)
    }
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_constraints(&self) -> usize {
        self.m
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for (p, l) in self.layout.iter().enumerate() {
            let ph = &self.ocp.phases[p];
            for j in 0..l.npts {
                for k in 0..l.nx {
                    let mut lo = ph.state_lower[k];
                    let mut hi = ph.state_upper[k];
                    if j == 0 {
                        lo = lo.max(ph.initial_state_lower[k]);
                        hi = hi.min(ph.initial_state_upper[k]);
                    }
                    if j == l.npts - 1 {
                        lo = lo.max(ph.final_state_lower[k]);
                        hi = hi.min(ph.final_state_upper[k]);
                    }
                    let s = ph.state_scaling[k];
                    lower[l.xv(j, k)] = s.to_scaled(lo);
                    upper[l.xv(j, k)] = s.to_scaled(hi);
                }
                for k in 0..l.nu {
                    let s = ph.control_scaling[k];
                    lower[l.uv(j, k)] = s.to_scaled(ph.control_lower[k]);
                    upper[l.uv(j, k)] = s.to_scaled(ph.control_upper[k]);
                }
            }
            lower[l.t_var] = ph.duration_scaling.to_scaled(ph.duration_lower);
            upper[l.t_var] = ph.duration_scaling.to_scaled(ph.duration_upper);
        }
        for (i, pa) in self.ocp.parameters.iter().enumerate() {
            lower[self.param_off + i] = pa.scaling.to_scaled(pa.lower);
            upper[self.param_off + i] = pa.scaling.to_scaled(pa.upper);
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper.iter_mut().for_each(|v| *v = 0.0);
        for (p, l) in self.layout.iter().enumerate() {
            let ph = &self.ocp.phases[p];
            for (pi, &j) in l.path_pts.iter().enumerate() {
                for i in 0..l.np {
                    // a row left free at the first or last point (Phase::path_rows_first/last)
                    let free = (j == 0 && !ph.path_rows_first.get(i).copied().unwrap_or(true))
                        || (j + 1 == l.npts && !ph.path_rows_last.get(i).copied().unwrap_or(true));
                    let (lo, hi) = if free {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (ph.path_lower[i], ph.path_upper[i])
                    };
                    lower[l.path_row + pi * l.np + i] = lo / ph.path_scale[i];
                    upper[l.path_row + pi * l.np + i] = hi / ph.path_scale[i];
                }
            }
            let nq = l.qrows.len();
            for qi in 0..l.qpts.len() {
                for (ii, &i) in l.qrows.iter().enumerate() {
                    lower[l.qpath_row + qi * nq + ii] = ph.path_lower[i] / ph.path_scale[i];
                    upper[l.qpath_row + qi * nq + ii] = ph.path_upper[i] / ph.path_scale[i];
                }
            }
        }
        for (e, el) in self.events.iter().enumerate() {
            let ev = &self.ocp.events[e];
            for i in 0..el.nout {
                lower[el.row + i] = ev.lower[i] / ev.scale[i];
                upper[el.row + i] = ev.upper[i] / ev.scale[i];
            }
        }
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.structure.clone()
    }
    fn hessian_structure(&self) -> Vec<HessianBlockShape> {
        self.shapes.clone()
    }
    fn objective(&mut self, x: &[f64]) -> std::result::Result<f64, EvalError> {
        self.ensure(x)?;
        Ok(self.obj_out / self.ocp.objective_scale + self.regulariser(x, None))
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> std::result::Result<(), EvalError> {
        self.ensure(x)?;
        for (p, l) in self.layout.iter().enumerate() {
            let ph = &self.ocp.phases[p];
            let d = &self.data[p];
            let nx = l.nx;
            let t = self.duration(p, x);
            let xp = |j: usize, i: usize| ph.state_scaling[i].to_physical(x[l.xv(j, i)]);
            for (k, &sig) in l.sigma.iter().enumerate() {
                let h = sig * t;
                let (j0, jm, j1) = (2 * k, 2 * k + 1, 2 * k + 2);
                let r0 = l.defect_row + 2 * k * nx;
                for i in 0..nx {
                    let (f0, fm, f1) = (d.f[j0 * nx + i], d.f[jm * nx + i], d.f[j1 * nx + i]);
                    let (x0, xm, x1) = (xp(j0, i), xp(jm, i), xp(j1, i));
                    let di = ph.defect_scale[i];
                    g[r0 + i] = (xm - 0.5 * (x0 + x1) - h / 8.0 * (f0 - f1)) / di;
                    g[r0 + nx + i] = (x1 - x0 - h / 6.0 * (f0 + 4.0 * fm + f1)) / di;
                }
            }
            for (pi, &j) in l.path_pts.iter().enumerate() {
                for i in 0..l.np {
                    g[l.path_row + pi * l.np + i] = d.c[j * l.np + i] / ph.path_scale[i];
                }
            }
            let nq = l.qrows.len();
            for qi in 0..l.qpts.len() {
                for (ii, &i) in l.qrows.iter().enumerate() {
                    g[l.qpath_row + qi * nq + ii] = d.qc[qi * l.np + i] / ph.path_scale[i];
                }
            }
            if let Some(lr) = l.link_row {
                let prev = &self.layout[p - 1];
                let pph = &self.ocp.phases[p - 1];
                for i in 0..nx {
                    let xf = pph.state_scaling[i].to_physical(x[prev.xv(prev.npts - 1, i)]);
                    g[lr + i] = (xp(0, i) - xf) / ph.state_scaling[i].scale;
                }
            }
        }
        for (e, el) in self.events.iter().enumerate() {
            for i in 0..el.nout {
                g[el.row + i] = self.ev_out[e][i] / el.out_scale[i];
            }
        }
        Ok(())
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> std::result::Result<(), EvalError> {
        self.ensure(x)?;
        grad.iter_mut().for_each(|v| *v = 0.0);
        let os = self.ocp.objective_scale;
        for (q, &v) in self.objective.vars.iter().enumerate() {
            grad[v] += self.obj_jac[q] * self.objective.scale[q] / os;
        }
        self.regulariser(x, Some(grad));
        Ok(())
    }
    fn jacobian(&mut self, x: &[f64], values: &mut [f64]) -> std::result::Result<(), EvalError> {
        self.ensure(x)?;
        let mut k = 0;
        self.walk_jacobian(x, &mut |_, _, v| {
            values[k] = v;
            k += 1;
        });
        Ok(())
    }
    fn hessian(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        blocks: &mut [Vec<f64>],
    ) -> std::result::Result<(), EvalError> {
        self.ensure(x)?;
        let mut bi = 0;
        for p in 0..self.layout.len() {
            bi = self.point_hessian_blocks(p, x, lambda, blocks, bi)?;
            bi = self.interior_hessian_blocks(p, x, lambda, blocks, bi)?;
        }
        for (e, el) in self.events.iter().enumerate() {
            let wv: Vec<f64> = (0..el.nout)
                .map(|i| lambda[el.row + i] / el.out_scale[i])
                .collect();
            self.event_hessian(
                self.ocp.events[e].function.as_ref(),
                el,
                x,
                &wv,
                &mut blocks[bi],
            )?;
            bi += 1;
        }
        let wo = [sigma / self.ocp.objective_scale];
        self.event_hessian(
            self.ocp.objective.as_ref(),
            &self.objective,
            x,
            &wo,
            &mut blocks[bi],
        )?;
        bi += 1;
        for (p, l) in self.layout.iter().enumerate() {
            let wgt = self.ocp.phases[p].control_smoothing;
            if wgt > 0.0 && l.nu > 0 {
                let nu = l.nu;
                let k = 2 * nu;
                for _ in 0..l.npts - 1 {
                    let blk = &mut blocks[bi];
                    bi += 1;
                    blk.iter_mut().for_each(|v| *v = 0.0);
                    for q in 0..nu {
                        let v = 2.0 * wgt * sigma;
                        blk[q * k + q] = v;
                        blk[(q + nu) * k + q + nu] = v;
                        blk[q * k + q + nu] = -v;
                        blk[(q + nu) * k + q] = -v;
                    }
                }
            }
        }
        Ok(())
    }
}
