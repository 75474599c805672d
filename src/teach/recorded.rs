//! The recorded teacher: a saved session's answers given again, in order (`replay --rerun`).

use super::{Answer, Giver, Need, Protocol, Teacher};
use crate::world::{StateId, Trajectory, World};
use std::collections::VecDeque;

/// A teacher that gives a saved session's recorded answers again, in order.
pub struct Recorded {
    demos: VecDeque<(Trajectory, Giver)>,
    subgoals: Vec<StateId>,
}

impl Recorded {
    /// The answers recorded in `protocol` (a saved session's).
    pub fn new(protocol: &Protocol) -> Self {
        Recorded {
            demos: protocol
                .demos()
                .iter()
                .map(|d| (d.traj.clone(), d.giver))
                .collect(),
            subgoals: protocol.subgoals().to_vec(),
        }
    }

    /// Recorded demonstrations not given yet.
    pub fn remaining(&self) -> usize {
        self.demos.len()
    }
}

impl Teacher for Recorded {
    fn answer(&mut self, _world: &World, need: &Need) -> Option<Answer> {
        match need {
            Need::FullDemo { .. } | Need::PartialDemo(_) => {
                self.demos.pop_front().map(|(t, g)| Answer::Demo(t, g))
            }
            Need::Subgoals => Some(Answer::Subgoals(self.subgoals.clone())),
            Need::Train | Need::Done => None,
        }
    }
}
