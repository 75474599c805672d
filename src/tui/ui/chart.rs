//! The learning curve: the test tasks' mean steps (mean true cost on a terrain map) after each
//! training round, a marker per round, against the oracle; the title says the latest figure.

use crate::teach::protocol::CurvePoint;
use crate::tui::app::App;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Widget};

/// Fewest rows the chart is drawn in (border included).
pub const MIN_ROWS: u16 = 6;

/// What the chart plots of a round: its mean test steps, or on a terrain map its mean cost.
pub fn figure(app: &App, p: &CurvePoint) -> f64 {
    if app.world().mdp.unit_costs() {
        p.eval.mean_steps
    } else {
        p.eval.mean_cost
    }
}

/// The oracle's figure: least steps, or least cost on a terrain map.
pub fn oracle_figure(app: &App) -> f64 {
    if app.world().mdp.unit_costs() {
        app.oracle()
    } else {
        app.oracle_cost()
    }
}

/// "26.0 steps, oracle 26.0" (or "cost 41.2, oracle 40.8"): the latest round against the oracle.
pub fn latest_text(app: &App) -> Option<String> {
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
    let datasets = vec![
        Dataset::default()
            .name("oracle")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::DarkGray))
            .data(&oracle),
        Dataset::default()
            .name(p.method().label())
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::Cyan))
            .data(&curve),
        // A marker on each round, so one round shows as a point and every round is seen.
        Dataset::default()
            .marker(Marker::Dot)
            .graph_type(GraphType::Scatter)
            .style(
                Style::new()
                    .fg(Color::LightCyan)
                    .add_modifier(Modifier::BOLD),
            )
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
    let x_cols = area
        .width
        .saturating_sub(4 + y_labels.iter().map(|l| l.len()).max().unwrap_or(1) as u16);
    Chart::new(datasets)
        .block(block)
        .x_axis(
            Axis::default()
                .title("round")
                .bounds([0.0, rounds as f64])
                .labels(x_labels(rounds, x_cols)),
        )
        .y_axis(Axis::default().bounds([0.0, y_top]).labels(y_labels))
        .render(area, buf);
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
