//! Running the protocol to the end with a teacher that answers at once (the automated expert,
//! or a session's recorded answers): what `replay` and `experiment` do.

use super::eval::{oracle_cost_mean, oracle_mean, start_costs, StartCost};
use super::imperfect::{teacher_seed, SimulatedTeacher, TeacherKind};
use super::protocol::{Method, Need, Protocol, ProtocolConfig, ProtocolVariant, SubgoalSource};
use super::teacher::Teacher;
use super::verdict::{Measure, Verdict};
use crate::irl::irlff::{IterReport, TrainConfig, TrainError, Trainer};
use crate::irl::net::NetKind;
use crate::world::{Teachable, World};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What happened, for progress displays.
#[derive(Debug, Clone)]
pub enum Progress<'a> {
    /// A training iteration finished.
    Iter {
        /// The protocol's round.
        round: usize,
        /// The iteration's report.
        report: &'a IterReport,
    },
    /// A round was trained and evaluated.
    Round {
        /// The round.
        round: usize,
        /// Demonstration steps so far.
        demo_steps: usize,
        /// Mean test steps after it.
        test_steps: f64,
    },
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Training failed.
    #[error(transparent)]
    Train(#[from] TrainError),
    /// The teacher could not answer a request (e.g. no path exists).
    #[error("the teacher could not answer: {0}")]
    Teacher(String),
    /// The teacher's answer was refused.
    #[error("the teacher's answer was refused: {0}")]
    Answer(#[from] super::protocol::AnswerError),
}

/// What the protocol needs, in words: `a full demonstration from (0, 1)`.
pub fn describe_need(world: &(impl Teachable + ?Sized), need: &Need) -> String {
    match need {
        Need::FullDemo { from } => {
            format!("a full demonstration from {}", world.state_label(*from))
        }
        Need::Subgoals => "the subgoals".into(),
        Need::Train => "a training round".into(),
        Need::PartialDemo(r) => format!(
            "a partial demonstration from {} to {}",
            world.state_label(r.from),
            r.to.map_or("the goal".to_string(), |t| world.state_label(t))
        ),
        Need::Done => "nothing (done)".into(),
    }
}

pub use super::verdict::{steps_to_oracle, steps_to_stable_oracle};

/// The machine summary of one run (`replay --json`, `experiment`'s results).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSummary {
    /// The map's name.
    pub map: String,
    /// The method (written by its CLI name, as results.json always had it).
    #[serde(with = "by_name")]
    pub method: Method,
    /// The reward net (written by its CLI name).
    #[serde(with = "by_name")]
    pub net: NetKind,
    /// The seed.
    pub seed: u64,
    /// The automated teacher (written only when it is not `expert`, so the results of expert
    /// runs read and write back byte-identical).
    #[serde(default, skip_serializing_if = "TeacherKind::is_expert")]
    pub teacher: TeacherKind,
    /// Where an HI-IRL run's subgoals came from (written by its CLI name, and only when not the
    /// map's, so results without `--subgoals` read and write back byte-identical; `map` for the
    /// other methods, whose stars the flag does not choose).
    #[serde(
        default,
        with = "source_name",
        skip_serializing_if = "SubgoalSource::is_map"
    )]
    pub subgoals: SubgoalSource,
    /// The protocol's variant (written by its CLI name, and only when not `paper`, so results
    /// made before variants existed read as what they were and write back byte-identical).
    #[serde(
        default,
        with = "by_name",
        skip_serializing_if = "ProtocolVariant::is_paper"
    )]
    pub protocol: ProtocolVariant,
    /// Mean shortest-path steps over the test starts.
    pub oracle_steps: f64,
    /// `[demonstration steps, mean test steps]` after each round.
    pub curve: Vec<(usize, f64)>,
    /// Mean least cost over the test starts (equal to `oracle_steps` on a unit-cost map;
    /// summaries saved before costs existed read it as 0, and write it back absent).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub oracle_cost: f64,
    /// `[demonstration steps, mean test cost]` after each round (equal to `curve` on a
    /// unit-cost map; absent from summaries saved before costs existed, and written back so).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cost_curve: Vec<(usize, f64)>,
    /// Demonstration steps at the first point whose mean test cost is within 5% of the
    /// oracle's, if any (on a unit-cost map: steps within 5% of the shortest paths). First
    /// touch: the verdict is [`RunSummary::demo_steps_to_stable_oracle`].
    pub demo_steps_to_oracle: Option<usize>,
    /// Demonstration steps at the first point after which every point, that one included,
    /// stays within 5% of the oracle's cost ([`steps_to_stable_oracle`]); `None` if the last
    /// point is not within it. Absent from results made before it existed (read as `None`).
    #[serde(default)]
    pub demo_steps_to_stable_oracle: Option<usize>,
    /// The last point's mean test cost over the oracle's (steps on a unit-cost map); 0 in
    /// results made before it existed.
    #[serde(default)]
    pub final_cost_ratio: f64,
    /// Each test start's cost after the last round against its least cost, in the map's order
    /// (absent from results made before it existed, and written back so).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub test_start_costs: Vec<StartCost>,
    /// The rounds whose new reward failed starts the reward before passed, with those starts
    /// (labels), for which the reward before was kept ([`super::round::guarded`]); absent when
    /// none (results made before it read so, and write back byte-identical).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kept: Vec<(usize, Vec<String>)>,
    /// Rounds trained (the initial training counts as round 0).
    pub rounds: usize,
    /// Partial or full demonstrations requested after the initial ones.
    pub requests: usize,
    /// Failure trajectories collected.
    pub failures: usize,
    /// Wall time of the run, in seconds.
    pub seconds: f64,
}

/// Serde by CLI name for the options of [`RunSummary`]: results.json reads `"hiirl"` and
/// `"map-fcn"` (the names a person types), while saved sessions keep the variant names.
mod by_name {
    use crate::choice::Choice;
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    /// Write `v` as its CLI name.
    pub fn serialize<T: Choice, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(v.choice_name())
    }

    /// Read a CLI name.
    pub fn deserialize<'de, T: Choice, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        let name = String::deserialize(d)?;
        T::from_name(&name).ok_or_else(|| D::Error::custom(format!("invalid variant: {name}")))
    }
}

/// Serde by CLI name for [`SubgoalSource`] (`every:6`, `suggested`), as results.json writes it.
mod source_name {
    use super::SubgoalSource;
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    /// Write `v` as its CLI name.
    pub fn serialize<S: Serializer>(v: &SubgoalSource, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&v.name())
    }

    /// Read a CLI name.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<SubgoalSource, D::Error> {
        let name = String::deserialize(d)?;
        SubgoalSource::parse(&name).map_err(D::Error::custom)
    }
}

/// A protocol and its trainer, driven together, with the automated teacher of the run (what
/// [`Run::run_own`] asks, what a save records; `expert` unless [`Run::with_teacher`] says).
///
/// ```
/// use hiirl::irl::{irlff::TrainConfig, net::NetKind};
/// use hiirl::teach::{driver::Run, Method, ProtocolConfig};
///
/// let world = hiirl::world::map_file::load_world("maps/terrain16.ron".as_ref())?;
/// let tcfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
/// let mut run = Run::new(&world, Method::HiIrl, ProtocolConfig::for_world(&world), tcfg, 1)?;
/// run.run_own(&world, Some(3), &mut |_| {})?;
/// let summary = run.summary(&world);
/// assert_eq!(summary.rounds, 3);
/// println!("{} requests; test cost {:?} (oracle {:.1})", summary.requests, summary.cost_curve.last(), summary.oracle_cost);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Run {
    /// The protocol state.
    pub protocol: Protocol,
    /// The reward learner.
    pub trainer: Trainer,
    seed: u64,
    started: Instant,
    teacher: SimulatedTeacher,
}

impl Run {
    /// A fresh run of `method` on `world` with everything random drawn from `seed`.
    pub fn new(
        world: &World,
        method: Method,
        pcfg: ProtocolConfig,
        tcfg: TrainConfig,
        seed: u64,
    ) -> Result<Self, RunError> {
        Ok(Run {
            protocol: Protocol::new(world, method, pcfg, seed),
            trainer: Trainer::new(world, tcfg, seed)?,
            seed,
            started: Instant::now(),
            teacher: TeacherKind::Expert.build(teacher_seed(seed)),
        })
    }

    /// This run with `kind` as its teacher, seeded from the run's seed ([`teacher_seed`]).
    pub fn with_teacher(mut self, kind: TeacherKind) -> Self {
        self.teacher = kind.build(teacher_seed(self.seed));
        self
    }

    /// The run's automated teacher (its kind and random stream, for saves).
    pub fn teacher(&self) -> &SimulatedTeacher {
        &self.teacher
    }

    /// The run's automated teacher, to restore its saved random stream.
    pub fn teacher_mut(&mut self) -> &mut SimulatedTeacher {
        &mut self.teacher
    }

    /// Take the run's teacher out (the expert is left in its place), for a UI that drives the
    /// protocol itself.
    pub fn take_teacher(&mut self) -> SimulatedTeacher {
        std::mem::replace(&mut self.teacher, TeacherKind::Expert.build(0))
    }

    /// [`Run::run`] with the run's own teacher answering.
    pub fn run_own(
        &mut self,
        world: &World,
        max_rounds: Option<usize>,
        on_event: &mut dyn FnMut(Progress),
    ) -> Result<(), RunError> {
        let mut teacher = self.take_teacher();
        let out = self.run(world, &mut teacher, max_rounds, on_event);
        self.teacher = teacher;
        out
    }

    /// Reassemble a run from a saved protocol, a restored trainer and its teacher.
    pub fn from_parts(
        protocol: Protocol,
        trainer: Trainer,
        seed: u64,
        teacher: SimulatedTeacher,
    ) -> Self {
        Run {
            protocol,
            trainer,
            seed,
            started: Instant::now(),
            teacher,
        }
    }

    /// The seed of the run.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Drive the protocol until it is done (or `max_rounds` more rounds have been trained),
    /// `teacher` answering every demonstration and subgoal request.
    pub fn run(
        &mut self,
        world: &World,
        teacher: &mut dyn Teacher,
        max_rounds: Option<usize>,
        on_event: &mut dyn FnMut(Progress),
    ) -> Result<(), RunError> {
        let mut trained = 0;
        loop {
            let need = self.protocol.need();
            // A demonstration the person gave unasked at this point of the session.
            if self.protocol.takes_extra_demo() {
                if let Some(extra) = teacher.extra(world, self.protocol.curve().len()) {
                    self.protocol.answer(world, extra)?;
                    continue;
                }
            }
            // A simulated person who presses `m` (`--volunteer`), when the figure stays high.
            if super::volunteer::wants(world, &self.protocol) {
                let plan = self.trainer.plan(&world.mdp);
                if let Some(extra) = super::volunteer::demonstration(world, &plan) {
                    self.protocol.answer(world, extra)?;
                    continue;
                }
            }
            match need {
                Need::Done => return Ok(()),
                Need::Train => {
                    if max_rounds.is_some_and(|m| trained >= m) {
                        return Ok(());
                    }
                    self.train(world, on_event)?;
                    trained += 1;
                }
                other => {
                    let answer = teacher
                        .answer(world, &other)
                        .ok_or_else(|| RunError::Teacher(describe_need(world, &other)))?;
                    self.protocol.answer(world, answer)?;
                }
            }
        }
    }

    /// Train one round on the protocol's D and F and hand the policy back to it.
    pub fn train(
        &mut self,
        world: &World,
        on_event: &mut dyn FnMut(Progress),
    ) -> Result<(), RunError> {
        let job = super::round::RoundJob::of(&self.protocol, &world.mdp);
        let round = job.round;
        let mut progress = |r: &IterReport| on_event(Progress::Iter { round, report: r });
        let trained =
            super::round::train_and_plan(&mut self.trainer, &world.mdp, &job, None, &mut progress)?;
        self.protocol.answer(world, trained.answer())?;
        if let Some(p) = self.protocol.curve().last() {
            on_event(Progress::Round {
                round: p.round,
                demo_steps: p.demo_steps,
                test_steps: p.eval.mean_steps,
            });
        }
        Ok(())
    }

    /// The run's summary.
    pub fn summary(&self, world: &World) -> RunSummary {
        let oracle = oracle_mean(world);
        let curve: Vec<(usize, f64)> = self
            .protocol
            .curve()
            .iter()
            .map(|p| (p.demo_steps, p.eval.mean_steps))
            .collect();
        let oracle_cost = oracle_cost_mean(world);
        let cost_curve: Vec<(usize, f64)> = self
            .protocol
            .curve()
            .iter()
            .map(|p| (p.demo_steps, p.eval.mean_cost))
            .collect();
        let demo_steps_to_oracle = steps_to_oracle(&cost_curve, oracle_cost);
        let demo_steps_to_stable_oracle = steps_to_stable_oracle(&cost_curve, oracle_cost);
        let final_cost_ratio = match cost_curve.last() {
            Some(&(_, c)) if oracle_cost > 0.0 => c / oracle_cost,
            _ => 0.0,
        };
        RunSummary {
            map: world.name.clone(),
            method: self.protocol.method(),
            net: self.trainer.config().net,
            seed: self.seed,
            teacher: self.teacher.kind(),
            subgoals: match self.protocol.method() {
                Method::HiIrl => self.protocol.config().subgoals,
                _ => SubgoalSource::Map,
            },
            protocol: self.protocol.config().protocol,
            oracle_steps: oracle,
            curve,
            oracle_cost,
            cost_curve,
            demo_steps_to_oracle,
            demo_steps_to_stable_oracle,
            final_cost_ratio,
            test_start_costs: self
                .protocol
                .curve()
                .last()
                .map_or_else(Vec::new, |p| start_costs(world, &p.eval)),
            kept: (self.protocol.curve().iter())
                .filter(|p| !p.kept.is_empty())
                .map(|p| {
                    (
                        p.round,
                        p.kept.iter().map(|&s| world.state_label(s)).collect(),
                    )
                })
                .collect(),
            rounds: self.protocol.curve().len(),
            requests: self
                .protocol
                .demos()
                .iter()
                .filter(|d| d.request.is_some())
                .count(),
            failures: self.protocol.failures().len(),
            seconds: self.started.elapsed().as_secs_f64(),
        }
    }
}

/// Whether a cost field was absent (see [`RunSummary::oracle_cost`]).
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl RunSummary {
    /// Whether the map has terrain costs, so runs are judged on cost rather than steps: the
    /// oracle's cost is not its steps, or a test route's cost is not its steps.
    pub fn judged_on_cost(&self) -> bool {
        !self.cost_curve.is_empty()
            && (self.oracle_cost != self.oracle_steps || self.cost_curve != self.curve)
    }

    /// The verdict on the whole judged curve ([`Verdict`]: the final ratio, the steps to a
    /// stable oracle), in the words every front end prints.
    pub fn verdict(&self) -> Verdict {
        let measure = if self.judged_on_cost() {
            Measure::Cost
        } else {
            Measure::Steps
        };
        Verdict::new(measure, self.judged_curve(), self.judged_oracle())
    }

    /// The oracle the run is judged against: the mean least cost on terrain, else the mean
    /// shortest path (the two agree on unit-cost maps).
    pub fn judged_oracle(&self) -> f64 {
        if self.judged_on_cost() {
            self.oracle_cost
        } else {
            self.oracle_steps
        }
    }

    /// The judged test cost over the oracle at a demonstration budget of `k` times the first
    /// demonstration's length: the last curve point within the budget (`None` without a curve).
    pub fn ratio_at_budget(&self, k: f64) -> Option<f64> {
        let curve = self.judged_curve();
        let budget = k * curve.first()?.0 as f64;
        let oracle = self.judged_oracle();
        curve
            .iter()
            .take_while(|(d, _)| *d as f64 <= budget)
            .last()
            .filter(|_| oracle > 0.0)
            .map(|(_, c)| c / oracle)
    }

    /// `[demonstration steps, mean test cost]` on terrain, else `[.., mean test steps]`.
    pub fn judged_curve(&self) -> &[(usize, f64)] {
        if self.judged_on_cost() {
            &self.cost_curve
        } else {
            &self.curve
        }
    }
}
