//! The teaching task on a world's states, apart from its dynamics: the stars, the test tasks'
//! starts and the training starts (the start and goals are the MDP's, as the planner needs them).

use super::{Mdp, StateId};

/// The teaching task on a world's states: what the teaching loop asks and tests, where the
/// [`Mdp`] is how the world moves.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Task {
    /// The critical subgoals (the map's stars), in the order a path from the start meets them.
    pub subgoals: Vec<StateId>,
    /// The test tasks' starts (disjoint from the training starts).
    pub test_starts: Vec<StateId>,
    /// Where demonstrations and the agent's attempts begin. In a loaded world the MDP's start
    /// comes first; a map file or [`world_of`](super::map_file::world_of) adds it when missing
    /// (and [`Teachable::train_starts`](super::Teachable::train_starts) for a bare task).
    pub train_starts: Vec<StateId>,
}

/// Why a task does not fit its MDP (a map file's checks say more, at the line and column).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TaskError {
    /// The task has no test start: nothing could tell an expert.
    #[error("the task has no test start; list at least one")]
    NoTestStart,
    /// A place that is no state of the MDP.
    #[error("{list} lists {state}, which is not a state: the MDP's states are 0 to {last}")]
    NotAState {
        /// Which list: `subgoals`, `test_starts` or `train_starts`.
        list: &'static str,
        /// The bad entry.
        state: StateId,
        /// The MDP's last state.
        last: usize,
    },
    /// A test start that is also a training start: the test would not be a test.
    #[error("state {0} is both a test start and a training start")]
    Shared(StateId),
}

impl Task {
    /// Check the task against `mdp` before a bare `(&mdp, &task)` is taught (a loaded world's
    /// task was checked with its map): every place a state, at least one test start, and the
    /// test starts apart from the training starts (the MDP's start among them).
    ///
    /// ```
    /// use hiirl::world::{task::TaskError, Mdp, Task};
    ///
    /// let next = (0..4u32).flat_map(|s| [s, s.saturating_sub(1), (s + 1).min(3), s, s]).collect();
    /// let mdp = Mdp::new(next, 0, vec![3]);
    /// assert_eq!(Task { test_starts: vec![1], ..Task::default() }.check(&mdp), Ok(()));
    /// let bad = Task { test_starts: vec![7], ..Task::default() };
    /// assert_eq!(bad.check(&mdp), Err(TaskError::NotAState { list: "test_starts", state: 7, last: 3 }));
    /// ```
    pub fn check(&self, mdp: &Mdp) -> Result<(), TaskError> {
        let lists = [
            ("subgoals", &self.subgoals),
            ("test_starts", &self.test_starts),
            ("train_starts", &self.train_starts),
        ];
        for (list, states) in lists {
            if let Some(&state) = states.iter().find(|&&s| s as usize >= mdp.n_states) {
                let last = mdp.n_states.saturating_sub(1);
                return Err(TaskError::NotAState { list, state, last });
            }
        }
        if self.test_starts.is_empty() {
            return Err(TaskError::NoTestStart);
        }
        let trained = |s: &StateId| *s == mdp.start || self.train_starts.contains(s);
        match self.test_starts.iter().find(|s| trained(s)) {
            Some(&s) => Err(TaskError::Shared(s)),
            None => Ok(()),
        }
    }
}
