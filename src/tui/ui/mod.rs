//! Rendering: `impl Widget for &App`, one function per panel.

pub mod chart;
pub mod heatmap;
pub(crate) mod overlays;
mod parking;
mod shown;
pub mod status;
pub mod training;
pub mod world;

use super::app::{App, Mode, Screen};
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::widgets::Widget;

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let Some(geom) = self.geometry_in(area) else {
            overlays::render_too_small(self, area, buf);
            if self.mode() == Mode::ConfirmQuit {
                overlays::render_confirm(area, buf);
            }
            return;
        };
        status::render_title(self, geom.panes.title, buf);
        world::render_world(self, &geom, buf);
        render_panels(self, geom.panes.side, geom.panes.below, buf);
        status::render_status(self, geom.panes.status, buf);
        if self.screen() == Screen::Done && !self.view().summary_hidden {
            overlays::render_summary(self, area, buf);
        }
        if self.mode() == Mode::Help {
            overlays::render_help(self, area, buf);
        }
        if self.mode() == Mode::ConfirmQuit {
            overlays::render_confirm(area, buf);
        }
    }
}

/// The task, training and chart panels: stacked beside the world at the rows their content
/// needs (the chart takes the rest), or side by side below it.
fn render_panels(app: &App, area: Rect, below: bool, buf: &mut Buffer) {
    if below {
        let [task, training, chart] = Layout::horizontal([
            Constraint::Ratio(1, 3),
            Constraint::Ratio(1, 3),
            Constraint::Ratio(1, 3),
        ])
        .areas(area);
        training::render_task(app, task, buf);
        training::render_training(app, training, buf);
        chart::render_chart(app, chart, buf);
        return;
    }
    let task_h = training::task_rows(app, area.width).min(area.height);
    // The training panel gives up rows (its oldest tries) before the chart goes: at least its
    // gauge and two lines.
    let rest = area.height - task_h;
    let want = training::training_rows(app, area.width).max(4);
    let train_h = if rest >= want + chart::MIN_ROWS {
        want
    } else {
        rest.saturating_sub(chart::MIN_ROWS).max(4).min(want)
    };
    let [task, training, chart] = Layout::vertical([
        Constraint::Length(task_h),
        Constraint::Length(train_h),
        Constraint::Min(0),
    ])
    .areas(area);
    training::render_task(app, task, buf);
    if chart.height >= chart::MIN_ROWS {
        training::render_training(app, training, buf);
        chart::render_chart(app, chart, buf);
    } else {
        // No room for a chart: the training panel keeps the rows.
        let rest = Rect::new(
            training.x,
            training.y,
            training.width,
            training.height + chart.height,
        );
        training::render_training(app, rest, buf);
    }
}
