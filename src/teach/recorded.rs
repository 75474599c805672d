//! The recorded teacher: a saved session's answers given again, in order (`replay --rerun`).

use super::{Answer, Giver, Need, Protocol, Teacher};
use crate::world::{StateId, Trajectory, World};
use std::collections::VecDeque;

/// A teacher that gives a saved session's recorded answers again, in order.
pub struct Recorded {
    demos: VecDeque<(Trajectory, Giver)>,
    /// The demonstrations given unasked, with the curve length they were given at.
    extras: VecDeque<(usize, Trajectory, Giver)>,
    subgoals: Vec<StateId>,
}

impl Recorded {
    /// The answers recorded in `protocol` (a saved session's).
    pub fn new(protocol: &Protocol) -> Self {
        Recorded {
            demos: protocol
                .demos()
                .iter()
                .filter(|d| d.extra_after.is_none())
                .map(|d| (d.traj.clone(), d.giver))
                .collect(),
            extras: (protocol.demos().iter())
                .filter_map(|d| d.extra_after.map(|at| (at, d.traj.clone(), d.giver)))
                .collect(),
            subgoals: protocol.subgoals().to_vec(),
        }
    }

    /// Recorded demonstrations not given yet.
    pub fn remaining(&self) -> usize {
        self.demos.len() + self.extras.len()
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

    fn extra(&mut self, _world: &World, curve_points: usize) -> Option<Answer> {
        if self.extras.front()?.0 != curve_points {
            return None;
        }
        let (_, t, g) = self.extras.pop_front()?;
        Some(Answer::ExtraDemo(t, g))
    }
}
