//! A round after training (Steps 2 and 3 of Algorithm 1): the test evaluation, the agent's
//! attempts at each subtask from this round's starts, how each is judged, and the requests a
//! struggle becomes.

use super::guard::StartCheck;
use super::{Ask, Attempt, AttemptStarts, CurvePoint, Method, Phase, Protocol, Request};
use crate::irl::rollout::rollout_until;
use crate::irl::SoftPlan;
use crate::teach::eval::evaluate;
use crate::world::limits::MAX_STEP_THR;
use crate::world::{paths, StateId, Target, Teachable, Trajectory};

impl Protocol {
    /// Evaluate, record the curve point, then run this round's attempts (Step 2) and queue the
    /// partial demonstrations they call for (Step 3), or finish.
    pub(super) fn after_training(
        &mut self,
        world: &(impl Teachable + ?Sized),
        plan: &SoftPlan,
        kept: Vec<StateId>,
    ) {
        self.curve.push(CurvePoint {
            round: self.round,
            demo_steps: self.demo_steps(),
            eval: evaluate(world, plan),
            kept,
        });
        if self.round >= self.cfg.rounds {
            self.phase = Phase::Done;
            return;
        }
        self.round += 1;
        if self.method == Method::MaxEnt {
            self.next_from = self.random_train_start(world);
            self.phase = Phase::MaxEntDemo;
            return;
        }
        self.last_attempts.clear();
        self.last_targets.clear();
        let starts: Vec<StateId> = match self.cfg.attempt_starts {
            AttemptStarts::Draw => (0..self.cfg.attempts.max(1))
                .map(|_| self.random_train_start(world))
                .collect(),
            AttemptStarts::All => world.train_starts(),
        };
        for &start in &starts {
            self.attempt(world, plan, start);
        }
        self.recheck(world, plan, &starts);
        if self.cfg.ask == Ask::Ambiguous {
            self.attempt_where_newly_stuck(world, plan);
        }
        if self.pending.is_empty() && self.cfg.ask == Ask::Ambiguous {
            self.ask_where_ambiguous(world, plan);
        }
        if self.pending.is_empty() && self.cfg.stop_when_solved {
            self.phase = Phase::Done;
        } else if self.pending.is_empty() {
            // Nothing to demonstrate this round: train again (the policy is unchanged, so the
            // next round draws a new start).
            self.phase = Phase::Train;
        } else {
            self.phase = Phase::Requests;
        }
    }

    /// Step 2 from `start`: try each subtask in turn; a struggle becomes a failure and a request.
    /// Under [`ProtocolVariant::Paper`] the chain is every star, in order, and every subtask is
    /// judged (Algorithm 1 as written); the other variants fit the chain to the start
    /// ([`Protocol::route_chain`]) and/or judge the whole task first.
    fn attempt(&mut self, world: &(impl Teachable + ?Sized), plan: &SoftPlan, start: StateId) {
        let mdp = world.mdp();
        let variant = self.cfg.protocol;
        let whole_first = variant.whole_task_first();
        let mut whole_failure = None;
        if whole_first {
            match self.judge(world, plan, start, None) {
                Some((run, true)) => {
                    self.record(run, true, None);
                    if self.cfg.protocol.recheck_passed() && !self.passed.contains(&start) {
                        self.passed.push(start);
                    }
                    return;
                }
                Some((run, false)) => whole_failure = Some(run),
                None => return,
            }
        }
        let mut chain: Vec<Option<StateId>> = if variant.per_start_chains() {
            self.route_chain(world, start)
        } else {
            self.subgoals
                .iter()
                .filter(|&&g| !Target::State(g).reached(mdp, start))
                .map(|&g| Some(g))
                .collect()
        };
        chain.push(None);
        let mut from = start;
        for target in chain {
            let Some((run, ok)) = self.judge(world, plan, from, target) else {
                continue;
            };
            let end = run.last();
            self.record(run.clone(), ok, target);
            if !ok {
                self.failures.push(run.clone());
                self.pending.push_back(Request {
                    from,
                    to: target,
                    attempt: run,
                    round: self.round,
                    unsure: None,
                });
                // The whole task is split at its first failed subtask only.
                if self.method == Method::Wos || whole_first {
                    return;
                }
            }
            // The next subtask starts where this one ended when it was reached (a state of the
            // subgoal's region, the subgoal itself on exact maps), at the subgoal otherwise.
            match target {
                Some(_) if ok => from = end,
                Some(g) => from = g,
                None => break,
            }
        }
        // Every subtask passed on its own, but the whole task did not fit its budget: a full
        // demonstration from the start.
        if let Some(run) = whole_failure {
            self.record(run.clone(), false, None);
            self.failures.push(run.clone());
            self.pending.push_back(Request {
                from: start,
                to: None,
                attempt: run,
                round: self.round,
                unsure: None,
            });
        }
    }

    /// After a round that trained on a new answer (its curve point has more demonstration steps
    /// than the one before): attempt again every
    /// start whose whole task passed before (but this round's own `starts`), so a failure there
    /// becomes a request like any struggle ([`ProtocolVariant::recheck_passed`]).
    ///
    /// [`ProtocolVariant::recheck_passed`]: super::ProtocolVariant::recheck_passed
    fn recheck(&mut self, world: &(impl Teachable + ?Sized), plan: &SoftPlan, starts: &[StateId]) {
        if !self.cfg.protocol.recheck_passed() || !self.trained_on_new_answer() {
            return;
        }
        let again: Vec<StateId> = (self.passed.iter())
            .filter(|s| !starts.contains(s))
            .copied()
            .collect();
        for start in again {
            self.attempt(world, plan, start);
        }
    }

    /// Whether the round just recorded trained on a new answer: its curve point has more
    /// demonstration steps than the one before.
    fn trained_on_new_answer(&self) -> bool {
        match self.curve.as_slice() {
            [.., before, now] => now.demo_steps > before.demo_steps,
            _ => false,
        }
    }

    /// Where the agent never asks from on its own: a test start (the test would learn its
    /// answer) or where a demonstration already started.
    fn not_asked_from(&self, world: &(impl Teachable + ?Sized)) -> Vec<StateId> {
        let demo_starts = self.demos.iter().map(|d| d.traj.first());
        (world.task().test_starts.iter().copied())
            .chain(demo_starts)
            .collect()
    }

    /// After a round that trained on a new answer: when its every attempt passed but the
    /// agent's greedy route now never reaches a goal from states from which the round before's
    /// did (it stays, or goes round a loop), an attempt from the one of them that most stuck
    /// routes pass through (never a test start, a goal or where a demonstration started). It
    /// fails, and is asked about like any struggle: the answer broke something the agent could
    /// do, and it knows without any test. Remembers where it is stuck for the next round.
    fn attempt_where_newly_stuck(&mut self, world: &(impl Teachable + ?Sized), plan: &SoftPlan) {
        let mdp = world.mdp();
        let counts = crate::irl::rollout::stuck_counts(mdp, plan);
        let now: Vec<StateId> = (0..mdp.n_states as StateId)
            .filter(|&s| counts[s as usize] > 0)
            .collect();
        let Some(before) = self.stuck.replace(now) else {
            return;
        };
        if !self.trained_on_new_answer() || !self.pending.is_empty() {
            return;
        }
        let off = self.not_asked_from(world);
        let best = (self.stuck.iter().flatten().copied())
            .filter(|s| before.binary_search(s).is_err() && !off.contains(s))
            .max_by_key(|&s| (counts[s as usize], std::cmp::Reverse(s)));
        if let Some(s) = best {
            self.attempt(world, plan, s);
        }
    }

    /// When every attempt passed: a demonstration from the state where the plausible rewards
    /// drive the most different routes ([`super::ambiguity`]), never from a test start, a goal or
    /// where a demonstration already started, to where those routes meet again.
    fn ask_where_ambiguous(&mut self, world: &(impl Teachable + ?Sized), plan: &SoftPlan) {
        let mdp = world.mdp();
        let off = self.not_asked_from(world);
        let candidates: Vec<StateId> = (0..mdp.n_states as StateId)
            .filter(|&s| !mdp.is_goal[s as usize] && !off.contains(&s))
            .collect();
        let asked_before = (self.demos.iter())
            .filter(|d| d.request.as_ref().is_some_and(|r| r.unsure.is_some()))
            .count();
        if asked_before >= super::AMBIGUITY_REQUESTS {
            return;
        }
        let demos = self.demo_trajs();
        let Some(q) = super::ambiguity::most_ambiguous(mdp, &plan.reward, &demos, &candidates)
        else {
            return;
        };
        // The piece where the plausible routes part, to where they meet again (the whole
        // task when they part to the end); the agent's own route shown up to there.
        let to = q.rejoin.filter(|&r| !mdp.is_goal[r as usize]);
        let cap = crate::teach::eval::eval_cap(world);
        let targets = Target::from(to).states(mdp);
        let run = rollout_until(
            mdp,
            q.from,
            cap,
            |s| targets.contains(&s),
            |s| plan.greedy_action(s),
        );
        self.record(run.clone(), true, to);
        self.pending.push_back(Request {
            from: q.from,
            to,
            attempt: run,
            round: self.round,
            unsure: Some(q.disagreement),
        });
    }

    /// Keep an attempt for display, with its target unless the variant is `paper`.
    fn record(&mut self, run: Trajectory, ok: bool, target: Option<StateId>) {
        self.last_attempts.push(Attempt { traj: run, ok });
        if !self.cfg.protocol.is_paper() {
            self.last_targets.push(target);
        }
    }

    /// The agent's greedy attempt from `from` to `target` (`None`: a goal) and whether it
    /// succeeded: reached within `step_min + step_thr` steps and, on a map with terrain costs,
    /// within `cost_thr` of the least cost. `None` when no path exists.
    fn judge(
        &self,
        world: &(impl Teachable + ?Sized),
        plan: &SoftPlan,
        from: StateId,
        target: Option<StateId>,
    ) -> Option<(Trajectory, bool)> {
        let mdp = world.mdp();
        let check = StartCheck::new(mdp, from, target, self.cfg.step_thr, self.cfg.cost_thr)?;
        Some(check.attempt(mdp, plan))
    }

    /// The stars on a near-optimal route from `start` to the goal, in the route's order: those
    /// whose region holds a state through which the least cost to the goal is within the slack
    /// of the best (`cost_thr` on a map with terrain costs, `step_thr` steps on a unit-cost map),
    /// ordered by the least cost from `start` to such a state. The referee uses the map's true
    /// costs, as it does to judge a struggle.
    fn route_chain(
        &self,
        world: &(impl Teachable + ?Sized),
        start: StateId,
    ) -> Vec<Option<StateId>> {
        let mdp = world.mdp();
        let preds = paths::Predecessors::new(mdp);
        let to_goal = paths::costs_to(mdp, &preds, &Target::from(None).states(mdp));
        let best = to_goal[start as usize];
        if !best.is_finite() {
            return Vec::new();
        }
        let slack = if mdp.unit_costs() {
            f64::from(self.cfg.step_thr.min(MAX_STEP_THR))
        } else {
            self.cfg.cost_thr
        };
        let from_start = paths::costs_from(mdp, start);
        let mut on_route: Vec<(f64, StateId)> = self
            .subgoals
            .iter()
            .filter(|&&g| !Target::State(g).reached(mdp, start))
            .filter_map(|&g| {
                Target::State(g)
                    .states(mdp)
                    .into_iter()
                    .filter(|&r| {
                        from_start[r as usize] + to_goal[r as usize] <= best + slack + 1e-9
                    })
                    .map(|r| from_start[r as usize])
                    .min_by(f64::total_cmp)
                    .map(|at| (at, g))
            })
            .collect();
        on_route.sort_by(|a, b| a.0.total_cmp(&b.0));
        on_route.into_iter().map(|(_, g)| Some(g)).collect()
    }
}
