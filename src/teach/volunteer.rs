//! A simulated person who presses `m` (`--volunteer N`): a demonstration nobody asked for,
//! given when the test figure stays above the oracle's and the agent asks nothing.
//!
//! In `teach` a person sees the chart and may press `m` to demonstrate from a start of their
//! choosing; `replay`'s automated teacher never did, so a run that stopped asking while wrong
//! stayed wrong. This person demonstrates the whole task, with the expert's least-cost path,
//! from the state where the agent's own route costs most above the best: never a test start
//! or a goal (the test stays a test). Each volunteered demonstration is an
//! [`Answer::ExtraDemo`], counted in the demonstration steps and saved like a person's `m`.

use super::eval::{eval_cap, eval_cost_cap, oracle_cost_mean};
use super::protocol::{Answer, Giver, Need, Protocol};
use super::verdict::WITHIN_ORACLE;
use crate::irl::rollout::rollout_greedy;
use crate::irl::SoftPlan;
use crate::world::{paths, StateId, Target, World};

/// Whether the person volunteers now: the protocol would train next and takes an extra
/// demonstration, nothing was asked or given since the last test, the test figure is more
/// than [`WITHIN_ORACLE`] above the oracle's, and fewer than the budget (`volunteer` in the
/// protocol's settings) were given unasked.
pub fn wants(world: &World, protocol: &Protocol) -> bool {
    let budget = protocol.config().volunteer;
    let given = (protocol.demos().iter())
        .filter(|d| d.extra_after.is_some())
        .count();
    let Some(last) = protocol.curve().last() else {
        return false;
    };
    budget > given
        && protocol.need() == Need::Train
        && protocol.takes_extra_demo()
        && last.demo_steps == protocol.demo_steps()
        && last.eval.mean_cost > WITHIN_ORACLE * oracle_cost_mean(world)
}

/// The state the person demonstrates from: of every state but the goals and the test starts
/// from which a goal can be reached, the one whose greedy route under `plan` costs most above
/// the least cost (a route that does not arrive costs [`eval_cost_cap`]); ties go to the
/// lowest state. `None` when the agent's route is a least-cost one from every such state.
pub fn worst_start(world: &World, plan: &SoftPlan) -> Option<StateId> {
    let mdp = &world.mdp;
    let goals = Target::from(None).states(mdp);
    let best = paths::costs_to(mdp, &paths::Predecessors::new(mdp), &goals);
    let (cap, cost_cap) = (eval_cap(world), eval_cost_cap(world));
    let mut worst: Option<(f64, StateId)> = None;
    for s in 0..mdp.n_states as StateId {
        let least = best[s as usize];
        if mdp.is_goal[s as usize] || world.task.test_starts.contains(&s) || !least.is_finite() {
            continue;
        }
        let run = rollout_greedy(mdp, plan, s, cap);
        let cost = match mdp.is_goal[run.last() as usize] {
            true => mdp.path_cost(&run.states),
            false => cost_cap,
        };
        let excess = cost - least;
        if excess > 1e-9 && worst.is_none_or(|(w, _)| excess > w) {
            worst = Some((excess, s));
        }
    }
    worst.map(|(_, s)| s)
}

/// The volunteered demonstration: the expert's least-cost path from [`worst_start`].
pub fn demonstration(world: &World, plan: &SoftPlan) -> Option<Answer> {
    let from = worst_start(world, plan)?;
    let demo = paths::shortest_path(&world.mdp, from, &world.mdp.goals)?;
    Some(Answer::ExtraDemo(demo, Giver::Expert))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::teach::protocol::{Method, ProtocolConfig, ProtocolVariant};
    use crate::teach::{AutoExpert, Teacher};
    use crate::world::map_file::load_world;

    fn grid16() -> World {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid16.ron");
        load_world(&path).unwrap()
    }

    /// A deterministic plan: a least-cost step everywhere, but staying put on `lazy` states.
    fn plan(world: &World, lazy: &[StateId]) -> SoftPlan {
        SoftPlan::expert_but(&world.mdp, lazy)
    }

    /// The person picks where the agent goes most wrong, never a test start or a goal, and
    /// nothing when the agent is right everywhere.
    #[test]
    fn the_start_is_where_the_agent_is_worst_and_never_a_test_start() {
        let w = grid16();
        assert_eq!(worst_start(&w, &plan(&w, &[])), None);
        let wrong = w.task.train_starts[0];
        let mut lazy = w.task.test_starts.clone();
        lazy.push(wrong);
        let from = worst_start(&w, &plan(&w, &lazy)).expect("somewhere to teach");
        assert!(!w.task.test_starts.contains(&from) && !w.mdp.is_goal[from as usize]);
        let Some(Answer::ExtraDemo(demo, Giver::Expert)) = demonstration(&w, &plan(&w, &lazy))
        else {
            panic!("an expert's extra demonstration")
        };
        assert_eq!(demo.first(), from);
        assert!(w.mdp.is_goal[demo.last() as usize]);
    }

    /// An agent right on its training starts but stuck at the test starts asks nothing; the
    /// person volunteers once per budget unit, only after a test that showed nothing new, and
    /// never when the budget is 0.
    #[test]
    fn the_person_volunteers_when_the_figure_stays_high_and_nothing_is_asked() {
        let w = grid16();
        // Lazy at the test starts no training route passes.
        let right = plan(&w, &[]);
        let cap = eval_cap(&w);
        let routes: Vec<StateId> = (w.task.train_starts.iter().chain(&w.task.subgoals))
            .flat_map(|&s| rollout_greedy(&w.mdp, &right, s, cap).states)
            .collect();
        let off: Vec<StateId> = (w.task.test_starts.iter())
            .filter(|s| !routes.contains(s))
            .copied()
            .collect();
        assert!(!off.is_empty());
        let lazy = plan(&w, &off);
        for budget in [0, 1] {
            let cfg = ProtocolConfig {
                volunteer: budget,
                ..ProtocolConfig::for_world(&w)
            };
            assert_eq!(cfg.protocol, ProtocolVariant::Robust);
            let mut p = Protocol::new(&w, Method::HiIrl, cfg, 1);
            while !matches!(p.need(), Need::Train) {
                let a = AutoExpert.answer(&w, &p.need()).unwrap();
                p.answer(&w, a).unwrap();
            }
            assert!(!wants(&w, &p), "before any test");
            p.answer(&w, Answer::Trained(lazy.clone())).unwrap();
            assert_eq!(p.need(), Need::Train, "nothing asked");
            assert_eq!(wants(&w, &p), budget == 1);
            if budget == 1 {
                let from = w.task.train_starts[0];
                let demo = paths::shortest_path(&w.mdp, from, &w.mdp.goals).unwrap();
                p.answer(&w, Answer::ExtraDemo(demo, Giver::Expert))
                    .unwrap();
                assert!(!wants(&w, &p), "given at this point already");
                p.answer(&w, Answer::Trained(lazy.clone())).unwrap();
                assert!(!wants(&w, &p), "the budget is spent");
            }
        }
    }
}
