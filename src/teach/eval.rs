//! Test-task evaluation: greedy rollouts of the learned policy from the map's test starts.
//!
//! Each rollout is judged in steps (as always) and in its true cost, the sum of the hidden
//! entry costs of the states it enters; on a unit-cost map the two are equal.

use crate::irl::rollout::rollout_greedy;
use crate::irl::SoftPlan;
use crate::world::{paths, Teachable, Trajectory};
use serde::{Deserialize, Serialize};

/// Test performance of one policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "EvaluationFile")]
pub struct Evaluation {
    /// Mean steps to the goal over the test starts (the cap where the goal was not reached).
    pub mean_steps: f64,
    /// Steps from each test start (capped).
    pub steps: Vec<usize>,
    /// How many test starts reached the goal.
    pub reached: usize,
    /// True cost from each test start ([`eval_cost_cap`] where the goal was not reached).
    pub costs: Vec<f64>,
    /// Mean true cost over the test starts.
    pub mean_cost: f64,
}

/// An evaluation as saved: sessions saved before costs existed have none, and were all on
/// unit-cost maps, so their costs are their steps.
#[derive(Deserialize)]
struct EvaluationFile {
    mean_steps: f64,
    steps: Vec<usize>,
    reached: usize,
    #[serde(default, deserialize_with = "plain_some")]
    costs: Option<Vec<f64>>,
    #[serde(default, deserialize_with = "plain_some")]
    mean_cost: Option<f64>,
}

/// A value written plainly (as [`Evaluation`] serialises it, not `Some(..)`), read as `Some`.
fn plain_some<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    T::deserialize(d).map(Some)
}

impl From<EvaluationFile> for Evaluation {
    fn from(f: EvaluationFile) -> Self {
        let costs = f
            .costs
            .unwrap_or_else(|| f.steps.iter().map(|&s| s as f64).collect());
        Evaluation {
            mean_cost: f.mean_cost.unwrap_or(f.mean_steps),
            mean_steps: f.mean_steps,
            steps: f.steps,
            reached: f.reached,
            costs,
        }
    }
}

/// The evaluation cap: three times the longest shortest path from a test start.
pub fn eval_cap(world: &(impl Teachable + ?Sized)) -> usize {
    3 * oracle_steps(world).into_iter().max().unwrap_or(1).max(1)
}

/// The evaluation's cost cap: three times the largest optimal cost from a test start (what a
/// rollout that misses the goal costs).
pub fn eval_cost_cap(world: &(impl Teachable + ?Sized)) -> f64 {
    let max = oracle_cost(world).into_iter().fold(0.0, f64::max);
    3.0 * if max > 0.0 { max } else { 1.0 }
}

/// Shortest-path lengths from each test start to the goal (the oracle).
pub fn oracle_steps(world: &(impl Teachable + ?Sized)) -> Vec<usize> {
    let mdp = world.mdp();
    let preds = paths::Predecessors::new(mdp);
    let dist = paths::distances_to(mdp, &preds, &mdp.goals);
    world
        .task()
        .test_starts
        .iter()
        .map(|&s| dist[s as usize] as usize)
        .collect()
}

/// The oracle's mean steps over the test starts.
pub fn oracle_mean(world: &(impl Teachable + ?Sized)) -> f64 {
    let o = oracle_steps(world);
    o.iter().sum::<usize>() as f64 / o.len().max(1) as f64
}

/// Least costs (Dijkstra on the entry costs) from each test start to the goal.
pub fn oracle_cost(world: &(impl Teachable + ?Sized)) -> Vec<f64> {
    let mdp = world.mdp();
    let preds = paths::Predecessors::new(mdp);
    let cost = paths::costs_to(mdp, &preds, &mdp.goals);
    world
        .task()
        .test_starts
        .iter()
        .map(|&s| cost[s as usize])
        .collect()
}

/// The oracle's mean cost over the test starts (its mean steps on a unit-cost map).
pub fn oracle_cost_mean(world: &(impl Teachable + ?Sized)) -> f64 {
    let o = oracle_cost(world);
    o.iter().sum::<f64>() / o.len().max(1) as f64
}

/// One test start's final figure against its optimum (`replay --json`, results.json), so a run
/// that ends above the oracle shows where.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartCost {
    /// The test start, as the map's places are written: "(1, 12)".
    pub start: String,
    /// The greedy rollout's true cost from it ([`eval_cost_cap`] if it missed the goal).
    pub cost: f64,
    /// The least cost from it to the goal.
    pub optimum: f64,
}

/// Each test start of `eval` (an [`evaluate`] of `world`) against its least cost, in the map's
/// order.
pub fn start_costs(world: &(impl Teachable + ?Sized), eval: &Evaluation) -> Vec<StartCost> {
    world
        .task()
        .test_starts
        .iter()
        .zip(&eval.costs)
        .zip(oracle_cost(world))
        .map(|((&s, &cost), optimum)| StartCost {
            start: world.state_label(s),
            cost,
            optimum,
        })
        .collect()
}

/// Most steps a cost-capped rollout may take, whatever the entry costs.
const MAX_EVAL_STEPS: f64 = 1e6;

/// The greedy rollout of `plan` from each test start, in the map's order, as [`evaluate`] judges
/// them (long enough for both caps; the TUI draws them).
pub fn test_rollouts(world: &(impl Teachable + ?Sized), plan: &SoftPlan) -> Vec<Trajectory> {
    let mdp = world.mdp();
    let cap = eval_cap(world);
    let cost_cap = eval_cost_cap(world);
    // Enough steps to spend the cost cap on the cheapest cells (one rollout serves both caps:
    // a longer greedy rollout only extends a shorter one).
    let cheapest = mdp.cost.iter().copied().fold(f64::INFINITY, f64::min);
    let by_cost = (cost_cap / cheapest).ceil().min(MAX_EVAL_STEPS);
    let horizon = cap.max(if by_cost.is_finite() {
        by_cost as usize
    } else {
        cap
    });
    world
        .task()
        .test_starts
        .iter()
        .map(|&s| rollout_greedy(mdp, plan, s, horizon))
        .collect()
}

/// Roll out `plan` greedily from every test start: in steps up to [`eval_cap`], in cost up to
/// [`eval_cost_cap`] (a rollout that misses the goal within either counts as that cap).
///
/// Greedy rollouts are deterministic, so the paper's five evaluation runs per test task would
/// all agree; one is enough, and every method is evaluated the same way.
pub fn evaluate(world: &(impl Teachable + ?Sized), plan: &SoftPlan) -> Evaluation {
    let mdp = world.mdp();
    let cap = eval_cap(world);
    let cost_cap = eval_cost_cap(world);
    let mut steps = Vec::with_capacity(world.task().test_starts.len());
    let mut costs = Vec::with_capacity(world.task().test_starts.len());
    let mut reached = 0;
    for run in test_rollouts(world, plan) {
        let at_goal = mdp.is_goal(run.last());
        if at_goal && run.len() <= cap {
            reached += 1;
            steps.push(run.len());
        } else {
            steps.push(cap);
        }
        let cost = mdp.path_cost(&run.states);
        costs.push(if at_goal && cost <= cost_cap {
            cost
        } else {
            cost_cap
        });
    }
    Evaluation {
        mean_steps: steps.iter().sum::<usize>() as f64 / steps.len().max(1) as f64,
        steps,
        reached,
        mean_cost: costs.iter().sum::<f64>() / costs.len().max(1) as f64,
        costs,
    }
}
