//! The one event type the App's `update` takes: keys, mouse, resizes, ticks, worker messages and
//! signals.

use crate::irl::SoftPlan;
use ratatui::crossterm::event::{KeyEvent, MouseEvent};

/// Everything that can happen to the App.
#[derive(Debug, Clone)]
pub enum Event {
    /// A key press.
    Key(KeyEvent),
    /// A mouse press, drag or release.
    Mouse(MouseEvent),
    /// The terminal now has this many columns and rows.
    Resize(u16, u16),
    /// Time passed (animations, the automated expert's pace in watch mode).
    Tick,
    /// The training thread reported something.
    Worker(WorkerMsg),
    /// The process got this signal (SIGTERM, SIGHUP or SIGINT): leave as Ctrl-C does.
    Signal(i32),
}

/// What the training thread reports.
#[derive(Debug, Clone)]
pub enum WorkerMsg {
    /// The trainer is built; `reward` is its initial (untrained) reward.
    Ready {
        /// The reward per state.
        reward: Vec<f64>,
    },
    /// One training iteration finished.
    Progress {
        /// The protocol round being trained.
        round: usize,
        /// Iteration within the round, 1-based.
        iter: usize,
        /// Iterations in the round.
        iters: usize,
        /// Negative log-likelihood of the demonstrations before the step.
        nll: f64,
        /// IRLFF lambda after the step.
        lambda: f64,
    },
    /// A round is trained: the new reward and the policy to hand to the protocol.
    Trained {
        /// The round trained.
        round: usize,
        /// Iterations actually run (fewer if cancelled).
        iters_run: usize,
        /// The learned reward per state.
        reward: Vec<f64>,
        /// The soft-optimal policy of that reward.
        plan: SoftPlan,
        /// The starts the round's new reward failed where the one before passed: the reward
        /// and plan above are then the round before's, kept (empty: the new reward stands).
        kept: Vec<crate::world::StateId>,
    },
    /// Training failed or panicked; the message says why. The session can go on watching.
    Failed(String),
    /// A save finished: where, and the error if it failed (the session stays in memory).
    Saved {
        /// The session file.
        path: String,
        /// Why it failed, if it did.
        error: Option<String>,
    },
}
