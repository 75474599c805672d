//! What the world view shows, whichever world it draws: the paths on show and what each is
//! ([`PathKind`], which the grid and the lot each draw in their own inks and glyphs), the stars,
//! the suggested stars and the test rollout.

use crate::tui::app::{App, Screen};
use crate::tui::kit::theme::{Lot, Theme};
use crate::world::StateId;
use ratatui::style::{Color, Style};

/// What a path on the world is: the roles it is drawn in, on the grid and on the lot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum PathKind {
    /// A demonstration already given.
    Demo,
    /// The path being drawn (driven, on the lot).
    Draft,
    /// A failed try of the agent.
    Failed,
    /// A try that reached the goal.
    Reached,
    /// The test rollout on show.
    TestRun,
    /// The greedy rollout of the learned policy (the lot's policy view).
    Rollout,
}

impl PathKind {
    /// Its style on the grid, in the theme's roles.
    pub(super) fn style(self, t: &Theme) -> Style {
        match self {
            PathKind::Demo => t.demo,
            PathKind::Draft => t.draft,
            PathKind::Failed => t.failed,
            PathKind::Reached => t.reached,
            PathKind::TestRun => t.test_run,
            PathKind::Rollout => t.label,
        }
    }

    /// Its glyph on the grid (symbols as well as colours, so the paths stay apart without
    /// colour too).
    pub(super) fn grid_glyph(self) -> &'static str {
        match self {
            PathKind::Failed => "×",
            PathKind::Reached => "·",
            PathKind::TestRun => "◦",
            _ => "•",
        }
    }

    /// Its dots' glyph on the lot without colour (and in the lot's legend): the
    /// demonstrations' `•`, the one being driven `+`, a failed try `×`, a passed one `·`, the
    /// test rollout `◦`, the latest rollout `∘`.
    pub(super) fn lot_glyph(self) -> &'static str {
        match self {
            PathKind::Draft => "+",
            PathKind::Demo => "•",
            PathKind::Failed => "×",
            PathKind::Reached => "·",
            PathKind::TestRun => "◦",
            PathKind::Rollout => "∘",
        }
    }

    /// Its dots' ink on the lot.
    pub(super) fn lot_ink(self, lot: &Lot) -> Color {
        match self {
            PathKind::Demo => lot.demo,
            PathKind::Draft => lot.trail,
            PathKind::Failed => lot.failed,
            PathKind::Reached => lot.reached,
            PathKind::TestRun => lot.test_run,
            PathKind::Rollout => lot.rollout,
        }
    }
}

/// The test rollout on show, if one is.
pub(super) fn test_run(app: &App) -> Option<&[StateId]> {
    let i = app.view().test_rollout?;
    app.learned().tests.get(i).map(|t| t.states.as_slice())
}

/// Paths to draw over the world, in drawing order.
pub(super) struct Paths<'a> {
    /// Each path and what it is.
    pub(super) list: Vec<(&'a [StateId], PathKind)>,
    /// Where the agent is in the rollout animation, while it runs.
    pub(super) agent: Option<StateId>,
}

/// Gather the demonstrations, the animated attempts and the draft.
pub(super) fn paths_of(app: &App) -> Paths<'_> {
    let mut list: Vec<(&[StateId], PathKind)> = Vec::new();
    for d in app.protocol().demos() {
        list.push((&d.traj.states, PathKind::Demo));
    }
    let mut budget = app.view().anim;
    let mut agent = None;
    for crate::teach::Attempt { traj: t, ok } in app.protocol().last_attempts() {
        if budget == 0 {
            break;
        }
        let n = t.states.len().min(budget);
        budget -= n;
        list.push((
            &t.states[..n],
            if *ok {
                PathKind::Reached
            } else {
                PathKind::Failed
            },
        ));
        if n < t.states.len() || budget == 0 {
            agent = Some(t.states[n - 1]);
        }
    }
    let total: usize = app
        .protocol()
        .last_attempts()
        .iter()
        .map(|a| a.traj.states.len())
        .sum();
    if app.view().anim >= total {
        agent = None;
    }
    if let Some(d) = app.draft() {
        list.push((&d.traj.states, PathKind::Draft));
    }
    Paths { list, agent }
}

/// The stars to draw: the marks while marking, the protocol's subgoals otherwise.
pub(super) fn stars_of(app: &App) -> &[StateId] {
    if app.screen() == Screen::Marking {
        &app.marking().marks
    } else {
        app.protocol().subgoals()
    }
}

/// The agent's suggested stars not yet marked, drawn dimmed while marking.
pub(super) fn suggested_of(app: &App) -> Vec<StateId> {
    if app.screen() != Screen::Marking {
        return Vec::new();
    }
    let m = app.marking();
    (m.suggested.iter())
        .filter(|s| !m.marks.contains(s))
        .copied()
        .collect()
}
