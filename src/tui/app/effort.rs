//! The person's effort as the App records it ([`crate::teach::effort`]): the open
//! demonstration's keys, clicks, undos and times, the star actions, each round's wait.

use super::keys::{action_for, Action};
use super::{App, Screen};
use crate::teach::effort::{
    seconds, Author, Clock, DemoEffort, Ledger, Purpose, RoundWait, StarEffort, StarKind,
    SystemClock,
};
use crate::teach::Giver;
use crate::tui::event::Event;
use crate::world::StateId;
use ratatui::crossterm::event::{KeyEventKind, MouseButton, MouseEventKind};
use std::sync::Arc;
use std::time::Duration;

/// The ledger and what is being timed now.
pub(crate) struct Tracker {
    clock: Arc<dyn Clock>,
    ledger: Ledger,
    /// The demonstration being drawn, since its request was shown.
    demo: Option<Open>,
    /// When the marking screen was shown.
    marking_since: Option<Duration>,
    /// When the training screen was shown (the wait for the next round's result).
    wait_since: Option<Duration>,
}

impl Default for Tracker {
    fn default() -> Self {
        Tracker {
            clock: Arc::new(SystemClock::default()),
            ledger: Ledger::default(),
            demo: None,
            marking_since: None,
            wait_since: None,
        }
    }
}

/// A demonstration being drawn: when it was asked for, the first input, what drew its steps.
#[derive(Debug, Clone, Default)]
struct Open {
    shown: Duration,
    first: Option<Duration>,
    keys: usize,
    mouse: usize,
    undos: usize,
    clears: usize,
    /// Steps drawn by keys, by mouse strokes, by clicks that drove the car.
    by: [usize; 3],
}

/// What an event was, for the ledger: a key (with its action) or a mouse press or drag.
#[derive(Debug, Clone, Copy)]
enum Input {
    Key(Option<Action>),
    Mouse,
}

/// The App as an event found it.
pub(super) struct Before {
    input: Option<Input>,
    draft: Option<usize>,
    demos: usize,
    curve: usize,
}

impl App {
    /// The effort ledger so far.
    pub fn ledger(&self) -> &Ledger {
        &self.effort.ledger
    }

    /// Go on with a loaded session's ledger (`None`: a save without one; it starts empty).
    pub(crate) fn set_ledger(&mut self, ledger: Option<Ledger>) {
        self.effort.ledger = ledger.unwrap_or_default();
    }

    /// Time the ledger by `clock` from now on (tests: a [`crate::teach::effort::ManualClock`]).
    pub fn set_clock(&mut self, clock: Arc<dyn Clock>) {
        self.effort.clock = clock;
        self.effort.demo = None;
        self.effort.marking_since = None;
        self.effort.wait_since = None;
        self.effort_screen();
    }

    fn now(&self) -> Duration {
        self.effort.clock.now()
    }

    /// What the ledger needs to know of the App before `event`.
    pub(super) fn effort_before(&self, event: &Event) -> Before {
        let drawing = matches!(self.screen(), Screen::Drawing { .. }) && !self.watch.auto;
        let input = match event {
            Event::Key(k) if drawing && k.kind != KeyEventKind::Release => {
                Some(Input::Key(action_for(k)))
            }
            Event::Mouse(m)
                if drawing
                    && matches!(
                        m.kind,
                        MouseEventKind::Down(MouseButton::Left)
                            | MouseEventKind::Drag(MouseButton::Left)
                    ) =>
            {
                Some(Input::Mouse)
            }
            _ => None,
        };
        Before {
            input,
            draft: self.drawing.draft.as_ref().map(|d| d.traj.len()),
            demos: self.protocol.demos().len(),
            curve: self.protocol.curve().len(),
        }
    }

    /// Record what the event did: its input, the demonstrations given, the rounds reported.
    pub(super) fn effort_after(&mut self, before: Before) {
        let now = self.now();
        let drive = self.drawing.drive.is_some();
        let after = self.drawing.draft.as_ref().map(|d| d.traj.len());
        let given = self.protocol.demos().len() > before.demos;
        if let (Some(input), Some(open)) = (before.input, self.effort.demo.as_mut()) {
            open.first.get_or_insert(now);
            match input {
                Input::Key(_) => open.keys += 1,
                Input::Mouse => open.mouse += 1,
            }
            if let (Some(b), Some(a), false) = (before.draft, after, given) {
                let by = match input {
                    Input::Key(_) => 0,
                    Input::Mouse if drive => 2,
                    Input::Mouse => 1,
                };
                match (input, a.cmp(&b)) {
                    (_, std::cmp::Ordering::Greater) => open.by[by] += a - b,
                    (Input::Key(Some(Action::Clear)), std::cmp::Ordering::Less) => open.clears += 1,
                    (Input::Key(_), std::cmp::Ordering::Less) => open.undos += 1,
                    (Input::Mouse, std::cmp::Ordering::Less) => open.undos += b - a,
                    _ => {}
                }
            }
        }
        for n in before.demos..self.protocol.demos().len() {
            self.close_demo(n, now);
        }
        for i in before.curve..self.protocol.curve().len() {
            let p = &self.protocol.curve()[i];
            let since = self.effort.wait_since.take().unwrap_or(now);
            self.effort.ledger.rounds.push(RoundWait {
                round: p.round,
                waited: seconds(now.saturating_sub(since)),
                test: p.eval.mean_cost,
            });
        }
        self.effort_screen();
    }

    /// Close the open demonstration as D's demonstration `n` (0-based), given at `now`.
    fn close_demo(&mut self, n: usize, now: Duration) {
        let open = self.effort.demo.take().unwrap_or(Open {
            shown: now,
            ..Open::default()
        });
        let d = &self.protocol.demos()[n];
        let purpose = match (&d.request, d.extra_after) {
            (_, Some(_)) => Purpose::Volunteered,
            (Some(r), None) => Purpose::Piece {
                from: r.from,
                to: r.to,
            },
            (None, None) => Purpose::Full,
        };
        let author = match (d.giver, open.by) {
            (Giver::Expert, _) => Author::Expert,
            (Giver::Person, [_, 0, 0]) => Author::Keys,
            (Giver::Person, [0, _, 0]) => Author::Mouse,
            (Giver::Person, [0, 0, _]) => Author::Drive,
            (Giver::Person, _) => Author::Mixed,
        };
        let first = open.first.unwrap_or(now);
        self.effort.ledger.demos.push(DemoEffort {
            demo: n + 1,
            purpose,
            author,
            steps: d.traj.len(),
            undos: open.undos,
            clears: open.clears,
            keys: open.keys,
            mouse: open.mouse,
            to_first_key: seconds(first.saturating_sub(open.shown)),
            drawing: seconds(now.saturating_sub(first)),
        });
    }

    /// Start timing what the screen now shows: a request to draw, the stars, a wait.
    pub(super) fn effort_screen(&mut self) {
        let now = self.now();
        let screen = self.screen();
        let t = &mut self.effort;
        match screen {
            Screen::Drawing { .. } => {
                t.demo.get_or_insert(Open {
                    shown: now,
                    ..Open::default()
                });
            }
            _ => t.demo = None,
        }
        match screen {
            Screen::Marking => {
                t.marking_since.get_or_insert(now);
            }
            _ => t.marking_since = None,
        }
        match screen {
            Screen::Training => {
                t.wait_since.get_or_insert(now);
            }
            _ => t.wait_since = None,
        }
    }

    /// Record a star action on the marking screen (`reason`: a refusal's sentence).
    pub(super) fn note_star(
        &mut self,
        kind: StarKind,
        state: Option<StateId>,
        reason: Option<&str>,
    ) {
        let now = self.now();
        let since = self.effort.marking_since.unwrap_or(now);
        self.effort.ledger.stars.push(StarEffort {
            kind,
            state,
            reason: reason.map(str::to_string),
            at: seconds(now.saturating_sub(since)),
        });
    }
}
