//! The help overlay, the quit question and the too-small message.

use super::geometry::min_size;
use crate::tui::app::keys::help_rows;
use crate::tui::app::App;
use ratatui::buffer::Buffer;
use ratatui::layout::{HorizontalAlignment, Rect};
use ratatui::style::{Color, Style, Stylize};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Widget, Wrap};

/// A rectangle of `w` x `h` centred in `area` (clipped).
pub fn centered(area: Rect, w: u16, h: u16) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    Rect::new(
        area.x + (area.width - w) / 2,
        area.y + (area.height - h) / 2,
        w,
        h,
    )
}

/// The help overlay: the rows of the key table ([`crate::tui::app::keys::KEYS`]).
pub fn render_help(area: Rect, buf: &mut Buffer) {
    let lines: Vec<Line> = help_rows()
        .map(|(k, what)| {
            Line::from(vec![
                Span::styled(format!("{k:>14}  "), Style::new().bold().fg(Color::Cyan)),
                Span::raw(what),
            ])
        })
        .collect();
    let rect = centered(area, 84, lines.len() as u16 + 2);
    Clear.render(rect, buf);
    Paragraph::new(lines)
        .block(Block::bordered().title(Line::from(" Keys (? closes) ")))
        .render(rect, buf);
}

/// The quit question.
pub fn render_confirm(area: Rect, buf: &mut Buffer) {
    let rect = centered(area, 44, 4);
    Clear.render(rect, buf);
    Paragraph::new(vec![
        Line::from("Save the session before quitting?"),
        Line::from("y yes · n no · Esc carry on".bold()),
    ])
    .alignment(HorizontalAlignment::Center)
    .block(Block::bordered().title(Line::from(" Quit ")))
    .render(rect, buf);
}

/// Shown instead of the picture when the terminal cannot hold the map.
pub fn render_too_small(app: &App, area: Rect, buf: &mut Buffer) {
    let (w, h) = min_size(app.world());
    let text = vec![
        Line::from("Terminal too small".bold()),
        Line::from(format!(
            "{} needs at least {w} x {h}; this one is {} x {}.",
            app.world().name,
            area.width,
            area.height
        )),
        Line::from("Enlarge the window (or use a smaller font)."),
        Line::from("q quits"),
    ];
    Paragraph::new(text)
        .wrap(Wrap { trim: true })
        .alignment(HorizontalAlignment::Center)
        .render(area, buf);
}
