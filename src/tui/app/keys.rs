//! The teaching screen's key bindings as data: one table that both [`App`]'s key handling and
//! the help overlay read, built from the toolkit's [`crate::tui::kit::keys`] (whose module doc
//! gives the modifier rule both screens share).

use super::{App, Effect, Mode, Screen};
use crate::tui::kit::dialog::{key_help_max_scroll, scroll_key};
use crate::tui::kit::keys::{self, code, ctrl, key};
use crate::world::grid::Dir;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind};

/// What a key asks for; what it does may depend on the screen (Enter gives a demonstration or
/// confirms the stars).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// A step of the demonstration, or a move of the marking cursor.
    Move(Dir),
    /// Undo the last step drawn.
    Undo,
    /// Clear the demonstration being drawn.
    Clear,
    /// Give the demonstration, or confirm the stars.
    Confirm,
    /// Toggle a star at the cursor.
    Star,
    /// Let the automated expert answer.
    Expert,
    /// Mark every star the agent suggests.
    AcceptSuggested,
    /// Reward heatmap on / off.
    Heatmap,
    /// Policy overlay on / off.
    Policy,
    /// Skip the rollout animation.
    SkipAnimation,
    /// Stop the training round early.
    CancelRound,
    /// Retry training after an error.
    Retry,
    /// Open the help.
    Help,
    /// Ask whether to save, then quit.
    Quit,
    /// Quit at once (autosaving).
    QuitNow,
    /// Save now (or after the running round).
    Save,
    /// Test starts on / off.
    TestStarts,
    /// The next test rollout of the latest evaluation.
    NextTest,
    /// Finish now (offered when a round asks for nothing).
    Finish,
    /// Teach on from a start the person picks (offered when the agent stops asking too early).
    More,
}

/// A row group of the help and the keys it describes.
pub type Binding = keys::Binding<Action>;

/// A binding of one key with a one-line help.
macro_rules! one {
    ($label:expr, $help:expr, $key:expr, $action:expr) => {
        Binding {
            label: $label,
            help: &[$help],
            keys: &[($key, $action)],
        }
    };
}

/// Every key of the teaching screen, in the help's order.
pub const KEYS: &[Binding] = &[
    Binding {
        label: "arrows / WASD",
        help: &[
            "draw a step (grid: up, down, left, right)",
            "parking: ↑ w forward, ↓ s back, ← a turn left, → d turn right",
        ],
        keys: &[
            (code(KeyCode::Up), Action::Move(Dir::Up)),
            (key('w'), Action::Move(Dir::Up)),
            (code(KeyCode::Down), Action::Move(Dir::Down)),
            (key('s'), Action::Move(Dir::Down)),
            (code(KeyCode::Left), Action::Move(Dir::Left)),
            (key('a'), Action::Move(Dir::Left)),
            (code(KeyCode::Right), Action::Move(Dir::Right)),
            (key('d'), Action::Move(Dir::Right)),
        ],
    },
    Binding {
        label: "mouse drag / click",
        help: &[
            "draw across cells (grid); gaps are filled",
            "parking: a click drives the car there (⌫ undoes the drive)",
        ],
        keys: &[],
    },
    one!(
        "Backspace",
        "undo the last step",
        code(KeyCode::Backspace),
        Action::Undo
    ),
    one!(
        "Esc",
        "clear the demonstration being drawn / hide the summary",
        code(KeyCode::Esc),
        Action::Clear
    ),
    one!(
        "Enter",
        "give the demonstration / confirm the stars",
        code(KeyCode::Enter),
        Action::Confirm
    ),
    one!(
        "Space / click",
        "toggle a star at the cursor (marking)",
        key(' '),
        Action::Star
    ),
    Binding {
        label: "e",
        help: &[
            "let the automated expert answer: draw the first demonstration,",
            "a request's piece or one from m's start; or mark the map's stars",
        ],
        keys: &[(key('e'), Action::Expert)],
    },
    one!(
        "g",
        "mark the agent's suggested stars (marking)",
        key('g'),
        Action::AcceptSuggested
    ),
    one!("h", "reward heatmap on / off", key('h'), Action::Heatmap),
    one!(
        "p",
        "policy arrows (grid) / latest rollout (parking)",
        key('p'),
        Action::Policy
    ),
    one!(
        "t",
        "test starts on / off (grey; the chart's figures come from them)",
        key('t'),
        Action::TestStarts
    ),
    one!(
        "n",
        "next test rollout of the latest round (after the last: none)",
        key('n'),
        Action::NextTest
    ),
    one!(
        "f",
        "finish now (offered when a round asks for nothing)",
        key('f'),
        Action::Finish
    ),
    one!(
        "m",
        "teach more from a start you pick (when asking stopped early)",
        key('m'),
        Action::More
    ),
    one!(
        "Tab",
        "skip the agent's rollout animation",
        code(KeyCode::Tab),
        Action::SkipAnimation
    ),
    one!(
        "c",
        "stop the training round early",
        key('c'),
        Action::CancelRound
    ),
    one!(
        "r",
        "retry training after an error",
        key('r'),
        Action::Retry
    ),
    one!("?", "this help", key('?'), Action::Help),
    one!("q", "quit (asks whether to save)", key('q'), Action::Quit),
    one!("Ctrl-C", "quit at once", ctrl('c'), Action::QuitNow),
    one!(
        "Ctrl-S",
        "save now (after the running round)",
        ctrl('s'),
        Action::Save
    ),
];

/// The widest the help overlay is drawn.
pub(crate) const HELP_WIDTH: u16 = 88;

/// The help's rows: each binding's label beside its first line, then its further lines.
pub fn help_rows() -> impl Iterator<Item = (&'static str, &'static str)> {
    keys::help_rows(KEYS)
}

/// The action key `k` means (the toolkit's modifier rule: Ctrl and Alt exactly, Shift carried
/// by the character).
pub(crate) fn action_for(k: &KeyEvent) -> Option<Action> {
    keys::action_for(KEYS, k)
}

impl App {
    /// A key press: the open overlay's keys first, then the table's.
    pub(super) fn on_key(&mut self, k: KeyEvent, cmds: &mut Vec<Effect>) {
        if k.kind == KeyEventKind::Release {
            return;
        }
        let action = action_for(&k);
        match action {
            Some(Action::QuitNow) => return self.quit_and_save(cmds),
            Some(Action::Save) => return self.save(cmds),
            _ => {}
        }
        match self.mode {
            Mode::ConfirmQuit => return self.confirm_key(k.code, cmds),
            Mode::Help => {
                let rows: Vec<_> = help_rows().collect();
                let max = key_help_max_scroll(self.view.size, &rows, HELP_WIDTH);
                if let Some(s) = scroll_key(k.code, self.view.help_scroll, max) {
                    return self.view.help_scroll = s;
                }
                if matches!(
                    k.code,
                    KeyCode::Char('?') | KeyCode::Esc | KeyCode::Char('q')
                ) {
                    self.mode = Mode::Normal;
                }
                return;
            }
            Mode::Normal | Mode::Quit => {}
        }
        if let Some(action) = action {
            self.act(action, cmds);
        }
    }

    /// The quit question's keys: y saves, n does not, Esc or c carries on.
    fn confirm_key(&mut self, code: KeyCode, cmds: &mut Vec<Effect>) {
        match code {
            KeyCode::Char('y' | 'Y' | 'n' | 'N') => {
                self.mode = Mode::Quit;
                cmds.push(Effect::CancelTraining);
                if matches!(code, KeyCode::Char('y' | 'Y')) {
                    cmds.push(Effect::Save);
                }
                cmds.push(Effect::Quit);
            }
            KeyCode::Esc | KeyCode::Char('c') => {
                self.mode = Mode::Normal;
                self.status.message = "Carry on.".into();
            }
            _ => {}
        }
    }

    fn save(&mut self, cmds: &mut Vec<Effect>) {
        self.status.message = if self.training.running {
            "Saving after this training round...".into()
        } else {
            "Saving...".into()
        };
        cmds.push(Effect::Save);
    }

    /// Do `action` on the current screen (a key that means nothing there is ignored).
    fn act(&mut self, action: Action, cmds: &mut Vec<Effect>) {
        match action {
            Action::Help => {
                self.view.help_scroll = 0;
                return self.mode = Mode::Help;
            }
            Action::Quit => return self.mode = Mode::ConfirmQuit,
            Action::Heatmap => return self.toggle_heatmap(),
            Action::Policy => return self.toggle_policy(),
            Action::SkipAnimation => return self.view.anim = usize::MAX,
            Action::TestStarts => return self.toggle_test_starts(),
            Action::NextTest => return self.next_test_rollout(),
            Action::Finish => return self.finish(cmds),
            Action::More if self.more.is_none() => return self.teach_more(cmds),
            _ => {}
        }
        let screen = self.screen();
        if self.watch.auto && matches!(screen, Screen::Drawing { .. } | Screen::Marking) {
            if let Some(why) = super::watch_refusal(action) {
                return self.status.message = why.into();
            }
        }
        match screen {
            Screen::PickStart => match action {
                Action::Move(d) => self.move_cursor(d),
                Action::Confirm => self.pick_start(),
                Action::Clear => self.cancel_more(),
                _ => {}
            },
            Screen::Drawing { .. } => self.drawing_action(action),
            Screen::Marking => self.marking_action(action),
            Screen::Training => match action {
                Action::CancelRound if self.training.running => {
                    cmds.push(Effect::CancelTraining);
                    self.status.message = "Stopping this round after the current iteration.".into();
                }
                Action::Retry if self.status.error.is_some() => {
                    self.status.error = None;
                    self.status.message = "Retrying the training round.".into();
                }
                _ => {}
            },
            Screen::Done => {
                if action == Action::Clear {
                    self.view.summary_hidden = !self.view.summary_hidden;
                }
            }
        }
    }

    fn toggle_heatmap(&mut self) {
        self.view.heatmap = !self.view.heatmap;
        self.status.message = if self.learned.reward.is_none() {
            "No reward yet: the heatmap appears once the net is built.".into()
        } else if self.view.heatmap {
            "Heatmap of the learned reward: on (bright = high reward).".into()
        } else {
            "Heatmap: off.".into()
        };
    }

    fn toggle_policy(&mut self) {
        self.view.policy = !self.view.policy;
        self.status.message = if self.learned.plan.is_none() {
            "No policy yet: it appears after the first training round.".into()
        } else if self.view.policy {
            "Policy overlay: on (arrows = the agent's most likely move).".into()
        } else {
            "Policy overlay: off.".into()
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_in_the_table_means_its_own_action() {
        for b in KEYS {
            for &(key, action) in b.keys {
                assert_eq!(
                    action_for(&key.event()),
                    Some(action),
                    "{} {key:?}",
                    b.label
                );
            }
        }
        assert_eq!(action_for(&KeyEvent::from(KeyCode::Char('z'))), None);
    }

    #[test]
    fn ctrl_chords_match_exactly_and_shifted_chars_match() {
        use ratatui::crossterm::event::KeyModifiers;
        let shifted = KeyEvent::new(KeyCode::Char('?'), KeyModifiers::SHIFT);
        assert_eq!(action_for(&shifted), Some(Action::Help));
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(action_for(&ctrl_c), Some(Action::QuitNow));
        let plain_c = KeyEvent::from(KeyCode::Char('c'));
        assert_eq!(action_for(&plain_c), Some(Action::CancelRound));
        // Ctrl with a key the table has only plain is not that key (it used to be).
        let ctrl_q = KeyEvent::new(KeyCode::Char('q'), KeyModifiers::CONTROL);
        assert_eq!(action_for(&ctrl_q), None);
        let alt_h = KeyEvent::new(KeyCode::Char('h'), KeyModifiers::ALT);
        assert_eq!(action_for(&alt_h), None);
    }

    #[test]
    fn every_binding_has_help_and_no_key_is_bound_twice() {
        assert_eq!(keys::table_problems(KEYS), Vec::<String>::new());
    }

    #[test]
    fn help_rows_list_every_described_binding_once() {
        let rows: Vec<_> = help_rows().collect();
        let lines: usize = KEYS.iter().map(|b| b.help.len()).sum();
        assert_eq!(rows.len(), lines);
        for b in KEYS.iter().filter(|b| !b.help.is_empty()) {
            assert_eq!(rows.iter().filter(|(l, _)| *l == b.label).count(), 1);
        }
    }
}
