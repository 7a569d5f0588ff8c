//! `freexo report`: the paper's figures (PNG and SVG, plotters) and an `index.html` with the
//! tables, from evaluate and ik outputs.
//!
//! Figures are described as data ([`Figure`]: panels of line series or grouped bars) and drawn
//! by one renderer for both backends. Text uses the DejaVu Sans font compiled into the binary
//! (`figures/assets/fonts/`, Bitstream Vera licence), so no system font is needed at run time.
//!
//! - Fig. 8: measured vs MLS-SVR predicted φed (θ1) and φpr (θ2) over time, one figure per motion.
//! - Fig. 9: R² and RMSE per motion, θ1 and θ2, MLS-SVR and polynomial.
//! - Fig. 10: measured vs MLS-SVR vs polynomial on touching head (or the named motion).
//! - Fig. 11: θ̂1 − θ1 and θ̂2 − θ2 over time for CTPPG-IK and J-IK (each on its own scale).

use crate::{Error, Result};
use freexo_io::schema;
use freexo_study::experiment::frames::{
    EvaluateSummary, IkFrames, IkSummary, PredictionFrames, ScoreRow,
};
pub use freexo_study::experiment::io::file_safe;
use freexo_study::experiment::io::{Table, write_bytes};
use freexo_study::experiment::tables::{self, TextTable, html_escape};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The font, compiled in (see `figures/assets/fonts/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TTF committed with the crate; a failure is a build defect.
        if plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            panic!("the bundled DejaVuSans.ttf is not a valid font");
        }
    });
}

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// The paper's colours: measured sky blue / dark blue, predicted orange / red.
pub mod colors {
    use super::Rgb;
    /// Measured θ1.
    pub const SKY_BLUE: Rgb = (86, 180, 233);
    /// Measured θ2.
    pub const DARK_BLUE: Rgb = (0, 60, 140);
    /// MLS-SVR θ1.
    pub const ORANGE: Rgb = (240, 150, 0);
    /// MLS-SVR θ2 / J-IK.
    pub const RED: Rgb = (200, 30, 30);
    /// Polynomial.
    pub const GREEN: Rgb = (0, 150, 90);
    /// Neutral grey.
    pub const GREY: Rgb = (120, 120, 120);
}

/// One line series: `(x, y)` points; NaN breaks the line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Colour.
    pub color: Rgb,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// X values (usually time, s).
    pub x: Vec<f64>,
    /// Y values.
    pub y: Vec<f64>,
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Panel {
    /// Lines over a shared x axis.
    Lines {
        /// Panel title.
        title: String,
        /// X axis label with unit.
        x_label: String,
        /// Y axis label with unit.
        y_label: String,
        /// The series.
        series: Vec<Series>,
    },
    /// Grouped vertical bars: one group per category, one bar per series.
    Bars {
        /// Panel title.
        title: String,
        /// Y axis label with unit.
        y_label: String,
        /// Category names (x axis).
        categories: Vec<String>,
        /// `(label, colour, one value per category)`.
        bars: Vec<(String, Rgb, Vec<f64>)>,
    },
}

/// A figure: a title and panels laid out on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem (`fig8_clean_table` → `.png` and `.svg`).
    pub name: String,
    /// Figure title.
    pub title: String,
    /// Caption for `index.html`.
    pub caption: String,
    /// Grid `(rows, cols)`.
    pub grid: (usize, usize),
    /// Panels, row-major.
    pub panels: Vec<Panel>,
    /// Pixel size `(width, height)`.
    pub size: (u32, u32),
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let scale = lo.abs().max(hi.abs());
    // A constant series (e.g. CTPPG-IK's girdle error, exactly 0) gets a readable axis of
    // ±1e-3 (or ±5 % of its value) instead of one the tick labels cannot resolve.
    let pad = if hi - lo <= 1e-12 * scale.max(1.0) {
        (scale * 0.05).max(1e-3)
    } else {
        ((hi - lo) * 0.06).max(scale * 1e-3)
    };
    (lo - pad, hi + pad)
}

fn segments(s: &Series) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for (&x, &y) in s.x.iter().zip(&s.y) {
        if x.is_finite() && y.is_finite() {
            out.last_mut().expect("non-empty").push((x, y));
        } else if !out.last().expect("non-empty").is_empty() {
            out.push(Vec::new());
        }
    }
    out.retain(|v| !v.is_empty());
    out
}

type DrawResult = std::result::Result<(), String>;

/// The series legend every chart uses (upper right, white box).
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> DrawResult {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|x| x.to_string())
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> DrawResult {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let xr = range(series.iter().flat_map(|s| s.x.iter().copied()));
    let yr = range(series.iter().flat_map(|s| s.y.iter().copied()));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 18))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;
    for s in series {
        let c = rgb(s.color);
        for (i, seg) in segments(s).into_iter().enumerate() {
            let ann = if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(seg, 6, 4, c.stroke_width(2)))
                    .map_err(|x| e(&x))?
            } else {
                chart
                    .draw_series(LineSeries::new(seg, c.stroke_width(2)))
                    .map_err(|x| e(&x))?
            };
            if i == 0 {
                ann.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            }
        }
    }
    draw_legend(&mut chart)
}

fn draw_bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    categories: &[String],
    bars: &[(String, Rgb, Vec<f64>)],
) -> DrawResult {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let vals = bars.iter().flat_map(|b| b.2.iter().copied());
    let (lo, hi) = range(vals.chain([0.0]));
    let n_cat = categories.len().max(1);
    let n_bar = bars.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 18))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..n_cat as f64, lo.min(0.0)..hi)
        .map_err(|x| e(&x))?;
    let cats = categories.to_vec();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n_cat * 2 + 1)
        .x_label_formatter(&|x: &f64| {
            let i = x.floor() as usize;
            if (x - x.floor() - 0.5).abs() < 1e-6 && i < cats.len() {
                cats[i].clone()
            } else {
                String::new()
            }
        })
        .y_desc(y_label)
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 14))
        .draw()
        .map_err(|x| e(&x))?;
    let w = 0.8 / n_bar as f64;
    for (j, (label, color, values)) in bars.iter().enumerate() {
        let c = rgb(*color);
        let rects = values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(i, &v)| {
                let x0 = i as f64 + 0.1 + j as f64 * w;
                Rectangle::new([(x0, 0.0), (x0 + w * 0.92, v)], c.filled())
            });
        chart
            .draw_series(rects)
            .map_err(|x| e(&x))?
            .label(label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
    }
    draw_legend(&mut chart)
}

fn draw_figure<DB: DrawingBackend>(fig: &Figure, root: DrawingArea<DB, Shift>) -> DrawResult {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let body = root.titled(&fig.title, (FAMILY, 22)).map_err(|x| e(&x))?;
    let areas = body.split_evenly(fig.grid);
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        match panel {
            Panel::Lines {
                title,
                x_label,
                y_label,
                series,
            } => draw_lines(area, title, x_label, y_label, series)?,
            Panel::Bars {
                title,
                y_label,
                categories,
                bars,
            } => draw_bars(area, title, y_label, categories, bars)?,
        }
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// Renders a figure to `dir/<name>.png` and `dir/<name>.svg` (each written atomically).
pub fn render(fig: &Figure, dir: &Path) -> Result<()> {
    register_font();
    let fail = |path: &Path, reason: String| Error::Malformed {
        path: path.to_path_buf(),
        field: "figure".into(),
        value: fig.name.clone(),
        reason,
    };
    let svg_path = dir.join(format!("{}.svg", fig.name));
    let mut svg = String::new();
    draw_figure(
        fig,
        SVGBackend::with_string(&mut svg, fig.size).into_drawing_area(),
    )
    .map_err(|r| fail(&svg_path, r))?;
    write_bytes(&svg_path, svg.as_bytes())?;
    let png_path = dir.join(format!("{}.png", fig.name));
    let io = |source| Error::Io {
        path: png_path.clone(),
        source,
    };
    // The bitmap backend writes by file name on present(): draw into a temporary `.png` in the
    // same directory, then rename it (never a partial figure).
    let tmp = tempfile::Builder::new()
        .prefix(".freexo-fig")
        .suffix(".png")
        .tempfile_in(dir)
        .map_err(io)?;
    draw_figure(
        fig,
        BitMapBackend::new(tmp.path(), fig.size).into_drawing_area(),
    )
    .map_err(|r| fail(&png_path, r))?;
    tmp.persist(&png_path).map_err(|e| io(e.error))?;
    Ok(())
}

/// Everything `freexo report` read.
#[derive(Debug, Clone, Default)]
pub struct ReportInputs {
    /// Per-frame predictions (one per trial).
    pub predictions: Vec<PredictionFrames>,
    /// Per-frame IK results (one per trial and solver).
    pub ik: Vec<IkFrames>,
    /// Evaluate summaries.
    pub evaluate: Vec<EvaluateSummary>,
    /// IK summaries.
    pub ik_summaries: Vec<IkSummary>,
}

impl ReportInputs {
    /// Loads files, or every `*.parquet` / `*.json` file directly inside given directories.
    /// Parquet files are recognised by their `freexo.kind` metadata, JSON by their `kind`.
    pub fn load(paths: &[PathBuf]) -> Result<ReportInputs> {
        let mut files = Vec::new();
        for p in paths {
            if p.is_dir() {
                let rd = std::fs::read_dir(p).map_err(|source| Error::Io {
                    path: p.clone(),
                    source,
                })?;
                let mut v: Vec<PathBuf> = rd
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|f| {
                        matches!(
                            f.extension().and_then(|e| e.to_str()),
                            Some("parquet" | "json")
                        )
                    })
                    .collect();
                v.sort();
                files.extend(v);
            } else {
                files.push(p.clone());
            }
        }
        let mut out = ReportInputs::default();
        for f in files {
            match f.extension().and_then(|e| e.to_str()) {
                Some("json") => {
                    let text = std::fs::read_to_string(&f).map_err(|source| Error::Io {
                        path: f.clone(),
                        source,
                    })?;
                    let v: serde_json::Value =
                        serde_json::from_str(&text).map_err(|e| json_err(&f, e))?;
                    match v.get("kind").and_then(|k| k.as_str()) {
                        Some("evaluate") => out
                            .evaluate
                            .push(serde_json::from_value(v).map_err(|e| json_err(&f, e))?),
                        Some("ik") => out
                            .ik_summaries
                            .push(serde_json::from_value(v).map_err(|e| json_err(&f, e))?),
                        _ => {} // other JSON (model files, …) is not report input
                    }
                }
                _ => {
                    let t = Table::read(&f)?;
                    match t.metadata(schema::KIND_KEY) {
                        Some(schema::KIND_PREDICTIONS) => {
                            out.predictions.push(PredictionFrames::from_table(&t)?)
                        }
                        Some(schema::KIND_IK) => out.ik.extend(IkFrames::from_table(&t)?),
                        other => {
                            return Err(Error::Malformed {
                                path: f.clone(),
                                field: schema::KIND_KEY.into(),
                                value: other.unwrap_or("(absent)").into(),
                                reason: "report reads evaluate predictions and ik tables".into(),
                            });
                        }
                    }
                }
            }
        }
        Ok(out)
    }
}

fn json_err(path: &Path, e: serde_json::Error) -> Error {
    Error::Malformed {
        path: path.to_path_buf(),
        field: "json".into(),
        value: format!("line {} column {}", e.line(), e.column()),
        reason: e.to_string(),
    }
}

fn series(label: &str, color: Rgb, x: &[f64], y: &[f64]) -> Series {
    Series {
        label: label.into(),
        color,
        dashed: false,
        x: x.to_vec(),
        y: y.to_vec(),
    }
}

/// Fig. 8 for one trial: measured vs MLS-SVR predicted θ1 and θ2 over time.
pub fn fig8(p: &PredictionFrames) -> Figure {
    let t = &p.time_s;
    Figure {
        name: format!("fig8_{}", file_safe(&p.motion)),
        title: format!(
            "Fig. 8 — measured vs MLS-SVR girdle angles: {} ({})",
            p.motion, p.trial
        ),
        caption: format!(
            "Measured (blue) and MLS-SVR predicted (orange/red) shoulder-girdle angles during {}.",
            p.motion
        ),
        grid: (2, 1),
        size: (1100, 760),
        panels: vec![
            Panel::Lines {
                title: "θ1 = φed (elevation +)".into(),
                x_label: "time (s)".into(),
                y_label: "angle (rad)".into(),
                series: vec![
                    series("measured θ1", colors::SKY_BLUE, t, &p.phi_ed),
                    series("MLS-SVR θ1", colors::ORANGE, t, &p.mls_ed),
                ],
            },
            Panel::Lines {
                title: "θ2 = φpr (protraction +)".into(),
                x_label: "time (s)".into(),
                y_label: "angle (rad)".into(),
                series: vec![
                    series("measured θ2", colors::DARK_BLUE, t, &p.phi_pr),
                    series("MLS-SVR θ2", colors::RED, t, &p.mls_pr),
                ],
            },
        ],
    }
}

/// Fig. 9: R² and RMSE bars per motion for θ1 and θ2, both models.
pub fn fig9(rows: &[ScoreRow]) -> Figure {
    let mut motions: Vec<String> = Vec::new();
    for r in rows {
        if !motions.contains(&r.motion) {
            motions.push(r.motion.clone());
        }
    }
    let pick = |model: &str, f: &dyn Fn(&ScoreRow) -> f64| -> Vec<f64> {
        motions
            .iter()
            .map(|m| {
                rows.iter()
                    .find(|r| &r.motion == m && r.model == model)
                    .map_or(f64::NAN, f)
            })
            .collect()
    };
    let bars = |f_ed: &dyn Fn(&ScoreRow) -> f64, f_pr: &dyn Fn(&ScoreRow) -> f64| {
        vec![
            (
                "MLS-SVR θ1".to_string(),
                colors::SKY_BLUE,
                pick("mls_svr", f_ed),
            ),
            (
                "MLS-SVR θ2".to_string(),
                colors::DARK_BLUE,
                pick("mls_svr", f_pr),
            ),
            (
                "polynomial θ1".to_string(),
                colors::ORANGE,
                pick("polynomial", f_ed),
            ),
            (
                "polynomial θ2".to_string(),
                colors::RED,
                pick("polynomial", f_pr),
            ),
        ]
    };
    Figure {
        name: "fig9_scores".into(),
        title: "Fig. 9 — prediction accuracy per motion".into(),
        caption: "(a) R² = 1 − SSE/SST and (b) RMSE of θ1 = φed and θ2 = φpr per motion, \
                  MLS-SVR and polynomial baseline."
            .into(),
        grid: (1, 2),
        size: (1300, 560),
        panels: vec![
            Panel::Bars {
                title: "(a) R²".into(),
                y_label: "R² (1)".into(),
                categories: motions.clone(),
                bars: bars(&|r| r.phi_ed.r2, &|r| r.phi_pr.r2),
            },
            Panel::Bars {
                title: "(b) RMSE".into(),
                y_label: "RMSE (rad)".into(),
                categories: motions.clone(),
                bars: bars(&|r| r.phi_ed.rmse_rad, &|r| r.phi_pr.rmse_rad),
            },
        ],
    }
}

/// Fig. 10: measured vs MLS-SVR vs polynomial for one trial (the paper: touching head).
pub fn fig10(p: &PredictionFrames) -> Figure {
    let t = &p.time_s;
    let panel = |name: &str, m: &[f64], a: &[f64], b: &[f64]| Panel::Lines {
        title: name.into(),
        x_label: "time (s)".into(),
        y_label: "angle (rad)".into(),
        series: vec![
            series("measured", colors::DARK_BLUE, t, m),
            series("MLS-SVR", colors::RED, t, a),
            series("polynomial", colors::GREEN, t, b),
        ],
    };
    Figure {
        name: format!("fig10_{}", file_safe(&p.motion)),
        title: format!(
            "Fig. 10 — MLS-SVR vs polynomial: {} ({})",
            p.motion, p.trial
        ),
        caption: format!(
            "MLS-SVR and the refitted polynomial baseline (Eq. 19–20) against the measured girdle \
             angles during {}.",
            p.motion
        ),
        grid: (1, 2),
        size: (1300, 560),
        panels: vec![
            panel("θ1 = φed", &p.phi_ed, &p.mls_ed, &p.poly_ed),
            panel("θ2 = φpr", &p.phi_pr, &p.mls_pr, &p.poly_pr),
        ],
    }
}

/// Fig. 11: girdle joint errors θ̂k − θk of CTPPG-IK (top row) and J-IK (bottom row, its own
/// scale: the errors differ by orders of magnitude) over time for one trial.
pub fn fig11(ctppg: &IkFrames, jik: &IkFrames) -> Figure {
    let signed = |r: &IkFrames, k: usize| -> Vec<f64> {
        r.target
            .iter()
            .zip(&r.theta)
            .map(|(g, t)| g[k] - t[k])
            .collect()
    };
    let panel = |r: &IkFrames, name: &str, color: Rgb, k: usize| Panel::Lines {
        title: format!("{name}: θ{} error (target − solved)", k + 1),
        x_label: "time (s)".into(),
        y_label: format!("θ{} error (rad)", k + 1),
        series: vec![Series {
            dashed: r.solver == "jik",
            ..series(name, color, &r.time_s, &signed(r, k))
        }],
    };
    Figure {
        name: format!("fig11_{}", file_safe(&ctppg.motion)),
        title: format!(
            "Fig. 11 — CTPPG-IK vs J-IK girdle errors: {} ({})",
            ctppg.motion, ctppg.trial
        ),
        caption: format!(
            "Girdle joint errors against the predicted targets during {}: CTPPG-IK (top, solid \
             blue) and J-IK (bottom, dashed red; note the different scales).",
            ctppg.motion
        ),
        grid: (2, 2),
        size: (1300, 820),
        panels: vec![
            panel(ctppg, "CTPPG-IK", colors::DARK_BLUE, 0),
            panel(ctppg, "CTPPG-IK", colors::DARK_BLUE, 1),
            panel(jik, "J-IK", colors::RED, 0),
            panel(jik, "J-IK", colors::RED, 1),
        ],
    }
}

/// What `freexo report` produced.
#[derive(Debug, Clone, Default)]
pub struct ReportOutput {
    /// Figure stems written (each as `.png` and `.svg`).
    pub figures: Vec<String>,
    /// The index page.
    pub index: PathBuf,
}

/// Builds every figure the inputs allow and `index.html` in `out_dir`.
///
/// `comparison_motion` picks the trial of Fig. 10 and Fig. 11 (the paper: `touch_head`); when
/// no trial has that motion, the first trial is used.
pub fn build_report(
    inputs: &ReportInputs,
    out_dir: &Path,
    comparison_motion: &str,
) -> Result<ReportOutput> {
    if inputs.predictions.is_empty()
        && inputs.ik.is_empty()
        && inputs.evaluate.is_empty()
        && inputs.ik_summaries.is_empty()
    {
        return Err(Error::Malformed {
            path: out_dir.to_path_buf(),
            field: "inputs".into(),
            value: "none".into(),
            reason: "no evaluate/ik outputs (*.predictions.parquet, *.ik.parquet, evaluate.json, \
                     ik.json) among the inputs"
                .into(),
        });
    }
    std::fs::create_dir_all(out_dir).map_err(|source| Error::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mut figs: Vec<Figure> = Vec::new();
    let mut seen = Vec::new();
    for p in &inputs.predictions {
        if !seen.contains(&p.motion) {
            seen.push(p.motion.clone());
            figs.push(fig8(p));
        }
    }
    let motion_rows: Vec<ScoreRow> = inputs
        .evaluate
        .iter()
        .flat_map(|s| s.motions.clone())
        .collect();
    if !motion_rows.is_empty() {
        figs.push(fig9(&motion_rows));
    }
    if let Some(p) = inputs
        .predictions
        .iter()
        .find(|p| p.motion == comparison_motion)
        .or(inputs.predictions.first())
    {
        figs.push(fig10(p));
    }
    let ctppg: Vec<&IkFrames> = inputs.ik.iter().filter(|r| r.solver == "ctppg").collect();
    let pair = ctppg
        .iter()
        .find(|r| r.motion == comparison_motion)
        .or(ctppg.first())
        .and_then(|c| {
            inputs
                .ik
                .iter()
                .find(|j| j.solver == "jik" && j.trial == c.trial)
                .map(|j| (*c, j))
        });
    if let Some((c, j)) = pair {
        figs.push(fig11(c, j));
    }
    for f in &figs {
        render(f, out_dir)?;
    }
    let mut html = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>freexo — the paper's experiment</title>\n<style>\n\
         body{font-family:sans-serif;max-width:1350px;margin:auto;padding:1em}\n\
         table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;\
         text-align:right}td:first-child,th:first-child{text-align:left}\
         caption{font-weight:bold;text-align:left;padding:4px 0}\nfigure{margin:1.5em 0}\
         img{max-width:100%}\n</style>\n</head>\n<body>\n\
         <h1>freexo — the paper's experiment</h1>\n\
         <p>Angles in rad, lengths in m, time in s. θ1 = φed, θ2 = φpr (CONVENTIONS.md).</p>\n",
    );
    let mut all_tables: Vec<TextTable> = Vec::new();
    for s in &inputs.evaluate {
        all_tables.extend(tables::evaluate_tables(s));
    }
    for s in &inputs.ik_summaries {
        all_tables.push(tables::ik_table(s));
    }
    all_tables.push(tables::paper_table());
    html.push_str("<h2>Tables</h2>\n");
    for t in &all_tables {
        html.push_str(&t.to_html());
    }
    html.push_str("<h2>Figures</h2>\n");
    for f in &figs {
        html.push_str(&format!(
            "<figure><img src=\"{n}.svg\" alt=\"{a}\"><figcaption>{c} \
             (<a href=\"{n}.png\">PNG</a>, <a href=\"{n}.svg\">SVG</a>)</figcaption></figure>\n",
            n = html_escape(&f.name),
            a = html_escape(&f.title),
            c = html_escape(&f.caption),
        ));
    }
    html.push_str("</body>\n</html>\n");
    let index = out_dir.join("index.html");
    write_bytes(&index, html.as_bytes())?;
    Ok(ReportOutput {
        figures: figs.into_iter().map(|f| f.name).collect(),
        index,
    })
}

#[cfg(test)]
mod tests {
    use super::range;

    #[test]
    fn constant_series_get_a_readable_axis() {
        let (lo, hi) = range([0.0, 0.0, 0.0].into_iter());
        assert!(hi - lo >= 2e-3, "zero series axis {lo}..{hi}");
        let (lo, hi) = range([2.0, 2.0].into_iter());
        assert!(
            lo < 2.0 && hi > 2.0 && hi - lo >= 0.2,
            "constant 2.0 axis {lo}..{hi}"
        );
        let (lo, hi) = range([0.0, 1.0].into_iter());
        assert!((lo + 0.06).abs() < 1e-12 && (hi - 1.06).abs() < 1e-12);
        assert_eq!(range([f64::NAN].into_iter()), (0.0, 1.0));
    }
}
