//! Algorithm 1 (HI-IRL) and the baselines MaxEntIRL, HI-IRLwos and HI-IRLwr as one state machine.

use crate::world::{StateId, Target, Teachable, Trajectory};
use rand::seq::IndexedRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

mod ambiguity;
mod guard;
mod messages;
mod records;
mod rounds;
mod subgoals;

pub use super::config::{
    Ask, AttemptStarts, Method, ProtocolConfig, ProtocolVariant, SubgoalSource, AMBIGUITY_REQUESTS,
    PER_ROUND, ROUNDS, VOLUNTEER,
};
pub use guard::{regressions, StartCheck};
pub use messages::{struggle_of, Answer, AnswerError, Giver, Need, Request, Struggle};
pub use records::{Attempt, CheckError, CurvePoint, DemoRecord};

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
///             trainer.train_round(&world.mdp, &demos, &protocol.training_failures(), None, |_| {})?;
///             let plan = trainer.plan(&world.mdp);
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
    /// Starts whose whole task an attempt passed, re-attempted after each new answer under
    /// [`ProtocolVariant::Robust`] (absent from older saves and from `paper`'s).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    passed: Vec<StateId>,
    /// The states from which the last plan's greedy route never reached a goal (`--ask
    /// ambiguous`), to tell a round that left the agent stuck somewhere new; `None` before the
    /// first such round, and in saves made before it existed (whose next round then only
    /// records it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stuck: Option<Vec<StateId>>,
}

impl Protocol {
    /// A new protocol for `world` with `method`, every random choice drawn from `seed`.
    pub fn new(
        world: &(impl Teachable + ?Sized),
        method: Method,
        cfg: ProtocolConfig,
        seed: u64,
    ) -> Self {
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
            next_from: world.mdp().start,
            curve: Vec::new(),
            last_attempts: Vec::new(),
            last_targets: Vec::new(),
            passed: Vec::new(),
            stuck: None,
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
    pub fn check(&self, world: &(impl Teachable + ?Sized)) -> Result<(), CheckError> {
        let mdp = world.mdp();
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
        if self
            .curve
            .iter()
            .flat_map(|p| &p.kept)
            .any(|&s| !state_ok(s))
        {
            return Err(CheckError::Kept);
        }
        let stuck = self.stuck.as_deref().unwrap_or_default();
        if stuck.iter().any(|&s| !state_ok(s)) || !stuck.is_sorted() {
            return Err(CheckError::Stuck);
        }
        if let Some(&s) = self.passed.iter().find(|&&s| !state_ok(s)) {
            return Err(CheckError::Passed(s));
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
    pub fn answer(
        &mut self,
        world: &(impl Teachable + ?Sized),
        answer: Answer,
    ) -> Result<(), AnswerError> {
        match (&self.phase, answer) {
            (Phase::InitialDemos | Phase::MaxEntDemo, Answer::Demo(traj, giver)) => {
                self.take_full_demo(world, traj, giver)
            }
            (Phase::Subgoals, Answer::Subgoals(goals)) => self.take_subgoals(world, goals),
            (Phase::Requests, Answer::Demo(traj, giver)) if !self.pending.is_empty() => {
                self.take_partial_demo(world, traj, giver)
            }
            (_, Answer::ExtraDemo(traj, giver)) if self.takes_extra_demo() => {
                self.take_extra_demo(world, traj, giver)
            }
            (Phase::Train | Phase::Requests, Answer::Trained(plan)) if self.pending.is_empty() => {
                self.after_training(world, &plan, Vec::new());
                Ok(())
            }
            (Phase::Train | Phase::Requests, Answer::Kept(plan, kept))
                if self.pending.is_empty() =>
            {
                if let Some(&bad) = kept.iter().find(|&&s| s as usize >= world.mdp().n_states) {
                    return Err(AnswerError::BadDemo(format!("start {bad} is not a state")));
                }
                self.after_training(world, &plan, kept);
                Ok(())
            }
            (_, a) => Err(AnswerError::Unexpected {
                expected: self.need_name(),
                got: match a {
                    Answer::Demo(..) => "a demonstration",
                    Answer::Subgoals(_) => "subgoals",
                    Answer::Trained(_) => "a trained policy",
                    Answer::Kept(..) => "a kept policy",
                    Answer::ExtraDemo(..) => "an extra demonstration",
                },
            }),
        }
    }

    /// An initial (or `maxent`'s next) full demonstration: into D, then the next start, or the
    /// subgoals once the initial demonstrations are in.
    fn take_full_demo(
        &mut self,
        world: &(impl Teachable + ?Sized),
        traj: Trajectory,
        giver: Giver,
    ) -> Result<(), AnswerError> {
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
            self.phase = self.after_initial_demos(world);
        }
        Ok(())
    }

    /// The teacher's subgoals, each a state of the map.
    fn take_subgoals(
        &mut self,
        world: &(impl Teachable + ?Sized),
        goals: Vec<StateId>,
    ) -> Result<(), AnswerError> {
        if let Some(&bad) = goals.iter().find(|&&s| s as usize >= world.mdp().n_states) {
            return Err(AnswerError::BadDemo(format!(
                "subgoal {bad} is not a state"
            )));
        }
        self.subgoals = goals;
        self.phase = Phase::Train;
        Ok(())
    }

    /// The partial demonstration the first pending request asked for; training follows the last.
    fn take_partial_demo(
        &mut self,
        world: &(impl Teachable + ?Sized),
        traj: Trajectory,
        giver: Giver,
    ) -> Result<(), AnswerError> {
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

    /// A full demonstration nobody asked for, from a start the test does not use; the next
    /// round trains on it.
    fn take_extra_demo(
        &mut self,
        world: &(impl Teachable + ?Sized),
        traj: Trajectory,
        giver: Giver,
    ) -> Result<(), AnswerError> {
        let from = traj.first();
        if world.task().test_starts.contains(&from) {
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

    fn need_name(&self) -> &'static str {
        match self.need() {
            Need::FullDemo { .. } => "a full demonstration request",
            Need::Subgoals => "a subgoal request",
            Need::Train => "a training request",
            Need::PartialDemo(_) => "a partial demonstration request",
            Need::Done => "nothing (the protocol is done)",
        }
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

    fn random_train_start(&mut self, world: &(impl Teachable + ?Sized)) -> StateId {
        *world
            .train_starts()
            .choose(&mut self.rng)
            .expect("the MDP's start is always a training start")
    }
}

/// A demonstration must follow the world's table, start at `from` and end at `to` (or a goal).
fn check_demo(
    world: &(impl Teachable + ?Sized),
    traj: &Trajectory,
    from: StateId,
    to: Option<StateId>,
) -> Result<(), AnswerError> {
    if !traj.is_consistent(world.mdp()) {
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
    if !target.reached(world.mdp(), end) {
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
    use crate::world::limits::MAX_STEP_THR;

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
