//! Range and consistency checks of a [`Config`].

use super::{Config, Strategy};

/// One violated rule: the dotted key and what was expected.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// Dotted key, e.g. `vehicle.dry_mass_kg`.
    pub key: String,
    /// What was expected, with the offending value.
    pub expected: String,
}

struct Checker {
    first: Option<Violation>,
}

impl Checker {
    fn fail(&mut self, key: &str, expected: String) {
        if self.first.is_none() {
            self.first = Some(Violation {
                key: key.to_string(),
                expected,
            });
        }
    }
    fn finite(&mut self, key: &str, v: f64) -> bool {
        if !v.is_finite() {
            self.fail(key, format!("expected a finite number, got {v}"));
            return false;
        }
        true
    }
    fn positive(&mut self, key: &str, v: f64) {
        if self.finite(key, v) && v <= 0.0 {
            self.fail(key, format!("expected a positive number, got {v}"));
        }
    }
    fn non_negative(&mut self, key: &str, v: f64) {
        if self.finite(key, v) && v < 0.0 {
            self.fail(key, format!("expected a number ≥ 0, got {v}"));
        }
    }
    fn within(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if self.finite(key, v) && !(lo..=hi).contains(&v) {
            self.fail(
                key,
                format!("expected a value in [{lo}, {hi}] {unit}, got {v}"),
            );
        }
    }
    fn range(&mut self, key: &str, r: [f64; 2], lo: f64, hi: f64, unit: &str) {
        if !(self.finite(key, r[0]) && self.finite(key, r[1])) {
            return;
        }
        if r[0] >= r[1] {
            self.fail(
                key,
                format!(
                    "expected a non-empty range [min, max] with min < max, got [{}, {}]",
                    r[0], r[1]
                ),
            );
        } else if r[0] < lo || r[1] > hi {
            self.fail(
                key,
                format!(
                    "expected a range within [{lo}, {hi}] {unit}, got [{}, {}]",
                    r[0], r[1]
                ),
            );
        }
    }
}

/// Check a configuration; returns the first violation.
pub(super) fn check(c: &Config) -> Result<(), Violation> {
    let mut k = Checker { first: None };
    check_study(&mut k, c);
    check_vehicle_body(&mut k, c);
    check_engine(&mut k, c);
    check_aero(&mut k, c);
    check_environment(&mut k, c);
    check_constraints(&mut k, c);
    check_meco(&mut k, c);
    check_landing(&mut k, c);
    check_domain(&mut k, c);
    check_sampling(&mut k, c);
    check_solver(&mut k, c);
    check_maps(&mut k, c);

    match k.first {
        Some(v) => Err(v),
        None => Ok(()),
    }
}

/// `study`: at least one strategy, each at most once, and a non-empty name.
fn check_study(k: &mut Checker, c: &Config) {
    if c.study.strategies.is_empty() {
        k.fail(
            "study.strategies",
            "expected at least one of \"rtls\", \"drl\"".into(),
        );
    }
    let mut s = c.study.strategies.clone();
    s.sort();
    s.dedup();
    if s.len() != c.study.strategies.len() {
        k.fail(
            "study.strategies",
            "expected each strategy at most once".into(),
        );
    }
    if c.study.name.trim().is_empty() {
        k.fail("study.name", "expected a non-empty name".into());
    }
}

/// `vehicle`: masses, nose radius and `vehicle.geometry`.
fn check_vehicle_body(k: &mut Checker, c: &Config) {
    let v = &c.vehicle;
    k.positive("vehicle.meco_mass_kg", v.meco_mass_kg);
    k.positive("vehicle.dry_mass_kg", v.dry_mass_kg);
    if v.dry_mass_kg.is_finite() && v.meco_mass_kg.is_finite() && v.dry_mass_kg >= v.meco_mass_kg {
        k.fail(
            "vehicle.dry_mass_kg",
            format!(
                "expected less than vehicle.meco_mass_kg ({} kg), got {} kg",
                v.meco_mass_kg, v.dry_mass_kg
            ),
        );
    }
    k.positive("vehicle.effective_nose_radius_m", v.effective_nose_radius_m);
    let g = &v.geometry;
    k.positive("vehicle.geometry.length_m", g.length_m);
    k.positive("vehicle.geometry.diameter_m", g.diameter_m);
    k.positive("vehicle.geometry.fin_chord_m", g.fin_chord_m);
    k.positive("vehicle.geometry.fin_span_m", g.fin_span_m);
    if k.finite("vehicle.geometry.cog_from_base_m", g.cog_from_base_m)
        && !(g.cog_from_base_m > 0.0 && g.cog_from_base_m < g.length_m)
    {
        k.fail(
            "vehicle.geometry.cog_from_base_m",
            format!(
                "expected a value between 0 and the body length ({} m), got {}",
                g.length_m, g.cog_from_base_m
            ),
        );
    }
    if !(1..=16).contains(&g.fin_count) {
        k.fail(
            "vehicle.geometry.fin_count",
            format!("expected 1 to 16 fins, got {}", g.fin_count),
        );
    }
}

/// `vehicle.engine`: engine count, thrust, Isp, exit area, reference pressure and throttle range.
fn check_engine(k: &mut Checker, c: &Config) {
    let e = &c.vehicle.engine;
    if !(1..=27).contains(&e.recovery_engines) {
        k.fail(
            "vehicle.engine.recovery_engines",
            format!("expected 1 to 27 engines, got {}", e.recovery_engines),
        );
    }
    k.positive("vehicle.engine.thrust_sl_n", e.thrust_sl_n);
    k.within("vehicle.engine.isp_sl_s", e.isp_sl_s, 50.0, 1000.0, "s");
    k.non_negative("vehicle.engine.exit_area_m2", e.exit_area_m2);
    k.positive(
        "vehicle.engine.sea_level_pressure_pa",
        e.sea_level_pressure_pa,
    );
    k.within("vehicle.engine.throttle_min", e.throttle_min, 0.0, 1.0, "");
    k.within("vehicle.engine.throttle_max", e.throttle_max, 0.0, 1.0, "");
    if e.throttle_min.is_finite() && e.throttle_max.is_finite() && e.throttle_min > e.throttle_max {
        k.fail(
            "vehicle.engine.throttle_min",
            format!(
                "expected at most vehicle.engine.throttle_max ({}), got {}",
                e.throttle_max, e.throttle_min
            ),
        );
    }
    if e.throttle_max.is_finite() && e.throttle_max <= 0.0 {
        k.fail(
            "vehicle.engine.throttle_max",
            "expected a positive throttle".into(),
        );
    }
}

/// `vehicle.aero`: plume model coefficients.
fn check_aero(k: &mut Checker, c: &Config) {
    let a = &c.vehicle.aero;
    k.within("vehicle.aero.plume_k_min", a.plume_k_min, 0.0, 1.0, "");
    k.positive("vehicle.aero.plume_ct0", a.plume_ct0);
    k.within("vehicle.aero.drag_scale", a.drag_scale, 0.1, 10.0, "");
}

/// `environment`: gravitational parameter, Earth radius and rotation rate.
fn check_environment(k: &mut Checker, c: &Config) {
    let env = &c.environment;
    k.positive("environment.mu_m3_s2", env.mu_m3_s2);
    k.positive("environment.earth_radius_m", env.earth_radius_m);
    k.within(
        "environment.earth_rotation_rad_s",
        env.earth_rotation_rad_s,
        -1e-2,
        1e-2,
        "rad/s",
    );
}

/// `constraints`: path limits, touchdown targets and tolerances.
fn check_constraints(k: &mut Checker, c: &Config) {
    let ct = &c.constraints;
    k.positive(
        "constraints.max_dynamic_pressure_pa",
        ct.max_dynamic_pressure_pa,
    );
    k.positive("constraints.max_heat_flux_w_m2", ct.max_heat_flux_w_m2);
    k.positive("constraints.max_axial_load_g", ct.max_axial_load_g);
    k.within(
        "constraints.max_aoa_rtls_deg",
        ct.max_aoa_rtls_deg,
        0.1,
        90.0,
        "deg",
    );
    k.within(
        "constraints.max_aoa_drl_deg",
        ct.max_aoa_drl_deg,
        0.1,
        90.0,
        "deg",
    );
    k.positive("constraints.touchdown_speed_m_s", ct.touchdown_speed_m_s);
    k.within(
        "constraints.touchdown_attitude_deg",
        ct.touchdown_attitude_deg,
        0.0,
        90.0,
        "deg",
    );
    k.positive(
        "constraints.touchdown_altitude_tol_m",
        ct.touchdown_altitude_tol_m,
    );
    k.positive("constraints.pad_miss_tol_m", ct.pad_miss_tol_m);
    k.positive(
        "constraints.touchdown_speed_tol_m_s",
        ct.touchdown_speed_tol_m_s,
    );
    k.within(
        "constraints.path_tol_fraction",
        ct.path_tol_fraction,
        0.0,
        0.5,
        "",
    );
}

/// `meco`: launch-site latitude, heading and the nominal MECO states of each strategy.
fn check_meco(k: &mut Checker, c: &Config) {
    let m = &c.meco;
    k.within("meco.latitude_deg", m.latitude_deg, -89.0, 89.0, "deg");
    k.within("meco.heading_deg", m.heading_deg, -360.0, 360.0, "deg");
    k.within(
        "meco.rtls.altitude_km",
        m.rtls.altitude_km,
        1.0,
        1000.0,
        "km",
    );
    k.within(
        "meco.drl.longitude_deg",
        m.drl.longitude_deg,
        -360.0,
        360.0,
        "deg",
    );
    k.positive(
        "meco.rtls.nominal_velocity_m_s",
        m.rtls.nominal_velocity_m_s,
    );
    k.within(
        "meco.rtls.nominal_fpa_deg",
        m.rtls.nominal_fpa_deg,
        -90.0,
        90.0,
        "deg",
    );
    k.positive(
        "meco.rtls.nominal_downrange_km",
        m.rtls.nominal_downrange_km,
    );
    k.positive("meco.drl.nominal_velocity_m_s", m.drl.nominal_velocity_m_s);
    k.within(
        "meco.drl.nominal_fpa_deg",
        m.drl.nominal_fpa_deg,
        -90.0,
        90.0,
        "deg",
    );
    k.within(
        "meco.drl.nominal_altitude_km",
        m.drl.nominal_altitude_km,
        1.0,
        1000.0,
        "km",
    );
}

/// `landing`: pad position and altitude.
fn check_landing(k: &mut Checker, c: &Config) {
    let l = &c.landing;
    k.within(
        "landing.pad_latitude_deg",
        l.pad_latitude_deg,
        -89.0,
        89.0,
        "deg",
    );
    k.within(
        "landing.pad_longitude_deg",
        l.pad_longitude_deg,
        -360.0,
        360.0,
        "deg",
    );
    k.within(
        "landing.pad_altitude_m",
        l.pad_altitude_m,
        -500.0,
        9000.0,
        "m",
    );
}

/// `domain`: MECO-state ranges of each strategy and the DRL velocity splits.
fn check_domain(k: &mut Checker, c: &Config) {
    let d = &c.domain;
    k.range(
        "domain.rtls.velocity_m_s",
        d.rtls.velocity_m_s,
        1.0,
        8000.0,
        "m/s",
    );
    k.range("domain.rtls.fpa_deg", d.rtls.fpa_deg, -89.0, 89.0, "deg");
    k.range(
        "domain.rtls.downrange_km",
        d.rtls.downrange_km,
        0.0,
        5000.0,
        "km",
    );
    k.range(
        "domain.drl.velocity_m_s",
        d.drl.velocity_m_s,
        1.0,
        8000.0,
        "m/s",
    );
    k.range("domain.drl.fpa_deg", d.drl.fpa_deg, -89.0, 89.0, "deg");
    k.range(
        "domain.drl.altitude_km",
        d.drl.altitude_km,
        1.0,
        1000.0,
        "km",
    );
    let mut prev = d.drl.velocity_m_s[0];
    for &s in &d.drl.velocity_split_m_s {
        if !(s.is_finite() && s > prev && s < d.drl.velocity_m_s[1]) {
            k.fail(
                "domain.drl.velocity_split_m_s",
                format!(
                    "expected increasing velocities strictly inside domain.drl.velocity_m_s \
                     [{}, {}], got {s}",
                    d.drl.velocity_m_s[0], d.drl.velocity_m_s[1]
                ),
            );
            break;
        }
        prev = s;
    }
}

/// `sampling`: sample counts of each strategy; a selected strategy needs at least two.
fn check_sampling(k: &mut Checker, c: &Config) {
    for (name, p) in [("rtls", &c.sampling.rtls), ("drl", &c.sampling.drl)] {
        let need = c.study.strategies.contains(&if name == "rtls" {
            Strategy::Rtls
        } else {
            Strategy::Drl
        });
        if need && p.lhs_samples < 2 {
            k.fail(
                &format!("sampling.{name}.lhs_samples"),
                format!("expected at least 2 samples, got {}", p.lhs_samples),
            );
        }
        if p.lhs_samples > 100_000 {
            k.fail(
                &format!("sampling.{name}.lhs_samples"),
                format!("expected at most 100000 samples, got {}", p.lhs_samples),
            );
        }
    }
}

/// `solver`: mesh, iteration, tolerance, multistart and budget settings.
fn check_solver(k: &mut Checker, c: &Config) {
    let so = &c.solver;
    if !(2..=400).contains(&so.segments_per_phase) {
        k.fail(
            "solver.segments_per_phase",
            format!("expected 2 to 400 segments, got {}", so.segments_per_phase),
        );
    }
    if !(2..=400).contains(&so.aero_coast_segments) {
        k.fail(
            "solver.aero_coast_segments",
            format!("expected 2 to 400 segments, got {}", so.aero_coast_segments),
        );
    }
    if so.mesh_refinements > 10 {
        k.fail(
            "solver.mesh_refinements",
            format!("expected 0 to 10 passes, got {}", so.mesh_refinements),
        );
    }
    k.within(
        "solver.refine_violation_fraction",
        so.refine_violation_fraction,
        1e-4,
        0.5,
        "",
    );
    if !(1..=100_000).contains(&so.max_iterations) {
        k.fail(
            "solver.max_iterations",
            format!("expected 1 to 100000 iterations, got {}", so.max_iterations),
        );
    }
    k.within("solver.kkt_tolerance", so.kkt_tolerance, 1e-14, 1e-1, "");
    if so.multistarts > 1000 {
        k.fail(
            "solver.multistarts",
            format!("expected at most 1000, got {}", so.multistarts),
        );
    }
    if !(1..=100).contains(&so.starts_per_sample) {
        k.fail(
            "solver.starts_per_sample",
            format!("expected 1 to 100, got {}", so.starts_per_sample),
        );
    }
    if so.polish_neighbours > 32 {
        k.fail(
            "solver.polish_neighbours",
            format!("expected 0 to 32 neighbours, got {}", so.polish_neighbours),
        );
    }
    k.positive("solver.time_budget_s", so.time_budget_s);
    k.non_negative("solver.entry_burn_min_s", so.entry_burn_min_s);
    if so.structure == super::StructureChoice::WithEntryBurn && so.entry_burn_min_s <= 0.0 {
        k.fail(
            "solver.structure",
            "\"with_entry_burn\" forces the burn only with solver.entry_burn_min_s > 0 \
             (with 0 the burn may vanish)"
                .to_string(),
        );
    }
    k.non_negative("solver.attitude_regularisation", so.attitude_regularisation);
}

/// `maps`: grid resolution and finite slice positions.
fn check_maps(k: &mut Checker, c: &Config) {
    let mp = &c.maps;
    if !(5..=2001).contains(&mp.resolution) {
        k.fail(
            "maps.resolution",
            format!("expected 5 to 2001 points per axis, got {}", mp.resolution),
        );
    }
    for &x in &mp.rtls_downrange_km {
        k.finite("maps.rtls_downrange_km", x);
    }
    for &x in &mp.drl_altitude_km {
        k.finite("maps.drl_altitude_km", x);
    }
    k.finite("maps.compare_downrange_km", mp.compare_downrange_km);
    k.finite("maps.compare_altitude_km", mp.compare_altitude_km);
}
