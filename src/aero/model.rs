//! The trimmed aerodynamic model used by the trajectory dynamics (SPEC §2.4): the interface
//! [`AeroModel`] and its tabulated implementation [`TrimmedAero`].
//!
//! # Interpolation coordinates
//!
//! The dynamics know `cos α = −u·v̂` (u the body axis toward the top, v̂ the velocity
//! direction). For the symmetric body `C_D` and `C_L / sin α` are even in α, so they are
//! functions of `cos α` alone; they are interpolated in `s = 1 − cos α` (≥ 0), on the nodes
//! `s_j = 1 − cos α_j` of the table's α_j ≥ 0. Then `∂/∂ cos α = −∂/∂s` is finite and
//! continuous at α = 0 (an interpolant in α would give `(dF/dα)/(−sin α)`, singular there).
//! Both are interpolated in (M, s) by the C¹ bicubic Hermite scheme of
//! [`interp`](super::interp) (modified-Akima nodal slopes), which reproduces the table at its
//! nodes and has continuous first derivatives, so the optimiser's Jacobians are meaningful.
//!
//! At α = 0 the table's `C_L / sin α` is 0/0; its value there is the trimmed lift slope
//! `dC_L/dα`, extrapolated from the three smallest positive α nodes by a quadratic **in α**
//! (not in s: the cross-flow term `sin α |sin α|` makes `C_L / sin α` linear in |α| near 0).
//!
//! # Clamping
//!
//! Outside the table (Mach below/above its range, α beyond its largest node) the coordinates
//! are clamped to the table's edge: the coefficients are held at their edge values and the
//! partial derivative with respect to the clamped coordinate is zero. `cos α > 1` (rounding)
//! is treated as α = 0.

use std::path::Path;
use std::sync::OnceLock;

use super::csvio::{self, CsvTable};
use super::interp::BicubicHermite;
use super::{invalid, AeroError, Result};

/// Trimmed aerodynamic coefficients and their partial derivatives at one (M, cos α).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AeroCoefficients {
    /// Drag coefficient (on S_ref).
    pub cd: f64,
    /// ∂C_D/∂M.
    pub dcd_dmach: f64,
    /// ∂C_D/∂(cos α).
    pub dcd_dcos: f64,
    /// C_L / sin α: the lift force is `q S_ref (C_L/sin α) k`, k = (v̂ × u) × v̂.
    pub cl_over_sin: f64,
    /// ∂(C_L/sin α)/∂M.
    pub dcl_over_sin_dmach: f64,
    /// ∂(C_L/sin α)/∂(cos α).
    pub dcl_over_sin_dcos: f64,
    /// Second derivatives of C_D: `[∂²/∂M², ∂²/∂M∂(cos α), ∂²/∂(cos α)²]`.
    pub d2cd: [f64; 3],
    /// Second derivatives of C_L/sin α, same order.
    pub d2cl_over_sin: [f64; 3],
}

/// An aerodynamic model of the trimmed vehicle for the dynamics.
pub trait AeroModel: Send + Sync {
    /// Coefficients at Mach `mach` and `cos_alpha` = cos α = −u·v̂.
    fn coefficients(&self, mach: f64, cos_alpha: f64) -> AeroCoefficients;
}

/// A trimmed database on a Mach × α grid: `C_L,trim`, `C_D,trim` (SPEC §2.4 sign).
#[derive(Debug, Clone, PartialEq)]
pub struct TrimmedTable {
    /// Mach nodes, strictly increasing.
    pub mach: Vec<f64>,
    /// α nodes, deg, strictly increasing.
    pub alpha_deg: Vec<f64>,
    /// C_L, index `i_mach · alpha_deg.len() + i_alpha`.
    pub cl: Vec<f64>,
    /// C_D, same index.
    pub cd: Vec<f64>,
}

impl TrimmedTable {
    /// Builds and validates a table (axes strictly increasing and finite, values finite and
    /// `mach.len() · alpha_deg.len()` of each).
    pub fn new(mach: Vec<f64>, alpha_deg: Vec<f64>, cl: Vec<f64>, cd: Vec<f64>) -> Result<Self> {
        super::database::check_axis("mach", &mach)?;
        super::database::check_axis("alpha_deg", &alpha_deg)?;
        let n = mach.len() * alpha_deg.len();
        if cl.len() != n || cd.len() != n {
            return Err(AeroError::InvalidTable(format!(
                "{}×{} grid needs {n} values, got cl {} and cd {}",
                mach.len(),
                alpha_deg.len(),
                cl.len(),
                cd.len()
            )));
        }
        if cl.iter().chain(cd.iter()).any(|v| !v.is_finite()) {
            return Err(AeroError::InvalidTable("non-finite coefficient".into()));
        }
        if alpha_deg.iter().any(|a| a.abs() >= 90.0) {
            return Err(invalid("alpha_deg", "nodes must lie in (-90, 90)"));
        }
        Ok(Self {
            mach,
            alpha_deg,
            cl,
            cd,
        })
    }

    /// Reads a CSV with (at least) the columns `mach, alpha_deg, cl, cd` forming a complete grid
    /// (e.g. `trimmed.csv`); other columns are ignored.
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let t = CsvTable::read(path)?;
        let m = t.numeric_column("mach")?;
        let a = t.numeric_column("alpha_deg")?;
        let cl_col = t.numeric_column("cl")?;
        let cd_col = t.numeric_column("cd")?;
        let (mach, alpha, slots) = csvio::grid_slots(&t, &m, &a)?;
        let n = slots.len();
        let mut cl = vec![f64::NAN; n];
        let mut cd = vec![f64::NAN; n];
        for (r, &k) in slots.iter().enumerate() {
            cl[k] = cl_col[r];
            cd[k] = cd_col[r];
        }
        Self::new(mach, alpha, cl, cd).map_err(|e| AeroError::Csv {
            path: t.path().to_path_buf(),
            line: 1,
            message: e.to_string(),
        })
    }

    /// Writes `mach,alpha_deg,cl,cd`.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        let na = self.alpha_deg.len();
        csvio::write(
            path.as_ref(),
            &["mach", "alpha_deg", "cl", "cd"],
            (0..self.cl.len()).map(|k| {
                vec![
                    csvio::num(self.mach[k / na]),
                    csvio::num(self.alpha_deg[k % na]),
                    csvio::num(self.cl[k]),
                    csvio::num(self.cd[k]),
                ]
            }),
        )
    }
}

/// The smooth interpolant of a trimmed database (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct TrimmedAero {
    cd: BicubicHermite,
    cl_over_sin: BicubicHermite,
    alpha_max_deg: f64,
}

/// Relative tolerance of the symmetry check between the ±α halves of a table.
const SYMMETRY_TOL: f64 = 1e-6;

impl TrimmedAero {
    /// Reads a trimmed CSV (see [`TrimmedTable::read_csv`]) and builds the interpolant.
    pub fn from_csv(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_table(&TrimmedTable::read_csv(path)?)
    }

    /// Builds the interpolant from a table. Needs α = 0 and at least two positive α nodes, and
    /// at least two Mach nodes. Nodes at negative α, when present, must mirror the positive
    /// ones (`C_D` even, `C_L` odd within 1e-6 relative) and are otherwise not used.
    pub fn from_table(table: &TrimmedTable) -> Result<Self> {
        let na = table.alpha_deg.len();
        let nm = table.mach.len();
        if nm < 2 {
            return Err(AeroError::InvalidTable(format!(
                "needs at least 2 Mach nodes, got {nm}"
            )));
        }
        let j0 = table
            .alpha_deg
            .iter()
            .position(|&a| a == 0.0)
            .ok_or_else(|| AeroError::InvalidTable("the table needs an α = 0 node".into()))?;
        let pos: Vec<usize> = (j0..na).collect();
        if pos.len() < 3 {
            return Err(AeroError::InvalidTable(format!(
                "needs at least two positive α nodes, got {}",
                pos.len() - 1
            )));
        }
        // Symmetry check of the mirrored nodes.
        for (j, &a) in table.alpha_deg.iter().enumerate() {
            if a >= 0.0 {
                continue;
            }
            let Some(jm) = table.alpha_deg.iter().position(|&b| b == -a) else {
                continue;
            };
            for i in 0..nm {
                let (kn, kp) = (i * na + j, i * na + jm);
                let scale = 1.0 + table.cd[kp].abs().max(table.cl[kp].abs());
                if (table.cd[kn] - table.cd[kp]).abs() > SYMMETRY_TOL * scale
                    || (table.cl[kn] + table.cl[kp]).abs() > SYMMETRY_TOL * scale
                {
                    return Err(AeroError::InvalidTable(format!(
                        "not symmetric at Mach {} α = ±{}°: expected C_D even and C_L odd",
                        table.mach[i],
                        a.abs()
                    )));
                }
            }
        }
        let alpha_rad: Vec<f64> = pos
            .iter()
            .map(|&j| table.alpha_deg[j].to_radians())
            .collect();
        let s: Vec<f64> = alpha_rad.iter().map(|a| 1.0 - a.cos()).collect();
        let ns = s.len();
        let mut cd = Vec::with_capacity(nm * ns);
        let mut g = Vec::with_capacity(nm * ns);
        for i in 0..nm {
            let mut row_g: Vec<f64> = Vec::with_capacity(ns);
            for (&j, &a) in pos.iter().zip(&alpha_rad) {
                cd.push(table.cd[i * na + j]);
                row_g.push(if a == 0.0 {
                    0.0
                } else {
                    table.cl[i * na + j] / a.sin()
                });
            }
            row_g[0] = extrapolate_to_zero(&alpha_rad[1..], &row_g[1..]);
            g.extend(row_g);
        }
        Ok(Self {
            cd: BicubicHermite::new(&table.mach, &s, &cd)?,
            cl_over_sin: BicubicHermite::new(&table.mach, &s, &g)?,
            alpha_max_deg: table.alpha_deg[na - 1],
        })
    }

    /// The built-in model: the trimmed database of [`AeroGeometry::default`],
    /// [`AeroGrid::default`] and [`FqaSettings::default`] (identical to the shipped
    /// `configs/aero/trimmed.csv`), computed once per process and cached.
    ///
    /// [`AeroGeometry::default`]: super::AeroGeometry
    /// [`AeroGrid::default`]: super::AeroGrid
    /// [`FqaSettings::default`]: super::FqaSettings
    pub fn built_in() -> Result<Self> {
        static BUILT_IN: OnceLock<TrimmedAero> = OnceLock::new();
        if let Some(m) = BUILT_IN.get() {
            return Ok(m.clone());
        }
        let aero = Self::from_table(&super::built_in_fqa()?.trimmed_table()?)?;
        Ok(BUILT_IN.get_or_init(|| aero).clone())
    }

    /// Largest α of the table, deg (beyond it the coefficients are held).
    pub fn alpha_max_deg(&self) -> f64 {
        self.alpha_max_deg
    }

    /// Mach range of the table.
    pub fn mach_range(&self) -> (f64, f64) {
        let m = self.cd.x_nodes();
        (m[0], m[m.len() - 1])
    }

    /// Signed lift and drag `(C_L, C_D)` at Mach `mach` and signed `alpha_rad`.
    pub fn lift_drag(&self, mach: f64, alpha_rad: f64) -> (f64, f64) {
        let c = self.coefficients(mach, alpha_rad.cos());
        (c.cl_over_sin * alpha_rad.sin(), c.cd)
    }
}

/// Value at α = 0 of a function known at positive α nodes (quadratic through the three
/// smallest, or linear through two).
fn extrapolate_to_zero(a: &[f64], v: &[f64]) -> f64 {
    if a.len() >= 3 {
        let (x0, x1, x2) = (a[0], a[1], a[2]);
        // Lagrange basis at x = 0.
        let l0 = x1 * x2 / ((x0 - x1) * (x0 - x2));
        let l1 = x0 * x2 / ((x1 - x0) * (x1 - x2));
        let l2 = x0 * x1 / ((x2 - x0) * (x2 - x1));
        l0 * v[0] + l1 * v[1] + l2 * v[2]
    } else {
        v[0] - a[0] * (v[1] - v[0]) / (a[1] - a[0])
    }
}

impl AeroModel for TrimmedAero {
    fn coefficients(&self, mach: f64, cos_alpha: f64) -> AeroCoefficients {
        // s = 1 − cos α ≥ 0; cos α > 1 from rounding is α = 0 (not a clamp of the table).
        let s = (1.0 - cos_alpha).max(0.0);
        let cd = self.cd.eval(mach, s);
        let g = self.cl_over_sin.eval(mach, s);
        AeroCoefficients {
            cd: cd.value,
            dcd_dmach: cd.d_dx,
            dcd_dcos: -cd.d_dy,
            cl_over_sin: g.value,
            dcl_over_sin_dmach: g.d_dx,
            dcl_over_sin_dcos: -g.d_dy,
            // s = 1 − cos α: ∂/∂cos = −∂/∂s, ∂²/∂cos² = ∂²/∂s²
            d2cd: [cd.d2_dx2, -cd.d2_dxdy, cd.d2_dy2],
            d2cl_over_sin: [g.d2_dx2, -g.d2_dxdy, g.d2_dy2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> TrimmedTable {
        let mach = vec![0.5, 1.0, 2.0];
        let alpha: Vec<f64> = (-4..=4).map(|a| 2.0 * f64::from(a)).collect();
        let mut cl = Vec::new();
        let mut cd = Vec::new();
        for &m in &mach {
            for &a in &alpha {
                let r = f64::to_radians(a);
                cl.push(-(0.5 + 0.1 * m) * r.sin() * r.cos());
                cd.push(1.0 + 0.2 * m + 3.0 * r.sin().powi(2));
            }
        }
        TrimmedTable::new(mach, alpha, cl, cd).unwrap()
    }

    #[test]
    fn limit_at_zero_and_nodes() {
        let t = table();
        let m = TrimmedAero::from_table(&t).unwrap();
        let c = m.coefficients(1.0, 1.0);
        // C_L/sin α = −(0.5 + 0.1 M) cos α → −0.6 at α = 0 (quadratic extrapolation in α).
        assert!((c.cl_over_sin + 0.6).abs() < 1e-4, "{}", c.cl_over_sin);
        let (cl, cd) = m.lift_drag(2.0, 6f64.to_radians());
        assert!((cl - t.cl[2 * 9 + 7]).abs() < 1e-13 && (cd - t.cd[2 * 9 + 7]).abs() < 1e-13);
    }

    #[test]
    fn rejects_asymmetric_or_incomplete_tables() {
        let mut t = table();
        t.cd[1] += 0.01;
        assert!(TrimmedAero::from_table(&t).is_err());
        let t = TrimmedTable::new(
            vec![1.0, 2.0],
            vec![1.0, 2.0, 3.0],
            vec![0.0; 6],
            vec![1.0; 6],
        )
        .unwrap();
        assert!(TrimmedAero::from_table(&t).is_err());
        assert!(TrimmedTable::new(vec![1.0], vec![0.0], vec![0.0; 2], vec![1.0]).is_err());
    }

    #[test]
    fn nan_input_does_not_panic() {
        let m = TrimmedAero::from_table(&table()).unwrap();
        let c = m.coefficients(f64::NAN, f64::NAN);
        assert!(c.cd.is_nan());
    }
}
