//! The dialogs both screens show over their picture: the quit question and the key help.

use super::layout::centered;
use super::theme::theme;
use ratatui::buffer::Buffer;
use ratatui::layout::{HorizontalAlignment, Rect};
use ratatui::style::Stylize;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Widget, Wrap};

/// The keys of the quit question, on both screens.
pub const CONFIRM_KEYS: &str = "y save and quit · n quit without saving · Esc carry on";

/// The quit question: `question` over the keys that answer it, centred in `area`, wrapped when
/// the screen is narrower than the dialog.
pub fn render_confirm(area: Rect, buf: &mut Buffer, question: &str) {
    let inner_w = question.chars().count().max(CONFIRM_KEYS.chars().count()) as u16;
    let w = (inner_w + 4).min(area.width);
    let lines = vec![
        Line::from(question.to_string()),
        Line::from(CONFIRM_KEYS.bold()),
    ];
    let h = lines.len() as u16 + 2;
    let text_w = w.saturating_sub(2);
    let rows: u16 = [question, CONFIRM_KEYS]
        .iter()
        .map(|t| super::layout::wrap(t, text_w).len() as u16)
        .sum();
    let rect = centered(area, w, h.max(rows + 2));
    Clear.render(rect, buf);
    Paragraph::new(lines)
        .wrap(Wrap { trim: true })
        .alignment(HorizontalAlignment::Center)
        .block(Block::bordered().title(Line::from(" Quit ")))
        .render(rect, buf);
}

/// A centred overlay of `(keys, what they do)` rows under `title`, `width` columns wide: the help
/// of teach and of the editor, each from its own key table.
pub fn render_key_help<'a>(
    area: Rect,
    buf: &mut Buffer,
    rows: impl Iterator<Item = (&'a str, &'a str)>,
    title: &str,
    width: u16,
) {
    let lines: Vec<Line> = rows
        .map(|(k, what)| {
            Line::from(vec![
                Span::styled(format!("{k:>14}  "), theme().key),
                Span::raw(what),
            ])
        })
        .collect();
    let rect = centered(area, width, lines.len() as u16 + 2);
    Clear.render(rect, buf);
    Paragraph::new(lines)
        .block(Block::bordered().title(Line::from(title.to_string())))
        .render(rect, buf);
}
