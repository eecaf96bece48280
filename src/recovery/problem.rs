//! The assembly of a transcribable recovery problem from its phases: the MECO state fixed, the
//! state scaling, the path rows (at the collocation points and interior points of every
//! segment), the
//! touchdown event and the objective −m_f.
//!
//! Touchdown (SPEC §3), on the last phase's final r, v and u:
//!
//! ```text
//!   free landing point (DRL):  h(r_f) = 0,         v_f + v_td r̂_f = 0,  û_f · r̂_f ≥ cos 5°
//!   on the pad (RTLS):         r_f − r_pad = 0,    v_f + v_td r̂_f = 0,  û_f · r̂_f ≥ cos 5°
//! ```
//!
//! `r̂_f = r_f/‖r_f‖` is the geocentric radial direction (the local vertical of the default
//! spherical Earth). On the pad the three position rows replace the altitude row (which they
//! imply for a pad at altitude 0: keeping both would make the constraint Jacobian rank
//! deficient).
//!
//! Scaling (SPEC §3): positions relative to the landing point (the guessed one for DRL, the
//! pad for RTLS) in units of 10 km, velocities in 1 km/s, mass relative to the MECO mass in
//! 1000 kg, durations in units of their guessed value (at least 10 s), the objective
//! −m_f / 1000 kg; every constraint row is divided by its physical scale (path rows by their
//! limits, the touchdown position by 100 m, the touchdown velocity by 1 m/s).

use std::sync::Arc;

use crate::autodiff::{vec3, Dual, Scalar};
use crate::config::Config;
use crate::dynamics::{RecoveryDynamics, NX};
use crate::earth::Earth;
use crate::nlp::EvalError;
use crate::ocp::{
    EventConstraint, EventFunction, EventVar, LinearEvent, Ocp, OcpGuess, Phase, PhaseDynamics,
    Scaling,
};

use super::options::{RecoveryOptions, Structure};
use super::phase::{AttitudeMode, PathRow, RecoveryPhase};

/// Name of the entry-burn phase in both strategies' problems.
pub const ENTRY_BURN_PHASE: &str = "entry burn";

/// Touchdown conditions as one event function of the last phase's final r, v and u:
/// `[h(r_f), v_f + v_td r̂_f (3), û_f · r̂_f]` for a free landing point, or
/// `[r_f − r_pad (3), v_f + v_td r̂_f (3), û_f · r̂_f]` on a pad.
#[derive(Clone, Debug)]
pub struct TouchdownEvent {
    /// Index of the last phase.
    pub phase: usize,
    /// Earth model (altitude of the free landing point).
    pub earth: Earth,
    /// Touchdown speed (vertical, downward), m/s.
    pub speed_m_s: f64,
    /// ECEF position of the pad, m; `None`: free landing point at altitude 0.
    pub pad_ecef_m: Option<[f64; 3]>,
}

impl TouchdownEvent {
    /// Number of position rows (1: altitude; 3: pad position).
    fn n_pos(&self) -> usize {
        if self.pad_ecef_m.is_some() {
            3
        } else {
            1
        }
    }

    /// The event constraint (bounds and scales) of this event.
    pub fn constraint(self, touchdown_attitude_deg: f64, position_scale_m: f64) -> EventConstraint {
        let np = self.n_pos();
        let cos_td = touchdown_attitude_deg.to_radians().cos();
        let mut lower = vec![0.0; np + 3];
        let mut upper = vec![0.0; np + 3];
        let mut scale = vec![position_scale_m; np];
        scale.extend([1.0, 1.0, 1.0, 1.0]);
        lower.push(cos_td);
        upper.push(1.0);
        EventConstraint {
            name: "touchdown".into(),
            function: Arc::new(self),
            lower,
            upper,
            scale,
        }
    }
}

impl EventFunction for TouchdownEvent {
    fn vars(&self) -> Vec<EventVar> {
        let p = self.phase;
        let mut v: Vec<EventVar> = (0..6)
            .map(|index| EventVar::FinalState { phase: p, index })
            .collect();
        v.extend((0..3).map(|index| EventVar::FinalControl { phase: p, index }));
        v
    }
    fn num_outputs(&self) -> usize {
        self.n_pos() + 4
    }
    fn eval(
        &self,
        v: &[f64],
        out: &mut [f64],
        jac: &mut [f64],
    ) -> std::result::Result<(), EvalError> {
        type D9 = Dual<9>;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(EvalError::new("touchdown event: non-finite input"));
        }
        let z: Vec<D9> = (0..9).map(|i| D9::variable(v[i], i)).collect();
        let r = [z[0], z[1], z[2]];
        let vel = [z[3], z[4], z[5]];
        let u = [z[6], z[7], z[8]];
        let rn = vec3::norm(&r);
        let un = vec3::norm(&u);
        if rn.re < 1.0 || un.re < 1e-9 {
            return Err(EvalError::new("touchdown event: degenerate r or u"));
        }
        let rhat = vec3::scale(&r, D9::cst(1.0) / rn);
        let mut outs: Vec<D9> = match self.pad_ecef_m {
            None => vec![self.earth.altitude(&r)],
            Some(p) => (0..3).map(|i| r[i] - p[i]).collect(),
        };
        outs.extend([
            vel[0] + rhat[0] * self.speed_m_s,
            vel[1] + rhat[1] * self.speed_m_s,
            vel[2] + rhat[2] * self.speed_m_s,
            vec3::dot(&u, &rhat) / un,
        ]);
        for (k, o) in outs.iter().enumerate() {
            out[k] = o.re;
            jac[k * 9..(k + 1) * 9].copy_from_slice(&o.eps);
        }
        Ok(())
    }
}

/// A transcribable recovery problem with its first guess.
#[derive(Clone)]
pub struct RecoveryProblem {
    /// The optimal control problem.
    pub ocp: Ocp,
    /// The first guess.
    pub guess: OcpGuess,
    /// Structure.
    pub structure: Structure,
    /// The phase dynamics, in order (for post-processing).
    pub phases: Vec<RecoveryPhase>,
    /// The pad (ECEF, m) the problem lands on; `None`: free landing point.
    pub pad_ecef_m: Option<[f64; 3]>,
}

/// The DRL problem (the same type as every recovery problem's).
pub type DrlProblem = RecoveryProblem;

/// The phases of a recovery problem before assembly.
pub(crate) struct PhaseSpec<'a> {
    /// Phase dynamics.
    pub phases: Vec<RecoveryPhase>,
    /// Phase names.
    pub names: Vec<&'a str>,
    /// Minimum durations, s.
    pub duration_min_s: Vec<f64>,
    /// The first guess.
    pub guess: OcpGuess,
    /// Entry-burn structure.
    pub structure: Structure,
}

/// Assembles the OCP of `spec`: MECO state `x0` fixed, positions scaled about `center`
/// (ECEF, m), touchdown on `pad_ecef_m` (or at a free point at altitude 0), objective −m_f.
pub(crate) fn assemble(
    cfg: &Config,
    dynm: &Arc<RecoveryDynamics>,
    x0: &[f64; NX],
    center: &[f64; 3],
    spec: PhaseSpec<'_>,
    pad_ecef_m: Option<[f64; 3]>,
    opts: &RecoveryOptions,
) -> RecoveryProblem {
    let c = &cfg.constraints;
    let PhaseSpec {
        phases,
        names,
        duration_min_s,
        guess,
        structure,
    } = spec;
    let nph = phases.len();
    let m0 = x0[6];
    let dry = cfg.vehicle.dry_mass_kg;
    let mut scaling: Vec<Scaling> = (0..3).map(|i| Scaling::new(center[i], 1e4)).collect();
    scaling.extend((0..3).map(|_| Scaling::new(0.0, 1e3)));
    scaling.push(Scaling::new(m0, 1e3));
    let p = &dynm.vehicle.propulsion;
    let inf = f64::INFINITY;
    let mut ocp_phases = Vec::with_capacity(nph);
    for (k, rp) in phases.iter().enumerate() {
        // the aerodynamic coast: unpowered, attitude free (RecoveryOptions::aero_coast_segments)
        let segments = if !rp.burning && rp.attitude == AttitudeMode::Free {
            opts.aero_coast_segments
        } else {
            opts.segments_per_phase
        };
        let mut ph = Phase::new(names[k], Arc::new(rp.clone()), segments.max(2))
            .with_state_scaling(scaling.clone());
        ph.state_lower = vec![-inf, -inf, -inf, -inf, -inf, -inf, dry];
        ph.state_upper = vec![inf, inf, inf, inf, inf, inf, m0];
        let nu = rp.nu();
        ph.control_lower = vec![-1.1; nu];
        ph.control_upper = vec![1.1; nu];
        if rp.burning {
            ph.control_lower[nu - 1] = p.throttle_min;
            ph.control_upper[nu - 1] = p.throttle_max;
        }
        if rp.attitude == AttitudeMode::Free {
            ph.control_smoothing = opts.attitude_regularisation;
        }
        let (lo, hi, sc) = rp.path_bounds();
        if !lo.is_empty() && opts.interior_path_points {
            bound_segment_interior(&mut ph, rp, opts);
        }
        ph.path_lower = lo;
        ph.path_upper = hi;
        ph.path_scale = sc;
        let (first, last) = boundary_rows(&phases, k);
        ph.path_rows_first = first;
        ph.path_rows_last = last;
        let d_scale = if opts.duration_scale_s > 0.0 {
            opts.duration_scale_s
        } else {
            guess.phases[k].duration.max(10.0)
        };
        ph.duration_scaling = Scaling::new(0.0, d_scale);
        ph.duration_lower = duration_min_s[k];
        ph.duration_upper = 3000.0;
        if k == 0 {
            ph = ph.with_initial_state(x0);
        }
        ocp_phases.push(ph);
    }
    let last = nph - 1;
    let touchdown = TouchdownEvent {
        phase: last,
        earth: dynm.earth.clone(),
        speed_m_s: c.touchdown_speed_m_s,
        pad_ecef_m,
    }
    .constraint(
        c.touchdown_attitude_deg,
        if pad_ecef_m.is_some() {
            opts.pad_scale_m
        } else {
            100.0
        },
    );
    let ocp = Ocp {
        phases: ocp_phases,
        parameters: vec![],
        events: vec![touchdown],
        objective: Arc::new(LinearEvent {
            terms: vec![(
                EventVar::FinalState {
                    phase: last,
                    index: 6,
                },
                -1.0,
            )],
            constant: 0.0,
        }),
        objective_scale: opts.objective_scale_kg,
    };
    RecoveryProblem {
        ocp,
        guess,
        structure,
        phases,
        pad_ecef_m,
    }
}

/// The path rows of phase `k` of `phases` bounded at its first and last collocation points
/// ([`crate::ocp::Phase::path_rows_first`], `path_rows_last`): at the first point of a phase
/// after one with the same rows, the rows that depend on the state alone (altitude, dynamic
/// pressure, heat flux) are left free, since the previous phase bounds them at the same
/// linked state; at the touchdown (the last point of the last phase) the altitude row and the
/// angle-of-attack row are left free, since the touchdown event implies them (altitude 0 or
/// the pad; v_f = −v_td r̂_f makes α the attitude's angle from the vertical, within the 5°
/// cone, inside every α limit). Identical active rows would violate LICQ.
fn boundary_rows(phases: &[RecoveryPhase], k: usize) -> (Vec<bool>, Vec<bool>) {
    let rows = phases[k].rows();
    let first = match k.checked_sub(1).map(|p| phases[p].rows()) {
        Some(prev) => rows
            .iter()
            .map(|r| {
                let state_only = matches!(
                    r,
                    PathRow::Altitude | PathRow::DynamicPressure | PathRow::HeatFlux
                );
                !(state_only && prev.contains(r))
            })
            .collect(),
        None => Vec::new(),
    };
    let last = if k + 1 == phases.len() {
        rows.iter()
            .map(|r| !matches!(r, PathRow::Altitude | PathRow::CosAoa))
            .collect()
    } else {
        Vec::new()
    };
    (first, last)
}

/// Bounds the load rows of `rp` (and its angle-of-attack rows when
/// [`RecoveryOptions::interior_path_aoa`]) also at the fractions
/// [`RecoveryOptions::interior_path_fractions`] of every segment of `ph`, on the
/// interpolants: load peaks fall between the collocation points, and seed 001's limits must
/// hold on the flown trajectory.
fn bound_segment_interior(ph: &mut crate::ocp::Phase, rp: &RecoveryPhase, opts: &RecoveryOptions) {
    ph.path_interior_fractions = opts.interior_path_fractions.clone();
    ph.path_interior_rows = rp
        .rows()
        .iter()
        .map(|r| match r {
            super::phase::PathRow::UnitAttitude => false,
            super::phase::PathRow::CosAoa | super::phase::PathRow::TrimCorridor => {
                opts.interior_path_aoa
            }
            _ => true,
        })
        .collect();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The touchdown event's Jacobian against central differences (relative 1e-6), free
    /// landing point and pad.
    #[test]
    fn touchdown_event_jacobian() {
        let earth = Earth::seed001();
        let v = [
            6_378_010.0,
            3000.0,
            -4000.0,
            -1.5,
            0.3,
            0.2,
            0.99,
            0.05,
            -0.02,
        ];
        for pad in [None, Some([6_378_000.0, 2990.0, -4005.0])] {
            let ev = TouchdownEvent {
                phase: 3,
                earth: earth.clone(),
                speed_m_s: 2.0,
                pad_ecef_m: pad,
            };
            let no = ev.num_outputs();
            assert_eq!(no, if pad.is_some() { 7 } else { 5 });
            let mut out = vec![0.0; no];
            let mut jac = vec![0.0; no * 9];
            ev.eval(&v, &mut out, &mut jac).unwrap();
            match pad {
                None => {
                    assert!((out[0] - (vec3::norm(&[v[0], v[1], v[2]]) - 6_378_000.0)).abs() < 1e-6)
                }
                Some(p) => {
                    for i in 0..3 {
                        assert!((out[i] - (v[i] - p[i])).abs() < 1e-9);
                    }
                }
            }
            for j in 0..9 {
                let h = if j < 3 { 1.0 } else { 1e-6 };
                let (mut vp, mut vm) = (v, v);
                vp[j] += h;
                vm[j] -= h;
                let (mut op, mut om) = (vec![0.0; no], vec![0.0; no]);
                let mut scratch = vec![0.0; no * 9];
                ev.eval(&vp, &mut op, &mut scratch).unwrap();
                ev.eval(&vm, &mut om, &mut scratch).unwrap();
                for i in 0..no {
                    let fd = (op[i] - om[i]) / (2.0 * h);
                    let an = jac[i * 9 + j];
                    assert!(
                        (fd - an).abs() <= 1e-6 * (1.0 + an.abs()),
                        "pad {pad:?}: d{i}/d{j}: {fd} vs {an}"
                    );
                }
            }
            assert!(ev.eval(&[f64::NAN; 9], &mut out, &mut jac).is_err());
            let c = ev.constraint(5.0, 100.0);
            assert_eq!(c.lower.len(), no);
            assert_eq!(c.scale.len(), no);
            assert!((c.lower[no - 1] - 5f64.to_radians().cos()).abs() < 1e-15);
        }
    }
}
