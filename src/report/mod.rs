//! Curves and tables from runs: the paper's Figure 3 (SVG and PNG) and a Markdown summary.

use crate::teach::driver::RunSummary;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Once;

/// Errors of writing a report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Drawing a figure failed.
    #[error("cannot draw {path}: {msg}")]
    Draw {
        /// The figure's path.
        path: String,
        /// What went wrong.
        msg: String,
    },
}

/// The bundled font (DejaVu Sans, see `DejaVuSans.LICENSE`), so figures need no system fonts.
static FONT: &[u8] = include_bytes!("DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The font is bundled and valid; if registration ever failed, text would be missing
        // from the PNG, not the run lost.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One method's curve on one map, aggregated over seeds round by round.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// The method's CLI name.
    pub method: String,
    /// Per round: median demonstration steps, median / min / max test steps.
    pub points: Vec<(f64, f64, f64, f64)>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Aggregate the runs of one map into one band per method (rounds present in every seed).
pub fn bands(runs: &[&RunSummary]) -> Vec<Band> {
    let mut by_method: BTreeMap<&str, Vec<&RunSummary>> = BTreeMap::new();
    for r in runs {
        by_method.entry(r.method.as_str()).or_default().push(r);
    }
    let order = ["maxent", "hiirl", "wos", "wr"];
    let mut out: Vec<Band> = by_method
        .into_iter()
        .map(|(method, rs)| {
            let rounds = rs.iter().map(|r| r.curve.len()).min().unwrap_or(0);
            let points = (0..rounds)
                .map(|i| {
                    let mut xs: Vec<f64> = rs.iter().map(|r| r.curve[i].0 as f64).collect();
                    let mut ys: Vec<f64> = rs.iter().map(|r| r.curve[i].1).collect();
                    let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    (median(&mut xs), median(&mut ys), lo, hi)
                })
                .collect();
            Band {
                method: method.to_string(),
                points,
            }
        })
        .collect();
    out.sort_by_key(|b| {
        order
            .iter()
            .position(|m| *m == b.method)
            .unwrap_or(order.len())
    });
    out
}

fn label(method: &str) -> &str {
    crate::teach::Method::parse(method).map_or(method, |m| m.label())
}

fn colour(method: &str) -> RGBColor {
    match method {
        "maxent" => RGBColor(31, 119, 180),
        "hiirl" => RGBColor(214, 39, 40),
        "wos" => RGBColor(44, 160, 44),
        "wr" => RGBColor(148, 103, 189),
        _ => RGBColor(100, 100, 100),
    }
}

/// Draw Figure 3 for one map: demonstration steps vs. steps to complete the test tasks, one
/// line per method (median over seeds) with a band for the spread, the oracle dashed.
pub fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    bands: &[Band],
    oracle: f64,
) -> Result<(), String> {
    register_font();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let x_max = bands
        .iter()
        .flat_map(|b| b.points.iter().map(|p| p.0))
        .fold(1.0, f64::max)
        * 1.05;
    let y_max = bands
        .iter()
        .flat_map(|b| b.points.iter().map(|p| p.3))
        .fold(oracle, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("demonstration steps")
        .y_desc("steps to complete the test tasks")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    for b in bands {
        let c = colour(&b.method);
        let mut poly: Vec<(f64, f64)> = b.points.iter().map(|p| (p.0, p.3)).collect();
        poly.extend(b.points.iter().rev().map(|p| (p.0, p.2)));
        if poly.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.15).filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .draw_series(LineSeries::new(
                b.points.iter().map(|p| (p.0, p.1)),
                c.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(label(&b.method))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(
                b.points
                    .iter()
                    .map(|p| Circle::new((p.0, p.1), 3, c.filled())),
            )
            .map_err(|e| e.to_string())?;
    }
    // The oracle, dashed.
    let dash = x_max / 60.0;
    let mut x = 0.0;
    let mut dashes = Vec::new();
    while x < x_max {
        dashes.push(PathElement::new(
            vec![(x, oracle), ((x + dash * 0.6).min(x_max), oracle)],
            BLACK.stroke_width(1),
        ));
        x += dash;
    }
    chart.draw_series(dashes).map_err(|e| e.to_string())?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, oracle), (0.0, oracle)],
            BLACK,
        )))
        .map_err(|e| e.to_string())?
        .label(format!("oracle ({oracle:.1})"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Write `stem.svg` and `stem.png` for one map.
pub fn write_figures(
    stem: &Path,
    title: &str,
    bands: &[Band],
    oracle: f64,
) -> Result<(), ReportError> {
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let err = |p: &Path, msg: String| ReportError::Draw {
        path: p.display().to_string(),
        msg,
    };
    draw_figure(
        SVGBackend::new(&svg, (800, 520)).into_drawing_area(),
        title,
        bands,
        oracle,
    )
    .map_err(|m| err(&svg, m))?;
    draw_figure(
        BitMapBackend::new(&png, (800, 520)).into_drawing_area(),
        title,
        bands,
        oracle,
    )
    .map_err(|m| err(&png, m))?;
    Ok(())
}

/// The Markdown summary: demonstration steps to reach the oracle per map and method.
pub fn summary_markdown(runs: &[RunSummary], command: &str) -> String {
    let mut maps: Vec<&str> = runs.iter().map(|r| r.map.as_str()).collect();
    maps.dedup();
    let mut seen = std::collections::BTreeSet::new();
    maps.retain(|m| seen.insert(*m));
    let mut out = String::new();
    out.push_str("# hiirl experiment: demonstration steps to reach the oracle\n\n");
    out.push_str(&format!("Command: `{command}`\n\n"));
    out.push_str("A run reaches the oracle at the first round whose mean test cost is within 5% of the mean least cost from the test starts (on maps without terrain, cost is steps: within 5% of the mean shortest path). Cells: median [min, max] over the seeds that reached it, and how many did.\n\n");
    for map in maps {
        let rs: Vec<&RunSummary> = runs.iter().filter(|r| r.map == map).collect();
        let oracle = rs.first().map_or(0.0, |r| r.oracle_steps);
        let net = rs.first().map_or("", |r| r.net.as_str());
        out.push_str(&format!(
            "## {map} (net {net}, oracle {oracle:.1} steps)\n\n"
        ));
        out.push_str("| method | demo steps to oracle | reached | final demo steps | final test steps | mean run time |\n|---|---|---|---|---|---|\n");
        for b in bands(&rs) {
            let mine: Vec<&&RunSummary> = rs.iter().filter(|r| r.method == b.method).collect();
            let mut hit: Vec<f64> = mine
                .iter()
                .filter_map(|r| r.demo_steps_to_oracle.map(|d| d as f64))
                .collect();
            let cell = if hit.is_empty() {
                "never".to_string()
            } else {
                let lo = hit.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = hit.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                format!("{} [{lo}, {hi}]", median(&mut hit))
            };
            let mut fin_d: Vec<f64> = mine
                .iter()
                .filter_map(|r| r.curve.last().map(|p| p.0 as f64))
                .collect();
            let mut fin_t: Vec<f64> = mine
                .iter()
                .filter_map(|r| r.curve.last().map(|p| p.1))
                .collect();
            let secs = mine.iter().map(|r| r.seconds).sum::<f64>() / mine.len().max(1) as f64;
            out.push_str(&format!(
                "| {} | {} | {}/{} | {} | {:.1} | {:.1} s |\n",
                label(&b.method),
                cell,
                hit.len(),
                mine.len(),
                median(&mut fin_d),
                median(&mut fin_t),
                secs
            ));
        }
        out.push('\n');
    }
    out
}
