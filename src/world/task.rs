//! The teaching task on a world's states, apart from its dynamics: the stars, the test tasks'
//! starts and the training starts (the start and goals are the MDP's, as the planner needs them).

use super::StateId;

/// The teaching task on a world's states: what the teaching loop asks and tests, where the
/// [`Mdp`](super::Mdp) is how the world moves.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Task {
    /// The critical subgoals (the map's stars), in the order a path from the start meets them.
    pub subgoals: Vec<StateId>,
    /// The test tasks' starts (disjoint from the training starts).
    pub test_starts: Vec<StateId>,
    /// Where demonstrations and the agent's attempts begin. In a loaded world the MDP's start
    /// comes first; a map file or [`world_of`](super::map_file::world_of) adds it when missing.
    pub train_starts: Vec<StateId>,
}
