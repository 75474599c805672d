//! What the protocol keeps of a session: the demonstrations in D ([`DemoRecord`]), the
//! learning curve ([`CurvePoint`]), the agent's attempts ([`Attempt`]), and why a loaded one
//! does not fit its map ([`CheckError`]).

use super::{Giver, Request};
use crate::teach::eval::Evaluation;
use crate::world::{StateId, Trajectory};
use serde::{Deserialize, Serialize};

/// A demonstration in D, with who gave it and what for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoRecord {
    /// The path.
    pub traj: Trajectory,
    /// Who demonstrated it.
    pub giver: Giver,
    /// The request it answered (`None` for the initial full demonstrations and `maxent`'s).
    pub request: Option<Request>,
    /// For a demonstration given unasked ([`Answer::ExtraDemo`](super::Answer::ExtraDemo)): how
    /// many curve points there were when it was given, which is when a replay gives it again.
    /// `None` for every other demonstration (and absent from their saves, which stay as they were).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra_after: Option<usize>,
}

/// One point of the learning curve: after a training round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Round (0 = after the initial demonstrations).
    pub round: usize,
    /// Total demonstration steps given so far (the paper's x axis).
    pub demo_steps: usize,
    /// Test performance of the policy trained on them.
    pub eval: Evaluation,
    /// The starts the round's new reward failed where the reward before passed, for which the
    /// reward before was kept ([`Answer::Kept`](super::Answer::Kept)); empty when the new one
    /// stands (and absent from saves then, which read and write as before).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kept: Vec<StateId>,
}

/// One of the agent's attempts at a subtask (Step 2): its path and whether it succeeded.
///
/// Saved as the pair `(path, ok)` it always was, so saves read and write as before.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "(Trajectory, bool)", into = "(Trajectory, bool)")]
pub struct Attempt {
    /// The path the agent's greedy policy took.
    pub traj: Trajectory,
    /// It reached its target within the budget (steps, and cost on a terrain map).
    pub ok: bool,
}

impl From<(Trajectory, bool)> for Attempt {
    fn from((traj, ok): (Trajectory, bool)) -> Self {
        Attempt { traj, ok }
    }
}

impl From<Attempt> for (Trajectory, bool) {
    fn from(a: Attempt) -> Self {
        (a.traj, a.ok)
    }
}

/// Why a loaded protocol does not fit its map ([`Protocol::check`](super::Protocol::check)); a
/// hand-edited save.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckError {
    /// Demonstration `n` (1-based) steps off the map's moves, or so does its request.
    #[error("demonstration {0} does not follow the map's moves")]
    Demo(usize),
    /// Failure `n` (1-based) steps off the map's moves.
    #[error("failure {0} does not follow the map's moves")]
    Failure(usize),
    /// A start the agent passed is not a state of the map.
    #[error("passed start {0} is not a state of the map")]
    Passed(StateId),
    /// The states where the agent was stuck are not states of the map, or not in order.
    #[error("the states where the agent was stuck are not states of the map, in order")]
    Stuck,
    /// A curve point's kept starts are not states of the map.
    #[error("a round's kept starts are not states of the map")]
    Kept,
    /// An attempt aims at a state the map does not have.
    #[error("an attempt's target is not a state of the map")]
    Target,
    /// A subgoal is not a state of the map.
    #[error("subgoal {0} is not a state of the map")]
    Subgoal(StateId),
    /// A pending request or an attempt does not fit the map.
    #[error("a pending request or attempt does not fit the map")]
    Pending,
    /// The next demonstration's start is not a state of the map.
    #[error("the next start {0} is not a state of the map")]
    NextStart(StateId),
    /// The protocol waits for a partial demonstration but has no request.
    #[error("the session waits for a partial demonstration but has no request")]
    NoRequest,
}
