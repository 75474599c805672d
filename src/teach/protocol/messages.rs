//! What passes between the protocol and its teacher: what it needs ([`Need`]), the answer
//! ([`Answer`]) and why one is refused ([`AnswerError`]), a request for a partial
//! demonstration ([`Request`]) with how the agent struggled ([`Struggle`]), and who gave a
//! demonstration ([`Giver`]).

use crate::irl::SoftPlan;
use crate::world::{paths, StateId, Target, Teachable, Trajectory};
use serde::{Deserialize, Serialize};

/// Who gave a demonstration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Giver {
    /// The automated expert (shortest paths).
    Expert,
    /// A person at the terminal.
    Person,
}

/// A request for a (partial) demonstration: the agent struggled from `from` to `to`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// Where the demonstration must start.
    pub from: StateId,
    /// The subgoal it must reach (`None`: any goal state, i.e. a full demonstration).
    pub to: Option<StateId>,
    /// The agent's failed attempt (it became failure experience).
    pub attempt: Trajectory,
    /// The round in which the agent struggled.
    pub round: usize,
    /// Set when the agent did not struggle but asks where its reward is ambiguous
    /// (`--ask ambiguous`): how many states the plausible routes from `from` do not share.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unsure: Option<usize>,
}

/// Why an attempt struggled, as [`Protocol`](super::Protocol) judged it: the one fact the request
/// panel and the tries list tell (data, so no front end parses a sentence).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Struggle {
    /// It reached its target, but dearer than the least cost allows (a terrain map's `cost_thr`).
    TooCostly {
        /// The attempt's true cost.
        cost: f64,
        /// The subtask's least cost (the expert's).
        best: f64,
    },
    /// It passed, but rewards that explain the demonstrations as well would go other ways from
    /// here (`--ask ambiguous`): `disagreement` states their routes do not share.
    Unsure {
        /// States the plausible routes do not share.
        disagreement: usize,
    },
    /// It did not reach its target within its step budget.
    Stuck {
        /// Where it ended.
        at: StateId,
        /// Its steps.
        steps: usize,
    },
}

/// How `attempt`, from its first state to `to` (`None`: a goal), struggled. An attempt that reached
/// its target struggled on cost (the only other way [`Protocol`](super::Protocol) fails one); one
/// that did not is stuck where it ended.
pub fn struggle_of(
    world: &(impl Teachable + ?Sized),
    to: Option<StateId>,
    attempt: &Trajectory,
) -> Struggle {
    let mdp = world.mdp();
    let targets = Target::from(to).states(mdp);
    let end = attempt.last();
    if targets.contains(&end) {
        let best = paths::shortest_path(mdp, attempt.first(), &targets)
            .map_or(f64::NAN, |e| mdp.path_cost(&e.states));
        return Struggle::TooCostly {
            cost: mdp.path_cost(&attempt.states),
            best,
        };
    }
    Struggle::Stuck {
        at: end,
        steps: attempt.len(),
    }
}

impl Request {
    /// How the agent struggled on this request's subtask ([`struggle_of`]).
    pub fn struggle(&self, world: &(impl Teachable + ?Sized)) -> Struggle {
        if let Some(disagreement) = self.unsure {
            return Struggle::Unsure { disagreement };
        }
        struggle_of(world, self.to, &self.attempt)
    }
}

/// What the protocol needs next.
#[derive(Debug, Clone, PartialEq)]
pub enum Need {
    /// A full demonstration from `from` to the goal.
    FullDemo {
        /// The start of the demonstration.
        from: StateId,
    },
    /// The critical subgoal states (HI-IRL only).
    Subgoals,
    /// A training round on [`Protocol::demos`](super::Protocol::demos) and
    /// [`Protocol::failures`](super::Protocol::failures); answer with the plan.
    Train,
    /// A partial demonstration for a subtask the agent struggled on.
    PartialDemo(Request),
    /// The protocol is finished.
    Done,
}

/// An answer to a [`Need`].
#[derive(Debug, Clone)]
pub enum Answer {
    /// A (full or partial) demonstration.
    Demo(Trajectory, Giver),
    /// The subgoals, in the order a path from the start meets them.
    Subgoals(Vec<StateId>),
    /// The policy after training.
    Trained(SoftPlan),
    /// The policy of the reward before the last round's, kept because the reward trained on the
    /// last answer failed these starts, which the one before passed
    /// ([`Protocol::last_round_guard`](super::Protocol::last_round_guard)).
    Kept(SoftPlan, Vec<StateId>),
    /// A full demonstration nobody asked for, from a start the teacher picked (not a test start),
    /// given between rounds or after the end
    /// ([`Protocol::takes_extra_demo`](super::Protocol::takes_extra_demo)): the person teaches on
    /// when the agent stopped asking too early. It joins D as a full demonstration and the next
    /// round trains on it.
    ExtraDemo(Trajectory, Giver),
}

/// Why an answer was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AnswerError {
    /// The answer does not fit what was asked.
    #[error("expected an answer to {expected}, got {got}")]
    Unexpected {
        /// What the protocol needed.
        expected: &'static str,
        /// What came.
        got: &'static str,
    },
    /// A demonstration that breaks the world's rules or misses its endpoints.
    #[error("{0}")]
    BadDemo(String),
}
