//! `surrogate.json`: the versioned file format of a fitted surrogate (schema v1).
//!
//! ```text
//! {
//!   "schema": "mecomap-surrogate",
//!   "schema_version": 1,
//!   "model": {
//!     "kernel": "gaussian",                  // φ(r) = exp(−(ε r)²)
//!     "epsilon": 3.2,                        // in normalised units
//!     "input_scales": [1.0, 0.4, 2.1],       // optional: s_a of φ(‖S(z − z_i)‖), one per
//!                                            // input; absent = all 1 (isotropic)
//!     "inputs": [ {"name": "velocity_m_s", "unit": "m/s", "lo": 1400.0, "hi": 2400.0}, … ],
//!     "normalisation": "domain" | "samples", // where lo/hi come from; z = (x − lo)/(hi − lo)
//!     "output": {"name": "landing_mass_kg", "unit": "kg"},
//!     "centres_normalised": [[z₁, z₂, z₃], …],   // N rows of len(inputs)
//!     "weights": [w₁, …],                        // N
//!     "polynomial_degree": null | 0 | 1,
//!     "polynomial_coefficients": [c₀, c₁, …],   // 0, 1 or 1 + len(inputs)
//!     "fit": { "shape_selection": "loocv" | "fixed", "nugget": 0.0, "condition_number": …,
//!              "solver": "cholesky" | "lu", "loocv_rmse": …, "loocv_max_abs_error": …,
//!              "loocv_scored_samples": …, "candidates_evaluated": …,
//!              "candidates_rejected": … },
//!     "validation": null | { "n_points": …, "rmse": …, "max_abs_error": …,
//!                            "mean_abs_error": …, "r_squared": null | … }
//!   },
//!   "feasibility": null | { "margin": { …a model as above, same inputs… }, "threshold": 0.0 },
//!   "metadata": { … free-form … }          // optional
//! }
//! ```
//!
//! Loading checks, in order: the file can be read; it is complete JSON; `schema` and
//! `schema_version` are known (checked before the body, so a future version is reported as
//! such and not as a missing field); every field is present with the right type and no unknown
//! field; lengths agree (weights = centres, coordinates = inputs, coefficients = tail terms,
//! input scales = inputs, each finite and > 0);
//! all numbers are finite; bounds have `lo < hi`; input names are unique; the feasibility
//! model has the same inputs. Every failure names the file and what is wrong.

use super::rbf::{ModelParts, RbfModel};
use super::spec::{FitInfo, InputAxis, Normalisation, OutputInfo, PolynomialTail};
use super::validation::ValidationMetrics;
use super::{Result, SurrogateError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Value of the `schema` key.
pub const SCHEMA_NAME: &str = "mecomap-surrogate";
/// The schema version written and the only one read.
pub const SCHEMA_VERSION: u64 = 1;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileV1 {
    schema: String,
    schema_version: u64,
    model: ModelV1,
    feasibility: Option<FeasibilityV1>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    metadata: BTreeMap<String, serde_json::Value>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelV1 {
    kernel: String,
    epsilon: f64,
    /// Per-input scales; written only when one differs from 1, read as all 1 when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    input_scales: Option<Vec<f64>>,
    inputs: Vec<InputAxis>,
    normalisation: Normalisation,
    output: OutputInfo,
    centres_normalised: Vec<Vec<f64>>,
    weights: Vec<f64>,
    polynomial_degree: Option<usize>,
    polynomial_coefficients: Vec<f64>,
    fit: FitInfo,
    validation: Option<ValidationMetrics>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FeasibilityV1 {
    margin: ModelV1,
    threshold: f64,
}

const KERNEL: &str = "gaussian";

impl ModelV1 {
    fn from_model(m: &RbfModel) -> Self {
        let p = m.to_parts();
        Self {
            kernel: KERNEL.to_string(),
            epsilon: p.epsilon,
            input_scales: (!m.is_isotropic()).then_some(p.input_scales),
            inputs: p.inputs,
            normalisation: p.normalisation,
            output: p.output,
            centres_normalised: p.centres,
            weights: p.weights,
            polynomial_degree: p.tail.degree(),
            polynomial_coefficients: p.tail_coefficients,
            fit: p.fit,
            validation: p.validation,
        }
    }

    fn into_model(self) -> std::result::Result<RbfModel, String> {
        if self.kernel != KERNEL {
            return Err(format!(
                "kernel `{}` is not supported (expected `{KERNEL}`)",
                self.kernel
            ));
        }
        let tail =
            PolynomialTail::from_degree(self.polynomial_degree).map_err(|e| e.to_string())?;
        let d = self.inputs.len();
        RbfModel::from_parts(ModelParts {
            input_scales: self.input_scales.unwrap_or_else(|| vec![1.0; d]),
            inputs: self.inputs,
            output: self.output,
            normalisation: self.normalisation,
            centres: self.centres_normalised,
            weights: self.weights,
            tail,
            tail_coefficients: self.polynomial_coefficients,
            epsilon: self.epsilon,
            fit: self.fit,
            validation: self.validation,
        })
    }
}

/// A feasibility model: an RBF of a feasibility margin over the same inputs; a point is
/// feasible when the predicted margin is at least `threshold` (SPEC §4: the zero level set of
/// the margin is the feasibility boundary).
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibilityModel {
    margin: RbfModel,
    threshold: f64,
}

impl FeasibilityModel {
    /// A feasibility model; `threshold` must be finite.
    pub fn new(margin: RbfModel, threshold: f64) -> Result<Self> {
        if !threshold.is_finite() {
            return Err(SurrogateError::BadOption {
                option: "feasibility threshold",
                reason: format!("{threshold} must be finite"),
            });
        }
        Ok(Self { margin, threshold })
    }

    /// The margin model.
    pub fn margin(&self) -> &RbfModel {
        &self.margin
    }

    /// Feasible when the margin is ≥ this.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// Whether `x` (physical units) is predicted feasible.
    pub fn is_feasible(&self, x: &[f64]) -> Result<bool> {
        Ok(self.margin.predict(x)? >= self.threshold)
    }
}

/// What `surrogate.json` holds: the output model, an optional feasibility model and free-form
/// metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Surrogate {
    model: RbfModel,
    feasibility: Option<FeasibilityModel>,
    metadata: BTreeMap<String, serde_json::Value>,
}

impl Surrogate {
    /// A surrogate with no feasibility model and no metadata.
    pub fn new(model: RbfModel) -> Self {
        Self {
            model,
            feasibility: None,
            metadata: BTreeMap::new(),
        }
    }

    /// Adds a feasibility model; its inputs must equal the model's (names, units, bounds).
    pub fn with_feasibility(mut self, f: FeasibilityModel) -> Result<Self> {
        if f.margin.inputs() != self.model.inputs() {
            return Err(SurrogateError::BadOption {
                option: "feasibility model",
                reason: "its inputs differ from the output model's".into(),
            });
        }
        self.feasibility = Some(f);
        Ok(self)
    }

    /// The output model.
    pub fn model(&self) -> &RbfModel {
        &self.model
    }

    /// The output model, mutable (e.g. to set validation metrics).
    pub fn model_mut(&mut self) -> &mut RbfModel {
        &mut self.model
    }

    /// The feasibility model, if any.
    pub fn feasibility(&self) -> Option<&FeasibilityModel> {
        self.feasibility.as_ref()
    }

    /// Free-form metadata (strategy, fixed MECO values, masses…).
    pub fn metadata(&self) -> &BTreeMap<String, serde_json::Value> {
        &self.metadata
    }

    /// Mutable metadata.
    pub fn metadata_mut(&mut self) -> &mut BTreeMap<String, serde_json::Value> {
        &mut self.metadata
    }

    /// The schema-v1 JSON text (pretty-printed).
    pub fn to_json(&self) -> String {
        let file = FileV1 {
            schema: SCHEMA_NAME.to_string(),
            schema_version: SCHEMA_VERSION,
            model: ModelV1::from_model(&self.model),
            feasibility: self.feasibility.as_ref().map(|f| FeasibilityV1 {
                margin: ModelV1::from_model(&f.margin),
                threshold: f.threshold,
            }),
            metadata: self.metadata.clone(),
        };
        // All numbers are finite by construction, and keys are strings: cannot fail.
        serde_json::to_string_pretty(&file).expect("surrogate serialises to JSON")
    }

    /// Writes `path` (through a temporary file renamed into place).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let io = |source| SurrogateError::Io {
            action: "write",
            path: path.to_path_buf(),
            source,
        };
        crate::table::write_atomic(path, (self.to_json() + "\n").as_bytes()).map_err(io)
    }

    /// Reads and validates `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SurrogateError::Io {
            action: "read",
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// Parses and validates schema-v1 JSON; `source` names the text in errors (a file path).
    pub fn from_json_str(text: &str, source: &str) -> Result<Self> {
        let bad = |reason: String| SurrogateError::InvalidFile {
            path: source.to_string(),
            reason,
        };
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            bad(if e.is_eof() {
                format!("truncated JSON ({e})")
            } else {
                format!("malformed JSON ({e})")
            })
        })?;
        let obj = value
            .as_object()
            .ok_or_else(|| bad("the top level is not a JSON object".into()))?;
        match obj.get("schema") {
            Some(serde_json::Value::String(s)) if s == SCHEMA_NAME => {}
            Some(other) => {
                return Err(bad(format!(
                    "`schema` is {other}, expected \"{SCHEMA_NAME}\""
                )))
            }
            None => return Err(bad("missing field `schema`".into())),
        }
        match obj.get("schema_version") {
            Some(v) if v.as_u64() == Some(SCHEMA_VERSION) => {}
            Some(v) => {
                return Err(bad(format!(
                    "unknown schema_version {v} (this build reads version {SCHEMA_VERSION})"
                )))
            }
            None => return Err(bad("missing field `schema_version`".into())),
        }
        let file: FileV1 = serde_path_to_error::deserialize(value).map_err(|e| {
            let at = e.path().to_string();
            if at == "." || at.is_empty() {
                bad(e.inner().to_string())
            } else {
                bad(format!("at `{at}`: {}", e.inner()))
            }
        })?;
        let model = file
            .model
            .into_model()
            .map_err(|e| bad(format!("model: {e}")))?;
        let feasibility = match file.feasibility {
            None => None,
            Some(f) => {
                let margin = f
                    .margin
                    .into_model()
                    .map_err(|e| bad(format!("feasibility.margin: {e}")))?;
                if margin.inputs() != model.inputs() {
                    return Err(bad(
                        "feasibility.margin: inputs differ from model.inputs".into()
                    ));
                }
                if !f.threshold.is_finite() {
                    return Err(bad("feasibility.threshold is not finite".into()));
                }
                Some(FeasibilityModel {
                    margin,
                    threshold: f.threshold,
                })
            }
        };
        Ok(Self {
            model,
            feasibility,
            metadata: file.metadata,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surrogate::spec::{ModelSpec, RbfParams};

    fn model() -> RbfModel {
        let spec = ModelSpec::from_domain(
            vec![
                InputAxis::new("velocity_m_s", "m/s", 1400.0, 2400.0).unwrap(),
                InputAxis::new("fpa_deg", "deg", 10.0, 40.0).unwrap(),
            ],
            OutputInfo::new("landing_mass_kg", "kg"),
        );
        let pts: Vec<Vec<f64>> = (0..15)
            .map(|i| {
                let t = i as f64 + 0.5;
                vec![
                    1400.0 + 1000.0 * ((t * 0.618) % 1.0),
                    10.0 + 30.0 * ((t * 0.414) % 1.0),
                ]
            })
            .collect();
        let vals: Vec<f64> = pts.iter().map(|p| 3000.0 - 0.5 * p[0] + p[1]).collect();
        RbfModel::fit(&spec, &pts, &vals, &RbfParams::fixed(2.0)).unwrap()
    }

    #[test]
    fn round_trip_is_exact() {
        let mut s = Surrogate::new(model());
        s.metadata_mut()
            .insert("strategy".into(), serde_json::Value::String("rtls".into()));
        let f = FeasibilityModel::new(model(), 0.0).unwrap();
        let s = s.with_feasibility(f).unwrap();
        let back = Surrogate::from_json_str(&s.to_json(), "mem").unwrap();
        assert_eq!(back, s);
        let x = [1810.0, 22.0];
        assert_eq!(
            back.model().predict(&x).unwrap(),
            s.model().predict(&x).unwrap()
        );
    }

    #[test]
    fn version_checked_before_body() {
        let s = Surrogate::new(model()).to_json();
        let v2 = s.replacen("\"schema_version\": 1", "\"schema_version\": 2", 1);
        let e = Surrogate::from_json_str(&v2, "x.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.json") && e.contains("unknown schema_version 2"),
            "{e}"
        );
        let other = s.replacen("mecomap-surrogate", "something-else", 1);
        let e = Surrogate::from_json_str(&other, "x.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`schema`"), "{e}");
    }
}
