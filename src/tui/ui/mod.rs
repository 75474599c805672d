//! Rendering: `impl Widget for &App`, one function per panel.

pub mod chart;
pub mod geometry;
pub mod heatmap;
pub mod overlays;
pub mod status;
pub mod terrain;
pub mod training;
pub mod world;

use super::app::{App, Mode, Screen};
use geometry::view_geometry;
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::widgets::Widget;

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let Some(geom) = view_geometry(self.world(), area) else {
            overlays::render_too_small(self, area, buf);
            if self.mode() == Mode::ConfirmQuit {
                overlays::render_confirm(area, buf);
            }
            return;
        };
        status::render_title(self, geom.panes.title, buf);
        world::render_world(self, &geom, buf);
        let task_rows = match self.screen() {
            Screen::Drawing { request: Some(_) } => 9,
            _ => 7,
        };
        let [task, training, chart] = Layout::vertical([
            Constraint::Length(task_rows),
            Constraint::Length(10),
            Constraint::Min(0),
        ])
        .areas(geom.panes.side);
        training::render_task(self, task, buf);
        training::render_training(self, training, buf);
        if chart.height >= 6 {
            chart::render_chart(self, chart, buf);
        }
        status::render_status(self, geom.panes.status, buf);
        if self.mode() == Mode::Help {
            overlays::render_help(area, buf);
        }
        if self.mode() == Mode::ConfirmQuit {
            overlays::render_confirm(area, buf);
        }
    }
}
