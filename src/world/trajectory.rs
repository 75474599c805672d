//! State-action sequences: demonstrations, partial demonstrations and the agent's attempts.

use super::{Mdp, StateId};
use serde::{Deserialize, Serialize};

/// A path through the MDP: `states[0]`, then `actions[i]` leads from `states[i]` to `states[i + 1]`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Visited states, one more than `actions`.
    pub states: Vec<StateId>,
    /// Actions taken, as indices into the world's action list.
    pub actions: Vec<u8>,
}

impl Trajectory {
    /// A trajectory that has not moved yet.
    pub fn at(start: StateId) -> Self {
        Trajectory {
            states: vec![start],
            actions: Vec::new(),
        }
    }

    /// Number of steps (actions) taken.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether no action has been taken.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// First state.
    pub fn first(&self) -> StateId {
        self.states[0]
    }

    /// Last state.
    pub fn last(&self) -> StateId {
        *self
            .states
            .last()
            .expect("a trajectory has at least one state")
    }

    /// Take action `a` in `mdp`, appending the action and the state it leads to.
    pub fn push(&mut self, mdp: &Mdp, a: usize) -> StateId {
        let s = mdp.step(self.last(), a);
        self.actions.push(a as u8);
        self.states.push(s);
        s
    }

    /// Whether every step agrees with the MDP's next-state table.
    pub fn is_consistent(&self, mdp: &Mdp) -> bool {
        self.states.len() == self.actions.len() + 1
            && self.states.iter().all(|&s| (s as usize) < mdp.n_states)
            && self.actions.iter().enumerate().all(|(i, &a)| {
                (a as usize) < mdp.n_actions
                    && mdp.step(self.states[i], a as usize) == self.states[i + 1]
            })
    }
}
