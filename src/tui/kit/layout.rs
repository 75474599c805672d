//! The rows every screen shares and text wrapping, as plain maths: a model may use these to
//! know where things are without reading the view.

use ratatui::layout::Rect;

/// Rows of the title bar.
pub(crate) const TITLE_ROWS: u16 = 1;
/// Rows of the key bar at the bottom.
pub(crate) const KEY_BAR_ROWS: u16 = 1;
/// Rows the status message is given at least (it may take more when it needs them).
pub(crate) const MESSAGE_ROWS: u16 = 2;
/// Rows of the status bar at least: the message's and the key bar's.
pub(crate) const STATUS_ROWS: u16 = MESSAGE_ROWS + KEY_BAR_ROWS;

/// `text` wrapped at word boundaries into lines of at most `width` columns (a word longer than
/// a line is split); never empty, and every character of `text` is on some line. A word that is
/// one sign (not a letter or digit) does not end a line that has other words: it goes down with
/// the word after it, so a key stays with what it does ("? for keys", not "?" then "for keys").
pub(crate) fn wrap(text: &str, width: u16) -> Vec<String> {
    let width = usize::from(width.max(1));
    let mut lines = Vec::new();
    for para in text.split('\n') {
        let mut line = String::new();
        let mut len = 0usize;
        // Whether the line's last word is one sign.
        let mut sign = false;
        for word in para.split(' ') {
            let mut word: Vec<char> = word.chars().collect();
            let gap = usize::from(len > 0);
            if len + gap + word.len() <= width {
                if gap == 1 {
                    line.push(' ');
                }
                line.extend(word.iter());
                len += gap + word.len();
                sign = is_sign(&word);
                continue;
            }
            let mut carry = None;
            if len > 0 {
                if sign && len > 2 && word.len() + 2 <= width {
                    carry = line.pop();
                    line.pop();
                }
                lines.push(std::mem::take(&mut line));
            }
            if let Some(c) = carry {
                word.splice(0..0, [c, ' ']);
            }
            while word.len() > width {
                let rest = word.split_off(width);
                lines.push(word.into_iter().collect());
                word = rest;
            }
            len = word.len();
            sign = is_sign(&word);
            line = word.into_iter().collect();
        }
        lines.push(line);
    }
    lines
}

/// Whether `word` is one sign, such as the key `?` (not a letter or a digit).
fn is_sign(word: &[char]) -> bool {
    matches!(word, [c] if !c.is_alphanumeric())
}

/// Rows of the status bar for `message` at `width` columns: the message's wrapped lines (at
/// least [`MESSAGE_ROWS`]) and the key bar, but at most `most` (and at least [`STATUS_ROWS`]).
pub(crate) fn status_rows(message: &str, width: u16, most: u16) -> u16 {
    let need = u16::try_from(wrap(message, width).len()).unwrap_or(u16::MAX);
    need.max(MESSAGE_ROWS)
        .saturating_add(KEY_BAR_ROWS)
        .min(most)
        .max(STATUS_ROWS)
}

/// A rectangle of `w` x `h` centred in `area` (clipped to it).
pub(crate) fn centered(area: Rect, w: u16, h: u16) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    Rect::new(
        area.x + (area.width - w) / 2,
        area.y + (area.height - h) / 2,
        w,
        h,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_keeps_every_word_and_fits_the_width() {
        let text = "The agent suggests 1 (dimmed ☆); press g to mark them all, or Space to pick.";
        for w in [1u16, 5, 12, 30, 80, 200] {
            let lines = wrap(text, w);
            assert!(
                lines.iter().all(|l| l.chars().count() <= usize::from(w)),
                "{w}: {lines:?}"
            );
            let joined: String = lines.concat().split_whitespace().collect();
            let want: String = text.split_whitespace().collect();
            assert_eq!(joined, want, "{w}");
        }
        assert_eq!(wrap("", 10), vec![String::new()]);
        assert_eq!(wrap("ab cd", 5), vec!["ab cd"]);
        assert_eq!(wrap("ab cd", 4), vec!["ab", "cd"]);
        // A one-character word goes down with the next rather than end a line.
        assert_eq!(
            wrap("Opened it; press ? for keys.", 19),
            vec!["Opened it; press", "? for keys."]
        );
        assert_eq!(wrap("go ? help", 6), vec!["go", "? help"]);
        assert_eq!(wrap("go ? help", 4), vec!["go ?", "help"]);
        assert_eq!(wrap("? help", 4), vec!["?", "help"]);
        assert_eq!(
            wrap("to star 1 (10, 7).", 10),
            vec!["to star 1", "(10, 7)."]
        );
        for w in 1..40u16 {
            let text = "Opened maps/terrain16.ron; press ? for keys.";
            let lines = wrap(text, w);
            if w >= 6 {
                assert!(
                    lines.iter().all(|l| !l.ends_with(" ?") && l != "?"),
                    "{w}: {lines:?}"
                );
            }
            let joined: String = lines.concat().split_whitespace().collect();
            assert_eq!(joined, text.split_whitespace().collect::<String>(), "{w}");
        }
        assert_eq!(status_rows("short", 80, 10), STATUS_ROWS);
        assert_eq!(status_rows(&"word ".repeat(60), 80, 10), 5);
        assert_eq!(status_rows(&"word ".repeat(60), 80, 4), 4);
    }
}
