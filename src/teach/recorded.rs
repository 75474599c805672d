//! The recorded teacher: a saved session's answers given again, in order (`replay --session`).

use super::{Answer, Giver, Need, Protocol, Teacher};
use crate::world::{StateId, Trajectory, World};
use std::collections::VecDeque;

/// A teacher that gives a saved session's recorded answers again, in order.
pub struct Recorded {
    /// The demonstrations that answered a need, with their number in the session (1-based).
    demos: VecDeque<(usize, Trajectory, Giver)>,
    /// The demonstrations given unasked, with the curve length they were given at and their
    /// number in the session.
    extras: VecDeque<(usize, usize, Trajectory, Giver)>,
    subgoals: Vec<StateId>,
}

impl Recorded {
    /// The answers recorded in `protocol` (a saved session's).
    pub fn new(protocol: &Protocol) -> Self {
        let numbered = || protocol.demos().iter().enumerate().map(|(i, d)| (i + 1, d));
        Recorded {
            demos: numbered()
                .filter(|(_, d)| d.extra_after.is_none())
                .map(|(n, d)| (n, d.traj.clone(), d.giver))
                .collect(),
            extras: numbered()
                .filter_map(|(n, d)| d.extra_after.map(|at| (at, n, d.traj.clone(), d.giver)))
                .collect(),
            subgoals: protocol.subgoals().to_vec(),
        }
    }

    /// Recorded demonstrations not given yet.
    pub fn remaining(&self) -> usize {
        self.demos.len() + self.extras.len()
    }

    /// The numbers (1-based, in the session's D) of the recorded demonstrations not given yet,
    /// in order: what a rerun that ended did not use.
    pub fn unused(&self) -> Vec<usize> {
        let mut n: Vec<usize> = (self.demos.iter().map(|d| d.0))
            .chain(self.extras.iter().map(|e| e.1))
            .collect();
        n.sort_unstable();
        n
    }
}

impl Teacher for Recorded {
    fn answer(&mut self, _world: &World, need: &Need) -> Option<Answer> {
        match need {
            Need::FullDemo { .. } | Need::PartialDemo(_) => {
                self.demos.pop_front().map(|(_, t, g)| Answer::Demo(t, g))
            }
            Need::Subgoals => Some(Answer::Subgoals(self.subgoals.clone())),
            Need::Train | Need::Done => None,
        }
    }

    fn extra(&mut self, _world: &World, curve_points: usize) -> Option<Answer> {
        if self.extras.front()?.0 != curve_points {
            return None;
        }
        let (_, _, t, g) = self.extras.pop_front()?;
        Some(Answer::ExtraDemo(t, g))
    }
}
