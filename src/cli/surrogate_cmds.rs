//! `mecomap fit --samples` and `mecomap query` (SPEC §6): the generic command-line front end of
//! the Gaussian RBF surrogate ([`crate::surrogate`]).
//!
//! # `fit`
//!
//! Reads a CSV table (header row, comma-separated, numeric cells in the used columns), fits
//!
//! ```text
//! f(z) = Σ_i w_i exp(−(ε ‖z − z_i‖)²),   z_a = (x_a − min_a) / (max_a − min_a)
//! ```
//!
//! with the inputs normalised by the samples' minimum and maximum per column (SPEC §4, §6; seed
//! 001 §4.2 eqs. 6–7). Without `--shape`, ε is chosen by leave-one-out cross-validation with
//! Rippa's closed form `e_k = w_k / (A⁻¹)_kk` (Rippa, *Adv. Comput. Math.* 11, 1999); with it,
//! ε is fixed. The chosen ε, the LOOCV RMSE, the condition number and the nugget are printed and
//! the model is written as `surrogate.json` schema v1 ([`crate::surrogate::persist`]). Units
//! are inferred from the column-name suffix (`_m_s` → m/s, `_deg` → deg, `_km` → km, `_kg` → kg,
//! `_m` → m, `_s` → s, `_pa` → Pa, `_n` → N; otherwise none).
//!
//! # `query`
//!
//! One point from the flags `--velocity`, `--fpa`, `--downrange` | `--altitude` (inputs
//! `velocity_m_s`, `fpa_deg`, `downrange_km` | `altitude_km`), or a table with `--input` /
//! `--output`. For a study model whose output is `landing_mass_kg` (or `propellant_kg`) the
//! other mass follows from the mass balance `propellant_kg = m_MECO − landing_mass_kg`, with
//! `m_MECO` from the model's metadata key `meco_mass_kg` (or `vehicle.meco_mass_kg`), default
//! 2000 kg (SPEC §1 vehicle). `feasible` comes from the feasibility model when the file has one
//! (predicted margin ≥ its threshold, 0 for study models: SPEC §4), otherwise from
//! `landing_mass_kg ≥ m_dry` (the landing mass cannot be below the dry mass), with `m_dry` from
//! the metadata key `dry_mass_kg` (or `vehicle.dry_mass_kg`), default 950 kg. When the file
//! lists failed design solves (metadata `failed_points`, as written by the study fit), a point
//! whose nearest design sample failed is reported not feasible — the nearest-neighbour veto of
//! [`crate::study::fit`], so `query` agrees with the study's maps.
//!
//! Tables are CSV (RFC 4180 quoting, surrounding whitespace trimmed) or Parquet (by the
//! `.parquet` extension, read through polars); every cell of the used columns must be a finite
//! number, and a bad one is reported with its file, row and column.

use anyhow::{bail, Context, Result};
use std::fmt::Write as _;
use std::path::Path;

use crate::study::fit::nearest_is_failed;
use crate::surrogate::{
    FeasibilityModel, ModelSpec, OutputInfo, RbfModel, RbfParams, Surrogate, SurrogateError,
};

/// MECO mass used when the model's metadata does not give one, kg (SPEC §1 vehicle default).
const DEFAULT_MECO_MASS_KG: f64 = 2000.0;
/// Dry mass used for the feasibility fallback when the metadata does not give one, kg.
const DEFAULT_DRY_MASS_KG: f64 = 950.0;

/// The single-point flags and the model inputs they set.
const FLAGS: [(&str, &str); 4] = [
    ("--velocity", "velocity_m_s"),
    ("--fpa", "fpa_deg"),
    ("--downrange", "downrange_km"),
    ("--altitude", "altitude_km"),
];

/// Unit of a column, inferred from its name's suffix (`""` when unknown).
pub fn unit_of(name: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 8] = [
        ("_m_s", "m/s"),
        ("_deg", "deg"),
        ("_km", "km"),
        ("_kg", "kg"),
        ("_pa", "Pa"),
        ("_m", "m"),
        ("_s", "s"),
        ("_n", "N"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| name.len() > s.len() && name.ends_with(s))
        .map_or("", |(_, u)| u)
}

/// A CSV table: header names and the data rows with their 1-based line numbers.
struct Table {
    header: Vec<String>,
    rows: Vec<(usize, Vec<String>)>,
}

fn split_fields(line: &str) -> Vec<String> {
    crate::table::split_csv(line)
        .into_iter()
        .map(|f| f.trim().to_string())
        .collect()
}

/// Read a CSV file, or a Parquet file (by extension) through [`crate::table::Table`]; a
/// Parquet table's cells are given back as text with their row numbers so both formats share
/// the same per-cell checks and messages.
fn read_csv(path: &Path) -> Result<Table> {
    if path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
    {
        let t = crate::table::Table::read_parquet(path)?;
        let n = t.n_rows();
        if n == 0 {
            bail!("`{}` has no data rows", path.display());
        }
        let cells: Vec<Vec<String>> = t
            .columns
            .iter()
            .map(|c| match c {
                crate::table::Column::F64(v) => v
                    .iter()
                    .map(|x| {
                        if x.is_nan() {
                            String::new()
                        } else {
                            format!("{x:e}")
                        }
                    })
                    .collect(),
                crate::table::Column::I64(v) => v.iter().map(|x| x.to_string()).collect(),
                crate::table::Column::Bool(v) => v.iter().map(|x| x.to_string()).collect(),
                crate::table::Column::Str(v) => v.clone(),
            })
            .collect();
        let rows = (0..n)
            .map(|r| (r + 2, cells.iter().map(|c| c[r].clone()).collect()))
            .collect();
        return Ok(Table {
            header: t.names.clone(),
            rows,
        });
    }
    read_text_csv(path)
}

fn read_text_csv(path: &Path) -> Result<Table> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read `{}`", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_start_matches('\u{feff}')))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, head)) = lines.next() else {
        bail!("`{}` is empty: expected a header row", path.display());
    };
    let header = split_fields(head);
    let mut rows = Vec::new();
    for (line, l) in lines {
        let fields = split_fields(l);
        if fields.len() != header.len() {
            bail!(
                "`{}`, line {line}: expected {} fields as in the header, got {}",
                path.display(),
                header.len(),
                fields.len()
            );
        }
        rows.push((line, fields));
    }
    if rows.is_empty() {
        bail!("`{}` has a header but no data rows", path.display());
    }
    Ok(Table { header, rows })
}

impl Table {
    /// Index of column `name`; errors naming the file and the column when it is absent or
    /// appears twice.
    fn column(&self, path: &Path, name: &str) -> Result<usize> {
        let mut hits = self
            .header
            .iter()
            .enumerate()
            .filter(|(_, h)| h.as_str() == name);
        let Some((i, _)) = hits.next() else {
            bail!(
                "`{}` has no column `{name}` (its columns: {})",
                path.display(),
                self.header.join(", ")
            );
        };
        if hits.next().is_some() {
            bail!(
                "`{}`: column `{name}` appears more than once in the header",
                path.display()
            );
        }
        Ok(i)
    }

    /// The finite number in column `col` of every row.
    fn numbers(&self, path: &Path, col: usize) -> Result<Vec<f64>> {
        let name = &self.header[col];
        self.rows
            .iter()
            .map(|(line, fields)| {
                let cell = fields[col].as_str();
                if cell.is_empty() {
                    bail!(
                        "`{}`, line {line}, column `{name}`: empty cell, expected a number",
                        path.display()
                    );
                }
                match cell.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    Ok(_) => bail!(
                        "`{}`, line {line}, column `{name}`: expected a finite number, got `{cell}`",
                        path.display()
                    ),
                    Err(_) => bail!(
                        "`{}`, line {line}, column `{name}`: expected a number, got `{cell}`",
                        path.display()
                    ),
                }
            })
            .collect()
    }

    /// Rows of the named columns, one `Vec` per data row.
    fn points(&self, path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
        let cols = names
            .iter()
            .map(|n| self.column(path, n).and_then(|c| self.numbers(path, c)))
            .collect::<Result<Vec<_>>>()?;
        Ok((0..self.rows.len())
            .map(|r| cols.iter().map(|c| c[r]).collect())
            .collect())
    }
}

/// How `fit --samples` chooses the shape parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeChoice {
    /// A fixed ε (`--shape`).
    Fixed(f64),
    /// One ε by LOOCV (the default).
    Loocv,
    /// One ε by LOOCV, then one per input from it, kept when its LOOCV error is lower
    /// (`--per-input-shape`).
    PerInput,
}

/// `mecomap fit --samples FILE --inputs COL,.. --output COL [--shape EPS | --per-input-shape]
/// --out MODEL.json`: fits a Gaussian RBF of column `output` over the columns `inputs` of the
/// CSV `samples` (normalised by the samples' min and max), prints the fit diagnostics and
/// writes the model.
pub fn fit_cmd(
    samples: &Path,
    inputs: &[String],
    output: &str,
    shape_choice: ShapeChoice,
    out: &Path,
) -> Result<()> {
    let (inputs, output) = checked_columns(inputs, output, shape_choice)?;
    let table = read_csv(samples)?;
    let points = table.points(samples, &inputs)?;
    let out_col = table.column(samples, output)?;
    let values = table.numbers(samples, out_col)?;
    for (a, name) in inputs.iter().enumerate() {
        let first = points[0][a];
        if points.iter().all(|p| p[a] == first) {
            bail!(
                "`{}`, column `{name}`: every sample has the value {first}; a constant input \
                 cannot be normalised (drop it from --inputs)",
                samples.display()
            );
        }
    }

    let names_units: Vec<(&str, &str)> = inputs.iter().map(|n| (*n, unit_of(n))).collect();
    let out_unit = unit_of(output);
    let spec = ModelSpec::from_samples(&names_units, OutputInfo::new(output, out_unit), &points)
        .with_context(|| format!("`{}`", samples.display()))?;
    let (model, per_input) =
        fit_with_choice(&spec, &points, &values, shape_choice).map_err(|e| match e {
            SurrogateError::DuplicateCentres { first, second } => anyhow::anyhow!(
                "`{}`: lines {} and {} have the same inputs; duplicate centres make the RBF \
                 matrix singular (deduplicate the samples)",
                samples.display(),
                table.rows[first].0,
                table.rows[second].0
            ),
            other => anyhow::Error::new(other)
                .context(format!("fitting `{output}` on `{}`", samples.display())),
        })?;
    print_fit(&model, &inputs, output, out_unit, shape_choice, per_input);

    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the folder `{}`", dir.display()))?;
    }
    let mut sur = Surrogate::new(model);
    sur.metadata_mut().insert(
        "samples_file".into(),
        serde_json::Value::String(samples.display().to_string()),
    );
    sur.save(out)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// The `--inputs` and `--output` column names of `fit --samples`, trimmed and checked (none
/// empty, none twice, the output not an input), and a fixed `--shape` checked positive.
fn checked_columns<'a>(
    inputs: &'a [String],
    output: &'a str,
    shape_choice: ShapeChoice,
) -> Result<(Vec<&'a str>, &'a str)> {
    if inputs.is_empty() || inputs.iter().any(|c| c.trim().is_empty()) {
        bail!("--inputs: expected a comma-separated list of column names, e.g. --inputs velocity_m_s,fpa_deg,altitude_km");
    }
    let inputs: Vec<&str> = inputs.iter().map(|s| s.trim()).collect();
    for (i, c) in inputs.iter().enumerate() {
        if inputs[..i].contains(c) {
            bail!("--inputs: column `{c}` is listed twice");
        }
    }
    let output = output.trim();
    if output.is_empty() {
        bail!("--output: expected the name of the column to fit");
    }
    if inputs.contains(&output) {
        bail!("--output: column `{output}` is also listed in --inputs");
    }
    if let ShapeChoice::Fixed(e) = shape_choice {
        if !(e.is_finite() && e > 0.0) {
            bail!("--shape: expected a shape parameter ε > 0, got {e}");
        }
    }
    Ok((inputs, output))
}

/// The model of `fit --samples`: the isotropic fit (ε fixed or by LOOCV) and, with
/// [`ShapeChoice::PerInput`], one shape per input from its optimum, kept when its LOOCV error
/// is lower (then the isotropic figures are printed first). Returns the model and whether it
/// has one shape per input.
fn fit_with_choice(
    spec: &ModelSpec,
    points: &[Vec<f64>],
    values: &[f64],
    shape_choice: ShapeChoice,
) -> std::result::Result<(RbfModel, bool), SurrogateError> {
    let params = match shape_choice {
        ShapeChoice::Fixed(e) => RbfParams::fixed(e),
        _ => RbfParams::default(),
    };
    let iso = RbfModel::fit(spec, points, values, &params)?;
    if shape_choice != ShapeChoice::PerInput {
        return Ok((iso, false));
    }
    println!(
        "isotropic shape ε = {:.6}: LOOCV RMSE {:.6e}",
        iso.epsilon(),
        iso.fit_info().loocv_rmse
    );
    let aniso = RbfModel::fit_anisotropic(
        spec,
        points,
        values,
        &params,
        iso.epsilon(),
        &crate::surrogate::AnisotropicSearch::default(),
    )
    .ok()
    .filter(|m| m.fit_info().loocv_rmse < iso.fit_info().loocv_rmse);
    Ok(match aniso {
        Some(m) => (m, true),
        None => (iso, false),
    })
}

/// The fit diagnostics of `fit --samples` on stdout.
fn print_fit(
    model: &RbfModel,
    inputs: &[&str],
    output: &str,
    out_unit: &str,
    shape_choice: ShapeChoice,
    per_input: bool,
) {
    let info = model.fit_info();
    let how = match (shape_choice, per_input) {
        (ShapeChoice::Fixed(_), _) => "fixed",
        (_, false) => "chosen by LOOCV",
        (_, true) => "one per input, chosen by LOOCV",
    };
    let u = if out_unit.is_empty() {
        String::new()
    } else {
        format!(" {out_unit}")
    };
    println!(
        "fitted `{output}` on {} samples of {} inputs ({})",
        model.n_centres(),
        inputs.len(),
        inputs.join(", ")
    );
    if per_input {
        let eps: Vec<String> = model
            .input_scales()
            .iter()
            .map(|s| format!("{:.6}", s * model.epsilon()))
            .collect();
        println!("shape ε per input = [{}] ({how})", eps.join(", "));
    } else {
        println!("shape ε = {:.6} ({how})", model.epsilon());
    }
    println!(
        "LOOCV RMSE = {:.6e}{u} (max |error| {:.6e}{u}, over {} samples)",
        info.loocv_rmse, info.loocv_max_abs_error, info.loocv_scored_samples
    );
    println!("condition number = {:.3e}", info.condition_number);
    println!("nugget = {:.3e}", info.nugget);
    match (model.sigma_scale(), model.sigma_coverage_factor()) {
        (Ok(s), Ok(c)) => println!(
            "predictive σ: local error level from the LOOCV errors, kriging scale {s:.3e}{u}, \
             coverage factor {c:.2} (2σ covers 95 % of the LOOCV errors)"
        ),
        (Err(e), _) | (_, Err(e)) => println!("predictive σ: not available ({e})"),
    }
}

/// Mass-balance and feasibility rules of a loaded model (see the module docs).
struct Evaluation<'a> {
    sur: &'a Surrogate,
    meco_mass_kg: f64,
    dry_mass_kg: f64,
    /// The file lists failed design solves (study models): nearest-neighbour veto.
    has_failed_points: bool,
}

/// One evaluated point.
struct Answer {
    value: f64,
    /// Predictive standard deviation of `value` (`None` when the variance factors of the
    /// model could not be built).
    sigma: Option<f64>,
    masses: Option<(f64, f64)>,
    /// The feasibility margin (against its threshold) and its σ.
    margin: Option<(f64, Option<f64>)>,
    feasible: Option<bool>,
    /// `Φ(margin / σ_margin)` (0 where the failed-neighbour veto applies).
    feasible_probability: Option<f64>,
    in_domain: bool,
}

fn metadata_number(sur: &Surrogate, key: &str) -> Option<f64> {
    let md = sur.metadata();
    md.get(key)
        .and_then(|v| v.as_f64())
        .or_else(|| md.get("vehicle")?.get(key)?.as_f64())
        .filter(|v| v.is_finite() && *v > 0.0)
}

/// The name of the σ of a quantity: `sigma` before a unit suffix (`landing_mass_kg` →
/// `landing_mass_sigma_kg`), else `_sigma` appended.
fn sigma_name(name: &str) -> String {
    let unit = unit_of(name);
    match name.rsplit_once('_') {
        Some((stem, suffix)) if !unit.is_empty() && !stem.is_empty() => {
            // `_m_s` is a two-part suffix.
            match stem
                .strip_suffix("_m")
                .filter(|_| suffix == "s" && unit == "m/s")
            {
                Some(stem2) => format!("{stem2}_sigma_m_s"),
                None => format!("{stem}_sigma_{suffix}"),
            }
        }
        _ => format!("{name}_sigma"),
    }
}

impl<'a> Evaluation<'a> {
    fn new(sur: &'a Surrogate) -> Self {
        Self {
            sur,
            meco_mass_kg: metadata_number(sur, "meco_mass_kg").unwrap_or(DEFAULT_MECO_MASS_KG),
            dry_mass_kg: metadata_number(sur, "dry_mass_kg").unwrap_or(DEFAULT_DRY_MASS_KG),
            has_failed_points: sur
                .metadata()
                .get("failed_points")
                .and_then(|v| v.as_array())
                .is_some_and(|a| !a.is_empty()),
        }
    }

    fn output(&self) -> &str {
        &self.sur.model().output().name
    }

    /// Whether the output is a study mass (then landing and propellant masses are reported).
    fn is_study(&self) -> bool {
        matches!(self.output(), "landing_mass_kg" | "propellant_kg")
    }

    fn reports_feasible(&self) -> bool {
        self.is_study() || self.sur.feasibility().is_some()
    }

    /// The key of the margin: `margin_kg` for study models and kg-valued feasibility models.
    fn margin_name(&self) -> &'static str {
        match self.sur.feasibility() {
            Some(f) if f.margin().output().unit != "kg" => "margin",
            _ => "margin_kg",
        }
    }

    /// Extra CSV columns after the output's, and the σ columns after `in_domain`.
    fn extra_columns(&self) -> (Vec<&'static str>, Vec<String>) {
        let mut c = Vec::new();
        let mut sigma = Vec::new();
        match self.output() {
            "landing_mass_kg" => c.push("propellant_kg"),
            "propellant_kg" => c.push("landing_mass_kg"),
            _ => {}
        }
        if self.is_study() {
            sigma.push("propellant_sigma_kg".to_string());
        } else {
            sigma.push(sigma_name(self.output()));
        }
        if self.reports_feasible() {
            c.push("feasible");
            sigma.push("feasible_probability".to_string());
        }
        (c, sigma)
    }

    /// The answer at `x` from the prediction `(value, σ)` and, for a file with a feasibility
    /// model, the predicted margin `(m, σ_m)`.
    fn answer(
        &self,
        x: &[f64],
        (value, sigma): (f64, Option<f64>),
        margin: Option<(f64, Option<f64>)>,
    ) -> Answer {
        let masses = match self.output() {
            "landing_mass_kg" => Some((value, self.meco_mass_kg - value)),
            "propellant_kg" => Some((self.meco_mass_kg - value, value)),
            _ => None,
        };
        let margin = match (self.sur.feasibility(), masses) {
            (Some(f), _) => margin.map(|(m, s)| (m - f.threshold(), s)),
            (None, Some((landing, _))) => Some((landing - self.dry_mass_kg, sigma)),
            (None, None) => None,
        };
        let vetoed = self.has_failed_points && nearest_is_failed(self.sur, x);
        let feasible = margin.map(|(m, _)| m >= 0.0 && !vetoed);
        let feasible_probability = margin.and_then(|(m, s)| {
            let s = s?;
            Some(if vetoed {
                0.0
            } else if s > 0.0 {
                mecomap_sampling::normal::cdf(m / s)
            } else {
                f64::from(u8::from(m >= 0.0))
            })
        });
        Answer {
            value,
            sigma,
            masses,
            margin,
            feasible,
            feasible_probability,
            in_domain: self.sur.model().in_domain(x),
        }
    }
}

/// `mecomap query MODEL.json ...`: evaluates a saved surrogate at one point given by flags
/// (`--velocity`, `--fpa`, `--downrange` | `--altitude`, optionally `--json`) or at the rows of
/// a CSV (`--input POINTS.csv --output OUT.csv`).
// The signature mirrors the subcommand's flags one to one (the dispatcher passes them through).
#[allow(clippy::too_many_arguments)]
pub fn query_cmd(
    model: &Path,
    velocity: Option<f64>,
    fpa: Option<f64>,
    downrange: Option<f64>,
    altitude: Option<f64>,
    json: bool,
    input: Option<&Path>,
    output: Option<&Path>,
) -> Result<()> {
    let given = [velocity, fpa, downrange, altitude];
    match (input, output) {
        (Some(inp), Some(out)) => {
            if let Some((flag, _)) = FLAGS.iter().zip(given).find(|(_, v)| v.is_some()) {
                bail!(
                    "{}: cannot be combined with --input (the points come from the file)",
                    flag.0
                );
            }
            if json {
                bail!("--json: applies to single-point queries, not to --input/--output");
            }
            let sur = Surrogate::load(model)?;
            query_table(&sur, inp, out)
        }
        (Some(_), None) => bail!("--output: --input needs --output OUT.csv to write the results"),
        (None, Some(_)) => bail!("--output: only used with --input POINTS.csv"),
        (None, None) => {
            let sur = Surrogate::load(model)?;
            query_point(&sur, model, given, json)
        }
    }
}

fn query_point(sur: &Surrogate, path: &Path, given: [Option<f64>; 4], json: bool) -> Result<()> {
    let m = sur.model();
    let names: Vec<&str> = m.inputs().iter().map(|a| a.name.as_str()).collect();
    for ((flag, input), v) in FLAGS.iter().zip(given) {
        if v.is_some() && !names.contains(input) {
            bail!(
                "{flag}: the model `{}` has no input `{input}` (its inputs: {})",
                path.display(),
                names.join(", ")
            );
        }
    }
    let mut x = Vec::with_capacity(names.len());
    for name in &names {
        let Some(i) = FLAGS.iter().position(|(_, n)| n == name) else {
            bail!(
                "the model `{}` has the input `{name}`, which has no flag; query it with --input POINTS.csv --output OUT.csv",
                path.display()
            );
        };
        match given[i] {
            Some(v) => x.push(v),
            None => bail!(
                "{}: missing; the model `{}` needs its input `{name}`",
                FLAGS[i].0,
                path.display()
            ),
        }
    }
    let ev = Evaluation::new(sur);
    let a = ev.answer(&x, with_sigma(m, &x)?, feasibility_margin(sur, &x)?);
    let out_name = ev.output().to_string();
    if json {
        let mut obj = serde_json::Map::new();
        obj.insert(out_name.clone(), a.value.into());
        if let Some(s) = a.sigma {
            obj.insert(sigma_name(&out_name), s.into());
        }
        if let Some((landing, prop)) = a.masses {
            obj.insert("landing_mass_kg".into(), landing.into());
            obj.insert("propellant_kg".into(), prop.into());
            if let Some(s) = a.sigma {
                obj.insert("landing_mass_sigma_kg".into(), s.into());
                obj.insert("propellant_sigma_kg".into(), s.into());
            }
        }
        if let Some((mg, s)) = a.margin {
            let name = ev.margin_name();
            obj.insert(name.into(), mg.into());
            if let Some(s) = s {
                obj.insert(sigma_name(name), s.into());
            }
        }
        if let Some(f) = a.feasible {
            obj.insert("feasible".into(), f.into());
        }
        if let Some(p) = a.feasible_probability {
            obj.insert("feasible_probability".into(), p.into());
        }
        obj.insert("in_domain".into(), a.in_domain.into());
        let inputs: serde_json::Map<_, _> = names
            .iter()
            .zip(&x)
            .map(|(n, v)| (n.to_string(), (*v).into()))
            .collect();
        obj.insert("inputs".into(), inputs.into());
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::Value::Object(obj))
                .context("serialising the answer")?
        );
    } else {
        let unit = |u: &str| {
            if u.is_empty() {
                String::new()
            } else {
                format!(" {u}")
            }
        };
        let at: Vec<String> = m
            .inputs()
            .iter()
            .zip(&x)
            .map(|(a, v)| format!("{} = {v}{}", a.name, unit(&a.unit)))
            .collect();
        let pm = |s: Option<f64>, u: &str| s.map_or(String::new(), |s| format!(" ± {s:.3}{u}"));
        let out_unit = unit(&m.output().unit);
        let mut line = format!("{out_name} = {:.3}{}{out_unit}", a.value, pm(a.sigma, ""));
        if let Some((landing, prop)) = a.masses {
            if out_name == "landing_mass_kg" {
                let _ = write!(line, ", propellant_kg = {prop:.3}{} kg", pm(a.sigma, ""));
            } else {
                let _ = write!(
                    line,
                    ", landing_mass_kg = {landing:.3}{} kg",
                    pm(a.sigma, "")
                );
            }
        }
        if a.sigma.is_some() {
            line.push_str(" (± 1σ)");
        }
        if let Some(f) = a.feasible {
            line.push_str(if f { ", feasible" } else { ", infeasible" });
        }
        if let Some(p) = a.feasible_probability {
            let _ = write!(line, " (probability {p:.3})");
        }
        let _ = write!(line, " at {}", at.join(", "));
        line.push_str(if a.in_domain {
            " (inside the fitted domain)"
        } else {
            " (outside the fitted domain: extrapolation)"
        });
        println!("{line}");
    }
    Ok(())
}

/// The prediction and, when the model's variance factors can be built, its σ.
fn with_sigma(m: &RbfModel, x: &[f64]) -> Result<(f64, Option<f64>)> {
    Ok(match m.predict_with_sigma(x) {
        Ok((v, s)) => (v, Some(s)),
        Err(SurrogateError::Singular { .. }) => (m.predict(x)?, None),
        Err(e) => return Err(e.into()),
    })
}

/// The feasibility model's margin and its σ at `x`, for a file that has one.
fn feasibility_margin(sur: &Surrogate, x: &[f64]) -> Result<Option<(f64, Option<f64>)>> {
    sur.feasibility()
        .map(|f| with_sigma(f.margin(), x))
        .transpose()
}

/// The fast evaluator of a model's prediction with its σ, or of the prediction alone when
/// the variance factors cannot be built.
enum PointEvaluator<'m> {
    WithSigma(crate::surrogate::SigmaEvaluator<'m>),
    Mean(crate::surrogate::Evaluator<'m>),
}

impl<'m> PointEvaluator<'m> {
    fn new(m: &'m RbfModel) -> Self {
        match m.sigma_evaluator() {
            Ok(e) => Self::WithSigma(e),
            Err(_) => Self::Mean(m.evaluator()),
        }
    }

    fn predict(&mut self, x: &[f64]) -> crate::surrogate::Result<(f64, Option<f64>)> {
        match self {
            Self::WithSigma(e) => e.predict(x).map(|(v, s)| (v, Some(s))),
            Self::Mean(e) => e.predict(x).map(|v| (v, None)),
        }
    }
}

fn query_table(sur: &Surrogate, inp: &Path, out: &Path) -> Result<()> {
    let m = sur.model();
    let names: Vec<&str> = m.inputs().iter().map(|a| a.name.as_str()).collect();
    let table = read_csv(inp)?;
    let points = table.points(inp, &names)?;
    let ev = Evaluation::new(sur);
    let mut model_ev = PointEvaluator::new(m);
    let mut margin_ev = sur
        .feasibility()
        .map(FeasibilityModel::margin)
        .map(PointEvaluator::new);

    let mut text = String::with_capacity(64 * (points.len() + 1));
    text.push_str(&names.join(","));
    let _ = write!(text, ",{}", ev.output());
    let (extra, sigma_cols) = ev.extra_columns();
    for c in extra {
        let _ = write!(text, ",{c}");
    }
    text.push_str(",in_domain");
    for c in &sigma_cols {
        let _ = write!(text, ",{c}");
    }
    text.push('\n');
    let nan_or = |v: Option<f64>| v.unwrap_or(f64::NAN);
    for (x, (line, _)) in points.iter().zip(&table.rows) {
        let at = || format!("`{}`, line {line}", inp.display());
        let value = model_ev.predict(x).with_context(at)?;
        let margin = margin_ev
            .as_mut()
            .map(|e| e.predict(x))
            .transpose()
            .with_context(at)?;
        let a = ev.answer(x, value, margin);
        for (i, v) in x.iter().enumerate() {
            if i > 0 {
                text.push(',');
            }
            let _ = write!(text, "{v}");
        }
        let _ = write!(text, ",{}", a.value);
        match (ev.output(), a.masses) {
            ("landing_mass_kg", Some((_, prop))) => {
                let _ = write!(text, ",{prop}");
            }
            ("propellant_kg", Some((landing, _))) => {
                let _ = write!(text, ",{landing}");
            }
            _ => {}
        }
        if let Some(f) = a.feasible {
            let _ = write!(text, ",{f}");
        }
        let _ = write!(text, ",{},{}", a.in_domain, nan_or(a.sigma));
        if ev.reports_feasible() {
            let _ = write!(text, ",{}", nan_or(a.feasible_probability));
        }
        text.push('\n');
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the folder `{}`", dir.display()))?;
    }
    crate::table::write_atomic(out, text.as_bytes())
        .with_context(|| format!("cannot write `{}`", out.display()))?;
    println!("wrote {} points to {}", points.len(), out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_from_suffixes() {
        assert_eq!(unit_of("velocity_m_s"), "m/s");
        assert_eq!(unit_of("fpa_deg"), "deg");
        assert_eq!(unit_of("downrange_km"), "km");
        assert_eq!(unit_of("altitude_km"), "km");
        assert_eq!(unit_of("landing_mass_kg"), "kg");
        assert_eq!(unit_of("margin"), "");
        assert_eq!(unit_of("_kg"), "");
    }

    #[test]
    fn fields_are_trimmed_and_unquoted() {
        assert_eq!(split_fields(" a , \"b\" ,c"), vec!["a", "b", "c"]);
    }
}
