//! Where the protocol's subgoals come from once the initial demonstrations are in: the map's
//! (asked of the teacher), random ones (HI-IRLwr), the agent's suggestions, or a simulated
//! imperfect person's (`every:K`, `jitter:R`).

use super::{Method, Phase, Protocol, SubgoalSource};
use crate::world::{StateId, Teachable};
use rand::seq::IndexedRandom;

impl Protocol {
    /// The phase after the last initial demonstration: [`Phase::Subgoals`] when the teacher is
    /// to give the map's stars, else training, with the subgoals `method` and the source draw.
    pub(super) fn after_initial_demos(&mut self, world: &(impl Teachable + ?Sized)) -> Phase {
        match (self.method, self.cfg.subgoals) {
            (Method::HiIrl, SubgoalSource::Map) => Phase::Subgoals,
            (Method::HiIrl, SubgoalSource::Random) | (Method::Wr, _) => {
                self.subgoals = self.random_subgoals(world);
                Phase::Train
            }
            (Method::HiIrl, SubgoalSource::Every(k)) => {
                self.subgoals = self.every_kth(k);
                Phase::Train
            }
            (Method::HiIrl, SubgoalSource::Jitter(r)) => {
                self.subgoals = self.jittered(world, r);
                Phase::Train
            }
            // The suggested sources: the agent chooses its own stars.
            (Method::HiIrl, source) => {
                let rule = source.rule().unwrap_or_default();
                self.subgoals =
                    crate::teach::suggest::suggest_subgoals(world, &self.demo_trajs(), rule);
                Phase::Train
            }
            _ => Phase::Train,
        }
    }

    /// HI-IRLwr: as many subgoals as the map has, drawn from the first demonstration's inner
    /// states, kept in the demonstration's order.
    fn random_subgoals(&mut self, world: &(impl Teachable + ?Sized)) -> Vec<StateId> {
        let Some(first) = self.demos.first() else {
            return Vec::new();
        };
        let inner = &first.traj.states[1..first.traj.states.len().saturating_sub(1)];
        let k = world.task().subgoals.len().min(inner.len());
        let mut picks: Vec<usize> =
            rand::seq::index::sample(&mut self.rng, inner.len(), k).into_vec();
        picks.sort_unstable();
        picks.into_iter().map(|i| inner[i]).collect()
    }

    /// `every:K`: every K-th inner state of the first demonstration, in its order (a person who
    /// stars states along the route, bottlenecks or not).
    fn every_kth(&self, k: u32) -> Vec<StateId> {
        let Some(first) = self.demos.first() else {
            return Vec::new();
        };
        let states = &first.traj.states;
        let k = (k as usize).max(1);
        (1..states.len().saturating_sub(1))
            .filter(|i| i % k == 0)
            .map(|i| states[i])
            .collect()
    }

    /// `jitter:R`: each map star moved to a state drawn uniformly from those within `r` of it
    /// ([`crate::teach::stars::near`]) that the first demonstration does not visit; a star
    /// with no such state stays where it is. Kept in the map's order, duplicates dropped.
    fn jittered(&mut self, world: &(impl Teachable + ?Sized), r: u32) -> Vec<StateId> {
        let on_demo: std::collections::HashSet<StateId> = self
            .demos
            .first()
            .map(|d| d.traj.states.iter().copied().collect())
            .unwrap_or_default();
        let mut out: Vec<StateId> = Vec::new();
        for &g in &world.task().subgoals {
            let near: Vec<StateId> = crate::teach::stars::near(world, g, r)
                .into_iter()
                .filter(|s| !on_demo.contains(s) && !world.mdp().is_goal(*s))
                .collect();
            let pick = near.choose(&mut self.rng).copied().unwrap_or(g);
            if !out.contains(&pick) {
                out.push(pick);
            }
        }
        out
    }
}
