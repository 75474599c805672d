//! The seam between the protocol and whoever answers it; the automated expert (imperfect
//! teachers are in [`super::imperfect`]).

use super::protocol::{Answer, Giver, Need};
use crate::world::{paths, Target, Teachable};

/// Whoever answers the protocol's demonstration and subgoal requests.
pub trait Teacher {
    /// Answer `need` now, or `None` if this teacher cannot (training is not a teacher's job).
    fn answer(&mut self, world: &dyn Teachable, need: &Need) -> Option<Answer>;

    /// A demonstration nobody asked for ([`Answer::ExtraDemo`]) to give now, when the protocol
    /// has `curve_points` points and takes one: only a recorded session has any (the person
    /// gave them in `teach`), so that a replay gives them where they were given.
    fn extra(&mut self, _world: &dyn Teachable, _curve_points: usize) -> Option<Answer> {
        None
    }
}

/// The automated expert: least-cost paths (Dijkstra on the hidden entry costs, shortest paths on
/// a unit-cost map; lowest action first on ties) and the map's subgoals.
#[derive(Debug, Clone, Copy, Default)]
pub struct AutoExpert;

impl Teacher for AutoExpert {
    fn answer(&mut self, world: &dyn Teachable, need: &Need) -> Option<Answer> {
        let mdp = world.mdp();
        match need {
            Need::FullDemo { from } => {
                paths::shortest_path(mdp, *from, &mdp.goals).map(|t| Answer::Demo(t, Giver::Expert))
            }
            Need::PartialDemo(req) => {
                paths::shortest_path(mdp, req.from, &Target::from(req.to).states(mdp))
                    .map(|t| Answer::Demo(t, Giver::Expert))
            }
            Need::Subgoals => Some(Answer::Subgoals(world.task().subgoals.clone())),
            Need::Train | Need::Done => None,
        }
    }
}
