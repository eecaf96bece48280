//! The feasibility-region comparison of the two strategies (seed 001 §5.3, Fig. 10; SPEC §5).
//!
//! Over the union of the two sampled (velocity, FPA) boxes, at the RTLS downrange
//! `maps.compare_downrange_km` and the DRL altitude `maps.compare_altitude_km`, each grid node
//! gets one [`Region`] from the two surrogates' predictions ([`predict_study`]): which strategy
//! is feasible, which of two feasible ones needs less propellant, and where a strategy was not
//! sampled (outside its box the surrogate would extrapolate, so it is not trusted).
//!
//! Area fractions are trapezoidal integrals of each region's indicator over the grid (see the
//! [module docs](super)); the mean propellant difference is
//! `Δ̄ = ∫_B (m_prop,DRL − m_prop,RTLS) dA / ∫_B dA` over the region B where both are feasible.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use mecomap_maps::{Category, CategoryGrid, Grid2, RegionMapFigure, RenderedFiles, Rgb};
use serde::Serialize;

use super::performance::{fpa_axis, velocity_axis, vf_bounds};
use super::{
    cell_widths, check_study_surrogate, maps_err, render_fig, resolution, ReportError, Result,
    SurrogateErrors,
};
use crate::config::Config;
use crate::study::fit::{predict_study, StudyPrediction};
use crate::surrogate::Surrogate;

/// The category of one (velocity, FPA) node of the comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Region {
    /// Both sampled; only RTLS feasible.
    OnlyRtls,
    /// Both sampled; only DRL feasible.
    OnlyDrl,
    /// Both feasible; RTLS needs less (or equal) propellant.
    BothRtlsCheaper,
    /// Both feasible; DRL needs less propellant.
    BothDrlCheaper,
    /// Both sampled; neither feasible.
    Neither,
    /// RTLS feasible; outside DRL's sampled domain.
    RtlsFeasibleDrlUnsampled,
    /// DRL feasible; outside RTLS's sampled domain.
    DrlFeasibleRtlsUnsampled,
    /// The one strategy sampled here is infeasible; the other was not sampled.
    InfeasibleOtherUnsampled,
    /// Outside both sampled domains.
    OutsideBoth,
}

impl Region {
    /// All regions, in legend order.
    pub const ALL: [Region; 9] = [
        Region::OnlyRtls,
        Region::OnlyDrl,
        Region::BothRtlsCheaper,
        Region::BothDrlCheaper,
        Region::Neither,
        Region::RtlsFeasibleDrlUnsampled,
        Region::DrlFeasibleRtlsUnsampled,
        Region::InfeasibleOtherUnsampled,
        Region::OutsideBoth,
    ];

    /// The key used in the CSV and in `summary.json`.
    pub fn key(self) -> &'static str {
        match self {
            Region::OnlyRtls => "only_rtls",
            Region::OnlyDrl => "only_drl",
            Region::BothRtlsCheaper => "both_rtls_cheaper",
            Region::BothDrlCheaper => "both_drl_cheaper",
            Region::Neither => "neither",
            Region::RtlsFeasibleDrlUnsampled => "rtls_feasible_drl_unsampled",
            Region::DrlFeasibleRtlsUnsampled => "drl_feasible_rtls_unsampled",
            Region::InfeasibleOtherUnsampled => "infeasible_other_unsampled",
            Region::OutsideBoth => "outside_both",
        }
    }

    /// The legend text.
    pub fn label(self) -> &'static str {
        match self {
            Region::OnlyRtls => "only RTLS feasible",
            Region::OnlyDrl => "only DRL feasible",
            Region::BothRtlsCheaper => "both feasible, RTLS cheaper",
            Region::BothDrlCheaper => "both feasible, DRL cheaper",
            Region::Neither => "neither feasible",
            Region::RtlsFeasibleDrlUnsampled => "RTLS feasible, DRL not sampled",
            Region::DrlFeasibleRtlsUnsampled => "DRL feasible, RTLS not sampled",
            Region::InfeasibleOtherUnsampled => "infeasible, other not sampled",
            Region::OutsideBoth => "outside both sampled domains",
        }
    }

    /// Fill colour (seed 001 Fig. 10: yellow RTLS, blue DRL, violet both with DRL cheaper;
    /// Okabe–Ito based, lighter tints where the other strategy was not sampled).
    fn colour(self) -> Rgb {
        match self {
            Region::OnlyRtls => Rgb(240, 228, 66),
            Region::OnlyDrl => Rgb(0, 114, 178),
            Region::BothRtlsCheaper => Rgb(230, 159, 0),
            Region::BothDrlCheaper => Rgb(142, 68, 173),
            Region::Neither => Rgb(213, 94, 0),
            Region::RtlsFeasibleDrlUnsampled => Rgb(249, 243, 176),
            Region::DrlFeasibleRtlsUnsampled => Rgb(153, 199, 230),
            Region::InfeasibleOtherUnsampled => Rgb(242, 190, 160),
            Region::OutsideBoth => Rgb::VOID_GREY,
        }
    }

    /// Classifies a node from the two predictions.
    pub fn classify(rtls: &StudyPrediction, drl: &StudyPrediction) -> Region {
        let rf = rtls.in_domain && rtls.feasible;
        let df = drl.in_domain && drl.feasible;
        match (rtls.in_domain, drl.in_domain) {
            (false, false) => Region::OutsideBoth,
            (true, false) if rf => Region::RtlsFeasibleDrlUnsampled,
            (false, true) if df => Region::DrlFeasibleRtlsUnsampled,
            (true, false) | (false, true) => Region::InfeasibleOtherUnsampled,
            (true, true) => match (rf, df) {
                (true, true) if rtls.propellant_kg <= drl.propellant_kg => Region::BothRtlsCheaper,
                (true, true) => Region::BothDrlCheaper,
                (true, false) => Region::OnlyRtls,
                (false, true) => Region::OnlyDrl,
                (false, false) => Region::Neither,
            },
        }
    }
}

/// One region's share of the compared area.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionFraction {
    /// Key (as in the CSV).
    pub region: Region,
    /// Legend text.
    pub label: String,
    /// Area fraction of the union box, 0–1.
    pub fraction: f64,
    /// Grid nodes in the region.
    pub nodes: usize,
}

/// The comparison grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridInfo {
    /// Nodes along velocity.
    pub nx: usize,
    /// Nodes along FPA.
    pub ny: usize,
    /// Velocity range, m/s.
    pub velocity_range_m_s: (f64, f64),
    /// FPA range, deg.
    pub fpa_range_deg: (f64, f64),
    /// Node spacing along velocity, m/s.
    pub velocity_step_m_s: f64,
    /// Node spacing along FPA, deg.
    pub fpa_step_deg: f64,
}

/// What [`compare`] found and wrote (also written as `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompareSummary {
    /// RTLS slice, km of downrange.
    pub rtls_downrange_km: f64,
    /// DRL slice, km of MECO altitude.
    pub drl_altitude_km: f64,
    /// The grid.
    pub grid: GridInfo,
    /// Area fraction of each region, keyed by [`Region::key`] (all regions listed).
    pub region_fractions: BTreeMap<String, f64>,
    /// The regions in legend order, with labels and node counts.
    pub regions: Vec<RegionFraction>,
    /// Area fraction where both are feasible.
    pub both_feasible_fraction: f64,
    /// Mean DRL − RTLS propellant where both are feasible, kg (`None` if nowhere).
    pub mean_propellant_difference_drl_minus_rtls_kg: Option<f64>,
    /// Errors of the RTLS surrogate.
    pub rtls_surrogate: SurrogateErrors,
    /// Errors of the DRL surrogate.
    pub drl_surrogate: SurrogateErrors,
    /// Files written.
    pub files: Vec<PathBuf>,
}

fn csv_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        String::new()
    }
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    crate::table::write_atomic(path, text.as_bytes()).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Compares RTLS and DRL over (velocity, FPA) at `cfg.maps.compare_downrange_km` and
/// `cfg.maps.compare_altitude_km` on a `cfg.maps.resolution`² grid spanning the union of the two
/// surrogates' (velocity, FPA) domains. Writes into `out_dir`: `feasibility_regions.png/.svg`,
/// `compare_grid.csv` (`velocity_m_s, fpa_deg, rtls_propellant_kg, rtls_feasible,
/// rtls_in_domain, drl_propellant_kg, drl_feasible, drl_in_domain, region`; propellant empty
/// outside a strategy's domain), `summary.json` and `summary.md`.
pub fn compare(
    cfg: &Config,
    rtls: &Surrogate,
    drl: &Surrogate,
    out_dir: &Path,
) -> Result<CompareSummary> {
    check_study_surrogate(rtls, "RTLS")?;
    check_study_surrogate(drl, "DRL")?;
    let n = resolution(cfg.maps.resolution)?;
    let (d_rtls, d_drl) = (cfg.maps.compare_downrange_km, cfg.maps.compare_altitude_km);
    if !d_rtls.is_finite() || !d_drl.is_finite() {
        return Err(ReportError::Invalid(
            "maps.compare_downrange_km and maps.compare_altitude_km must be finite".into(),
        ));
    }
    let (rv, rg) = vf_bounds(rtls);
    let (dv, dg) = vf_bounds(drl);
    let (v0, v1) = (rv.0.min(dv.0), rv.1.max(dv.1));
    let (g0, g1) = (rg.0.min(dg.0), rg.1.max(dg.1));
    let vs = Grid2::linspace(v0, v1, n);
    let gs = Grid2::linspace(g0, g1, n);
    let total = (v1 - v0) * (g1 - g0);

    std::fs::create_dir_all(out_dir).map_err(|source| ReportError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let nodes = classify_grid(rtls, drl, (d_rtls, d_drl), &vs, &gs)?;
    let csv_path = out_dir.join("compare_grid.csv");
    write_file(&csv_path, &nodes.csv)?;

    let regions = region_fractions(&nodes.area, total);
    let mean_diff = (nodes.both_area > 0.0).then(|| nodes.diff_area / nodes.both_area);
    let files = render_regions(out_dir, &vs, &gs, &nodes, mean_diff, (d_rtls, d_drl))?;

    let summary = CompareSummary {
        rtls_downrange_km: d_rtls,
        drl_altitude_km: d_drl,
        grid: GridInfo {
            nx: n,
            ny: n,
            velocity_range_m_s: (v0, v1),
            fpa_range_deg: (g0, g1),
            velocity_step_m_s: (v1 - v0) / (n - 1) as f64,
            fpa_step_deg: (g1 - g0) / (n - 1) as f64,
        },
        region_fractions: regions
            .iter()
            .map(|r| (r.region.key().to_string(), r.fraction))
            .collect(),
        both_feasible_fraction: nodes.both_area / total,
        regions,
        mean_propellant_difference_drl_minus_rtls_kg: mean_diff,
        rtls_surrogate: SurrogateErrors::of(rtls),
        drl_surrogate: SurrogateErrors::of(drl),
        files: vec![
            files.png,
            files.svg,
            csv_path,
            out_dir.join("summary.json"),
            out_dir.join("summary.md"),
        ],
    };
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| ReportError::Invalid(format!("summary.json: {e}")))?;
    write_file(&out_dir.join("summary.json"), &(json + "\n"))?;
    write_file(&out_dir.join("summary.md"), &markdown(&summary))?;
    Ok(summary)
}

/// The classified comparison grid.
struct ClassifiedGrid {
    /// `compare_grid.csv`, header included.
    csv: String,
    /// The region of each node, velocity fastest, FPA slowest.
    cells: Vec<Region>,
    /// Area (cell-width weighted) and node count of each region present.
    area: BTreeMap<Region, (f64, usize)>,
    /// ∫ (m_prop,DRL − m_prop,RTLS) dA over the nodes where both are feasible.
    diff_area: f64,
    /// Area where both are feasible.
    both_area: f64,
}

/// Predicts both surrogates at every (velocity `vs`, FPA `gs`) node, RTLS at downrange
/// `slices.0` km and DRL at altitude `slices.1` km; classifies each node, accumulates the
/// region areas and writes the CSV rows.
fn classify_grid(
    rtls: &Surrogate,
    drl: &Surrogate,
    slices: (f64, f64),
    vs: &[f64],
    gs: &[f64],
) -> Result<ClassifiedGrid> {
    let (d_rtls, d_drl) = slices;
    let (wv, wg) = (cell_widths(vs), cell_widths(gs));
    let mut csv = String::from(
        "velocity_m_s,fpa_deg,rtls_propellant_kg,rtls_feasible,rtls_in_domain,\
         drl_propellant_kg,drl_feasible,drl_in_domain,region\n",
    );
    let mut cells = Vec::with_capacity(vs.len() * gs.len());
    let mut area: BTreeMap<Region, (f64, usize)> = BTreeMap::new();
    let (mut diff_area, mut both_area) = (0.0, 0.0);
    for (j, &g) in gs.iter().enumerate() {
        for (i, &v) in vs.iter().enumerate() {
            let pred = |s: &Surrogate, third: f64, what: &str| {
                predict_study(s, &[v, g, third]).map_err(|source| ReportError::Surrogate {
                    what: format!("{what} surrogate at ({v} m/s, {g} deg, {third} km)"),
                    source,
                })
            };
            let r = pred(rtls, d_rtls, "RTLS")?;
            let d = pred(drl, d_drl, "DRL")?;
            let region = Region::classify(&r, &d);
            let w = wv[i] * wg[j];
            let e = area.entry(region).or_insert((0.0, 0));
            e.0 += w;
            e.1 += 1;
            if matches!(region, Region::BothRtlsCheaper | Region::BothDrlCheaper) {
                both_area += w;
                diff_area += w * (d.propellant_kg - r.propellant_kg);
            }
            cells.push(region);
            let prop = |p: &StudyPrediction| {
                if p.in_domain {
                    csv_num(p.propellant_kg)
                } else {
                    String::new()
                }
            };
            let _ = writeln!(
                csv,
                "{v:.3},{g:.4},{},{},{},{},{},{},{}",
                prop(&r),
                r.in_domain && r.feasible,
                r.in_domain,
                prop(&d),
                d.in_domain && d.feasible,
                d.in_domain,
                region.key()
            );
        }
    }
    Ok(ClassifiedGrid {
        csv,
        cells,
        area,
        diff_area,
        both_area,
    })
}

/// Every region in legend order with its share of the `total` area and its node count.
fn region_fractions(area: &BTreeMap<Region, (f64, usize)>, total: f64) -> Vec<RegionFraction> {
    Region::ALL
        .iter()
        .map(|&k| {
            let (a, nodes) = area.get(&k).copied().unwrap_or((0.0, 0));
            RegionFraction {
                region: k,
                label: k.label().to_string(),
                fraction: a / total,
                nodes,
            }
        })
        .collect()
}

/// Renders `feasibility_regions.png/.svg` into `out_dir`: the regions present, in legend
/// order, annotated with the slices (`slices`: RTLS downrange, DRL altitude, km) and the mean
/// propellant difference.
fn render_regions(
    out_dir: &Path,
    vs: &[f64],
    gs: &[f64],
    nodes: &ClassifiedGrid,
    mean_diff: Option<f64>,
    slices: (f64, f64),
) -> Result<RenderedFiles> {
    let (d_rtls, d_drl) = slices;
    let stem = out_dir.join("feasibility_regions");
    let present: Vec<Region> = Region::ALL
        .iter()
        .copied()
        .filter(|k| nodes.area.contains_key(k))
        .collect();
    let categories: Vec<Category> = present
        .iter()
        .map(|k| Category::new(k.label(), k.colour()))
        .collect();
    let cells: Vec<Option<usize>> = nodes
        .cells
        .iter()
        .map(|&c| present.iter().position(|&k| k == c))
        .collect();
    let grid = CategoryGrid::new(vs.to_vec(), gs.to_vec(), cells).map_err(maps_err(&stem))?;
    let diff_text = match mean_diff {
        Some(d) => format!("mean DRL − RTLS propellant where both feasible: {d:+.0} kg"),
        None => "nowhere are both feasible".to_string(),
    };
    let fig = RegionMapFigure::new(
        "Recovery feasibility region: RTLS vs DRL",
        velocity_axis(),
        fpa_axis(),
        grid,
        categories,
    )
    .with_legend_title("region")
    .with_annotation(format!(
        "RTLS at downrange {d_rtls} km, DRL at MECO altitude {d_drl} km; {diff_text}"
    ));
    render_fig(&fig, &stem)
}

fn markdown(s: &CompareSummary) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Strategy comparison: RTLS vs DRL\n");
    let _ = writeln!(
        m,
        "RTLS at downrange {} km, DRL at MECO altitude {} km, over velocity {:.0}–{:.0} m/s \
         and flight-path angle {:.1}–{:.1} deg on a {}×{} grid (steps {:.2} m/s, {:.3} deg).\n",
        s.rtls_downrange_km,
        s.drl_altitude_km,
        s.grid.velocity_range_m_s.0,
        s.grid.velocity_range_m_s.1,
        s.grid.fpa_range_deg.0,
        s.grid.fpa_range_deg.1,
        s.grid.nx,
        s.grid.ny,
        s.grid.velocity_step_m_s,
        s.grid.fpa_step_deg
    );
    let _ = writeln!(
        m,
        "| region | area fraction | grid nodes |\n|---|---:|---:|"
    );
    for r in &s.regions {
        let _ = writeln!(m, "| {} | {:.4} | {} |", r.label, r.fraction, r.nodes);
    }
    let _ = writeln!(
        m,
        "\nBoth feasible on {:.4} of the area.",
        s.both_feasible_fraction
    );
    match s.mean_propellant_difference_drl_minus_rtls_kg {
        Some(d) => {
            let _ = writeln!(
                m,
                "Mean propellant difference DRL − RTLS where both are feasible: {d:.1} kg."
            );
        }
        None => {
            let _ = writeln!(m, "Nowhere are both strategies feasible.");
        }
    }
    let _ = writeln!(m, "\n## Surrogate errors\n");
    for (name, e) in [("RTLS", &s.rtls_surrogate), ("DRL", &s.drl_surrogate)] {
        let _ = writeln!(m, "- {name}: {}", e.annotation());
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(propellant_kg: f64, feasible: bool, in_domain: bool) -> StudyPrediction {
        StudyPrediction {
            landing_mass_kg: 2000.0 - propellant_kg,
            propellant_kg,
            feasible,
            in_domain,
        }
    }

    #[test]
    fn classification_covers_every_case() {
        use Region::*;
        let c = |r, d| Region::classify(&r, &d);
        assert_eq!(
            c(p(500.0, true, true), p(600.0, true, true)),
            BothRtlsCheaper
        );
        assert_eq!(
            c(p(700.0, true, true), p(600.0, true, true)),
            BothDrlCheaper
        );
        assert_eq!(c(p(700.0, true, true), p(600.0, false, true)), OnlyRtls);
        assert_eq!(c(p(700.0, false, true), p(600.0, true, true)), OnlyDrl);
        assert_eq!(c(p(700.0, false, true), p(600.0, false, true)), Neither);
        assert_eq!(
            c(p(700.0, true, true), p(600.0, true, false)),
            RtlsFeasibleDrlUnsampled
        );
        assert_eq!(
            c(p(700.0, false, false), p(600.0, true, true)),
            DrlFeasibleRtlsUnsampled
        );
        // A prediction outside its domain is never feasible, whatever the surrogate says.
        assert_eq!(
            c(p(700.0, true, false), p(600.0, false, true)),
            InfeasibleOtherUnsampled
        );
        assert_eq!(c(p(1.0, true, false), p(1.0, true, false)), OutsideBoth);
        assert_eq!(Region::ALL.len(), 9);
    }
}
