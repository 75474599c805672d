//! The learning curve: demonstration steps against steps to complete the test tasks.

use crate::tui::app::App;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Widget};

/// Fewest rows the chart is drawn in (border included).
pub const MIN_ROWS: u16 = 6;

/// The learning curve: demonstration steps against mean test steps, with the oracle line.
pub fn render_chart(app: &App, area: Rect, buf: &mut Buffer) {
    let curve: Vec<(f64, f64)> = app
        .protocol()
        .curve()
        .iter()
        .map(|c| (c.demo_steps as f64, c.eval.mean_steps))
        .collect();
    let x_max = curve.iter().map(|c| c.0).fold(10.0_f64, f64::max) * 1.1;
    let y_max = curve
        .iter()
        .map(|c| c.1)
        .fold(app.oracle() * 2.0, f64::max)
        .max(1.0)
        * 1.1;
    let oracle = [(0.0, app.oracle()), (x_max, app.oracle())];
    let datasets = vec![
        Dataset::default()
            .name("oracle")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::DarkGray))
            .data(&oracle),
        Dataset::default()
            .name(app.protocol().method().label())
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::Cyan))
            .data(&curve),
    ];
    Chart::new(datasets)
        .block(Block::bordered().title(Line::from(" Test steps vs demo steps ")))
        .x_axis(
            Axis::default()
                .bounds([0.0, x_max])
                .labels(["0".to_string(), format!("{x_max:.0}")]),
        )
        .y_axis(
            Axis::default()
                .bounds([0.0, y_max])
                .labels(["0".to_string(), format!("{y_max:.0}")]),
        )
        .render(area, buf);
}
