//! Curves and tables from runs: the paper's Figure 3 (SVG and PNG) and a Markdown summary.

use crate::teach::driver::RunSummary;
use crate::teach::verdict::{within_words, FINAL_RATIO, NEVER, STEPS_TO_STABLE};
use crate::teach::{Method, Verdict};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;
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
    /// The method.
    pub method: Method,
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

/// Aggregate the runs of one map into one band per method (rounds present in every seed), in
/// the paper's order of methods.
pub fn bands(runs: &[&RunSummary]) -> Vec<Band> {
    Method::ALL
        .into_iter()
        .filter_map(|method| {
            let rs: Vec<&RunSummary> = runs
                .iter()
                .copied()
                .filter(|r| r.method == method)
                .collect();
            let rounds = rs.iter().map(|r| r.judged_curve().len()).min()?;
            let points = (0..rounds)
                .map(|i| {
                    let mut xs: Vec<f64> =
                        rs.iter().map(|r| r.judged_curve()[i].0 as f64).collect();
                    let mut ys: Vec<f64> = rs.iter().map(|r| r.judged_curve()[i].1).collect();
                    let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    (median(&mut xs), median(&mut ys), lo, hi)
                })
                .collect();
            Some(Band { method, points })
        })
        .collect()
}

/// The method's colour in the figures.
fn colour(method: Method) -> RGBColor {
    match method {
        Method::MaxEnt => RGBColor(31, 119, 180),
        Method::HiIrl => RGBColor(214, 39, 40),
        Method::Wos => RGBColor(44, 160, 44),
        Method::Wr => RGBColor(148, 103, 189),
    }
}

/// Draw Figure 3 for one map: demonstration steps vs. steps to complete the test tasks, one
/// line per method (median over seeds) with a band for the spread, the oracle dashed.
pub fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    bands: &[Band],
    oracle: f64,
    y_desc: &str,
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
        .y_desc(y_desc)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    for b in bands {
        draw_band(&mut chart, b)?;
    }
    draw_oracle(&mut chart, oracle, x_max)?;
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

/// The chart Figure 3 draws on: demonstration steps against test steps (or cost).
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// One method's band: the spread filled, the median as a line with its legend entry, and a dot
/// at each point.
fn draw_band<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, b: &Band) -> Result<(), String> {
    let c = colour(b.method);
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
        .label(b.method.label())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    chart
        .draw_series(
            b.points
                .iter()
                .map(|p| Circle::new((p.0, p.1), 3, c.filled())),
        )
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// The oracle across the whole chart, dashed, with its legend entry.
fn draw_oracle<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    oracle: f64,
    x_max: f64,
) -> Result<(), String> {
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
    Ok(())
}

/// Write `stem.svg` and `stem.png` for one map (`y_desc` names the y axis: test steps, or test
/// cost on terrain).
pub fn write_figures(
    stem: &Path,
    title: &str,
    bands: &[Band],
    oracle: f64,
    y_desc: &str,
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
        y_desc,
    )
    .map_err(|m| err(&svg, m))?;
    draw_figure(
        BitMapBackend::new(&png, (800, 520)).into_drawing_area(),
        title,
        bands,
        oracle,
        y_desc,
    )
    .map_err(|m| err(&png, m))?;
    Ok(())
}

/// The Markdown summary per map and method: the demonstration steps to the first point within
/// the oracle, the final figures, then the verdict on the whole curve (`honest_table`), named
/// as `replay`, `teach` and `sessions` name them ([`crate::teach::verdict`]).
pub fn summary_markdown(runs: &[RunSummary], command: &str) -> String {
    let mut maps: Vec<&str> = runs.iter().map(|r| r.map.as_str()).collect();
    maps.dedup();
    let mut seen = std::collections::BTreeSet::new();
    maps.retain(|m| seen.insert(*m));
    let w = within_words();
    let mut out = String::new();
    out.push_str("# hiirl experiment: the learning curves against the oracle\n\n");
    out.push_str(&format!("Command: `{command}`\n\n"));
    // One teacher per invocation: named when it is not the expert (expert summaries unchanged).
    if let Some(t) = runs.iter().map(|r| r.teacher).find(|t| !t.is_expert()) {
        out.push_str(&format!(
            "Teacher: `{t}` (an imperfect automated teacher; docs/protocol.md, \"Imperfect teachers\").\n\n"
        ));
    }
    out.push_str(&format!("Runs are judged on the mean test cost against the oracle's, the mean least cost from the test starts (on maps without terrain, cost is steps: the mean shortest path), within {w}. *First within {w}*: the demonstration steps at the first round within it, median [min, max] over the seeds that touched it, and how many did. A run may leave it again, so the verdict is each map's second table, on the whole curve: *{STEPS_TO_STABLE}*, the demonstration steps at the first point after which every point stays within {w} ({NEVER} if the last is above it), and how many runs end within it; *{FINAL_RATIO}*, the last point's test cost over the oracle's; and the test cost over the oracle's at demonstration budgets of 2x, 3x and 5x the first demonstration (the last round within the budget); medians over seeds.\n\n"));
    for map in maps {
        let rs: Vec<&RunSummary> = runs.iter().filter(|r| r.map == map).collect();
        let oracle = rs.first().map_or(0.0, |r| r.judged_oracle());
        let net = rs.first().map_or("", |r| r.net.name());
        // On terrain the runs are judged on cost, and the table says so.
        let unit = if rs.first().is_some_and(|r| r.judged_on_cost()) {
            "cost"
        } else {
            "steps"
        };
        out.push_str(&format!(
            "## {map} (net {net}, oracle {oracle:.1} {unit})\n\n"
        ));
        out.push_str(&format!("| method | first within {w} | touched | final demo steps | final test {unit} | mean run time |\n|---|---|---|---|---|---|\n"));
        for b in bands(&rs) {
            let mine: Vec<&&RunSummary> = rs.iter().filter(|r| r.method == b.method).collect();
            let mut hit: Vec<f64> = mine
                .iter()
                .filter_map(|r| r.verdict().steps_to_first_oracle.map(|d| d as f64))
                .collect();
            let cell = if hit.is_empty() {
                NEVER.to_string()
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
                .filter_map(|r| r.judged_curve().last().map(|p| p.1))
                .collect();
            let secs = mine.iter().map(|r| r.seconds).sum::<f64>() / mine.len().max(1) as f64;
            out.push_str(&format!(
                "| {} | {} | {}/{} | {} | {:.1} | {:.1} s |\n",
                b.method.label(),
                cell,
                hit.len(),
                mine.len(),
                median(&mut fin_d),
                median(&mut fin_t),
                secs
            ));
        }
        out.push('\n');
        out.push_str(&honest_table(&rs));
    }
    out
}

/// The demonstration budgets (multiples of the first demonstration's length) at which
/// `honest_table` reports the test cost.
pub const BUDGETS: [f64; 3] = [2.0, 3.0, 5.0];

/// The whole curve, per method (issue 22): the verdict of every run ([`RunSummary::verdict`],
/// read from its curve, so results made before the verdict's fields existed get it too): the
/// demonstration steps to the *stable* oracle, the final ratio, and the ratio at [`BUDGETS`];
/// medians over seeds.
fn honest_table(rs: &[&RunSummary]) -> String {
    let w = within_words();
    let mut out = format!("| method | stars | protocol | {STEPS_TO_STABLE} | ends within {w} | {FINAL_RATIO} | at 2x | at 3x | at 5x | requests |\n|---|---|---|---|---|---|---|---|---|---|\n");
    let mut groups: Vec<(Method, String, &'static str)> = Vec::new();
    for r in rs {
        let key = (r.method, r.subgoals.name(), r.protocol.name());
        if !groups.contains(&key) {
            groups.push(key);
        }
    }
    groups.sort_by_key(|(m, _, _)| Method::ALL.iter().position(|x| x == m));
    for (method, stars, protocol) in groups {
        let mine: Vec<&&RunSummary> = rs
            .iter()
            .filter(|r| {
                r.method == method && r.subgoals.name() == stars && r.protocol.name() == protocol
            })
            .collect();
        let verdicts: Vec<Verdict> = mine.iter().map(|r| r.verdict()).collect();
        let mut hit: Vec<f64> = verdicts
            .iter()
            .filter_map(|v| v.steps_to_stable_oracle.map(|d| d as f64))
            .collect();
        let reached = hit.len();
        let cell = if hit.is_empty() {
            NEVER.to_string()
        } else {
            format!("{}", median(&mut hit))
        };
        let mut fin: Vec<f64> = verdicts.iter().filter_map(Verdict::final_ratio).collect();
        let at = |k: f64| {
            let mut v: Vec<f64> = mine.iter().filter_map(|r| r.ratio_at_budget(k)).collect();
            if v.is_empty() {
                "-".to_string()
            } else {
                format!("{:.2}", median(&mut v))
            }
        };
        let mut req: Vec<f64> = mine.iter().map(|r| r.requests as f64).collect();
        out.push_str(&format!(
            "| {} | {stars} | {protocol} | {cell} | {reached}/{} | {:.2} | {} | {} | {} | {} |\n",
            method.label(),
            mine.len(),
            median(&mut fin),
            at(BUDGETS[0]),
            at(BUDGETS[1]),
            at(BUDGETS[2]),
            median(&mut req)
        ));
    }
    out.push('\n');
    out
}

/// File stems for the figures of `names` (map names): a slug of `[A-Za-z0-9_-]` (anything else
/// becomes `_`), so a name cannot reach outside the output folder, made unique (ignoring case,
/// for case-insensitive file systems) by a `-2`, `-3`... suffix when two maps collide.
pub fn figure_stems(names: &[&str]) -> Vec<String> {
    let mut taken = std::collections::HashSet::new();
    names
        .iter()
        .map(|name| {
            let slug = slug(name);
            let mut stem = slug.clone();
            let mut n = 2;
            while !taken.insert(stem.to_ascii_lowercase()) {
                stem = format!("{slug}-{n}");
                n += 1;
            }
            stem
        })
        .collect()
}

pub use crate::world::limits::slug;

/// `YYYY-MM-DD HH:MM` (UTC) of a Unix time in seconds.
pub fn utc_minute(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let (h, m) = ((secs % 86_400) / 3600, (secs % 3600) / 60);
    // Civil date from days since 1970-01-01 (Howard Hinnant's `civil_from_days`).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let mo = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(mo <= 2);
    format!("{y:04}-{mo:02}-{d:02} {h:02}:{m:02}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_minute_counts_days_across_leap_days_and_centuries() {
        // Checked against `date -u -d @SECS '+%F %H:%M'`.
        assert_eq!(utc_minute(0), "1970-01-01 00:00");
        assert_eq!(utc_minute(951_782_400), "2000-02-29 00:00");
        assert_eq!(utc_minute(951_868_799), "2000-02-29 23:59");
        assert_eq!(utc_minute(4_107_542_400), "2100-03-01 00:00");
        assert_eq!(utc_minute(1_797_272_459), "2026-12-14 18:20");
    }

    #[test]
    fn utc_minute_agrees_with_a_day_by_day_count() {
        // Walk a day at a time from 1970, counting months by hand.
        let (mut y, mut mo, mut d) = (1970i64, 1, 1);
        for day in 0..150_000u64 {
            assert_eq!(
                utc_minute(day * 86_400 + 3_599),
                format!("{y:04}-{mo:02}-{d:02} 00:59")
            );
            let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
            let len = [
                31,
                if leap { 29 } else { 28 },
                31,
                30,
                31,
                30,
                31,
                31,
                30,
                31,
                30,
                31,
            ];
            d += 1;
            if d > len[mo as usize - 1] {
                (d, mo) = (1, mo + 1);
                if mo > 12 {
                    (mo, y) = (1, y + 1);
                }
            }
        }
    }

    #[test]
    fn the_committed_results_read_back_and_give_the_committed_summaries() {
        // docs/results/<net>/results.json (method and net by CLI name) still reads as
        // RunSummary, writes back the same, and gives the same summary.md tables.
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/results");
        let mut seen = 0;
        for entry in std::fs::read_dir(&root).unwrap() {
            let dir = entry.unwrap().path();
            let Ok(text) = std::fs::read_to_string(dir.join("results.json")) else {
                continue;
            };
            let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
            let runs: Vec<RunSummary> = serde_json::from_value(doc["runs"].clone()).unwrap();
            // Written back, they gain only the metrics added since (issue 22), at their defaults.
            let mut back = serde_json::to_value(&runs).unwrap();
            for r in back.as_array_mut().unwrap() {
                let r = r.as_object_mut().unwrap();
                assert_eq!(
                    r.remove("demo_steps_to_stable_oracle"),
                    Some(serde_json::Value::Null)
                );
                assert_eq!(r.remove("final_cost_ratio"), Some(0.0.into()));
            }
            assert_eq!(back, doc["runs"]);
            let command = doc["command"].as_str().unwrap();
            let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
            assert!(
                md.starts_with(&summary_markdown(&runs, command)),
                "{}",
                dir.display()
            );
            seen += 1;
        }
        assert!(seen > 0, "no results under {}", root.display());
    }

    #[test]
    fn summary_md_gives_the_verdict_of_the_whole_curve_even_for_old_results() {
        // A run that touches the oracle and leaves it, saved before the verdict's fields
        // existed (no stable steps, final ratio 0): its table says "never" and 1.14, not reached.
        let curve = vec![(27, 74.0), (71, 41.0), (101, 46.5)];
        let run = RunSummary {
            map: "terrain".into(),
            method: Method::HiIrl,
            net: crate::irl::net::NetKind::Tabular,
            seed: 1,
            teacher: Default::default(),
            subgoals: Default::default(),
            protocol: Default::default(),
            oracle_steps: 39.5,
            curve: vec![(27, 40.0), (71, 40.0), (101, 40.2)],
            oracle_cost: 40.8,
            cost_curve: curve,
            demo_steps_to_oracle: Some(71),
            demo_steps_to_stable_oracle: None,
            final_cost_ratio: 0.0,
            test_start_costs: Vec::new(),
            kept: Vec::new(),
            rounds: 3,
            requests: 2,
            failures: 0,
            seconds: 0.0,
        };
        let md = summary_markdown(&[run], "hiirl experiment");
        assert!(
            md.contains("| HI-IRL | 71 [71, 71] | 1/1 | 101 | 46.5 |"),
            "{md}"
        );
        assert!(
            md.contains("| HI-IRL | map | paper | never | 0/1 | 1.14 |"),
            "{md}"
        );
        assert!(md.contains("steps to stable oracle") && md.contains("final ratio"));
    }

    #[test]
    fn figure_stems_are_safe_and_unique_ignoring_case() {
        let stems = figure_stems(&["grid12", "../etc", "Grid12", "grid12", ""]);
        assert_eq!(stems, ["grid12", "___etc", "Grid12-2", "grid12-3", "map"]);
    }

    #[test]
    fn bands_follow_the_papers_order_of_methods() {
        let run = |method, seed| RunSummary {
            map: "m".into(),
            method,
            net: crate::irl::net::NetKind::MapFcn,
            seed,
            teacher: Default::default(),
            subgoals: Default::default(),
            protocol: Default::default(),
            oracle_steps: 1.0,
            curve: vec![(1, 3.0), (2, 1.0 + seed as f64)],
            oracle_cost: 1.0,
            cost_curve: vec![(1, 3.0), (2, 1.0 + seed as f64)],
            demo_steps_to_oracle: None,
            demo_steps_to_stable_oracle: None,
            final_cost_ratio: 0.0,
            test_start_costs: Vec::new(),
            kept: Vec::new(),
            rounds: 2,
            requests: 0,
            failures: 0,
            seconds: 0.0,
        };
        let runs = [
            run(Method::Wr, 1),
            run(Method::HiIrl, 1),
            run(Method::HiIrl, 2),
        ];
        let refs: Vec<&RunSummary> = runs.iter().collect();
        let b = bands(&refs);
        assert_eq!(
            b.iter().map(|b| b.method).collect::<Vec<_>>(),
            [Method::HiIrl, Method::Wr]
        );
        // HI-IRL's second round: median of 2 and 3, spread 2..3.
        assert_eq!(b[0].points[1], (2.0, 2.5, 2.0, 3.0));
    }
}
