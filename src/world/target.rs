//! What a demonstration or an attempt must reach: any goal state, or one subgoal.

use super::{Mdp, StateId};

/// The end a path must reach: a goal state (full demonstrations, the last subtask) or a subgoal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Any of the world's goal states.
    Goal,
    /// This one state (a critical subgoal).
    State(StateId),
}

impl From<Option<StateId>> for Target {
    /// `None` is the goal (how requests and drafts store it), `Some(s)` the subgoal `s`.
    fn from(to: Option<StateId>) -> Self {
        to.map_or(Target::Goal, Target::State)
    }
}

impl Target {
    /// Whether state `s` reaches the target: a goal state, or a state of the subgoal's region
    /// (the subgoal itself unless the world sets a tolerance, see `world::region`).
    pub fn reached(self, mdp: &Mdp, s: StateId) -> bool {
        match self {
            Target::Goal => mdp.is_goal(s),
            Target::State(t) => mdp.in_region(t, s),
        }
    }

    /// The states that count as reaching it (for shortest paths).
    pub fn states(self, mdp: &Mdp) -> Vec<StateId> {
        match self {
            Target::Goal => mdp.goals.clone(),
            Target::State(t) => mdp.region(t),
        }
    }

    /// "the goal", or the subgoal named by `name`.
    pub fn label(self, name: impl FnOnce(StateId) -> String) -> String {
        match self {
            Target::Goal => "the goal".into(),
            Target::State(t) => name(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three states in a row with the goal at 2 (every action moves one state right).
    fn line() -> Mdp {
        Mdp::new([vec![1; 5], vec![2; 5], vec![2; 5]].concat(), 0, vec![2])
    }

    #[test]
    fn goal_and_subgoal_are_reached_by_their_states_only() {
        let mdp = line();
        assert!(Target::Goal.reached(&mdp, 2));
        assert!(!Target::Goal.reached(&mdp, 1));
        assert!(Target::State(1).reached(&mdp, 1));
        assert!(!Target::State(1).reached(&mdp, 2));
        assert_eq!(Target::Goal.states(&mdp), vec![2]);
        assert_eq!(Target::State(1).states(&mdp), vec![1]);
    }

    #[test]
    fn a_subgoal_region_counts_its_near_states() {
        let mdp = line().with_near(vec![vec![], vec![0, 2], vec![]]);
        assert!(Target::State(1).reached(&mdp, 0));
        assert!(Target::State(1).reached(&mdp, 2));
        assert!(!Target::State(0).reached(&mdp, 1));
        assert_eq!(Target::State(1).states(&mdp), vec![1, 0, 2]);
        assert_eq!(Target::State(2).states(&mdp), vec![2]);
    }

    #[test]
    fn none_is_the_goal_and_labels_name_it() {
        assert_eq!(Target::from(None), Target::Goal);
        assert_eq!(Target::from(Some(4)), Target::State(4));
        assert_eq!(Target::Goal.label(|s| format!("s{s}")), "the goal");
        assert_eq!(Target::State(4).label(|s| format!("s{s}")), "s4");
    }
}
