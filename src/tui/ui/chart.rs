//! The learning curve: the test tasks' mean steps (mean true cost on a terrain map) after each
//! training round, a marker per round, against the oracle; the title says the latest figure.

use crate::teach::protocol::CurvePoint;
use crate::tui::app::App;
use crate::tui::kit::theme::theme;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Widget};

/// Fewest rows the chart is drawn in (border included).
pub(crate) const MIN_ROWS: u16 = 6;

/// What the chart plots of a round: its mean test steps, or on a terrain map its mean cost.
pub fn figure(app: &App, p: &CurvePoint) -> f64 {
    if app.world().mdp.unit_costs() {
        p.eval.mean_steps
    } else {
        p.eval.mean_cost
    }
}

/// The oracle's figure: least steps, or least cost on a terrain map.
pub(crate) fn oracle_figure(app: &App) -> f64 {
    if app.world().mdp.unit_costs() {
        app.oracle()
    } else {
        app.oracle_cost()
    }
}

/// "26.0 steps, oracle 26.0" (or "cost 41.2, oracle 40.8"): the latest round against the oracle.
pub(crate) fn latest_text(app: &App) -> Option<String> {
    let last = app.protocol().curve().last()?;
    let (v, o) = (figure(app, last), oracle_figure(app));
    Some(if app.world().mdp.unit_costs() {
        format!("{v:.1} steps, oracle {o:.1}")
    } else {
        format!("cost {v:.1}, oracle {o:.1}")
    })
}

/// A round number near `x` (1, 2 or 5 times a power of ten), at least `x`.
fn nice_step(x: f64) -> f64 {
    if !x.is_finite() || x <= 0.0 {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s >= x)
        .unwrap_or(10.0 * p)
}

/// The y axis: its top and its tick labels (evenly spaced from 0, as ratatui places them), as
/// many as `rows` rows hold with a blank row between.
fn y_axis(max: f64, rows: u16) -> (f64, Vec<String>) {
    let ticks = usize::from(rows.saturating_sub(1) / 2).clamp(1, 4);
    let step = nice_step(max * 1.1 / ticks as f64);
    let n = ((max * 1.1 / step).ceil() as usize).max(1);
    let top = step * n as f64;
    // Fewer labels than steps when the rows are few: every k-th step, k dividing n.
    let k = (1..=n)
        .find(|&k| n.is_multiple_of(k) && n / k <= ticks)
        .unwrap_or(n);
    let labels = (0..=n / k)
        .map(|i| format!("{}", step * (i * k) as f64))
        .collect();
    (top, labels)
}

/// The x axis' labels for rounds `0..=n`: every k-th round, k dividing n, as `cols` columns hold.
fn x_labels(n: usize, cols: u16) -> Vec<String> {
    let fit = usize::from(cols / 4).max(2);
    let n = n.max(1);
    let k = (1..=n)
        .find(|&k| n.is_multiple_of(k) && n / k < fit)
        .unwrap_or(n);
    (0..=n / k).map(|i| (i * k).to_string()).collect()
}

/// The learning curve by round: a marker per round, joined by a line, and the oracle line.
pub fn render_chart(app: &App, area: Rect, buf: &mut Buffer) {
    let p = app.protocol();
    let rounds = p.config().rounds.max(1);
    let curve: Vec<(f64, f64)> = p
        .curve()
        .iter()
        .map(|c| (c.round as f64, figure(app, c)))
        .collect();
    let oracle_v = oracle_figure(app);
    let max = curve.iter().map(|c| c.1).fold(oracle_v * 1.5, f64::max);
    let (y_top, y_labels) = y_axis(max.max(1.0), area.height.saturating_sub(4));
    let oracle = [(0.0, oracle_v), (rounds as f64, oracle_v)];
    let what = if app.world().mdp.unit_costs() {
        "steps"
    } else {
        "cost"
    };
    let t = theme();
    // Without colour the two lines differ by their marks, and the legend names each mark.
    let (oracle_mark, oracle_name, curve_name) = if t.mono {
        let label = format!("• {}", p.method().label());
        (Marker::Bar, "▄ oracle".to_string(), label)
    } else {
        let label = p.method().label().to_string();
        (Marker::Braille, "oracle".to_string(), label)
    };
    let datasets = vec![
        Dataset::default()
            .name(oracle_name)
            .marker(oracle_mark)
            .graph_type(GraphType::Line)
            .style(t.test_start)
            .data(&oracle),
        Dataset::default()
            .name(curve_name)
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(t.curve.remove_modifier(Modifier::BOLD))
            .data(&curve),
        // A marker on each round, so one round shows as a point and every round is seen.
        Dataset::default()
            .marker(Marker::Dot)
            .graph_type(GraphType::Scatter)
            .style(t.curve)
            .data(&curve),
    ];
    let title = match latest_text(app) {
        Some(t) => format!(" Test: {t} "),
        None => format!(" Test {what}: oracle {oracle_v:.1} "),
    };
    let block = Block::bordered()
        .title(Line::from(title))
        .title_bottom(Line::from(Span::raw(format!(
            " demo steps {} ",
            p.demo_steps()
        ))));
    let inner = block.inner(area);
    if inner.height < GRAPH_ROWS + 2 {
        // Too few rows for an axis whose ticks mean something: the figures in words instead.
        block.render(area, buf);
        return render_figures(app, inner, buf);
    }
    let y_w = y_labels.iter().map(|l| l.len()).max().unwrap_or(1) as u16;
    let x_cols = area.width.saturating_sub(4 + y_w);
    let labels = x_labels(rounds, x_cols);
    // Blank labels keep ratatui's row for them; the numbers go under their markers below.
    let blanks = vec![String::new(); labels.len()];
    Chart::new(datasets)
        .block(block)
        .x_axis(
            Axis::default()
                .title("round")
                .bounds([0.0, rounds as f64])
                .labels(blanks),
        )
        .y_axis(Axis::default().bounds([0.0, y_top]).labels(y_labels))
        .render(area, buf);
    put_x_labels(inner, buf, y_w, rounds, &labels);
}

/// Fewest rows of graph (above the round axis) the chart is drawn with: fewer cannot place a
/// value near its tick, and the figures are written out instead (`render_figures`).
pub(crate) const GRAPH_ROWS: u16 = 5;

/// The curve in words, for a chart too short to draw: the latest round against the oracle, then
/// each round's figure, the latest ones kept when they do not all fit.
fn render_figures(app: &App, inner: Rect, buf: &mut Buffer) {
    let p = app.protocol();
    let o = oracle_figure(app);
    let unit = if app.world().mdp.unit_costs() {
        "steps"
    } else {
        "cost"
    };
    let first = match p.curve().last() {
        Some(c) if o > 0.0 => format!(
            "Round {}: {unit} {:.1}, {:.2}x the oracle's {o:.1}.",
            c.round,
            figure(app, c),
            figure(app, c) / o
        ),
        Some(c) => format!("Round {}: {unit} {:.1}.", c.round, figure(app, c)),
        None => format!("No round trained yet; the oracle's {unit}: {o:.1}."),
    };
    let mut lines = vec![Line::from(first)];
    if !p.curve().is_empty() {
        let each: Vec<String> = (p.curve().iter())
            .map(|c| {
                format!(
                    "{}:{}",
                    c.round,
                    crate::tui::kit::terrain::cost_text(figure(app, c))
                )
            })
            .collect();
        let room = usize::from(inner.width).saturating_sub("By round: … ".len());
        let mut kept: Vec<&str> = Vec::new();
        let mut used = 0;
        for e in each.iter().rev() {
            if used + e.len() + 1 > room {
                break;
            }
            used += e.len() + 1;
            kept.insert(0, e);
        }
        let cut = if kept.len() < each.len() { "… " } else { "" };
        lines.push(Line::from(format!("By round: {cut}{}", kept.join(" "))));
    }
    ratatui::widgets::Paragraph::new(lines)
        .wrap(ratatui::widgets::Wrap { trim: true })
        .render(inner, buf);
}

/// The graph's columns inside the chart's `inner` area: its first column and its width, as
/// ratatui lays them out (the y labels, at most a third of the width, then the y axis).
pub(crate) fn graph_columns(inner: Rect, y_label_w: u16) -> (u16, u16) {
    let left = inner.left() + y_label_w.min(inner.width / 3) + 1;
    (left, inner.right().saturating_sub(left))
}

/// The column round `x` of `0..=rounds` is plotted at: where ratatui's canvas puts a point.
pub(crate) fn round_column(left: u16, width: u16, x: f64, rounds: usize) -> u16 {
    let frac = x / rounds.max(1) as f64;
    left + (frac * f64::from(width.saturating_sub(1))).round() as u16
}

/// Each round label centred under its round's marker on the chart's bottom row (kept inside
/// the chart, and not over the label before it).
fn put_x_labels(inner: Rect, buf: &mut Buffer, y_w: u16, rounds: usize, labels: &[String]) {
    if inner.height < 3 || inner.width < 2 || labels.len() < 2 {
        return;
    }
    let (left, width) = graph_columns(inner, y_w);
    let y = inner.bottom() - 1;
    let mut free_from = inner.left();
    for l in labels {
        let Ok(x) = l.parse::<f64>() else { continue };
        let n = l.chars().count() as u16;
        let col = round_column(left, width, x, rounds);
        let start = col
            .saturating_sub((n - 1) / 2)
            .min(inner.right().saturating_sub(n))
            .max(free_from);
        if start + n > inner.right() {
            break;
        }
        buf.set_string(start, y, l, Style::new());
        free_from = start + n + 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_labels_are_round_and_evenly_spaced() {
        let (top, labels) = y_axis(26.0, 9);
        assert_eq!(labels.first().map(String::as_str), Some("0"));
        assert_eq!(
            labels.last().map(|l| l.parse::<f64>().ok()),
            Some(Some(top))
        );
        assert!(top >= 26.0 * 1.1 && labels.len() >= 3, "{top} {labels:?}");
        let gaps: Vec<f64> = labels
            .windows(2)
            .map(|w| w[1].parse::<f64>().unwrap() - w[0].parse::<f64>().unwrap())
            .collect();
        assert!(
            gaps.iter().all(|g| (g - gaps[0]).abs() < 1e-9),
            "{labels:?}"
        );
        assert_eq!(x_labels(10, 80).len(), 11);
        assert_eq!(x_labels(10, 8), vec!["0", "10"]);
        assert_eq!(x_labels(10, 12), vec!["0", "5", "10"]);
    }
}
