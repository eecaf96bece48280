//! The assessment of an optimal-control solution in physical units against the SPEC §3
//! tolerances: peak loads at the nodes, touchdown conditions, the feasibility verdict of one
//! solve, and the boost-back Δv.

use crate::autodiff::vec3;
use crate::config::Config;
use crate::dynamics::{RecoveryDynamics, NX};
use crate::earth::geodesy::great_circle_distance_m;
use crate::nlp::Status;
use crate::ocp::OcpSolution;

use super::phase::RecoveryPhase;
use super::problem::RecoveryProblem;

/// Peak loads at the collocation points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeakLoads {
    /// Dynamic pressure, Pa.
    pub dynamic_pressure_pa: f64,
    /// Heat flux, W/m².
    pub heat_flux_w_m2: f64,
    /// Axial load, g0.
    pub axial_load_g: f64,
    /// Angle of attack, degrees.
    pub aoa_deg: f64,
}

impl PeakLoads {
    pub(crate) fn nan() -> Self {
        Self {
            dynamic_pressure_pa: f64::NAN,
            heat_flux_w_m2: f64::NAN,
            axial_load_g: f64::NAN,
            aoa_deg: f64::NAN,
        }
    }
    pub(crate) fn zero() -> Self {
        Self {
            dynamic_pressure_pa: 0.0,
            heat_flux_w_m2: 0.0,
            axial_load_g: 0.0,
            aoa_deg: 0.0,
        }
    }
}

/// Touchdown conditions of a solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TouchdownReport {
    /// Latitude, degrees.
    pub latitude_deg: f64,
    /// Longitude, degrees.
    pub longitude_deg: f64,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// ‖v_f − (−v_td r̂_f)‖, m/s.
    pub velocity_error_m_s: f64,
    /// Angle between the body axis and the local vertical, degrees.
    pub attitude_deg: f64,
    /// Great-circle distance of the touchdown point from the pad (`[landing]`, the launch
    /// site), m: the pad miss of an RTLS landing, the barge's distance from the launch site
    /// for DRL.
    pub distance_from_pad_m: f64,
}

impl TouchdownReport {
    pub(crate) fn nan() -> Self {
        Self {
            latitude_deg: f64::NAN,
            longitude_deg: f64::NAN,
            altitude_m: f64::NAN,
            speed_m_s: f64::NAN,
            velocity_error_m_s: f64::NAN,
            attitude_deg: f64::NAN,
            distance_from_pad_m: f64::NAN,
        }
    }
}

/// Post-processing of one OCP solution.
pub(crate) struct Assessment {
    pub feasible: bool,
    pub peak: PeakLoads,
    pub peak_ballistic: PeakLoads,
    pub violation: f64,
    pub min_altitude_m: f64,
    pub touchdown: TouchdownReport,
    pub landing_mass_kg: f64,
}

/// Assesses a solution against the SPEC §3 criteria: converged, path constraints within
/// `constraints.path_tol_fraction` of their limits at the nodes, touchdown altitude, speed
/// and attitude within tolerance, on the pad within `constraints.pad_miss_tol_m` (when the
/// problem has one), m_f ≥ dry mass.
pub(crate) fn assess(
    cfg: &Config,
    dynm: &RecoveryDynamics,
    prob: &RecoveryProblem,
    sol: &OcpSolution,
) -> Assessment {
    let c = &cfg.constraints;
    let mut peak = PeakLoads::zero();
    let mut peak_b = PeakLoads::zero();
    let mut violation = f64::NEG_INFINITY;
    let mut min_alt = f64::INFINITY;
    let mut ok_eval = true;
    for (rp, ps) in prob.phases.iter().zip(&sol.phases) {
        for (x, u) in ps.states.iter().zip(&ps.controls) {
            let Ok(e) = rp.evaluate(x, u) else {
                ok_eval = false;
                continue;
            };
            let aoa = e.cos_alpha.re.clamp(-1.0, 1.0).acos().to_degrees();
            let h = e.altitude_m.re;
            min_alt = min_alt.min(h);
            let target = if rp.limits.is_some() {
                &mut peak
            } else {
                &mut peak_b
            };
            target.dynamic_pressure_pa = target.dynamic_pressure_pa.max(e.dynamic_pressure_pa.re);
            target.heat_flux_w_m2 = target.heat_flux_w_m2.max(e.heat_flux_w_m2.re);
            target.axial_load_g = target.axial_load_g.max(e.axial_load_g.re);
            target.aoa_deg = target.aoa_deg.max(aoa);
            if let Some(l) = rp.limits {
                for v in [
                    e.dynamic_pressure_pa.re / l.max_dynamic_pressure_pa - 1.0,
                    e.heat_flux_w_m2.re / l.max_heat_flux_w_m2 - 1.0,
                    e.axial_load_g.re / l.max_axial_load_g - 1.0,
                    aoa / l.max_aoa_deg - 1.0,
                ] {
                    violation = violation.max(v);
                }
                if let Some(x) = rp.corridor_excess_deg(e.mach.re, e.cos_alpha.re) {
                    violation = violation.max(aoa / (aoa - x) - 1.0);
                }
            }
        }
    }
    let last = sol.phases.last().expect("at least one phase");
    let xf = last.final_state();
    let uf = last.controls.last().expect("controls").clone();
    let r = [xf[0], xf[1], xf[2]];
    let v = [xf[3], xf[4], xf[5]];
    let rn = vec3::norm(&r);
    let rhat = vec3::scale(&r, 1.0 / rn);
    let verr = vec3::norm(&vec3::add(&v, &vec3::scale(&rhat, c.touchdown_speed_m_s)));
    let u3 = [uf[0], uf[1], uf[2]];
    let att = (vec3::dot(&u3, &rhat) / vec3::norm(&u3).max(1e-12))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    let gp = dynm.earth.geodesy.from_ecef(&r);
    let pad = &cfg.landing;
    let touchdown = TouchdownReport {
        latitude_deg: gp.latitude_deg,
        longitude_deg: gp.longitude_deg,
        altitude_m: gp.altitude_m,
        speed_m_s: vec3::norm(&v),
        velocity_error_m_s: verr,
        attitude_deg: att,
        distance_from_pad_m: great_circle_distance_m(
            gp.latitude_deg,
            gp.longitude_deg,
            pad.pad_latitude_deg,
            pad.pad_longitude_deg,
            dynm.earth.mean_radius_m(),
        ),
    };
    // on a pad: the altitude is the pad's, and the miss is bounded
    let (target_alt, on_target) = match prob.pad_ecef_m {
        Some(p) => (
            pad.pad_altitude_m,
            vec3::norm(&vec3::sub(&r, &p)) <= c.pad_miss_tol_m,
        ),
        None => (0.0, true),
    };
    let mf = xf[6];
    let tol = c.path_tol_fraction;
    let feasible = sol.status == Status::Optimal
        && ok_eval
        && (touchdown.altitude_m - target_alt).abs() <= c.touchdown_altitude_tol_m
        && on_target
        && verr <= c.touchdown_speed_tol_m_s
        && att <= c.touchdown_attitude_deg * (1.0 + tol)
        && violation <= tol
        && min_alt >= -c.touchdown_altitude_tol_m
        && mf >= cfg.vehicle.dry_mass_kg - 1e-6;
    Assessment {
        feasible,
        peak,
        peak_ballistic: peak_b,
        violation,
        min_altitude_m: min_alt,
        touchdown,
        landing_mass_kg: mf,
    }
}

/// Δv of a burning phase, ∫ F/m dt, by Simpson's rule on the Hermite–Simpson points
/// (end points and midpoints of each segment), m/s.
pub(crate) fn burn_delta_v_m_s(rp: &RecoveryPhase, ps: &crate::ocp::PhaseSolution) -> f64 {
    if !rp.burning || ps.times.len() < 3 {
        return 0.0;
    }
    let acc: Vec<f64> = ps
        .states
        .iter()
        .zip(&ps.controls)
        .map(|(x, u)| {
            let xs: [f64; NX] = std::array::from_fn(|i| x[i]);
            let (axis, tau) = rp.body_axis_and_throttle(x, u);
            let (_, fs) = rp.dynamics.evaluate(&xs, &axis, tau, true);
            fs.thrust_n / x[6]
        })
        .collect();
    let ns = (ps.times.len() - 1) / 2;
    (0..ns)
        .map(|k| {
            let h = ps.times[2 * k + 2] - ps.times[2 * k];
            h / 6.0 * (acc[2 * k] + 4.0 * acc[2 * k + 1] + acc[2 * k + 2])
        })
        .sum()
}
