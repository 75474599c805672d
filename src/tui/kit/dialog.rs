//! The dialogs both screens show over their picture: the quit question and the key help.

use super::layout::centered;
use super::theme::theme;
use ratatui::buffer::Buffer;
use ratatui::crossterm::event::KeyCode;
use ratatui::layout::{HorizontalAlignment, Rect};
use ratatui::style::Stylize;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Widget, Wrap};

/// The keys of the quit question, on both screens.
pub(crate) const CONFIRM_KEYS: &str = "y save and quit · n quit without saving · Esc carry on";

/// The quit question: `question` over the keys that answer it, centred in `area`, wrapped when
/// the screen is narrower than the dialog.
pub(crate) fn render_confirm(area: Rect, buf: &mut Buffer, question: &str) {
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

/// The key help's box in `area` (at most `width` columns wide) and its lines: each key's label
/// right-aligned in one column, what it does wrapped beside it.
fn key_help_layout(area: Rect, rows: &[(&str, &str)], width: u16) -> (Rect, Vec<Line<'static>>) {
    let inner_w = width.min(area.width).saturating_sub(2);
    let widest = rows
        .iter()
        .map(|(k, _)| k.chars().count())
        .max()
        .unwrap_or(0);
    let label_w = widest.min(usize::from(inner_w / 3));
    let text_w = (usize::from(inner_w)).saturating_sub(label_w + 2).max(8) as u16;
    let mut lines = Vec::new();
    for (k, what) in rows {
        for (i, part) in super::layout::wrap(what, text_w).into_iter().enumerate() {
            let label = if i == 0 { *k } else { "" };
            lines.push(Line::from(vec![
                Span::styled(format!("{label:>label_w$}  "), theme().key),
                Span::raw(part),
            ]));
        }
    }
    let rect = centered(area, width, lines.len() as u16 + 2);
    (rect, lines)
}

/// How far the key help of `rows` can scroll in `area`: the lines that do not fit (0 when all do).
pub(crate) fn key_help_max_scroll(area: Rect, rows: &[(&str, &str)], width: u16) -> u16 {
    let (rect, lines) = key_help_layout(area, rows, width);
    (lines.len() as u16).saturating_sub(rect.height.saturating_sub(2))
}

/// The help's scroll after key `code`: ↑ ↓ a line, PgUp PgDn a page, Home End to either end,
/// at most `max`; `None` for a key that does not scroll.
pub(crate) fn scroll_key(code: KeyCode, scroll: u16, max: u16) -> Option<u16> {
    let to = match code {
        KeyCode::Up | KeyCode::Char('k') => scroll.saturating_sub(1),
        KeyCode::Down | KeyCode::Char('j') => scroll.saturating_add(1),
        KeyCode::PageUp => scroll.saturating_sub(10),
        KeyCode::PageDown | KeyCode::Char(' ') => scroll.saturating_add(10),
        KeyCode::Home => 0,
        KeyCode::End => max,
        _ => return None,
    };
    Some(to.min(max))
}

/// A centred overlay of `(keys, what they do)` rows under `title`, at most `width` columns wide:
/// the help of teach and of the editor, each from its own key table. When the rows do not all
/// fit, it shows them from row `scroll` and its title says how to scroll.
pub(crate) fn render_key_help(
    area: Rect,
    buf: &mut Buffer,
    rows: &[(&str, &str)],
    title: &str,
    width: u16,
    scroll: u16,
) {
    let (rect, lines) = key_help_layout(area, rows, width);
    let shown = rect.height.saturating_sub(2);
    let total = lines.len() as u16;
    let scroll = scroll.min(total.saturating_sub(shown));
    let title = if total > shown {
        let last = (scroll + shown).min(total);
        format!(
            "{} · ↑↓ PgUp PgDn scroll: {}-{last} of {total} ",
            title.trim_end(),
            scroll + 1
        )
    } else {
        title.to_string()
    };
    Clear.render(rect, buf);
    Paragraph::new(lines)
        .scroll((scroll, 0))
        .block(Block::bordered().title(Line::from(title)))
        .render(rect, buf);
}
