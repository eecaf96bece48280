//! Trajectory spectra (seed 001 Figs. 7 and 9): all solved trajectories in the altitude–velocity
//! plane with the entry corridor, and in the altitude–downrange plane, coloured by landing mass.
//!
//! The corridor draws each path-constraint limit (SPEC §2.5, seed 001 Table 1) as the curve
//! v_lim(h) in the altitude–velocity plane, with ρ(h) and a(h) from the US Standard Atmosphere
//! 1976 ([`us76`]):
//!
//! ```text
//! dynamic pressure   q  = ½ ρ v²                 = q_max   ⇒ v = √(2 q_max / ρ)
//! heat flux          q̇  = k √(ρ / R_n) v³        = q̇_max   ⇒ v = (q̇_max / (k √(ρ/R_n)))^⅓
//!                    (Sutton & Graves 1971, k = 1.7415e-4 kg^½/m, R_n the effective nose radius)
//! axial load         n_x = ½ ρ v² S C_D(M, α=0) / (m g0) = n_max,   M = v / a(h)
//! ```
//!
//! The axial-load curve is the unpowered, base-first (α = 0) drag deceleration at the MECO mass
//! (the largest mass, so the most permissive curve; burns add thrust to n_x and are not drawn);
//! it is solved for v by bisection and omitted, with a note, without an aerodynamic model. A
//! trajectory is inside the corridor at altitude h when its speed is below every curve.

use std::path::Path;

use mecomap_maps::{
    Axis, ColourBar, Dash, LimitLine, LimitShape, LinePlot, LineStyle, Rgb, Series, SeriesColour,
};

use super::{render_fig, strategy_title, Figures, ReportError, Result};
use crate::aero::AeroModel;
use crate::atmosphere::us76;
use crate::config::{Config, Strategy};
use crate::earth::G0_M_S2;
use crate::vehicle::loads::SUTTON_GRAVES_K;

/// One point of a trajectory trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    /// Speed (Earth-relative), m/s.
    pub velocity_m_s: f64,
    /// Altitude, km.
    pub altitude_km: f64,
    /// Downrange (ground distance from the MECO point, or signed toward the pad), km.
    pub downrange_km: f64,
}

/// A solved trajectory as the spectra need it.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryTrace {
    /// Landing mass, kg (NaN for a trajectory without one: drawn grey).
    pub landing_mass_kg: f64,
    /// The points, in time order.
    pub points: Vec<TracePoint>,
    /// `(Mach, α in degrees)` along the aerodynamic coast, in time order (empty when the time
    /// history has no such phase or columns): what the trim-corridor figure draws.
    pub coast_mach_aoa: Vec<(f64, f64)>,
}

impl TrajectoryTrace {
    /// A trace from `(velocity_m_s, altitude_km, downrange_km)` triples.
    pub fn new(landing_mass_kg: f64, points: Vec<(f64, f64, f64)>) -> Self {
        Self {
            landing_mass_kg,
            points: points
                .into_iter()
                .map(|(v, h, d)| TracePoint {
                    velocity_m_s: v,
                    altitude_km: h,
                    downrange_km: d,
                })
                .collect(),
            coast_mach_aoa: Vec::new(),
        }
    }

    /// The same trace with its aerodynamic coast's `(Mach, α°)` points.
    pub fn with_coast_mach_aoa(mut self, points: Vec<(f64, f64)>) -> Self {
        self.coast_mach_aoa = points;
        self
    }
}

/// The entry-corridor limit curves in the altitude–velocity plane, as `(velocity_m_s,
/// altitude_km)` polylines.
#[derive(Debug, Clone, PartialEq)]
pub struct EntryCorridor {
    /// q = q_max.
    pub dynamic_pressure: Vec<(f64, f64)>,
    /// q̇ = q̇_max.
    pub heat_flux: Vec<(f64, f64)>,
    /// n_x = n_max for drag alone at α = 0 and the MECO mass (`None` without aerodynamics).
    pub axial_load: Option<Vec<(f64, f64)>>,
    /// q_max, Pa.
    pub dynamic_pressure_limit_pa: f64,
    /// q̇_max, W/m².
    pub heat_flux_limit_w_m2: f64,
    /// n_max, g0.
    pub axial_load_limit_g: f64,
    /// Effective nose radius, m.
    pub nose_radius_m: f64,
    /// Mass of the axial-load curve, kg.
    pub axial_load_mass_kg: f64,
}

/// Speeds above this are not kept in the curves (far beyond any plot).
const MAX_CURVE_SPEED_M_S: f64 = 20_000.0;

/// The corridor curves from 0 to `max_altitude_km` at `points` altitudes (≥ 2), with the limits,
/// nose radius, reference area and MECO mass of `cfg` and, for n_x, the drag coefficient of
/// `aero` at α = 0.
pub fn entry_corridor(
    cfg: &Config,
    aero: Option<&dyn AeroModel>,
    max_altitude_km: f64,
    points: usize,
) -> Result<EntryCorridor> {
    if !(max_altitude_km.is_finite() && max_altitude_km > 0.0) || points < 2 {
        return Err(ReportError::Invalid(format!(
            "entry corridor: need a positive finite top altitude and at least 2 points \
             (got {max_altitude_km} km, {points} points)"
        )));
    }
    let c = &cfg.constraints;
    let (q_max, qdot_max, n_max) = (
        c.max_dynamic_pressure_pa,
        c.max_heat_flux_w_m2,
        c.max_axial_load_g,
    );
    let rn = cfg.vehicle.effective_nose_radius_m;
    let mass = cfg.vehicle.meco_mass_kg;
    let area = cfg.vehicle.geometry.reference_area_m2();
    let mut qc = Vec::with_capacity(points);
    let mut hc = Vec::with_capacity(points);
    let mut nc = Vec::with_capacity(points);
    for k in 0..points {
        let h_km = max_altitude_km * k as f64 / (points - 1) as f64;
        let atm = us76(h_km * 1e3);
        let rho = atm.density_kg_m3;
        if !(rho.is_finite() && rho > 0.0) {
            continue;
        }
        let vq = (2.0 * q_max / rho).sqrt();
        if vq <= MAX_CURVE_SPEED_M_S {
            qc.push((vq, h_km));
        }
        let vh = (qdot_max / (SUTTON_GRAVES_K * (rho / rn).sqrt())).cbrt();
        if vh <= MAX_CURVE_SPEED_M_S {
            hc.push((vh, h_km));
        }
        if let Some(a) = aero {
            let nx = |v: f64| {
                let cd = a.coefficients(v / atm.speed_of_sound_m_s, 1.0).cd;
                0.5 * rho * v * v * area * cd / (mass * G0_M_S2) - n_max
            };
            if nx(MAX_CURVE_SPEED_M_S) > 0.0 {
                let (mut lo, mut hi) = (0.0, MAX_CURVE_SPEED_M_S);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if nx(mid) > 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                nc.push((0.5 * (lo + hi), h_km));
            }
        }
    }
    Ok(EntryCorridor {
        dynamic_pressure: qc,
        heat_flux: hc,
        axial_load: aero.map(|_| nc),
        dynamic_pressure_limit_pa: q_max,
        heat_flux_limit_w_m2: qdot_max,
        axial_load_limit_g: n_max,
        nose_radius_m: rn,
        axial_load_mass_kg: mass,
    })
}

/// The trimmed aerodynamic model of `cfg` for the corridor's n_x curve, chosen as the dynamics
/// choose it ([`crate::dynamics::RecoveryDynamics::from_config`]): the configured trimmed table, else the built-in
/// model, else the configured geometry's table built in memory; `None` when aerodynamics are off.
pub fn aero_for_corridor(cfg: &Config) -> Result<Option<crate::aero::TrimmedAero>> {
    use crate::aero::{
        flying_qualities, fqa_maps, AeroGeometry, AeroGrid, ComponentBuildUp, FqaSettings,
        TrimmedAero,
    };
    if !cfg.vehicle.aero.enabled {
        return Ok(None);
    }
    let err = |e: crate::aero::AeroError| {
        ReportError::Invalid(format!("aerodynamic model for the entry corridor: {e}"))
    };
    let table = &cfg.vehicle.aero.trimmed_table;
    if !table.is_empty() {
        return TrimmedAero::from_csv(table).map(Some).map_err(err);
    }
    let (geometry, settings) = fqa_maps::geometry_from_config(cfg);
    if geometry == AeroGeometry::default() && settings == FqaSettings::default() {
        return TrimmedAero::built_in().map(Some).map_err(err);
    }
    let model = ComponentBuildUp::new(geometry).map_err(err)?;
    let grid = AeroGrid::default();
    let fqa = flying_qualities(&model, &settings, &grid.mach, &grid.alpha_deg).map_err(err)?;
    let table = fqa.trimmed_table().map_err(err)?;
    TrimmedAero::from_table(&table).map(Some).map_err(err)
}

fn series_of(
    traces: &[TrajectoryTrace],
    xy: impl Fn(&TracePoint) -> (f64, f64),
) -> (Vec<Series>, bool) {
    series_of_points(traces, |t| t.points.iter().map(&xy).collect())
}

/// One series per trace with at least two points of `points`, coloured by landing mass; and
/// whether any has one.
fn series_of_points(
    traces: &[TrajectoryTrace],
    points: impl Fn(&TrajectoryTrace) -> Vec<(f64, f64)>,
) -> (Vec<Series>, bool) {
    let mut any_value = false;
    let series = traces
        .iter()
        .map(&points)
        .zip(traces)
        .filter(|(pts, _)| pts.len() >= 2)
        .map(|(pts, t)| {
            if t.landing_mass_kg.is_finite() {
                any_value = true;
                Series::new(pts, SeriesColour::Value(t.landing_mass_kg))
            } else {
                Series::new(pts, SeriesColour::Fixed(Rgb(150, 150, 150)))
                    .named("no landing mass (infeasible)")
            }
        })
        .collect();
    (series, any_value)
}

/// Writes `<strategy>_spectrum_altitude_velocity` (with the entry corridor of
/// [`entry_corridor`]; the n_x curve needs `aero`, see [`aero_for_corridor`]) and
/// `<strategy>_spectrum_altitude_downrange` into `out_dir`, every trajectory coloured by its
/// landing mass.
pub fn trajectory_spectra(
    cfg: &Config,
    strategy: Strategy,
    trajectories: &[TrajectoryTrace],
    aero: Option<&dyn AeroModel>,
    out_dir: &Path,
) -> Result<Figures> {
    let name = strategy_title(strategy);
    let finite = |p: &&TracePoint| {
        p.velocity_m_s.is_finite() && p.altitude_km.is_finite() && p.downrange_km.is_finite()
    };
    let all: Vec<&TracePoint> = trajectories
        .iter()
        .flat_map(|t| t.points.iter())
        .filter(finite)
        .collect();
    if all.len() < 2 || trajectories.iter().all(|t| t.points.len() < 2) {
        return Err(ReportError::Invalid(format!(
            "{name} trajectory spectra: no trajectory with at least two points"
        )));
    }
    let v_max = all.iter().map(|p| p.velocity_m_s).fold(0.0, f64::max);
    let h_max = all.iter().map(|p| p.altitude_km).fold(0.0, f64::max);
    let (v_top, h_top) = (1.05 * v_max.max(1.0), 1.05 * h_max.max(1.0));
    let bar = ColourBar::new("landing mass", "kg");
    let mut out = Figures::default();

    // Altitude–velocity with the corridor.
    let corridor = entry_corridor(cfg, aero, h_top, 400)?;
    let (series, any_value) = series_of(trajectories, |p| (p.velocity_m_s, p.altitude_km));
    let mut fig = LinePlot::new(
        format!("{name} trajectories: altitude–velocity with the entry corridor"),
        Axis::new("velocity", "m/s").with_range(0.0, v_top),
        Axis::new("altitude", "km").with_range(0.0, h_top),
    );
    fig.series = series;
    if any_value {
        fig = fig.with_colour_bar(bar.clone());
    }
    fig = fig
        .with_limit(LimitLine::new(
            format!(
                "dynamic pressure {:.0} kPa",
                corridor.dynamic_pressure_limit_pa / 1e3
            ),
            LimitShape::Curve(corridor.dynamic_pressure.clone()),
            LineStyle::new(Rgb(213, 94, 0), 2.2, Dash::Solid),
        ))
        .with_limit(LimitLine::new(
            format!(
                "heat flux {:.0} kW/m² (nose radius {} m)",
                corridor.heat_flux_limit_w_m2 / 1e3,
                corridor.nose_radius_m
            ),
            LimitShape::Curve(corridor.heat_flux.clone()),
            LineStyle::new(Rgb(204, 121, 167), 2.2, Dash::Dashed),
        ));
    let note = match &corridor.axial_load {
        Some(c) => {
            fig = fig.with_limit(LimitLine::new(
                format!(
                    "axial load {} g (drag at α = 0, {:.0} kg)",
                    corridor.axial_load_limit_g, corridor.axial_load_mass_kg
                ),
                LimitShape::Curve(c.clone()),
                LineStyle::new(Rgb(0, 0, 0), 2.0, Dash::DashDot),
            ));
            "entry-corridor limits bind to the right of each curve (constrained phases only; \
             burns add thrust to the axial load)"
                .to_string()
        }
        None => {
            let n = "axial-load limit not drawn (no aerodynamic model)".to_string();
            out.notes.push(format!("{name}: {n}"));
            format!("entry-corridor limits bind to the right of each curve; {n}")
        }
    };
    fig = fig.with_annotation(note);
    out.files.push(render_fig(
        &fig,
        &out_dir.join(format!("{}_spectrum_altitude_velocity", strategy.name())),
    )?);

    // Altitude–downrange.
    let (series, any_value) = series_of(trajectories, |p| (p.downrange_km, p.altitude_km));
    let mut fig = LinePlot::new(
        format!("{name} trajectories: altitude–downrange"),
        Axis::new("downrange", "km"),
        Axis::new("altitude", "km").with_range(0.0, h_top),
    );
    fig.series = series;
    if any_value {
        fig = fig.with_colour_bar(bar);
    }
    fig = fig.with_annotation(format!(
        "{} trajectories from the MECO point to touchdown",
        trajectories.iter().filter(|t| t.points.len() >= 2).count()
    ));
    out.files.push(render_fig(
        &fig,
        &out_dir.join(format!("{}_spectrum_altitude_downrange", strategy.name())),
    )?);
    Ok(out)
}

/// Writes `<strategy>_trim_corridor`: the FQA's trim corridor α ≤ α_max(M) of `corridor` (its
/// edge without margin, [`crate::aero::TrimCorridor::edge_deg`]) and the strategy's constant α
/// limit in the Mach–α plane, with every trajectory's α(M) along the aerodynamic coast
/// coloured by landing mass (seed 001 §3.6 corridor; Figs. 7/9 style).
pub fn trim_corridor_figure(
    cfg: &Config,
    strategy: Strategy,
    trajectories: &[TrajectoryTrace],
    corridor: &crate::aero::TrimCorridor,
    out_dir: &Path,
) -> Result<Figures> {
    let name = strategy_title(strategy);
    let (series, any_value) = series_of_points(trajectories, |t| t.coast_mach_aoa.clone());
    if series.is_empty() {
        return Err(ReportError::Invalid(format!(
            "{name} trim corridor: no trajectory with an aerodynamic coast"
        )));
    }
    let (mach, _) = corridor.nodes();
    let (m_lo, m_hi) = (mach[0], mach[mach.len() - 1]);
    let m_top = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(m_hi, f64::max);
    let edge: Vec<(f64, f64)> = (0..=400)
        .map(|i| {
            let m = m_lo + (m_top - m_lo) * f64::from(i) / 400.0;
            (m, corridor.edge_deg(m))
        })
        .collect();
    let limit = match strategy {
        Strategy::Rtls => cfg.constraints.max_aoa_rtls_deg,
        Strategy::Drl => cfg.constraints.max_aoa_drl_deg,
    };
    let a_top = 1.1 * limit.max(corridor.nodes().1.iter().copied().fold(0.0, f64::max));
    let mut fig = LinePlot::new(
        format!(
            "{name} trajectories: angle of attack in the aerodynamic coast and the trim corridor"
        ),
        Axis::new("Mach number", "-").with_range(0.0, 1.02 * m_top),
        Axis::new("angle of attack", "deg").with_range(0.0, a_top),
    );
    let drawn = series.len();
    fig.series = series;
    if any_value {
        fig = fig.with_colour_bar(ColourBar::new("landing mass", "kg"));
    }
    let bounded = if cfg.constraints.trim_corridor {
        "bounded"
    } else {
        "not bounded ([constraints] trim_corridor = false)"
    };
    fig = fig
        .with_limit(LimitLine::new(
            format!(
                "trim corridor α_max(M): fins at ±{:.0}° ({bounded})",
                crate::aero::FqaSettings::default().max_deflection_deg
            ),
            LimitShape::Curve(edge),
            LineStyle::new(Rgb(0, 158, 115), 2.4, Dash::Solid),
        ))
        .with_limit(LimitLine::new(
            format!("α limit {limit}°"),
            LimitShape::ConstantY(limit),
            LineStyle::new(Rgb(213, 94, 0), 2.0, Dash::Dashed),
        ))
        .with_annotation(format!(
            "{} trajectories; the fins trim the vehicle below the corridor's edge (its lower \
             edge, static stability about α = 0, is not imposed)",
            drawn
        ));
    let mut out = Figures::default();
    out.files.push(render_fig(
        &fig,
        &out_dir.join(format!("{}_trim_corridor", strategy.name())),
    )?);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::AeroCoefficients;

    struct ConstantDrag(f64);
    impl AeroModel for ConstantDrag {
        fn coefficients(&self, _mach: f64, _cos_alpha: f64) -> AeroCoefficients {
            AeroCoefficients {
                cd: self.0,
                ..Default::default()
            }
        }
    }

    /// Sea-level corridor speeds against closed forms with the standard sea-level density
    /// ρ0 = 1.225 kg/m³ (US76 Table I); tolerance 1e-3 relative (ρ0 is given to 4 digits).
    #[test]
    fn corridor_at_sea_level_matches_closed_forms() {
        let cfg = Config::default();
        let aero = ConstantDrag(1.0);
        let c = entry_corridor(&cfg, Some(&aero), 100.0, 11).unwrap();
        let rho0: f64 = 1.225;
        let vq = (2.0 * 150_000.0 / rho0).sqrt();
        assert!((c.dynamic_pressure[0].0 / vq - 1.0).abs() < 1e-3);
        assert_eq!(c.dynamic_pressure[0].1, 0.0);
        let vh = (200_000.0 / (1.7415e-4 * (rho0 / 0.6f64).sqrt())).cbrt();
        assert!((c.heat_flux[0].0 / vh - 1.0).abs() < 1e-3);
        let s = std::f64::consts::PI * 0.36;
        let vn = (2.0 * 7.5 * 2000.0 * 9.80665 / (rho0 * s)).sqrt();
        let n = c.axial_load.as_ref().unwrap();
        assert!((n[0].0 / vn - 1.0).abs() < 1e-3, "{} vs {vn}", n[0].0);
        // Thinner air higher up: every limit speed grows with altitude.
        for curve in [&c.dynamic_pressure, &c.heat_flux, n] {
            assert!(curve.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1));
        }
    }

    #[test]
    fn corridor_without_aero_omits_axial_load_and_rejects_bad_input() {
        let cfg = Config::default();
        let c = entry_corridor(&cfg, None, 80.0, 5).unwrap();
        assert!(c.axial_load.is_none());
        assert!(entry_corridor(&cfg, None, f64::NAN, 5).is_err());
        assert!(entry_corridor(&cfg, None, 80.0, 1).is_err());
    }
}
