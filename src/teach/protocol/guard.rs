//! The guard on the last round: the whole-task checks from every start the agent passed, which
//! a reward trained on the last answer must still pass, or the reward of the round before is
//! kept (no later round would notice and ask).

use super::{Ask, Protocol};
use crate::irl::rollout::rollout_until;
use crate::irl::SoftPlan;
use crate::world::limits::MAX_STEP_THR;
use crate::world::{paths, Mdp, StateId, Target, Trajectory};

/// One attempt's budget, as Step 2 judges it: from `from` to `target` within `cap` steps and, on
/// a map with terrain costs, at most `max_cost`.
#[derive(Debug, Clone, PartialEq)]
pub struct StartCheck {
    /// Where the attempt starts.
    pub from: StateId,
    /// Where it must get to (`None`: a goal).
    pub target: Option<StateId>,
    /// The step budget, `step_min + step_thr`.
    pub cap: usize,
    /// The cost budget, the least cost plus `cost_thr` (`None` on a unit-cost map).
    pub max_cost: Option<f64>,
}

impl StartCheck {
    /// The budget from `from` to `target` on `mdp` with the protocol's thresholds; `None` when no
    /// path exists.
    pub fn new(
        mdp: &Mdp,
        from: StateId,
        target: Option<StateId>,
        step_thr: u32,
        cost_thr: f64,
    ) -> Option<Self> {
        let targets = Target::from(target).states(mdp);
        // The expert's path: its steps are the budget's base (`step_min` on a unit-cost map),
        // its cost the optimal cost.
        let expert = paths::shortest_path(mdp, from, &targets)?;
        let step_min = u32::try_from(expert.len()).unwrap_or(u32::MAX);
        // Bounded and saturating: a step_thr from an unchecked source must neither wrap to a
        // short cap nor allow billions of steps.
        let cap = step_min.saturating_add(step_thr.min(MAX_STEP_THR)) as usize;
        let max_cost = (!mdp.unit_costs()).then(|| mdp.path_cost(&expert.states) + cost_thr);
        Some(StartCheck {
            from,
            target,
            cap,
            max_cost,
        })
    }

    /// The agent's greedy attempt under `plan` and whether it keeps to the budget.
    pub fn attempt(&self, mdp: &Mdp, plan: &SoftPlan) -> (Trajectory, bool) {
        let targets = Target::from(self.target).states(mdp);
        let reached = |s: StateId| targets.contains(&s);
        let run = rollout_until(mdp, self.from, self.cap, reached, |s| plan.greedy_action(s));
        let too_costly = self
            .max_cost
            .is_some_and(|max| mdp.path_cost(&run.states) > max);
        let ok = reached(run.last()) && !too_costly;
        (run, ok)
    }

    /// Whether the greedy attempt under `plan` keeps to the budget.
    pub fn passes(&self, mdp: &Mdp, plan: &SoftPlan) -> bool {
        self.attempt(mdp, plan).1
    }
}

/// The starts whose check `before` passes and `after` fails, in the checks' order, when they
/// outnumber the starts `after` passes and `before` fails; empty otherwise (the new reward broke
/// no more than it fixed, and stands).
pub fn regressions(
    mdp: &Mdp,
    checks: &[StartCheck],
    before: &SoftPlan,
    after: &SoftPlan,
) -> Vec<StateId> {
    let mut broken = Vec::new();
    let mut fixed = 0;
    for c in checks {
        match (c.passes(mdp, before), c.passes(mdp, after)) {
            (true, false) => broken.push(c.from),
            (false, true) => fixed += 1,
            _ => {}
        }
    }
    if broken.len() > fixed {
        broken
    } else {
        Vec::new()
    }
}

impl Protocol {
    /// The checks the round about to train must keep, when it is the last one and trains on a
    /// new answer, under a variant that re-checks passed starts
    /// ([`ProtocolVariant::recheck_passed`](super::ProtocolVariant::recheck_passed)) and an
    /// agent that asks where it is unsure ([`Ask::Ambiguous`]): the whole task from every
    /// start passed before and from every start this round's answers came from (what the
    /// answers should fix, weighed against what they break, [`regressions`]). Empty otherwise:
    /// an earlier round's re-check asks where it fails, a round with nothing new changes
    /// nothing, and Algorithm 1's asking (`--ask struggles`) stands as its records were made.
    pub fn last_round_guard(&self, mdp: &Mdp) -> Vec<StartCheck> {
        let last = self.round >= self.cfg.rounds;
        let new_answer = self
            .curve
            .last()
            .is_some_and(|p| self.demo_steps() > p.demo_steps);
        let guarded = self.cfg.protocol.recheck_passed() && self.cfg.ask == Ask::Ambiguous;
        if !last || !new_answer || !guarded {
            return Vec::new();
        }
        let mut starts = self.passed.clone();
        let answered = (self.demos.iter())
            .filter_map(|d| d.request.as_ref())
            .filter(|r| r.round == self.round)
            .map(|r| r.from);
        for s in answered {
            if !starts.contains(&s) {
                starts.push(s);
            }
        }
        (starts.into_iter())
            .filter_map(|s| StartCheck::new(mdp, s, None, self.cfg.step_thr, self.cfg.cost_thr))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Ask, CurvePoint, DemoRecord, Giver, Method, ProtocolConfig};
    use super::*;
    use crate::irl::{optimal::optimal_plan, PlannerConfig};
    use crate::teach::eval::evaluate;
    use crate::world::map_file::load_world;

    /// A protocol on grid12 at the last round, one start passed, one demonstration given
    /// after the last curve point: the guard is that start's whole task; a round before the
    /// last, a round with nothing new, `paper` and `--ask struggles` have none.
    #[test]
    fn only_the_last_round_on_a_new_answer_is_guarded() {
        let world = load_world("maps/grid12.ron".as_ref()).unwrap();
        let mdp = &world.mdp;
        let demo = paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
        let plan = optimal_plan(mdp, &vec![0.0; mdp.n_states], &PlannerConfig::default());
        let at_last = |cfg: ProtocolConfig, new_answer: bool, round: usize| {
            let mut p = Protocol::new(&world, Method::HiIrl, cfg, 1);
            p.round = round;
            p.passed = vec![mdp.start];
            p.curve.push(CurvePoint {
                round: round - 1,
                demo_steps: if new_answer { 0 } else { demo.len() },
                eval: evaluate(&world, &plan),
                kept: Vec::new(),
            });
            p.demos.push(DemoRecord {
                traj: demo.clone(),
                giver: Giver::Expert,
                request: None,
                extra_after: None,
            });
            p.last_round_guard(mdp)
        };
        let robust = ProtocolConfig {
            ask: Ask::Ambiguous,
            ..ProtocolConfig::for_world(&world)
        };
        assert!(robust.protocol.recheck_passed());
        let last = robust.rounds;
        let guard = at_last(robust, true, last);
        assert_eq!(guard.len(), 1);
        assert_eq!((guard[0].from, guard[0].target), (mdp.start, None));
        assert!(
            at_last(robust, true, last - 1).is_empty(),
            "not the last round"
        );
        assert!(at_last(robust, false, last).is_empty(), "nothing new");
        let struggles = ProtocolConfig {
            ask: Ask::Struggles,
            ..robust
        };
        assert!(at_last(struggles, true, last).is_empty(), "--ask struggles");
        let paper = ProtocolConfig {
            protocol: super::super::ProtocolVariant::Paper,
            ..robust
        };
        assert!(at_last(paper, true, last).is_empty(), "--protocol paper");
    }

    /// The budget is the expert's steps plus `step_thr` (and on terrain its cost plus
    /// `cost_thr`); the expert's own path keeps to it.
    #[test]
    fn the_budget_is_the_experts_plus_the_thresholds() {
        let world = load_world("maps/terrain16.ron".as_ref()).unwrap();
        let mdp = &world.mdp;
        let check = StartCheck::new(mdp, mdp.start, None, 4, 3.0).unwrap();
        let expert = paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
        assert_eq!(check.cap, expert.len() + 4);
        assert_eq!(check.max_cost, Some(mdp.path_cost(&expert.states) + 3.0));
    }

    fn plan_staying_at(world: &crate::world::World, stay: &[StateId]) -> SoftPlan {
        SoftPlan::expert_but(&world.mdp, stay)
    }

    /// A new reward that breaks one start and fixes another stands; one that breaks two and
    /// fixes one is named by the two it broke.
    #[test]
    fn what_a_reward_broke_is_weighed_against_what_it_fixed() {
        let world = load_world("maps/grid12.ron".as_ref()).unwrap();
        let mdp = &world.mdp;
        // Three states no other state's expert route passes through: staying put at one fails
        // its own check and no other.
        let expert = plan_staying_at(&world, &[]);
        let through: Vec<StateId> = (0..mdp.n_states as StateId)
            .flat_map(|s| {
                crate::irl::rollout::rollout_greedy(mdp, &expert, s, 200).states[1..].to_vec()
            })
            .collect();
        let starts: Vec<StateId> = (0..mdp.n_states as StateId)
            .filter(|s| !through.contains(s) && !mdp.is_goal[*s as usize])
            .take(3)
            .collect();
        assert_eq!(
            starts.len(),
            3,
            "grid12 has three leaves of the expert's routes"
        );
        let checks: Vec<StartCheck> = (starts.iter())
            .map(|&s| StartCheck::new(mdp, s, None, 4, 3.0).unwrap())
            .collect();
        let [a, b, c] = [starts[0], starts[1], starts[2]];
        let fails_a = plan_staying_at(&world, &[a]);
        let fails_b = plan_staying_at(&world, &[b]);
        let fails_bc = plan_staying_at(&world, &[b, c]);
        assert!(
            regressions(mdp, &checks, &fails_a, &fails_b).is_empty(),
            "1 broken, 1 fixed"
        );
        assert_eq!(regressions(mdp, &checks, &fails_a, &fails_bc), vec![b, c]);
        assert!(regressions(mdp, &checks, &fails_bc, &fails_a).is_empty());
    }

    /// A hand-edited save whose passed starts or stuck states are not the map's (or whose stuck
    /// states are out of order) is refused by the check every load runs, before any round.
    #[test]
    fn saved_passed_and_stuck_states_are_checked() {
        use super::super::CheckError;
        let world = load_world("maps/grid12.ron".as_ref()).unwrap();
        let n = world.mdp.n_states as StateId;
        let fresh = || Protocol::new(&world, Method::HiIrl, ProtocolConfig::for_world(&world), 1);
        let mut p = fresh();
        p.passed = vec![n + 3];
        assert_eq!(p.check(&world), Err(CheckError::Passed(n + 3)));
        let mut p = fresh();
        p.stuck = Some(vec![n]);
        assert_eq!(p.check(&world), Err(CheckError::Stuck));
        p.stuck = Some(vec![5, 2]);
        assert_eq!(p.check(&world), Err(CheckError::Stuck));
        p.stuck = Some(vec![2, 5]);
        assert_eq!(p.check(&world), Ok(()));
    }
}
