//! The tabular MDP that every world becomes: state ids and a deterministic next-state table.

/// Index of a state in a world's MDP (0-based, dense).
pub type StateId = u32;

/// Number of actions of the grid and parking worlds (grid: stay, up, down, left, right;
/// parking: stay, forward, back, turn left, turn right), and of [`Mdp::new`]'s MDPs. An MDP's
/// own count is [`Mdp::n_actions`]: a table map or an MDP from Python may have any.
pub const N_ACTIONS: usize = 5;

/// A deterministic tabular MDP: `next[s * n_actions + a]` is the state reached from `s` by `a`.
///
/// Goal states are listed in `goals`; whether they are absorbing is a choice of the planner
/// (see `irl::SoftConfig`), not of the table, so the table always holds the world's own rules.
#[derive(Debug, Clone, PartialEq)]
pub struct Mdp {
    /// Number of states.
    pub n_states: usize,
    /// Number of actions, the same in every state (at least 1).
    pub n_actions: usize,
    /// Row-major `[state][action]` next-state table, `n_states * n_actions` long.
    pub next: Vec<StateId>,
    /// The map's designated start state.
    pub start: StateId,
    /// The goal set (sorted, non-empty).
    pub goals: Vec<StateId>,
    /// `is_goal[s]` is true when `s` is in `goals`.
    pub is_goal: Vec<bool>,
    /// The true cost of entering each state (a stay re-enters its own): 1.0 everywhere except on
    /// terrain maps. Only the expert, the oracle and the evaluation read it; no learner does.
    pub cost: Vec<f64>,
    /// `near[s]`: the other states that count as reaching `s` when `s` is a subgoal (see
    /// `world::region`); empty when every subgoal is exactly its own state.
    pub near: Vec<Vec<StateId>>,
}

impl Mdp {
    /// Build an MDP of [`N_ACTIONS`] actions from its table, start and goal set (goals are
    /// sorted and de-duplicated).
    pub fn new(next: Vec<StateId>, start: StateId, goals: Vec<StateId>) -> Self {
        Mdp::with_actions(N_ACTIONS, next, start, goals)
    }

    /// Build an MDP of `n_actions` actions (1 to [`MAX_ACTIONS`](super::limits::MAX_ACTIONS))
    /// from its table of `n_states * n_actions` next states, its start and goal set (goals are
    /// sorted and de-duplicated).
    pub fn with_actions(
        n_actions: usize,
        next: Vec<StateId>,
        start: StateId,
        mut goals: Vec<StateId>,
    ) -> Self {
        assert!(
            (1..=super::limits::MAX_ACTIONS).contains(&n_actions),
            "an MDP has 1 to MAX_ACTIONS actions"
        );
        let n_states = next.len() / n_actions;
        assert_eq!(
            next.len(),
            n_states * n_actions,
            "next table is not [state][action]"
        );
        goals.sort_unstable();
        goals.dedup();
        let mut is_goal = vec![false; n_states];
        for &g in &goals {
            is_goal[g as usize] = true;
        }
        Mdp {
            n_states,
            n_actions,
            next,
            start,
            goals,
            is_goal,
            cost: vec![1.0; n_states],
            near: Vec::new(),
        }
    }

    /// The same MDP with subgoal regions `near` (one sorted list per state, as
    /// `world::region::near_lists` makes them: [`Mdp::in_region`] searches them); ignored unless
    /// it has one list per state.
    pub fn with_near(mut self, near: Vec<Vec<StateId>>) -> Self {
        if near.len() == self.n_states {
            self.near = near;
        }
        self
    }

    /// The states that count as reaching subgoal `t`: `t` and the states near it, `t` first.
    pub fn region(&self, t: StateId) -> Vec<StateId> {
        let mut states = vec![t];
        if let Some(near) = self.near.get(t as usize) {
            states.extend_from_slice(near);
        }
        states
    }

    /// Whether state `s` counts as reaching subgoal `t`.
    pub fn in_region(&self, t: StateId, s: StateId) -> bool {
        s == t
            || self
                .near
                .get(t as usize)
                .is_some_and(|near| near.binary_search(&s).is_ok())
    }

    /// The same MDP with entry costs `cost` (one per state); ignored unless it has one per state.
    pub fn with_costs(mut self, cost: Vec<f64>) -> Self {
        if cost.len() == self.n_states {
            self.cost = cost;
        }
        self
    }

    /// Whether every entry cost is 1 (then cost equals steps).
    pub fn unit_costs(&self) -> bool {
        self.cost.iter().all(|&c| c == 1.0)
    }

    /// The true cost of taking action `a` in `s`: the entry cost of the state it leads to.
    #[inline]
    pub fn step_cost(&self, s: StateId, a: usize) -> f64 {
        self.cost[self.step(s, a) as usize]
    }

    /// The true cost of a state sequence: the entry cost of every state after the first.
    pub fn path_cost(&self, states: &[StateId]) -> f64 {
        states.iter().skip(1).map(|&s| self.cost[s as usize]).sum()
    }

    /// The state reached from `s` by action `a`.
    #[inline]
    pub fn step(&self, s: StateId, a: usize) -> StateId {
        self.next[s as usize * self.n_actions + a]
    }

    /// The successors of `s`, one per action.
    #[inline]
    pub fn successors(&self, s: StateId) -> &[StateId] {
        let i = s as usize * self.n_actions;
        &self.next[i..i + self.n_actions]
    }

    /// Whether `s` is a goal state.
    #[inline]
    pub fn is_goal(&self, s: StateId) -> bool {
        self.is_goal[s as usize]
    }
}
