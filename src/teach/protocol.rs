//! Algorithm 1 (HI-IRL) and the baselines MaxEntIRL, HI-IRLwos and HI-IRLwr as one state machine.

use super::eval::{evaluate, Evaluation};
use crate::irl::rollout::rollout_until;
use crate::irl::SoftPlan;
use crate::world::limits::MAX_STEP_THR;
use crate::world::{paths, StateId, Target, Trajectory, World};
use rand::seq::IndexedRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

pub use super::config::{
    AttemptStarts, Method, ProtocolConfig, ProtocolVariant, SubgoalSource, PER_ROUND, ROUNDS,
};

/// Who gave a demonstration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Giver {
    /// The automated expert (shortest paths).
    Expert,
    /// A person at the terminal.
    Person,
}

/// A request for a (partial) demonstration: the agent struggled from `from` to `to`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// Where the demonstration must start.
    pub from: StateId,
    /// The subgoal it must reach (`None`: any goal state, i.e. a full demonstration).
    pub to: Option<StateId>,
    /// The agent's failed attempt (it became failure experience).
    pub attempt: Trajectory,
    /// The round in which the agent struggled.
    pub round: usize,
}

/// Why an attempt struggled, as [`Protocol`] judged it: the one fact the request panel and the
/// tries list tell (data, so no front end parses a sentence).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Struggle {
    /// It reached its target, but dearer than the least cost allows (a terrain map's `cost_thr`).
    TooCostly {
        /// The attempt's true cost.
        cost: f64,
        /// The subtask's least cost (the expert's).
        best: f64,
    },
    /// It did not reach its target within its step budget.
    Stuck {
        /// Where it ended.
        at: StateId,
        /// Its steps.
        steps: usize,
    },
}

/// How `attempt`, from its first state to `to` (`None`: a goal), struggled. An attempt that
/// reached its target struggled on cost (the only other way [`Protocol`] fails one); one that
/// did not is stuck where it ended.
pub fn struggle_of(world: &World, to: Option<StateId>, attempt: &Trajectory) -> Struggle {
    let mdp = &world.mdp;
    let targets = Target::from(to).states(mdp);
    let end = attempt.last();
    if targets.contains(&end) {
        let best = paths::shortest_path(mdp, attempt.first(), &targets)
            .map_or(f64::NAN, |e| mdp.path_cost(&e.states));
        return Struggle::TooCostly {
            cost: mdp.path_cost(&attempt.states),
            best,
        };
    }
    Struggle::Stuck {
        at: end,
        steps: attempt.len(),
    }
}

impl Request {
    /// How the agent struggled on this request's subtask ([`struggle_of`]).
    pub fn struggle(&self, world: &World) -> Struggle {
        struggle_of(world, self.to, &self.attempt)
    }
}

/// A demonstration in D, with who gave it and what for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoRecord {
    /// The path.
    pub traj: Trajectory,
    /// Who demonstrated it.
    pub giver: Giver,
    /// The request it answered (`None` for the initial full demonstrations and `maxent`'s).
    pub request: Option<Request>,
    /// For a demonstration given unasked ([`Answer::ExtraDemo`]): how many curve points there
    /// were when it was given, which is when a replay gives it again. `None` for every other
    /// demonstration (and absent from their saves, which stay as they were).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra_after: Option<usize>,
}

/// What the protocol needs next.
#[derive(Debug, Clone, PartialEq)]
pub enum Need {
    /// A full demonstration from `from` to the goal.
    FullDemo {
        /// The start of the demonstration.
        from: StateId,
    },
    /// The critical subgoal states (HI-IRL only).
    Subgoals,
    /// A training round on [`Protocol::demos`] and [`Protocol::failures`]; answer with the plan.
    Train,
    /// A partial demonstration for a subtask the agent struggled on.
    PartialDemo(Request),
    /// The protocol is finished.
    Done,
}

/// An answer to a [`Need`].
#[derive(Debug, Clone)]
pub enum Answer {
    /// A (full or partial) demonstration.
    Demo(Trajectory, Giver),
    /// The subgoals, in the order a path from the start meets them.
    Subgoals(Vec<StateId>),
    /// The policy after training.
    Trained(SoftPlan),
    /// A full demonstration nobody asked for, from a start the teacher picked (not a test
    /// start), given between rounds or after the end ([`Protocol::takes_extra_demo`]): the
    /// person teaches on when the agent stopped asking too early. It joins D as a full
    /// demonstration and the next round trains on it.
    ExtraDemo(Trajectory, Giver),
}

/// Why an answer was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AnswerError {
    /// The answer does not fit what was asked.
    #[error("expected an answer to {expected}, got {got}")]
    Unexpected {
        /// What the protocol needed.
        expected: &'static str,
        /// What came.
        got: &'static str,
    },
    /// A demonstration that breaks the world's rules or misses its endpoints.
    #[error("{0}")]
    BadDemo(String),
}

/// One point of the learning curve: after a training round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Round (0 = after the initial demonstrations).
    pub round: usize,
    /// Total demonstration steps given so far (the paper's x axis).
    pub demo_steps: usize,
    /// Test performance of the policy trained on them.
    pub eval: Evaluation,
}

/// One of the agent's attempts at a subtask (Step 2): its path and whether it succeeded.
///
/// Saved as the pair `(path, ok)` it always was, so saves read and write as before.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "(Trajectory, bool)", into = "(Trajectory, bool)")]
pub struct Attempt {
    /// The path the agent's greedy policy took.
    pub traj: Trajectory,
    /// It reached its target within the budget (steps, and cost on a terrain map).
    pub ok: bool,
}

impl From<(Trajectory, bool)> for Attempt {
    fn from((traj, ok): (Trajectory, bool)) -> Self {
        Attempt { traj, ok }
    }
}

impl From<Attempt> for (Trajectory, bool) {
    fn from(a: Attempt) -> Self {
        (a.traj, a.ok)
    }
}

/// Why a loaded protocol does not fit its map ([`Protocol::check`]); a hand-edited save.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckError {
    /// Demonstration `n` (1-based) steps off the map's moves, or so does its request.
    #[error("demonstration {0} does not follow the map's moves")]
    Demo(usize),
    /// Failure `n` (1-based) steps off the map's moves.
    #[error("failure {0} does not follow the map's moves")]
    Failure(usize),
    /// An attempt aims at a state the map does not have.
    #[error("an attempt's target is not a state of the map")]
    Target,
    /// A subgoal is not a state of the map.
    #[error("subgoal {0} is not a state of the map")]
    Subgoal(StateId),
    /// A pending request or an attempt does not fit the map.
    #[error("a pending request or attempt does not fit the map")]
    Pending,
    /// The next demonstration's start is not a state of the map.
    #[error("the next start {0} is not a state of the map")]
    NextStart(StateId),
    /// The protocol waits for a partial demonstration but has no request.
    #[error("the session waits for a partial demonstration but has no request")]
    NoRequest,
}

/// Where the protocol is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Phase {
    InitialDemos,
    Subgoals,
    Train,
    Requests,
    MaxEntDemo,
    Done,
}

/// The HI-IRL protocol state: everything a session must save to go on later.
///
/// It never blocks and never draws: [`Protocol::need`] says what it wants and
/// [`Protocol::answer`] takes it, so a person, the automated expert or a test drive the same
/// code. Driven by hand with a [`Teacher`](super::Teacher) and a trainer:
///
/// ```
/// use hiirl::irl::{irlff::{TrainConfig, Trainer}, net::NetKind};
/// use hiirl::teach::{Answer, AutoExpert, Method, Need, Protocol, ProtocolConfig, Teacher};
///
/// let world = hiirl::world::map_file::load_world("maps/grid12.ron".as_ref())?;
/// let mut protocol = Protocol::new(&world, Method::HiIrl, ProtocolConfig::for_world(&world), 1);
/// let mut trainer = Trainer::new(&world, TrainConfig::for_world_net(&world, NetKind::Tabular), 1)?;
/// let mut teacher = AutoExpert;
/// while protocol.curve().len() < 2 {
///     match protocol.need() {
///         Need::Done => break,
///         Need::Train => {
///             let demos = protocol.demo_trajs();
///             trainer.train_round(&world, &demos, &protocol.training_failures(), None, |_| {})?;
///             let plan = trainer.plan(&world);
///             protocol.answer(&world, Answer::Trained(plan))?;
///         }
///         need => {
///             let answer = teacher.answer(&world, &need).expect("the expert answers");
///             protocol.answer(&world, answer)?;
///         }
///     }
/// }
/// let point = &protocol.curve()[1];
/// println!("round {}: {} demonstration steps, test steps {:.1}", point.round, point.demo_steps, point.eval.mean_steps);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Protocol {
    method: Method,
    cfg: ProtocolConfig,
    rng: ChaCha8Rng,
    phase: Phase,
    round: usize,
    demos: Vec<DemoRecord>,
    failures: Vec<Trajectory>,
    subgoals: Vec<StateId>,
    pending: VecDeque<Request>,
    /// The start of the next `maxent` / initial demonstration.
    next_from: StateId,
    curve: Vec<CurvePoint>,
    /// The latest attempts (for display): one per subtask tried.
    last_attempts: Vec<Attempt>,
    /// What each of the latest attempts aimed at (a star; `None`: the goal), recorded by the
    /// variants other than `paper`, whose chains differ from start to start (absent from the
    /// saves of `paper`, which are as they were).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    last_targets: Vec<Option<StateId>>,
}

impl Protocol {
    /// A new protocol for `world` with `method`, every random choice drawn from `seed`.
    pub fn new(world: &World, method: Method, cfg: ProtocolConfig, seed: u64) -> Self {
        Protocol {
            method,
            cfg,
            // The protocol's own stream: the seed XOR the bytes of "hiirl\0" (0x68 'h', 0x69 'i',
            // 0x69 'i', 0x72 'r', 0x6c 'l', 0x00), so it never equals the stream another part
            // seeds from the same run seed (the nets' initial weights, the imperfect teacher).
            // Fixed forever: saves and committed results depend on it.
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6869_6972_6c00),
            phase: Phase::InitialDemos,
            round: 0,
            demos: Vec::new(),
            failures: Vec::new(),
            subgoals: Vec::new(),
            pending: VecDeque::new(),
            next_from: world.mdp.start,
            curve: Vec::new(),
            last_attempts: Vec::new(),
            last_targets: Vec::new(),
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The configuration.
    pub fn config(&self) -> &ProtocolConfig {
        &self.cfg
    }

    /// The current round (0 until the first interaction round).
    pub fn round(&self) -> usize {
        self.round
    }

    /// The round a person is told the session is at, the one counting every screen and listing
    /// uses: round 0 is the first training on the full demonstrations, rounds 1..=`rounds` the
    /// interaction rounds after it; while the protocol runs, the round being asked for or
    /// trained, and once it is done, the last round trained (not the one it would have gone on
    /// to).
    pub fn round_shown(&self) -> usize {
        match (&self.phase, self.curve.last()) {
            (Phase::Done, Some(last)) => last.round,
            _ => self.round,
        }
    }

    /// The demonstrations D, in the order given.
    pub fn demos(&self) -> &[DemoRecord] {
        &self.demos
    }

    /// The demonstration paths (what training takes).
    pub fn demo_trajs(&self) -> Vec<Trajectory> {
        self.demos.iter().map(|d| d.traj.clone()).collect()
    }

    /// The failure experience F.
    pub fn failures(&self) -> &[Trajectory] {
        &self.failures
    }

    /// The failures a training round takes: all of F, except that MaxEnt IRL ignores failures
    /// (it learns from demonstrations alone).
    pub fn training_failures(&self) -> Vec<Trajectory> {
        if self.method == Method::MaxEnt {
            Vec::new()
        } else {
            self.failures.clone()
        }
    }

    /// The subgoals in use (for HI-IRL those of its [`SubgoalSource`], by default the map's;
    /// random ones for HI-IRLwr; none otherwise).
    pub fn subgoals(&self) -> &[StateId] {
        &self.subgoals
    }

    /// The learning curve so far.
    pub fn curve(&self) -> &[CurvePoint] {
        &self.curve
    }

    /// The agent's latest attempts, one per subtask, with whether each succeeded.
    pub fn last_attempts(&self) -> &[Attempt] {
        &self.last_attempts
    }

    /// What each of [`Protocol::last_attempts`] aimed at (`None`: the goal); empty under
    /// `paper`, whose chain is every star after the start, in order.
    pub fn last_targets(&self) -> &[Option<StateId>] {
        &self.last_targets
    }

    /// Total demonstration steps given so far.
    pub fn demo_steps(&self) -> usize {
        self.demos.iter().map(|d| d.traj.len()).sum()
    }

    /// Check that every state and path in a (loaded) protocol fits `world`, so that nothing a
    /// hand-edited save says can make later steps index out of range.
    pub fn check(&self, world: &World) -> Result<(), CheckError> {
        let mdp = &world.mdp;
        let state_ok = |s: StateId| (s as usize) < mdp.n_states;
        let traj_ok = |t: &Trajectory| !t.states.is_empty() && t.is_consistent(mdp);
        let req_ok =
            |r: &Request| state_ok(r.from) && r.to.is_none_or(state_ok) && traj_ok(&r.attempt);
        for (i, d) in self.demos.iter().enumerate() {
            if !traj_ok(&d.traj) || d.request.as_ref().is_some_and(|r| !req_ok(r)) {
                return Err(CheckError::Demo(i + 1));
            }
        }
        if let Some(i) = self.failures.iter().position(|t| !traj_ok(t)) {
            return Err(CheckError::Failure(i + 1));
        }
        if self.last_targets.iter().flatten().any(|&s| !state_ok(s)) {
            return Err(CheckError::Target);
        }
        if let Some(&s) = self.subgoals.iter().find(|&&s| !state_ok(s)) {
            return Err(CheckError::Subgoal(s));
        }
        if self.pending.iter().any(|r| !req_ok(r))
            || self.last_attempts.iter().any(|a| !traj_ok(&a.traj))
        {
            return Err(CheckError::Pending);
        }
        if !state_ok(self.next_from) {
            return Err(CheckError::NextStart(self.next_from));
        }
        if self.phase == Phase::Requests && self.pending.is_empty() {
            return Err(CheckError::NoRequest);
        }
        Ok(())
    }

    /// End the session now, before the round limit (the person saw a round ask for nothing):
    /// any requests still pending are dropped, and nothing more is needed.
    pub fn finish(&mut self) {
        self.pending.clear();
        self.phase = Phase::Done;
    }

    /// Whether an [`Answer::ExtraDemo`] is taken now: a round has been trained and nothing is
    /// asked (the next round is to train, or the session is done).
    pub fn takes_extra_demo(&self) -> bool {
        !self.curve.is_empty()
            && self.pending.is_empty()
            && matches!(self.phase, Phase::Train | Phase::Requests | Phase::Done)
    }

    /// What the protocol needs next.
    pub fn need(&self) -> Need {
        match self.phase {
            Phase::InitialDemos | Phase::MaxEntDemo => Need::FullDemo {
                from: self.next_from,
            },
            Phase::Subgoals => Need::Subgoals,
            Phase::Train => Need::Train,
            Phase::Requests => match self.pending.front() {
                Some(r) => Need::PartialDemo(r.clone()),
                None => Need::Train,
            },
            Phase::Done => Need::Done,
        }
    }

    /// Take the answer to [`Protocol::need`].
    pub fn answer(&mut self, world: &World, answer: Answer) -> Result<(), AnswerError> {
        match (&self.phase, answer) {
            (Phase::InitialDemos | Phase::MaxEntDemo, Answer::Demo(traj, giver)) => {
                check_demo(world, &traj, self.next_from, None)?;
                self.demos.push(DemoRecord {
                    traj,
                    giver,
                    request: None,
                    extra_after: None,
                });
                if self.phase == Phase::MaxEntDemo {
                    self.phase = Phase::Train;
                } else if self.demos.len() < self.cfg.initial_demos.max(1) {
                    self.next_from = self.random_train_start(world);
                } else {
                    self.phase = match (self.method, self.cfg.subgoals) {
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
                                super::suggest::suggest_subgoals(world, &self.demo_trajs(), rule);
                            Phase::Train
                        }
                        _ => Phase::Train,
                    };
                }
                Ok(())
            }
            (Phase::Subgoals, Answer::Subgoals(goals)) => {
                if let Some(&bad) = goals.iter().find(|&&s| s as usize >= world.mdp.n_states) {
                    return Err(AnswerError::BadDemo(format!(
                        "subgoal {bad} is not a state"
                    )));
                }
                self.subgoals = goals;
                self.phase = Phase::Train;
                Ok(())
            }
            (Phase::Requests, Answer::Demo(traj, giver)) if !self.pending.is_empty() => {
                let req = self.pending.front().expect("checked non-empty").clone();
                check_demo(world, &traj, req.from, req.to)?;
                self.pending.pop_front();
                self.demos.push(DemoRecord {
                    traj,
                    giver,
                    request: Some(req),
                    extra_after: None,
                });
                if self.pending.is_empty() {
                    self.phase = Phase::Train;
                }
                Ok(())
            }
            (_, Answer::ExtraDemo(traj, giver)) if self.takes_extra_demo() => {
                let from = traj.first();
                if world.test_starts.contains(&from) {
                    return Err(AnswerError::BadDemo(format!(
                        "the demonstration starts at {}, a test start; pick a start the test does not use",
                        world.state_label(from)
                    )));
                }
                check_demo(world, &traj, from, None)?;
                self.demos.push(DemoRecord {
                    traj,
                    giver,
                    request: None,
                    extra_after: Some(self.curve.len()),
                });
                self.phase = Phase::Train;
                Ok(())
            }
            (Phase::Train | Phase::Requests, Answer::Trained(plan)) if self.pending.is_empty() => {
                self.after_training(world, &plan);
                Ok(())
            }
            (_, a) => Err(AnswerError::Unexpected {
                expected: self.need_name(),
                got: match a {
                    Answer::Demo(..) => "a demonstration",
                    Answer::Subgoals(_) => "subgoals",
                    Answer::Trained(_) => "a trained policy",
                    Answer::ExtraDemo(..) => "an extra demonstration",
                },
            }),
        }
    }

    fn need_name(&self) -> &'static str {
        match self.need() {
            Need::FullDemo { .. } => "a full demonstration request",
            Need::Subgoals => "a subgoal request",
            Need::Train => "a training request",
            Need::PartialDemo(_) => "a partial demonstration request",
            Need::Done => "nothing (the protocol is done)",
        }
    }

    /// Evaluate, record the curve point, then run this round's attempts (Step 2) and queue the
    /// partial demonstrations they call for (Step 3), or finish.
    fn after_training(&mut self, world: &World, plan: &SoftPlan) {
        self.curve.push(CurvePoint {
            round: self.round,
            demo_steps: self.demo_steps(),
            eval: evaluate(world, plan),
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
            AttemptStarts::All => world.train_starts.clone(),
        };
        for start in starts {
            self.attempt(world, plan, start);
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
    fn attempt(&mut self, world: &World, plan: &SoftPlan, start: StateId) {
        let mdp = &world.mdp;
        let variant = self.cfg.protocol;
        let whole_first = variant.whole_task_first();
        let mut whole_failure = None;
        if whole_first {
            match self.judge(world, plan, start, None) {
                Some((run, true)) => {
                    self.record(run, true, None);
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
            });
        }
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
        world: &World,
        plan: &SoftPlan,
        from: StateId,
        target: Option<StateId>,
    ) -> Option<(Trajectory, bool)> {
        let mdp = &world.mdp;
        let targets = Target::from(target).states(mdp);
        // The expert's path: its steps are the budget's base (`step_min` on a unit-cost
        // map), its cost the optimal cost.
        let expert = paths::shortest_path(mdp, from, &targets)?;
        let step_min = u32::try_from(expert.len()).unwrap_or(u32::MAX);
        // Bounded and saturating: a step_thr from an unchecked source must neither wrap to
        // a short cap nor allow billions of steps.
        let cap = step_min.saturating_add(self.cfg.step_thr.min(MAX_STEP_THR)) as usize;
        let reached = |s: StateId| targets.contains(&s);
        let run = rollout_until(mdp, from, cap, reached, |s| plan.greedy_action(s));
        let too_costly = !mdp.unit_costs()
            && mdp.path_cost(&run.states) > mdp.path_cost(&expert.states) + self.cfg.cost_thr;
        let ok = reached(run.last()) && !too_costly;
        Some((run, ok))
    }

    /// The stars on a near-optimal route from `start` to the goal, in the route's order: those
    /// whose region holds a state through which the least cost to the goal is within the slack
    /// of the best (`cost_thr` on a map with terrain costs, `step_thr` steps on a unit-cost map),
    /// ordered by the least cost from `start` to such a state. The referee uses the map's true
    /// costs, as it does to judge a struggle.
    fn route_chain(&self, world: &World, start: StateId) -> Vec<Option<StateId>> {
        let mdp = &world.mdp;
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

    /// Whether the coming training round has nothing new to learn from (no demonstration since
    /// the last round, hence no failure either: every failure comes with a request) and the
    /// variant then keeps the reward as it is ([`ProtocolVariant::steady_rounds`]).
    pub fn steady_round(&self) -> bool {
        self.cfg.protocol.steady_rounds()
            && self
                .curve
                .last()
                .is_some_and(|p| p.demo_steps == self.demo_steps())
    }

    fn random_train_start(&mut self, world: &World) -> StateId {
        *world
            .train_starts
            .choose(&mut self.rng)
            .unwrap_or(&world.mdp.start)
    }

    /// HI-IRLwr: as many subgoals as the map has, drawn from the first demonstration's inner
    /// states, kept in the demonstration's order.
    fn random_subgoals(&mut self, world: &World) -> Vec<StateId> {
        let Some(first) = self.demos.first() else {
            return Vec::new();
        };
        let inner = &first.traj.states[1..first.traj.states.len().saturating_sub(1)];
        let k = world.subgoals.len().min(inner.len());
        let mut picks: Vec<usize> =
            rand::seq::index::sample(&mut self.rng, inner.len(), k).into_vec();
        picks.sort_unstable();
        picks.into_iter().map(|i| inner[i]).collect()
    }
}

impl Protocol {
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
    /// ([`super::stars::near`]) that the first demonstration does not visit; a star
    /// with no such state stays where it is. Kept in the map's order, duplicates dropped.
    fn jittered(&mut self, world: &World, r: u32) -> Vec<StateId> {
        let on_demo: std::collections::HashSet<StateId> = self
            .demos
            .first()
            .map(|d| d.traj.states.iter().copied().collect())
            .unwrap_or_default();
        let mut out: Vec<StateId> = Vec::new();
        for &g in &world.subgoals {
            let near: Vec<StateId> = super::stars::near(world, g, r)
                .into_iter()
                .filter(|s| !on_demo.contains(s) && !world.mdp.is_goal(*s))
                .collect();
            let pick = near.choose(&mut self.rng).copied().unwrap_or(g);
            if !out.contains(&pick) {
                out.push(pick);
            }
        }
        out
    }
}

/// A demonstration must follow the world's table, start at `from` and end at `to` (or a goal).
fn check_demo(
    world: &World,
    traj: &Trajectory,
    from: StateId,
    to: Option<StateId>,
) -> Result<(), AnswerError> {
    if !traj.is_consistent(&world.mdp) {
        return Err(AnswerError::BadDemo(
            "the demonstration does not follow the world's moves".into(),
        ));
    }
    if traj.first() != from {
        return Err(AnswerError::BadDemo(format!(
            "the demonstration starts at {} but was asked from {}",
            world.state_label(traj.first()),
            world.state_label(from)
        )));
    }
    let end = traj.last();
    let target = Target::from(to);
    if !target.reached(&world.mdp, end) {
        return Err(AnswerError::BadDemo(format!(
            "the demonstration ends at {}, not at {}",
            world.state_label(end),
            target.label(|t| world.state_label(t))
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::irlff::TrainConfig;
    use crate::teach::driver::Run;
    use crate::teach::AutoExpert;

    /// A `step_thr` of `u32::MAX` (never allowed in by the CLI or a save, but a library caller
    /// can set it) neither overflows `step_min + step_thr` nor lets an attempt run unbounded.
    #[test]
    fn a_huge_step_thr_neither_overflows_nor_runs_unbounded() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
        let world = crate::world::map_file::load_world(&path).unwrap();
        let pcfg = ProtocolConfig {
            step_thr: u32::MAX,
            rounds: 2,
            ..ProtocolConfig::default()
        };
        let tcfg = TrainConfig {
            iters: 2,
            ..TrainConfig::default()
        };
        let mut run = Run::new(&world, Method::HiIrl, pcfg, tcfg, 3).unwrap();
        run.run(&world, &mut AutoExpert, Some(2), &mut |_| {})
            .unwrap();
        assert_eq!(run.protocol.curve().len(), 2);
        assert!(!run.protocol.last_attempts().is_empty());
        let bound = world.mdp.n_states + MAX_STEP_THR as usize + 1;
        for Attempt { traj: t, .. } in run.protocol.last_attempts() {
            assert!(
                t.states.len() <= bound,
                "an attempt of {} states",
                t.states.len()
            );
        }
    }
}
