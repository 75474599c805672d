//! The deterministic optimal policy of a reward (hard value iteration): how the agent acts on
//! what it learned, free of the soft policy's entropy bonus.
//!
//! MaxEnt training needs the soft policy, whose values add up to `ln 5` a step (on a grid or the
//! lot; `ln` of the number of actions in general) for states with many distinct moves, so its
//! greedy route prefers open ground to an edge or a corridor when the learned reward's scale is
//! small. The policy optimal for the learned reward does not
//! depend on that scale (nor on a constant added to every state's reward, with absorbing goals):
//! it is the standard way to act on, and to judge, a learned reward.

use super::soft_vi::SoftPlan;
use super::PlannerConfig;
use crate::world::{Mdp, StateId};
use serde::{Deserialize, Serialize};

/// How the agent acts on its learned reward (`--act`): in its attempts and in the test.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Act {
    /// The soft policy's most probable action (what every run before `--act` did).
    #[default]
    Soft,
    /// The deterministic optimal policy of the learned reward ([`optimal_plan`]).
    Optimal,
}

crate::choice::choices!(Act { Soft => "soft", Optimal => "optimal" });

impl Act {
    /// Whether this is [`Act::Soft`] (absent from saves and results when so).
    pub fn is_soft(&self) -> bool {
        *self == Act::Soft
    }
}

/// Values within this of the best count as tied; ties go to the lowest action index, as
/// [`SoftPlan::greedy_action`] breaks them.
const TIE: f64 = 1e-9;

/// The optimal values `V(s) = r(s) + gamma max_a V(s'_a)` (absorbing goals: `r / (1 - gamma)`)
/// by Gauss-Seidel sweeps to `cfg.vi_tol` (at most `cfg.max_sweeps`), and a one-hot policy on
/// the best action of each state.
pub fn optimal_plan(mdp: &Mdp, reward: &[f64], cfg: &PlannerConfig) -> SoftPlan {
    assert_eq!(reward.len(), mdp.n_states, "one reward per state");
    let gamma = cfg.gamma;
    let absorbing = |s: usize| cfg.absorbing_goals && mdp.is_goal[s];
    // A pessimistic start (the value of the least reward forever): values only rise.
    let floor = reward.iter().copied().fold(f64::INFINITY, f64::min) / (1.0 - gamma);
    let mut v: Vec<f64> = (0..mdp.n_states)
        .map(|s| {
            if absorbing(s) {
                reward[s] / (1.0 - gamma)
            } else {
                floor
            }
        })
        .collect();
    let mut sweeps = 0;
    let mut converged = false;
    while sweeps < cfg.max_sweeps {
        sweeps += 1;
        let mut delta: f64 = 0.0;
        let pass = |s: usize, v: &mut Vec<f64>, delta: &mut f64| {
            if absorbing(s) {
                return;
            }
            let best = mdp
                .successors(s as StateId)
                .iter()
                .map(|&t| v[t as usize])
                .fold(f64::NEG_INFINITY, f64::max);
            let new = reward[s] + gamma * best;
            *delta = delta.max((new - v[s]).abs());
            v[s] = new;
        };
        if sweeps % 2 == 1 {
            (0..mdp.n_states).for_each(|s| pass(s, &mut v, &mut delta));
        } else {
            (0..mdp.n_states)
                .rev()
                .for_each(|s| pass(s, &mut v, &mut delta));
        }
        if delta <= cfg.vi_tol * 1e-3 {
            converged = true;
            break;
        }
    }
    let mut policy = vec![0.0; mdp.n_states * mdp.n_actions];
    for s in 0..mdp.n_states {
        let out = &mut policy[s * mdp.n_actions..(s + 1) * mdp.n_actions];
        if absorbing(s) {
            out.iter_mut().for_each(|p| *p = 1.0 / mdp.n_actions as f64);
            continue;
        }
        let succ = mdp.successors(s as StateId);
        let best = succ
            .iter()
            .map(|&t| v[t as usize])
            .fold(f64::NEG_INFINITY, f64::max);
        let a = succ
            .iter()
            .position(|&t| v[t as usize] >= best - TIE * best.abs().max(1.0))
            .unwrap_or(0);
        out[a] = 1.0;
    }
    SoftPlan {
        v,
        policy,
        sweeps,
        converged,
        reward: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::rollout::rollout_greedy;
    use crate::world::{map_file::load_world, paths};

    fn terrain16() -> crate::world::World {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/terrain16.ron");
        load_world(&path).unwrap()
    }

    /// Acting optimally on the true reward (each state's entry cost, negated; the goal 0) with a
    /// discount near 1 walks a least-cost route from every test start.
    #[test]
    fn the_optimal_plan_of_the_true_reward_is_least_cost() {
        let world = terrain16();
        let mdp = &world.mdp;
        let reward: Vec<f64> = (0..mdp.n_states)
            .map(|s| if mdp.is_goal[s] { 0.0 } else { -mdp.cost[s] })
            .collect();
        let cfg = PlannerConfig {
            gamma: 0.9999,
            ..PlannerConfig::default()
        };
        let plan = optimal_plan(mdp, &reward, &cfg);
        assert!(plan.converged);
        let preds = paths::Predecessors::new(mdp);
        let best = paths::costs_to(mdp, &preds, &mdp.goals);
        for &s in &world.task.test_starts {
            let run = rollout_greedy(mdp, &plan, s, 10 * mdp.n_states);
            assert!(mdp.is_goal[run.last() as usize]);
            let cost = mdp.path_cost(&run.states);
            assert!(
                (cost - best[s as usize]).abs() < 1e-9,
                "{cost} against {}",
                best[s as usize]
            );
        }
    }

    /// Scaling or shifting the reward (goals too: they are absorbing) scales and shifts every
    /// value alike, so the policy stays the same wherever no two moves tie.
    #[test]
    fn the_optimal_policy_ignores_scale_and_shift() {
        let world = terrain16();
        let mdp = &world.mdp;
        let cfg = PlannerConfig::default();
        let reward: Vec<f64> = (0..mdp.n_states)
            .map(|s| -mdp.cost[s] + 0.01 * (s % 7) as f64)
            .collect();
        let a = optimal_plan(mdp, &reward, &cfg);
        let moved: Vec<f64> = reward.iter().map(|r| 3.0 * r + 5.0).collect();
        let b = optimal_plan(mdp, &moved, &cfg);
        let shift = 5.0 / (1.0 - cfg.gamma);
        for s in 0..mdp.n_states {
            assert!((b.v[s] - (3.0 * a.v[s] + shift)).abs() < 1e-4, "state {s}");
            let mut next: Vec<f64> = mdp
                .successors(s as StateId)
                .iter()
                .map(|&t| a.v[t as usize])
                .collect();
            next.sort_by(|x, y| y.total_cmp(x));
            next.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
            if next.len() < 2 || next[0] - next[1] > 1e-6 {
                assert_eq!(
                    a.greedy_action(s as StateId),
                    b.greedy_action(s as StateId),
                    "state {s}"
                );
            }
        }
    }
}
