//! The map editor's key bindings as data: one table that both the editor's key handling and its
//! help overlay read, built from the toolkit's [`crate::tui::kit::keys`] (whose module doc gives
//! the modifier rule both screens share).

use crate::tui::kit::keys::{self, code, ctrl, key};
use ratatui::crossterm::event::{KeyCode, KeyEvent};

/// What a key asks the editor for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Move the cursor up (parking: by the car's step).
    Up,
    /// Move the cursor down.
    Down,
    /// Move the cursor left.
    Left,
    /// Move the cursor right.
    Right,
    /// Turn the parking cursor a quarter turn anticlockwise.
    TurnLeft,
    /// Turn the parking cursor a quarter turn clockwise.
    TurnRight,
    /// Paint the brush at the cursor.
    Paint,
    /// Pick brush `n`: 0 wall, 1 free, 2 + k the map's terrain class k.
    Brush(u8),
    /// Pick the next brush (after the last class, the wall again): reaches every class.
    NextBrush,
    /// Pick the previous brush.
    PrevBrush,
    /// Put the start `S` at the cursor.
    Start,
    /// Put the goal `G` at the cursor.
    Goal,
    /// Toggle a star (critical subgoal) at the cursor.
    Star,
    /// Toggle a test start at the cursor.
    TestStart,
    /// Toggle a training start at the cursor.
    TrainStart,
    /// Add a terrain class (a prompt for `CHAR COST [NAME]`).
    AddClass,
    /// Change the cost of the brush's terrain class (a prompt).
    ClassCost,
    /// Remove the brush's terrain class (only when no cell uses it).
    RemoveClass,
    /// Resize the grid at its right and bottom edges (a prompt for `COLSxROWS`).
    Resize,
    /// Undo the last change.
    Undo,
    /// Edit the map's name.
    Name,
    /// Edit the map's description.
    Description,
    /// Rename the brush's terrain class (a prompt).
    RenameClass,
    /// Write the map file (only a map that loads).
    Save,
    /// Save if needed, then teach on the map.
    Teach,
    /// Open the help.
    Help,
    /// Quit (asks when there are unsaved changes).
    Quit,
}

/// A group of keys and the help's lines for them.
pub type Binding = keys::Binding<Action>;

/// Every key of the editor, in the help's order.
pub const KEYS: &[Binding] = &[
    Binding {
        label: "arrows / hjkl",
        help: &["move the cursor (parking: by the car's step)"],
        keys: &[
            (code(KeyCode::Up), Action::Up),
            (key('k'), Action::Up),
            (code(KeyCode::Down), Action::Down),
            (key('j'), Action::Down),
            (code(KeyCode::Left), Action::Left),
            (key('h'), Action::Left),
            (code(KeyCode::Right), Action::Right),
            (key('l'), Action::Right),
        ],
    },
    Binding {
        label: "Space / Enter",
        help: &["paint the brush at the cursor"],
        keys: &[
            (key(' '), Action::Paint),
            (code(KeyCode::Enter), Action::Paint),
        ],
    },
    Binding {
        label: "mouse",
        help: &["click or drag: paint cells (grid) / move the cursor car (parking)"],
        keys: &[],
    },
    Binding {
        label: "1 or #",
        help: &["brush: wall"],
        keys: &[(key('1'), Action::Brush(0)), (key('#'), Action::Brush(0))],
    },
    Binding {
        label: "2 or .",
        help: &["brush: free (plain) cell"],
        keys: &[(key('2'), Action::Brush(1)), (key('.'), Action::Brush(1))],
    },
    Binding {
        label: "3-9",
        help: &["brush: the map's terrain classes in order (or a class's own character)"],
        keys: &[
            (key('3'), Action::Brush(2)),
            (key('4'), Action::Brush(3)),
            (key('5'), Action::Brush(4)),
            (key('6'), Action::Brush(5)),
            (key('7'), Action::Brush(6)),
            (key('8'), Action::Brush(7)),
            (key('9'), Action::Brush(8)),
        ],
    },
    Binding {
        label: "Tab / S-Tab",
        help: &["brush: the next / previous one (S-Tab: Shift-Tab), through every class"],
        keys: &[
            (code(KeyCode::Tab), Action::NextBrush),
            (code(KeyCode::BackTab), Action::PrevBrush),
        ],
    },
    Binding {
        label: "+",
        help: &["add a terrain class: type CHAR COST [NAME], e.g. ~ 20 river"],
        keys: &[(key('+'), Action::AddClass)],
    },
    Binding {
        label: "c / r / -",
        help: &["the brush's class: its cost / rename it / remove it if unused"],
        keys: &[
            (key('c'), Action::ClassCost),
            (key('r'), Action::RenameClass),
            (key('-'), Action::RemoveClass),
        ],
    },
    Binding {
        label: "R",
        help: &["resize: type COLSxROWS (cells come and go at right and bottom)"],
        keys: &[(key('R'), Action::Resize)],
    },
    Binding {
        label: "S / G",
        help: &["put the start / the goal at the cursor"],
        keys: &[(key('S'), Action::Start), (key('G'), Action::Goal)],
    },
    Binding {
        label: "*",
        help: &["star (critical subgoal) at the cursor: on / off"],
        keys: &[(key('*'), Action::Star)],
    },
    Binding {
        label: "T",
        help: &["test start at the cursor: on / off"],
        keys: &[(key('T'), Action::TestStart)],
    },
    Binding {
        label: "D",
        help: &["training (demonstration) start at the cursor: on / off"],
        keys: &[(key('D'), Action::TrainStart)],
    },
    Binding {
        label: "[ / ]",
        help: &["turn the cursor car left / right (parking)"],
        keys: &[(key('['), Action::TurnLeft), (key(']'), Action::TurnRight)],
    },
    Binding {
        label: "u",
        help: &["undo the last change (a drag stroke is one)"],
        keys: &[(key('u'), Action::Undo)],
    },
    Binding {
        label: "n / N",
        help: &["edit the map's name / its description"],
        keys: &[(key('n'), Action::Name), (key('N'), Action::Description)],
    },
    Binding {
        label: "Ctrl-S",
        help: &["save (only a map that loads is written)"],
        keys: &[(ctrl('s'), Action::Save)],
    },
    Binding {
        label: "t",
        help: &["teach on this map (saves first)"],
        keys: &[(key('t'), Action::Teach)],
    },
    Binding {
        label: "?",
        help: &["this help"],
        keys: &[(key('?'), Action::Help)],
    },
    Binding {
        label: "q / Ctrl-C",
        help: &["quit (asks when there are unsaved changes)"],
        keys: &[(key('q'), Action::Quit), (ctrl('c'), Action::Quit)],
    },
];

/// The widest the help overlay is drawn.
pub(crate) const HELP_WIDTH: u16 = 90;

/// The help's rows: (keys, what they do).
pub fn help_rows() -> impl Iterator<Item = (&'static str, &'static str)> {
    keys::help_rows(KEYS)
}

/// The action key `k` means (the toolkit's modifier rule: Ctrl and Alt exactly, Shift carried
/// by the character).
pub(crate) fn action_for(k: &KeyEvent) -> Option<Action> {
    keys::action_for(KEYS, k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::kit::keys::Key;
    use ratatui::crossterm::event::KeyModifiers;

    #[test]
    fn every_key_means_its_own_action_and_keys_are_not_shared() {
        let mut seen: Vec<Key> = Vec::new();
        for b in KEYS {
            for &(key, action) in b.keys {
                assert_eq!(action_for(&key.event()), Some(action));
                assert!(!seen.contains(&key), "{key:?} is bound twice");
                seen.push(key);
            }
        }
        let shifted = KeyEvent::new(KeyCode::Char('S'), KeyModifiers::SHIFT);
        assert_eq!(action_for(&shifted), Some(Action::Start));
        assert_eq!(action_for(&KeyEvent::from(KeyCode::Char('z'))), None);
    }
}
