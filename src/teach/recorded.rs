//! The recorded teacher: a saved session's answers given again (`replay --session`), in order
//! to the same learner, or piece by piece to a changed one with an automated teacher answering
//! what the record does not hold ([`Recorded::rerun`]).

use super::{Answer, Giver, Need, Protocol, SimulatedTeacher, Teacher};
use crate::world::{StateId, Teachable, Trajectory};
use serde::Serialize;
use std::collections::VecDeque;

/// What a demonstration is for: its start and its target (`None`: the goal, a full task).
type Piece = (StateId, Option<StateId>);

/// One recorded demonstration: its number in the session's D (1-based), the piece it was for,
/// the path and who gave it.
struct Given {
    n: usize,
    piece: Piece,
    traj: Trajectory,
    giver: Giver,
}

/// How many demonstrations of a rerun came from the record and how many from the automated
/// teacher, with their steps (`replay --session --json`'s `"answers"`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Tally {
    /// Recorded demonstrations given again.
    pub recorded: usize,
    /// Their steps.
    pub recorded_steps: usize,
    /// Demonstrations the automated teacher gave (what the record does not hold).
    pub automated: usize,
    /// Their steps.
    pub automated_steps: usize,
    /// Recorded demonstrations not given (so far).
    pub unused: usize,
}

/// A teacher that gives a saved session's recorded answers again.
pub struct Recorded {
    /// The demonstrations that answered a need.
    demos: VecDeque<Given>,
    /// The demonstrations given unasked, with the curve length they were given at.
    extras: VecDeque<(usize, Given)>,
    subgoals: Vec<StateId>,
    /// Who answers what the record does not hold (a rerun with a changed learner); `None`: the
    /// record is given in order and ends where it ends.
    fallback: Option<SimulatedTeacher>,
    tally: Tally,
}

impl Recorded {
    /// The answers recorded in `protocol` (a saved session's), given in order: for a rerun with
    /// the learner the session was taught with, which asks for them in the same order.
    pub fn new(protocol: &Protocol) -> Self {
        let given = |(i, d): (usize, &super::DemoRecord)| Given {
            n: i + 1,
            piece: d
                .request
                .as_ref()
                .map_or((d.traj.first(), None), |r| (r.from, r.to)),
            traj: d.traj.clone(),
            giver: d.giver,
        };
        let numbered = || protocol.demos().iter().enumerate();
        Recorded {
            demos: numbered()
                .filter(|(_, d)| d.extra_after.is_none())
                .map(given)
                .collect(),
            extras: numbered()
                .filter_map(|(i, d)| d.extra_after.map(|at| (at, given((i, d)))))
                .collect(),
            subgoals: protocol.subgoals().to_vec(),
            fallback: None,
            tally: Tally::default(),
        }
    }

    /// The answers recorded in `protocol`, for a changed learner: a recorded demonstration is
    /// given whenever the learner asks for the same piece (the same start and target; the first
    /// such not given yet), the recorded stars whenever it asks for stars (if the session has
    /// any), and `fallback` answers the rest.
    pub fn rerun(protocol: &Protocol, fallback: SimulatedTeacher) -> Self {
        Recorded {
            fallback: Some(fallback),
            ..Recorded::new(protocol)
        }
    }

    /// Whether an automated teacher answers what the record does not hold ([`Recorded::rerun`]).
    pub fn has_fallback(&self) -> bool {
        self.fallback.is_some()
    }

    /// The automated teacher that answered what the record does not hold, given back.
    pub fn take_fallback(&mut self) -> Option<SimulatedTeacher> {
        self.fallback.take()
    }

    /// Recorded demonstrations not given yet.
    pub fn remaining(&self) -> usize {
        self.demos.len() + self.extras.len()
    }

    /// The demonstrations given so far, by where they came from.
    pub fn tally(&self) -> Tally {
        Tally {
            unused: self.remaining(),
            ..self.tally
        }
    }

    /// The numbers (1-based, in the session's D) of the recorded demonstrations not given yet,
    /// in order: what a rerun that ended did not use.
    pub fn unused(&self) -> Vec<usize> {
        let mut n: Vec<usize> = (self.demos.iter().map(|d| d.n))
            .chain(self.extras.iter().map(|e| e.1.n))
            .collect();
        n.sort_unstable();
        n
    }

    /// The recorded demonstration to give for `piece`: the next in order, or with a fallback
    /// the first recorded for that piece.
    fn recorded_for(&mut self, piece: Piece) -> Option<Given> {
        if self.fallback.is_none() {
            return self.demos.pop_front();
        }
        let at = self.demos.iter().position(|g| g.piece == piece)?;
        self.demos.remove(at)
    }

    /// Count `g` as given from the record.
    fn give(&mut self, g: Given) -> (Trajectory, Giver) {
        self.tally.recorded += 1;
        self.tally.recorded_steps += g.traj.len();
        (g.traj, g.giver)
    }
}

impl Teacher for Recorded {
    fn answer(&mut self, world: &dyn Teachable, need: &Need) -> Option<Answer> {
        let piece = match need {
            Need::FullDemo { from } => (*from, None),
            Need::PartialDemo(r) => (r.from, r.to),
            Need::Subgoals if self.fallback.is_none() || !self.subgoals.is_empty() => {
                return Some(Answer::Subgoals(self.subgoals.clone()));
            }
            Need::Subgoals => return self.fallback.as_mut()?.answer(world, need),
            Need::Train | Need::Done => return None,
        };
        if let Some(g) = self.recorded_for(piece) {
            let (t, giver) = self.give(g);
            return Some(Answer::Demo(t, giver));
        }
        let answer = self.fallback.as_mut()?.answer(world, need)?;
        if let Answer::Demo(t, _) = &answer {
            self.tally.automated += 1;
            self.tally.automated_steps += t.len();
        }
        Some(answer)
    }

    fn extra(&mut self, _world: &dyn Teachable, curve_points: usize) -> Option<Answer> {
        if self.extras.front()?.0 != curve_points {
            return None;
        }
        let (_, g) = self.extras.pop_front()?;
        let (t, giver) = self.give(g);
        Some(Answer::ExtraDemo(t, giver))
    }
}
