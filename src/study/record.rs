//! One row of `solutions.csv` (SPEC §5): the outcome of one sample's recovery solve.
//!
//! Every sample gets exactly one record, solved or not: a failed solve is a record with its
//! status and reason, never a missing row. Units are in the column names.

use serde::{Deserialize, Serialize};

use crate::config::{ConstraintsConfig, Strategy};

/// Names of the phases, in order, per strategy (SPEC §3).
pub fn phase_names(strategy: Strategy) -> &'static [&'static str] {
    match strategy {
        Strategy::Rtls => &[
            "boostback",
            "ballistic",
            "entry_burn",
            "aerodynamic",
            "landing_burn",
        ],
        Strategy::Drl => &["ballistic", "entry_burn", "aerodynamic", "landing_burn"],
    }
}

/// JSON has no NaN: serde_json writes it as `null`; read `null` back as NaN.
fn nan() -> f64 {
    f64::NAN
}

fn nan_or_f64<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The outcome of one sample.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveRecord {
    /// Sample id.
    pub id: usize,
    /// `lhs`, `vertex` or `test`.
    pub kind: String,
    /// MECO speed, m/s.
    #[serde(deserialize_with = "nan_or_f64")]
    pub velocity_m_s: f64,
    /// Flight-path angle, degrees.
    #[serde(deserialize_with = "nan_or_f64")]
    pub fpa_deg: f64,
    /// RTLS downrange or DRL altitude, km (the column is named after the strategy's input).
    #[serde(deserialize_with = "nan_or_f64")]
    pub third: f64,
    /// The verdict: `optimal` (a feasible optimum), `infeasible` (the margin problem
    /// converged), `unknown` (no solve converged; the reason says why); or one of the batch's
    /// `panic`, `time_budget`, `no_warm_start`.
    pub status: String,
    /// Why, when not optimal.
    pub reason: String,
    /// Converged, within every tolerance and m_f ≥ dry mass.
    pub feasible: bool,
    /// Feasibility margin, kg: m_f − m_dry when feasible, m_MECO − m0,min when not (SPEC §3).
    #[serde(deserialize_with = "nan_or_f64")]
    pub margin_kg: f64,
    /// Landing mass, kg (NaN when infeasible).
    #[serde(deserialize_with = "nan_or_f64")]
    pub landing_mass_kg: f64,
    /// Propellant required, kg: m_MECO − m_f, or m0,min − m_dry when infeasible.
    #[serde(deserialize_with = "nan_or_f64")]
    pub propellant_kg: f64,
    /// Minimum MECO mass to land dry, kg (NaN when feasible).
    #[serde(deserialize_with = "nan_or_f64")]
    pub min_meco_mass_kg: f64,
    /// `with_entry_burn` or `without_entry_burn`.
    pub structure: String,
    /// Phase durations, s, in the order of [`phase_names`].
    pub phase_durations_s: Vec<f64>,
    /// Peak dynamic pressure, Pa.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_dynamic_pressure_pa: f64,
    /// Altitude of the peak dynamic pressure, km.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_dynamic_pressure_altitude_km: f64,
    /// Peak heat flux, W/m².
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_heat_flux_w_m2: f64,
    /// Altitude of the peak heat flux, km.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_heat_flux_altitude_km: f64,
    /// Peak axial load, g0.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_axial_load_g: f64,
    /// Altitude of the peak axial load, km.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_axial_load_altitude_km: f64,
    /// Peak angle of attack in the constrained phases, degrees.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_aoa_deg: f64,
    /// Integrated stagnation heat load, J/m².
    #[serde(deserialize_with = "nan_or_f64")]
    pub heat_load_j_m2: f64,
    /// Landing latitude, degrees.
    #[serde(deserialize_with = "nan_or_f64")]
    pub landing_latitude_deg: f64,
    /// Landing longitude, degrees.
    #[serde(deserialize_with = "nan_or_f64")]
    pub landing_longitude_deg: f64,
    /// Great-circle distance of the landing point from the launch site (the pad), km.
    #[serde(deserialize_with = "nan_or_f64")]
    pub landing_distance_from_launch_km: f64,
    /// RTLS boost-back Δv (∫ F/m dt over the burn), m/s (NaN for DRL).
    #[serde(deserialize_with = "nan_or_f64")]
    pub boostback_dv_m_s: f64,
    /// SQP iterations (all structures and attempts).
    pub iterations: u32,
    /// Wall-clock solve time, s.
    #[serde(deserialize_with = "nan_or_f64")]
    pub solve_time_s: f64,
    /// Largest position defect of the re-propagated trajectory, m.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_position_defect_m: f64,
    /// Largest velocity defect, m/s.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_velocity_defect_m_s: f64,
    /// Largest mass defect, kg.
    #[serde(deserialize_with = "nan_or_f64")]
    pub max_mass_defect_kg: f64,
    /// Final scaled constraint violation.
    #[serde(deserialize_with = "nan_or_f64")]
    pub constraint_violation: f64,
    /// Final scaled KKT residual.
    #[serde(deserialize_with = "nan_or_f64")]
    pub kkt_residual: f64,
    /// Landing mass gained by the tightened final phase of the optimum (KKT tolerances a
    /// hundred times smaller per step down to 1e-8, warm from it: what the first stop left on
    /// the table), kg; NaN when not measured (no feasible optimum, or the first tightened step
    /// did not converge).
    #[serde(default = "nan", deserialize_with = "nan_or_f64")]
    pub tightening_gain_kg: f64,
    /// Peak dynamic pressure at the collocation nodes (what the NLP constrained), Pa; the
    /// `max_*` columns are the peaks of the re-propagated trajectory, between the nodes too.
    #[serde(default = "nan", deserialize_with = "nan_or_f64")]
    pub node_max_dynamic_pressure_pa: f64,
    /// Peak heat flux at the collocation nodes, W/m².
    #[serde(default = "nan", deserialize_with = "nan_or_f64")]
    pub node_max_heat_flux_w_m2: f64,
    /// Peak axial load at the collocation nodes, g0.
    #[serde(default = "nan", deserialize_with = "nan_or_f64")]
    pub node_max_axial_load_g: f64,
    /// Peak angle of attack at the collocation nodes, degrees.
    #[serde(default = "nan", deserialize_with = "nan_or_f64")]
    pub node_max_aoa_deg: f64,
    /// Largest α − α_max(M) of the trim corridor on the re-propagated trajectory, degrees
    /// (≤ 0: inside; NaN: no corridor bounded, e.g. DRL, whose 5° limit is inside it).
    #[serde(default = "nan", deserialize_with = "nan_or_f64")]
    pub max_trim_corridor_excess_deg: f64,
    /// The re-propagated loads exceed a limit by more than the path tolerance
    /// (`constraints.path_tol_fraction`, SPEC §3's 0.1 %; the `max_*` columns carry the
    /// peaks). Ranks the record below one within it ([`Self::better_than`]) and makes the
    /// batch try a cold solve after a warm one ([`crate::batch::BatchRecord::is_settled`]);
    /// kept in the journal, not a column of `solutions.csv`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub flown_over_tolerance: bool,
    /// The time history of a solved sample as CSV text (empty when none); not a column of
    /// `solutions.csv`: the batch writes it to `trajectories/<id>.csv` and
    /// `trajectories.parquet`.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub trajectory_csv: String,
    /// The solution as a warm start for the neighbours' retries and polishing (SPEC §3 batch;
    /// [`crate::recovery::WarmStart`]); `None` without a solution. Kept in the journal (so a
    /// resumed run warm-starts from the same data), not a column of `solutions.csv`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<crate::recovery::WarmStart>,
    /// Where the solve's time went ([`SolveProfile`]); kept in the journal, not a column of
    /// `solutions.csv` (timings differ from run to run).
    #[serde(default)]
    pub profile: SolveProfile,
}

/// Where the time of one sample's solve went: its NLP solves (counts and the solver's own
/// timers) and the work around them. Every time in seconds of wall clock.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveProfile {
    /// NLP solves (every structure, restart, refinement pass, lead and margin solve).
    pub nlp_solves: usize,
    /// Iterations of all NLP solves.
    pub iterations: usize,
    /// Values and first derivatives (forward-mode automatic differentiation computes both
    /// in one pass), s.
    pub eval_values_jacobian_s: f64,
    /// The Hessian of the Lagrangian, s.
    pub eval_hessian_s: f64,
    /// Numeric factorisations of the KKT matrix (assembly, equilibration, LDLᵀ), s.
    pub kkt_factorisation_s: f64,
    /// Triangular solves with iterative refinement (the SQP: its QP subproblems), s.
    pub kkt_solves_s: f64,
    /// Restoration phases (their evaluations and linear algebra included), s.
    pub restoration_s: f64,
    /// The rest of the NLP solves (line search bookkeeping, transcription set-up), s.
    pub nlp_other_s: f64,
    /// First guesses (guidance-law propagation, problem assembly), s.
    pub first_guess_s: f64,
    /// Dormand–Prince re-propagation of the solution (the record's and the refinement's), s.
    pub repropagation_s: f64,
    /// Everything else: assessment, orchestration, the record, s.
    pub orchestration_s: f64,
    /// The whole solve, s.
    pub total_s: f64,
}

/// Columns of `solutions.csv` that are optional on reading (a curated table such as
/// `results/paper` may lack them): read when present, NaN otherwise.
const OPTIONAL_COLUMNS: [&str; 6] = [
    "tightening_gain_kg",
    "node_max_dynamic_pressure_pa",
    "node_max_heat_flux_w_m2",
    "node_max_axial_load_g",
    "node_max_aoa_deg",
    "max_trim_corridor_excess_deg",
];

/// Margin differences below this are round-off for [`SolveRecord::better_than`], kg.
pub const BETTER_TOLERANCE_KG: f64 = 0.01;

impl SolveRecord {
    /// A record of a sample that produced no solution.
    pub fn failed(id: usize, status: &str, reason: &str) -> Self {
        Self {
            id,
            status: status.into(),
            reason: reason.into(),
            feasible: false,
            margin_kg: f64::NAN,
            landing_mass_kg: f64::NAN,
            propellant_kg: f64::NAN,
            min_meco_mass_kg: f64::NAN,
            max_dynamic_pressure_pa: f64::NAN,
            max_dynamic_pressure_altitude_km: f64::NAN,
            max_heat_flux_w_m2: f64::NAN,
            max_heat_flux_altitude_km: f64::NAN,
            max_axial_load_g: f64::NAN,
            max_axial_load_altitude_km: f64::NAN,
            max_aoa_deg: f64::NAN,
            heat_load_j_m2: f64::NAN,
            landing_latitude_deg: f64::NAN,
            landing_longitude_deg: f64::NAN,
            landing_distance_from_launch_km: f64::NAN,
            boostback_dv_m_s: f64::NAN,
            max_position_defect_m: f64::NAN,
            max_velocity_defect_m_s: f64::NAN,
            max_mass_defect_kg: f64::NAN,
            constraint_violation: f64::NAN,
            kkt_residual: f64::NAN,
            tightening_gain_kg: f64::NAN,
            node_max_dynamic_pressure_pa: f64::NAN,
            node_max_heat_flux_w_m2: f64::NAN,
            node_max_axial_load_g: f64::NAN,
            node_max_aoa_deg: f64::NAN,
            max_trim_corridor_excess_deg: f64::NAN,
            ..Default::default()
        }
    }

    /// True when the solve converged to an optimum of the main or of the margin problem, so
    /// the margin is a computed value.
    pub fn has_margin(&self) -> bool {
        (self.status == "optimal" || self.status == "infeasible") && self.margin_kg.is_finite()
    }

    /// The records of a `solutions.csv` written by [`SolveRecord::csv_header`] /
    /// [`SolveRecord::csv_row`] (a curated study folder keeps it but not the journal). Empty
    /// numeric cells read as NaN; the trajectories and warm starts are not in the table and
    /// stay empty. A missing column, a row of the wrong width or an unreadable number is an
    /// error naming the file, the row and the column.
    pub fn read_csv(path: &std::path::Path, strategy: Strategy) -> Result<Vec<Self>, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<String> = crate::table::split_csv(lines.next().unwrap_or(""))
            .into_iter()
            .map(|c| c.trim().to_string())
            .collect();
        // every column but the optional ones (read below when present)
        let want: Vec<String> = crate::table::split_csv(&Self::csv_header(strategy))
            .into_iter()
            .filter(|c| !OPTIONAL_COLUMNS.contains(&c.as_str()))
            .collect();
        debug_assert_eq!(want.len(), 13 + phase_names(strategy).len() + 18);
        let mut at = Vec::with_capacity(want.len());
        for w in &want {
            let k = header.iter().position(|h| h == w).ok_or_else(|| {
                format!(
                    "{}: no column `{w}` (not a {strategy} solutions table)",
                    path.display()
                )
            })?;
            at.push(k);
        }
        let mut out = Vec::new();
        for (i, line) in lines.enumerate() {
            let row = crate::table::split_csv(line);
            let where_ = |c: &str| format!("{}, row {}, column `{c}`", path.display(), i + 2);
            if row.len() != header.len() {
                return Err(format!(
                    "{}, row {}: {} cells, the header has {}",
                    path.display(),
                    i + 2,
                    row.len(),
                    header.len()
                ));
            }
            let cell = |j: usize| row[at[j]].trim();
            let num = |j: usize| -> Result<f64, String> {
                let c = cell(j);
                if c.is_empty() {
                    Ok(f64::NAN)
                } else {
                    c.parse()
                        .map_err(|_| format!("{}: `{c}` is not a number", where_(&want[j])))
                }
            };
            let n_ph = phase_names(strategy).len();
            let mut r = SolveRecord {
                id: num(0)? as usize,
                kind: cell(1).to_string(),
                velocity_m_s: num(2)?,
                fpa_deg: num(3)?,
                third: num(4)?,
                status: cell(5).to_string(),
                reason: cell(6).to_string(),
                feasible: cell(7) == "true",
                margin_kg: num(8)?,
                landing_mass_kg: num(9)?,
                propellant_kg: num(10)?,
                min_meco_mass_kg: num(11)?,
                structure: cell(12).to_string(),
                phase_durations_s: (0..n_ph).map(|k| num(13 + k)).collect::<Result<_, _>>()?,
                ..Default::default()
            };
            // the numeric columns after the phase durations, in the order of csv_row
            let b = 13 + n_ph;
            let it = num(b + 12)?;
            r.iterations = if it.is_finite() { it as u32 } else { 0 };
            let fields: [&mut f64; 17] = [
                &mut r.max_dynamic_pressure_pa,
                &mut r.max_dynamic_pressure_altitude_km,
                &mut r.max_heat_flux_w_m2,
                &mut r.max_heat_flux_altitude_km,
                &mut r.max_axial_load_g,
                &mut r.max_axial_load_altitude_km,
                &mut r.max_aoa_deg,
                &mut r.heat_load_j_m2,
                &mut r.landing_latitude_deg,
                &mut r.landing_longitude_deg,
                &mut r.landing_distance_from_launch_km,
                &mut r.boostback_dv_m_s,
                &mut r.max_position_defect_m,
                &mut r.max_velocity_defect_m_s,
                &mut r.max_mass_defect_kg,
                &mut r.constraint_violation,
                &mut r.kkt_residual,
            ];
            for (k, f) in fields.into_iter().enumerate() {
                // column b + 12 is the iteration count
                *f = num(b + k + usize::from(k >= 12))?;
            }
            // the wall-clock time is in `timings.csv`; tables written before it moved there
            // carry it as a column
            if let Some(k) = header.iter().position(|h| h == "solve_time_s") {
                r.solve_time_s = row[k].trim().parse().unwrap_or(f64::NAN);
            }
            let optional: [&mut f64; 6] = [
                &mut r.tightening_gain_kg,
                &mut r.node_max_dynamic_pressure_pa,
                &mut r.node_max_heat_flux_w_m2,
                &mut r.node_max_axial_load_g,
                &mut r.node_max_aoa_deg,
                &mut r.max_trim_corridor_excess_deg,
            ];
            for (name, f) in OPTIONAL_COLUMNS.iter().zip(optional) {
                if let Some(k) = header.iter().position(|h| h == name) {
                    *f = row[k].trim().parse().unwrap_or(f64::NAN);
                }
            }
            out.push(r);
        }
        Ok(out)
    }

    /// A solved record (computed margin) whose re-propagated loads exceed a configured limit by
    /// more than the 1 % the recovery solve accepts between the nodes
    /// ([`crate::recovery::refine::ACCEPT_VIOLATION_FRACTION`], [`Self::load_limit_excess`]):
    /// ringed on the maps, counted in the findings.
    pub fn over_load_limit(&self, c: &ConstraintsConfig, strategy: Strategy) -> bool {
        self.has_margin()
            && self.load_limit_excess(c, strategy)
                > crate::recovery::refine::ACCEPT_VIOLATION_FRACTION
    }

    /// The largest excess of this record's peak loads (those of the re-propagated trajectory,
    /// [`crate::verify`]) over the configured limits `c`: the largest `peak/limit − 1` of the
    /// dynamic pressure, heat flux, axial load and angle of attack (the α limit of
    /// `strategy`). ≤ 0: every limit met between the nodes too; NaN: no peak recorded. The
    /// solver's own check (the record's `reason`) is against the limits it imposed, which for
    /// RTLS hold α 0.1° inside the configured limit, so it is the stricter of the two.
    pub fn load_limit_excess(&self, c: &ConstraintsConfig, strategy: Strategy) -> f64 {
        let aoa = match strategy {
            Strategy::Rtls => c.max_aoa_rtls_deg,
            Strategy::Drl => c.max_aoa_drl_deg,
        };
        [
            self.max_dynamic_pressure_pa / c.max_dynamic_pressure_pa,
            self.max_heat_flux_w_m2 / c.max_heat_flux_w_m2,
            self.max_axial_load_g / c.max_axial_load_g,
            self.max_aoa_deg / aoa,
        ]
        .into_iter()
        .filter(|r| r.is_finite())
        .fold(
            f64::NAN,
            |a, r| if a.is_nan() { r - 1.0 } else { a.max(r - 1.0) },
        )
    }

    /// Whether this is a strictly better outcome than `other` (the batch's polishing keeps a
    /// re-solve only then): feasible beats infeasible, then loads within the path tolerance
    /// on the re-propagated trajectory beat loads over it ([`Self::flown_over_tolerance`]: a
    /// heavier landing bought with room between the path points is not a better one), then a
    /// computed margin beats none, then a margin larger by more than [`BETTER_TOLERANCE_KG`].
    pub fn better_than(&self, other: &SolveRecord) -> bool {
        let key = |r: &SolveRecord| (r.feasible, !r.flown_over_tolerance, r.has_margin());
        let (ka, kb) = (key(self), key(other));
        ka > kb || (ka == kb && ka.2 && self.margin_kg > other.margin_kg + BETTER_TOLERANCE_KG)
    }

    /// CSV header for a strategy (units in the names).
    pub fn csv_header(strategy: Strategy) -> String {
        let mut cols: Vec<String> = [
            "id",
            "kind",
            "velocity_m_s",
            "fpa_deg",
            strategy.third_input(),
            "status",
            "reason",
            "feasible",
            "margin_kg",
            "landing_mass_kg",
            "propellant_kg",
            "min_meco_mass_kg",
            "structure",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        cols.extend(
            phase_names(strategy)
                .iter()
                .map(|p| format!("{p}_duration_s")),
        );
        cols.extend(
            [
                "max_dynamic_pressure_pa",
                "max_dynamic_pressure_altitude_km",
                "max_heat_flux_w_m2",
                "max_heat_flux_altitude_km",
                "max_axial_load_g",
                "max_axial_load_altitude_km",
                "max_aoa_deg",
                "heat_load_j_m2",
                "landing_latitude_deg",
                "landing_longitude_deg",
                "landing_distance_from_launch_km",
                "boostback_dv_m_s",
                "iterations",
                "max_position_defect_m",
                "max_velocity_defect_m_s",
                "max_mass_defect_kg",
                "constraint_violation",
                "kkt_residual",
                "tightening_gain_kg",
                "node_max_dynamic_pressure_pa",
                "node_max_heat_flux_w_m2",
                "node_max_axial_load_g",
                "node_max_aoa_deg",
                "max_trim_corridor_excess_deg",
            ]
            .iter()
            .map(|s| s.to_string()),
        );
        cols.join(",")
    }

    /// One CSV row (NaN written as an empty cell; text fields quoted when needed).
    pub fn csv_row(&self, strategy: Strategy) -> String {
        fn num(v: f64) -> String {
            if v.is_finite() {
                format!("{v}")
            } else {
                String::new()
            }
        }
        fn text(s: &str) -> String {
            if s.contains([',', '"', '\n']) {
                format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
            } else {
                s.to_string()
            }
        }
        let mut cells = vec![
            self.id.to_string(),
            text(&self.kind),
            num(self.velocity_m_s),
            num(self.fpa_deg),
            num(self.third),
            text(&self.status),
            text(&self.reason),
            self.feasible.to_string(),
            num(self.margin_kg),
            num(self.landing_mass_kg),
            num(self.propellant_kg),
            num(self.min_meco_mass_kg),
            text(&self.structure),
        ];
        let n = phase_names(strategy).len();
        for k in 0..n {
            cells.push(num(self
                .phase_durations_s
                .get(k)
                .copied()
                .unwrap_or(f64::NAN)));
        }
        for v in [
            self.max_dynamic_pressure_pa,
            self.max_dynamic_pressure_altitude_km,
            self.max_heat_flux_w_m2,
            self.max_heat_flux_altitude_km,
            self.max_axial_load_g,
            self.max_axial_load_altitude_km,
            self.max_aoa_deg,
            self.heat_load_j_m2,
            self.landing_latitude_deg,
            self.landing_longitude_deg,
            self.landing_distance_from_launch_km,
            self.boostback_dv_m_s,
        ] {
            cells.push(num(v));
        }
        cells.push(self.iterations.to_string());
        for v in [
            self.max_position_defect_m,
            self.max_velocity_defect_m_s,
            self.max_mass_defect_kg,
            self.constraint_violation,
            self.kkt_residual,
            self.tightening_gain_kg,
            self.node_max_dynamic_pressure_pa,
            self.node_max_heat_flux_w_m2,
            self.node_max_axial_load_g,
            self.node_max_aoa_deg,
            self.max_trim_corridor_excess_deg,
        ] {
            cells.push(num(v));
        }
        cells.join(",")
    }
}

/// The columns of `timings.csv`: where each sample's wall-clock time went
/// ([`SolveProfile`]). Kept apart from `solutions.csv` so that the solutions of a given
/// configuration and seed are byte-identical from run to run and with any number of workers.
pub const TIMINGS_COLUMNS: [&str; 12] = [
    "id",
    "solve_time_s",
    "nlp_solves",
    "eval_values_jacobian_s",
    "eval_hessian_s",
    "kkt_factorisation_s",
    "kkt_solves_s",
    "restoration_s",
    "nlp_other_s",
    "first_guess_s",
    "repropagation_s",
    "orchestration_s",
];

impl SolveRecord {
    /// One row of `timings.csv`, columns as [`TIMINGS_COLUMNS`] (NaN as an empty cell).
    pub fn timings_row(&self) -> String {
        let p = &self.profile;
        let mut cells = vec![self.id.to_string()];
        cells.extend(
            [
                self.solve_time_s,
                p.nlp_solves as f64,
                p.eval_values_jacobian_s,
                p.eval_hessian_s,
                p.kkt_factorisation_s,
                p.kkt_solves_s,
                p.restoration_s,
                p.nlp_other_s,
                p.first_guess_s,
                p.repropagation_s,
                p.orchestration_s,
            ]
            .map(|v| {
                if v.is_finite() {
                    format!("{v}")
                } else {
                    String::new()
                }
            }),
        );
        cells.join(",")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solutions_csv_reads_back() {
        let dir = std::env::temp_dir().join(format!("mecomap-record-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("solutions.csv");
        for s in [Strategy::Rtls, Strategy::Drl] {
            let mut a = SolveRecord::failed(3, "optimal", "re-propagated: a limit, \"quoted\"");
            a.kind = "lhs".into();
            a.velocity_m_s = 1700.0;
            a.fpa_deg = 70.0;
            a.third = 35.0;
            a.feasible = true;
            a.margin_kg = 621.5;
            a.landing_mass_kg = 1571.5;
            a.structure = "with_entry_burn".into();
            a.phase_durations_s = vec![14.3; phase_names(s).len()];
            a.max_axial_load_g = 7.5;
            a.iterations = 605;
            a.kkt_residual = 1e-7;
            let b = SolveRecord::failed(4, "numerical_failure", "no solution");
            let text = format!(
                "{}\n{}\n{}\n",
                SolveRecord::csv_header(s),
                a.csv_row(s),
                b.csv_row(s)
            );
            std::fs::write(&p, text).unwrap();
            let back = SolveRecord::read_csv(&p, s).unwrap();
            assert_eq!(back.len(), 2);
            assert_eq!(back[0].csv_row(s), a.csv_row(s), "{s}");
            assert_eq!(back[1].csv_row(s), b.csv_row(s), "{s}");
            assert!(back[0].feasible && !back[1].feasible);
        }
        std::fs::write(&p, "id,kind\n1,lhs\n").unwrap();
        let e = SolveRecord::read_csv(&p, Strategy::Rtls).unwrap_err();
        assert!(
            e.contains("solutions.csv") && e.contains("velocity_m_s"),
            "{e}"
        );
        let mut t = SolveRecord::csv_header(Strategy::Rtls);
        t.push('\n');
        let row = SolveRecord::failed(1, "optimal", "").csv_row(Strategy::Rtls);
        let mut cells: Vec<String> = row.split(',').map(str::to_string).collect();
        cells[2] = "fast".into();
        t.push_str(&cells.join(","));
        std::fs::write(&p, t).unwrap();
        let e = SolveRecord::read_csv(&p, Strategy::Rtls).unwrap_err();
        assert!(
            e.contains("row 2") && e.contains("velocity_m_s") && e.contains("fast"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn load_limit_excess_is_the_largest_peak_over_limit() {
        let c = ConstraintsConfig::default();
        let mut r = SolveRecord::failed(0, "optimal", "");
        assert!(
            r.load_limit_excess(&c, Strategy::Rtls).is_nan(),
            "no peak recorded"
        );
        r.max_dynamic_pressure_pa = 0.5 * c.max_dynamic_pressure_pa;
        r.max_heat_flux_w_m2 = 1.003 * c.max_heat_flux_w_m2;
        r.max_axial_load_g = 0.9 * c.max_axial_load_g;
        assert!((r.load_limit_excess(&c, Strategy::Rtls) - 0.003).abs() < 1e-12);
        // α against the strategy's own limit
        r.max_aoa_deg = 1.04 * c.max_aoa_drl_deg;
        assert!((r.load_limit_excess(&c, Strategy::Drl) - 0.04).abs() < 1e-12);
        let rtls = r.max_aoa_deg / c.max_aoa_rtls_deg - 1.0;
        assert!((r.load_limit_excess(&c, Strategy::Rtls) - rtls.max(0.003)).abs() < 1e-12);
    }

    #[test]
    fn header_and_row_have_the_same_width() {
        for s in [Strategy::Rtls, Strategy::Drl] {
            let h = SolveRecord::csv_header(s);
            let r = SolveRecord::failed(3, "panic", "index out of bounds, at x").csv_row(s);
            // The quoted reason holds one comma.
            assert_eq!(h.split(',').count() + 1, r.split(',').count(), "{s}");
            assert!(h.contains(s.third_input()));
        }
    }

    #[test]
    fn tagged_records_name_their_strategy_and_round_trip() {
        use crate::batch::BatchRecord;
        let r = Tagged::<DrlTag>::failed(7, "panic", "boom");
        assert!(Tagged::<DrlTag>::csv_header().contains("altitude_km"));
        assert!(Tagged::<RtlsTag>::csv_header().contains("boostback_duration_s"));
        let j = serde_json::to_string(&r).unwrap();
        let back: Tagged<DrlTag> = serde_json::from_str(&j).unwrap();
        assert_eq!(back.id(), 7);
        assert!(!back.is_success());
        assert_eq!(back.status(), "panic");
    }

    #[test]
    fn better_than_orders_feasible_margin_and_ignores_round_off() {
        let mut a = SolveRecord::failed(0, "optimal", "");
        a.feasible = true;
        a.margin_kg = 600.0;
        let mut b = a.clone();
        b.margin_kg = 600.005; // round-off
        assert!(!b.better_than(&a) && !a.better_than(&b) && !a.better_than(&a));
        b.margin_kg = 600.5;
        assert!(b.better_than(&a) && !a.better_than(&b));
        // a heavier landing over the path tolerance between the nodes ranks below
        let mut over = b.clone();
        over.flown_over_tolerance = true;
        assert!(a.better_than(&over) && !over.better_than(&a));
        let mut c = SolveRecord::failed(0, "optimal", "");
        c.margin_kg = -20.0; // a computed shortfall
        assert!(a.better_than(&c) && !c.better_than(&a));
        let d = SolveRecord::failed(0, "iteration_limit", "");
        assert!(c.better_than(&d) && !d.better_than(&c) && !d.better_than(&d));
    }

    #[test]
    fn failed_records_round_trip_through_json_with_nan() {
        let r = SolveRecord::failed(1, "numerical_failure", "QP failed");
        let j = serde_json::to_string(&r).unwrap();
        let back: SolveRecord = serde_json::from_str(&j).unwrap();
        assert_eq!(back.id, 1);
        assert!(back.margin_kg.is_nan());
        assert_eq!(back.status, "numerical_failure");
    }
}

/// A strategy known at the type level, so the batch's `solutions.csv` header (a function of the
/// record type) names the strategy's third input.
pub trait StrategyTag: Clone + std::fmt::Debug + PartialEq + Send + Sync + 'static {
    /// The strategy.
    const STRATEGY: Strategy;
}

/// RTLS tag.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RtlsTag;
impl StrategyTag for RtlsTag {
    const STRATEGY: Strategy = Strategy::Rtls;
}

/// DRL tag.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DrlTag;
impl StrategyTag for DrlTag {
    const STRATEGY: Strategy = Strategy::Drl;
}

/// A [`SolveRecord`] of a strategy, as stored in the batch journal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Tagged<T: StrategyTag> {
    /// The record.
    pub record: SolveRecord,
    #[serde(skip)]
    _tag: std::marker::PhantomData<T>,
}

impl<T: StrategyTag> Tagged<T> {
    /// Wrap a record.
    pub fn new(record: SolveRecord) -> Self {
        Self {
            record,
            _tag: std::marker::PhantomData,
        }
    }
}

impl<T: StrategyTag> From<Tagged<T>> for SolveRecord {
    fn from(t: Tagged<T>) -> Self {
        t.record
    }
}

impl<T: StrategyTag> crate::batch::BatchRecord for Tagged<T> {
    fn id(&self) -> usize {
        self.record.id
    }
    fn failed(id: usize, status: &str, reason: &str) -> Self {
        Self::new(SolveRecord::failed(id, status, reason))
    }
    fn is_success(&self) -> bool {
        self.record.has_margin()
    }
    fn is_settled(&self) -> bool {
        self.record.has_margin() && !self.record.flown_over_tolerance
    }
    fn status(&self) -> &str {
        &self.record.status
    }
    fn csv_header() -> String {
        SolveRecord::csv_header(T::STRATEGY)
    }
    fn csv_row(&self) -> String {
        self.record.csv_row(T::STRATEGY)
    }
    fn trajectory_csv(&self) -> Option<String> {
        (!self.record.trajectory_csv.is_empty()).then(|| self.record.trajectory_csv.clone())
    }
    fn timings_header() -> Option<String> {
        Some(TIMINGS_COLUMNS.join(","))
    }
    fn timings_row(&self) -> String {
        self.record.timings_row()
    }
    fn better_than(&self, other: &Self) -> bool {
        self.record.better_than(&other.record)
    }
    fn score(&self) -> Option<f64> {
        self.record.has_margin().then_some(self.record.margin_kg)
    }
    fn score_unit() -> &'static str {
        "kg"
    }
    fn note_over_budget(&mut self, elapsed_s: f64, budget_s: f64) {
        if !self.record.reason.is_empty() {
            self.record.reason.push_str("; ");
        }
        self.record.reason.push_str(&format!(
            "solved in {elapsed_s:.1} s, past the {budget_s} s budget"
        ));
    }
}
