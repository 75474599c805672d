//! Rendering: `impl Widget for &App`, one function per panel.

pub mod geometry;
pub mod heatmap;
pub mod panels;
pub mod world;

use super::app::{App, Screen};
use geometry::view_geometry;
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::widgets::Widget;

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let Some(geom) = view_geometry(self.world(), area) else {
            panels::render_too_small(self, area, buf);
            return;
        };
        panels::render_title(self, geom.panes.title, buf);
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
        panels::render_task(self, task, buf);
        panels::render_training(self, training, buf);
        if chart.height >= 6 {
            panels::render_chart(self, chart, buf);
        }
        panels::render_status(self, geom.panes.status, buf);
        if self.help_open() {
            panels::render_help(area, buf);
        }
        if self.confirming_quit() {
            panels::render_confirm(area, buf);
        }
    }
}
