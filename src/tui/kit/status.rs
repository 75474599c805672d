//! The status bar of both screens: the latest message, wrapped onto as many rows as the bar
//! has (never cut: a message longer than every row ends in "…" only when the bar is full), and
//! the key bar, fitted to the width by leaving out keys the `?` help lists (never `? help` or
//! `q quit`).

use super::layout::wrap;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget};

/// Between two keys of the key bar.
pub(crate) const SEP: &str = " · ";

/// Whether a key-bar item is one that always stays (the help and quitting).
fn kept(item: &str) -> bool {
    item.starts_with("? ") || item.starts_with("q ") || item.starts_with("Esc ")
}

/// `hint` (items joined by [`SEP`]) fitted into `width` columns: whole when it fits, else
/// without the rightmost items that are not `? help`, `q quit` or `Esc ...` until it fits
/// (each left out is in the `?` help).
pub(crate) fn fit_key_bar(hint: &str, width: u16) -> String {
    let width = usize::from(width);
    let mut items: Vec<&str> = hint.split(SEP).collect();
    let len = |items: &[&str]| -> usize {
        items.iter().map(|i| i.chars().count()).sum::<usize>()
            + SEP.chars().count() * items.len().saturating_sub(1)
    };
    while len(&items) > width {
        match items.iter().rposition(|i| !kept(i)) {
            Some(at) => {
                items.remove(at);
            }
            None => break,
        }
    }
    let text = items.join(SEP);
    if text.chars().count() <= width {
        return text;
    }
    // Not even the kept keys fit: as much as fits, said to be cut.
    let mut out: String = text.chars().take(width.saturating_sub(1)).collect();
    out.push('…');
    out
}

/// The message's rows in a bar of `rows` message rows at `width`: its wrapped lines, the last
/// shortened with "…" only if even `rows` rows cannot hold it.
pub fn message_lines(message: &str, width: u16, rows: u16) -> Vec<String> {
    let mut lines = wrap(message, width);
    let rows = usize::from(rows.max(1));
    if lines.len() > rows {
        lines.truncate(rows);
        if let Some(last) = lines.last_mut() {
            let keep = usize::from(width).saturating_sub(1);
            *last = last.chars().take(keep).collect();
            last.push('…');
        }
    }
    lines
}

/// Draw the status bar in `area`: `message` in `style` on every row but the last, wrapped, and
/// the key bar `hint` (fitted) on the last row.
pub(crate) fn render_status(area: Rect, buf: &mut Buffer, message: &str, style: Style, hint: &str) {
    let rows = area.height.saturating_sub(1);
    let mut lines: Vec<Line> = message_lines(message, area.width, rows)
        .into_iter()
        .map(|l| Line::styled(l, style))
        .collect();
    lines.resize(usize::from(rows), Line::from(""));
    lines.push(Line::styled(
        fit_key_bar(hint, area.width),
        Style::new().add_modifier(Modifier::DIM),
    ));
    Paragraph::new(lines).render(area, buf);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_bar_fits_and_keeps_help_and_quit() {
        let hint = "arrows/WASD or drag: draw · ⌫ undo · Enter done · e expert · h heat · p policy · ? help · q quit";
        assert_eq!(fit_key_bar(hint, 200), hint);
        let at80 = fit_key_bar(hint, 80);
        assert!(at80.chars().count() <= 80, "{at80}");
        assert!(at80.ends_with("? help · q quit"), "{at80}");
        assert!(
            at80.starts_with("arrows/WASD or drag: draw · ⌫ undo"),
            "{at80}"
        );
        let narrow = fit_key_bar(hint, 20);
        assert_eq!(narrow, "? help · q quit");
        assert_eq!(fit_key_bar(hint, 5).chars().count(), 5);
    }

    #[test]
    fn a_message_wraps_and_is_shortened_only_when_the_rows_are_full() {
        let m = "The agent suggests 1 (dimmed); g marks them, Space marks one, Enter confirms.";
        assert_eq!(message_lines(m, 200, 2), vec![m.to_string()]);
        let two = message_lines(m, 40, 2);
        assert_eq!(two.len(), 2);
        assert_eq!(two.join(" "), m);
        let one = message_lines(m, 40, 1);
        assert!(
            one[0].ends_with('…') && one[0].chars().count() <= 40,
            "{one:?}"
        );
    }
}
