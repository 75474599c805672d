//! The person's effort in a teaching session: the ledger `teach` keeps of every demonstration,
//! star and wait ([`Ledger`], saved in the session), its totals ([`Totals`]), and the clock it
//! is timed by ([`Clock`], a manual one in tests).

use crate::world::StateId;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The ledger format version this build writes and reads.
pub const LEDGER_VERSION: u32 = 1;

/// Largest number of seconds one entry may hold (a hand-edited save is refused beyond it).
pub const MAX_SECONDS: f64 = 1e9;

/// Where the ledger's times come from: time since some fixed origin.
pub trait Clock: Send + Sync {
    /// Time since the clock's origin.
    fn now(&self) -> Duration;
}

/// The monotonic system clock, from when it was made.
#[derive(Debug, Clone, Copy)]
pub struct SystemClock(Instant);

impl Default for SystemClock {
    fn default() -> Self {
        SystemClock(Instant::now())
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.0.elapsed()
    }
}

/// A clock that moves only when told (tests), in whole milliseconds.
#[derive(Debug, Default)]
pub struct ManualClock(AtomicU64);

impl ManualClock {
    /// Move the clock on by `d`.
    pub fn advance(&self, d: Duration) {
        let ms = u64::try_from(d.as_millis()).unwrap_or(u64::MAX);
        self.0.fetch_add(ms, Ordering::Relaxed);
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Duration {
        Duration::from_millis(self.0.load(Ordering::Relaxed))
    }
}

/// Seconds of `d`, to the millisecond (what the ledger stores).
pub fn seconds(d: Duration) -> f64 {
    (d.as_millis() as f64) / 1000.0
}

/// What a demonstration was for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Purpose {
    /// The whole task, before any round (the first demonstrations).
    Full,
    /// A piece the agent asked for: from `from` to `to` (`None`: the goal).
    Piece {
        /// Where it starts.
        from: StateId,
        /// The star it reaches (`None`: the goal).
        to: Option<StateId>,
    },
    /// Given unasked (`m`).
    Volunteered,
}

/// Who gave a demonstration, and how.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Author {
    /// The person, by keys.
    Keys,
    /// The person, by mouse strokes.
    Mouse,
    /// The person, by clicks that drive the car (the parking lot).
    Drive,
    /// The person, by more than one of those.
    Mixed,
    /// The automated expert (`e`, or watch mode).
    Expert,
}

impl Author {
    /// The name `hiirl effort` prints.
    pub fn name(self) -> &'static str {
        match self {
            Author::Keys => "keys",
            Author::Mouse => "mouse",
            Author::Drive => "drive",
            Author::Mixed => "mixed",
            Author::Expert => "expert",
        }
    }
}

/// One demonstration's cost to the person.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoEffort {
    /// Its number in the session's D (1-based).
    pub demo: usize,
    /// What it was for.
    pub purpose: Purpose,
    /// Who gave it.
    pub author: Author,
    /// Its steps.
    pub steps: usize,
    /// Steps undone (Backspace, dragging back), one per undo.
    pub undos: usize,
    /// Times it was cleared (Esc).
    pub clears: usize,
    /// Keys pressed while it was drawn.
    pub keys: usize,
    /// Mouse presses and drags while it was drawn.
    pub mouse: usize,
    /// Seconds from the request being shown to the first key or click (to the answer if none).
    pub to_first_key: f64,
    /// Seconds from the first key or click to Enter (or `e`).
    pub drawing: f64,
}

/// What a star action was.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StarKind {
    /// A star marked where it was pointed.
    Mark,
    /// A star marked at the nearest state of the path, not where it was pointed.
    Move,
    /// A mark refused (the reason shown is kept).
    Refuse,
    /// A star removed.
    Unmark,
    /// The agent's suggested stars marked (`g`).
    Suggested,
    /// The map's stars marked (`e`).
    Map,
    /// The stars confirmed (Enter).
    Confirm,
}

/// One star action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StarEffort {
    /// What it was.
    pub kind: StarKind,
    /// The state it concerned (none for `suggested`, `map`, `confirm`, a refusal on a wall).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<StateId>,
    /// For a refusal: the reason shown.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Seconds since the marking screen was shown (for `confirm`: the seconds spent marking).
    pub at: f64,
}

/// One training round's wait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoundWait {
    /// The round (0 is the first training).
    pub round: usize,
    /// Seconds the person waited: from the training screen being shown (after Enter, or the
    /// round before) to the round's result.
    pub waited: f64,
    /// The test figure the screen then showed (mean test cost; steps on a unit-cost map).
    pub test: f64,
}

/// The effort ledger of a session (saved beside its protocol).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ledger {
    /// Format version, [`LEDGER_VERSION`].
    pub version: u32,
    /// Every demonstration, in the order given.
    #[serde(default)]
    pub demos: Vec<DemoEffort>,
    /// Every star action, in order.
    #[serde(default)]
    pub stars: Vec<StarEffort>,
    /// Every training round's wait, in order.
    #[serde(default)]
    pub rounds: Vec<RoundWait>,
}

impl Default for Ledger {
    fn default() -> Self {
        Ledger {
            version: LEDGER_VERSION,
            demos: Vec::new(),
            stars: Vec::new(),
            rounds: Vec::new(),
        }
    }
}

/// A ledger's totals (`hiirl effort`, `hiirl sessions`, teach's summary).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Totals {
    /// Demonstrations the person gave.
    pub person_demos: usize,
    /// Their steps.
    pub person_steps: usize,
    /// Demonstrations the automated expert gave.
    pub expert_demos: usize,
    /// Their steps.
    pub expert_steps: usize,
    /// Requests answered (pieces), by anyone.
    pub requests: usize,
    /// Undos over all demonstrations.
    pub undos: usize,
    /// Keys pressed while drawing.
    pub keys: usize,
    /// Mouse presses and drags while drawing.
    pub mouse: usize,
    /// Star actions (marks, moves, refusals, unmarks, `g` and `e`; not the confirmations).
    pub star_actions: usize,
    /// Seconds from each request shown to its answer, summed (thinking and drawing).
    pub drawing_seconds: f64,
    /// Seconds spent marking stars.
    pub marking_seconds: f64,
    /// Rounds trained.
    pub rounds: usize,
    /// Seconds waited for training.
    pub waiting_seconds: f64,
    /// The person's time, drawing and marking, in minutes.
    pub person_minutes: f64,
}

impl Ledger {
    /// The totals of this ledger.
    pub fn totals(&self) -> Totals {
        let mut t = Totals::default();
        for d in &self.demos {
            if d.author == Author::Expert {
                t.expert_demos += 1;
                t.expert_steps += d.steps;
            } else {
                t.person_demos += 1;
                t.person_steps += d.steps;
            }
            t.requests += usize::from(matches!(d.purpose, Purpose::Piece { .. }));
            t.undos += d.undos;
            t.keys += d.keys;
            t.mouse += d.mouse;
            t.drawing_seconds += d.to_first_key + d.drawing;
        }
        for s in &self.stars {
            match s.kind {
                StarKind::Confirm => t.marking_seconds += s.at,
                _ => t.star_actions += 1,
            }
        }
        t.rounds = self.rounds.len();
        t.waiting_seconds = self.rounds.iter().map(|r| r.waited).sum();
        t.person_minutes = (t.drawing_seconds + t.marking_seconds) / 60.0;
        t
    }

    /// What a hand-edited ledger gets wrong, if anything, for a session of `demos`
    /// demonstrations: its version, a demonstration number outside D or out of order, a time
    /// that is not a number of seconds from 0 to [`MAX_SECONDS`].
    pub fn check(&self, demos: usize) -> Result<(), String> {
        if self.version != LEDGER_VERSION {
            return Err(format!(
                "effort ledger version {} is not supported; this build reads version {LEDGER_VERSION}",
                self.version
            ));
        }
        let ok = |v: f64| v.is_finite() && (0.0..=MAX_SECONDS).contains(&v);
        let mut last = 0;
        for (i, d) in self.demos.iter().enumerate() {
            if d.demo <= last || d.demo > demos {
                return Err(format!(
                    "effort entry {} names demonstration {}, not one after {last} of the session's {demos}",
                    i + 1,
                    d.demo
                ));
            }
            last = d.demo;
            if !ok(d.to_first_key) || !ok(d.drawing) {
                return Err(format!(
                    "effort entry {}: its seconds must be numbers from 0 to {MAX_SECONDS:e}",
                    i + 1
                ));
            }
        }
        if let Some(i) = self.stars.iter().position(|s| !ok(s.at)) {
            return Err(format!(
                "star action {}: its seconds must be a number from 0 to {MAX_SECONDS:e}",
                i + 1
            ));
        }
        if let Some(i) = (self.rounds.iter()).position(|r| !ok(r.waited) || !r.test.is_finite()) {
            return Err(format!("round wait {}: its seconds must be a number from 0 to {MAX_SECONDS:e}, its test figure a number", i + 1));
        }
        Ok(())
    }

    /// This ledger for a session cut to its first `demos` demonstrations and `rounds` rounds (a
    /// rerun saved before it gave them all).
    pub fn kept(&self, demos: usize, rounds: usize) -> Ledger {
        Ledger {
            version: self.version,
            demos: (self.demos.iter())
                .filter(|d| d.demo <= demos)
                .cloned()
                .collect(),
            stars: self.stars.clone(),
            rounds: (self.rounds.iter())
                .filter(|r| r.round < rounds)
                .cloned()
                .collect(),
        }
    }

    /// The effort in a few lines, as teach's summary and `hiirl effort` print it.
    pub fn summary_rows(&self) -> Vec<(&'static str, String)> {
        let t = self.totals();
        let by_how = |a: Author| self.demos.iter().filter(|d| d.author == a).count();
        let how: Vec<String> = [Author::Keys, Author::Mouse, Author::Drive, Author::Mixed]
            .into_iter()
            .filter(|&a| by_how(a) > 0)
            .map(|a| format!("{} by {}", by_how(a), a.name()))
            .collect();
        let how = match how.is_empty() {
            true => String::new(),
            false => format!(" ({})", how.join(", ")),
        };
        vec![
            (
                "Given by you",
                format!(
                    "{}, {}{how}, {}",
                    count(t.person_demos, "demonstration"),
                    count(t.person_steps, "step"),
                    count(t.undos, "undo")
                ),
            ),
            (
                "By the expert",
                format!(
                    "{}, {}",
                    count(t.expert_demos, "demonstration"),
                    count(t.expert_steps, "step")
                ),
            ),
            (
                "Your time",
                format!(
                    "{:.1} min drawing, {:.1} min on {}, {:.0} s waiting",
                    t.drawing_seconds / 60.0,
                    t.marking_seconds / 60.0,
                    count(t.star_actions, "star action"),
                    t.waiting_seconds
                ),
            ),
        ]
    }
}

/// "1 step", "3 steps".
fn count(n: usize, what: &str) -> String {
    match n {
        1 => format!("1 {what}"),
        _ => format!("{n} {what}s"),
    }
}
