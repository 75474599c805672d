//! Test-task evaluation: greedy rollouts of the learned policy from the map's test starts.

use crate::irl::rollout::rollout_greedy;
use crate::irl::SoftPlan;
use crate::world::{paths, World};
use serde::{Deserialize, Serialize};

/// Test performance of one policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Mean steps to the goal over the test starts (the cap where the goal was not reached).
    pub mean_steps: f64,
    /// Steps from each test start (capped).
    pub steps: Vec<usize>,
    /// How many test starts reached the goal.
    pub reached: usize,
}

/// The evaluation cap: three times the longest shortest path from a test start.
pub fn eval_cap(world: &World) -> usize {
    3 * oracle_steps(world).into_iter().max().unwrap_or(1).max(1)
}

/// Shortest-path lengths from each test start to the goal (the oracle).
pub fn oracle_steps(world: &World) -> Vec<usize> {
    let mdp = &world.mdp;
    let preds = paths::Predecessors::new(mdp);
    let dist = paths::distances_to(mdp, &preds, &mdp.goals);
    world
        .test_starts
        .iter()
        .map(|&s| dist[s as usize] as usize)
        .collect()
}

/// The oracle's mean steps over the test starts.
pub fn oracle_mean(world: &World) -> f64 {
    let o = oracle_steps(world);
    o.iter().sum::<usize>() as f64 / o.len().max(1) as f64
}

/// Roll out `plan` greedily from every test start, up to [`eval_cap`] steps each.
///
/// Greedy rollouts are deterministic, so the paper's five evaluation runs per test task would
/// all agree; one is enough, and every method is evaluated the same way.
pub fn evaluate(world: &World, plan: &SoftPlan) -> Evaluation {
    let cap = eval_cap(world);
    let mut steps = Vec::with_capacity(world.test_starts.len());
    let mut reached = 0;
    for &s in &world.test_starts {
        let run = rollout_greedy(&world.mdp, plan, s, cap);
        if world.mdp.is_goal(run.last()) {
            reached += 1;
            steps.push(run.len());
        } else {
            steps.push(cap);
        }
    }
    Evaluation {
        mean_steps: steps.iter().sum::<usize>() as f64 / steps.len().max(1) as f64,
        steps,
        reached,
    }
}
