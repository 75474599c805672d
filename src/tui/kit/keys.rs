//! Key bindings as data: a table of [`Binding`]s that a screen's key handling and its help
//! overlay both read, so the help cannot drift from the keys (as gitui's `KeysList` does).
//!
//! **The modifier rule**, the same on every screen: a key press means a table key when its code
//! is the key's and its modifiers are exactly the key's (Ctrl, Alt or none), where Shift does
//! not count on a character or on Shift-Tab (the character already carries it: `?`, `S`, `#`).
//! So Ctrl-C is not `c`, Alt-q is not `q`, Ctrl-S is not `s`, and a shifted `?` is `?`.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// One key: a code and the modifiers that must be held with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    /// The key's code.
    pub code: KeyCode,
    /// Ctrl and Alt as they must be held (Shift is never listed: see the module doc).
    pub mods: KeyModifiers,
}

impl Key {
    /// The key press this key is.
    pub fn event(self) -> KeyEvent {
        KeyEvent::new(self.code, self.mods)
    }

    /// Whether the key press `k` is this key, by the module's modifier rule.
    pub fn matches(self, k: &KeyEvent) -> bool {
        let mut held =
            k.modifiers & (KeyModifiers::CONTROL | KeyModifiers::ALT | KeyModifiers::SHIFT);
        if matches!(k.code, KeyCode::Char(_) | KeyCode::BackTab) {
            held.remove(KeyModifiers::SHIFT);
        }
        self.code == k.code && held == self.mods
    }
}

/// The plain key `c`.
pub const fn key(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        mods: KeyModifiers::NONE,
    }
}

/// The plain key `code` (arrows, Enter, ...).
pub const fn code(code: KeyCode) -> Key {
    Key {
        code,
        mods: KeyModifiers::NONE,
    }
}

/// Ctrl held with `c`.
pub const fn ctrl(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        mods: KeyModifiers::CONTROL,
    }
}

/// A group of keys, how the help names them and the help's lines for them.
#[derive(Debug, Clone, Copy)]
pub struct Binding<A: 'static> {
    /// How the help names the keys.
    pub label: &'static str,
    /// The help's lines (the first beside the label); every binding has at least one.
    pub help: &'static [&'static str],
    /// Each key and its action (none: a mouse gesture or a rule the help explains).
    pub keys: &'static [(Key, A)],
}

/// The action the key press `k` means in `table` (see the module doc for the modifier rule).
pub(crate) fn action_for<A: Copy>(table: &[Binding<A>], k: &KeyEvent) -> Option<A> {
    table
        .iter()
        .flat_map(|b| b.keys.iter())
        .find(|(key, _)| key.matches(k))
        .map(|&(_, action)| action)
}

/// The help's rows of `table`: each binding's label beside its first line, then its further
/// lines with a blank label.
pub fn help_rows<A>(
    table: &'static [Binding<A>],
) -> impl Iterator<Item = (&'static str, &'static str)> {
    table.iter().flat_map(|b| {
        b.help
            .iter()
            .enumerate()
            .map(move |(i, line)| (if i == 0 { b.label } else { "" }, *line))
    })
}

/// What is wrong with `table`, if anything: a binding without help, or a key bound twice (the
/// first would shadow the second).
pub fn table_problems<A>(table: &[Binding<A>]) -> Vec<String> {
    let mut out = Vec::new();
    let mut seen: Vec<Key> = Vec::new();
    for b in table {
        if b.help.is_empty() {
            out.push(format!("{} has no help line", b.label));
        }
        for (k, _) in b.keys {
            if seen.contains(k) {
                out.push(format!("{k:?} ({}) is bound twice", b.label));
            }
            seen.push(*k);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum A {
        Quit,
        QuitNow,
        Start,
        Help,
        Prev,
    }

    const TABLE: &[Binding<A>] = &[
        Binding {
            label: "q",
            help: &["quit"],
            keys: &[(key('q'), A::Quit)],
        },
        Binding {
            label: "Ctrl-C",
            help: &["quit at once"],
            keys: &[(ctrl('c'), A::QuitNow)],
        },
        Binding {
            label: "S",
            help: &["start"],
            keys: &[(key('S'), A::Start)],
        },
        Binding {
            label: "?",
            help: &["help"],
            keys: &[(key('?'), A::Help)],
        },
        Binding {
            label: "S-Tab",
            help: &["back"],
            keys: &[(code(KeyCode::BackTab), A::Prev)],
        },
    ];

    fn ev(c: KeyCode, m: KeyModifiers) -> KeyEvent {
        KeyEvent::new(c, m)
    }

    #[test]
    fn ctrl_and_alt_match_exactly_and_shift_is_carried_by_the_char() {
        let find = |k| action_for(TABLE, &k);
        assert_eq!(
            find(ev(KeyCode::Char('q'), KeyModifiers::NONE)),
            Some(A::Quit)
        );
        assert_eq!(find(ev(KeyCode::Char('q'), KeyModifiers::CONTROL)), None);
        assert_eq!(find(ev(KeyCode::Char('q'), KeyModifiers::ALT)), None);
        assert_eq!(
            find(ev(KeyCode::Char('c'), KeyModifiers::CONTROL)),
            Some(A::QuitNow)
        );
        assert_eq!(find(ev(KeyCode::Char('c'), KeyModifiers::NONE)), None);
        let ctrl_alt = KeyModifiers::CONTROL | KeyModifiers::ALT;
        assert_eq!(find(ev(KeyCode::Char('c'), ctrl_alt)), None);
        assert_eq!(
            find(ev(KeyCode::Char('S'), KeyModifiers::SHIFT)),
            Some(A::Start)
        );
        assert_eq!(
            find(ev(KeyCode::Char('S'), KeyModifiers::NONE)),
            Some(A::Start)
        );
        assert_eq!(
            find(ev(KeyCode::Char('?'), KeyModifiers::SHIFT)),
            Some(A::Help)
        );
        assert_eq!(
            find(ev(KeyCode::BackTab, KeyModifiers::SHIFT)),
            Some(A::Prev)
        );
        assert_eq!(table_problems(TABLE), Vec::<String>::new());
        let rows: Vec<_> = help_rows(TABLE).collect();
        assert_eq!(rows.len(), TABLE.len());
    }
}
