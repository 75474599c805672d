//! The App model: the protocol, the demonstration being drawn, the stars, the training view, and
//! [`App::update`], which turns one [`Event`] into state changes and [`Effect`]s without any I/O.
//! Drawing and marking live in [`draft`], the key table and its handling in [`keys`].

pub mod draft;
pub mod keys;
mod request;
mod tests_view;

use super::event::{Event, WorkerMsg};
use super::geometry::{view_geometry, ViewGeom};
use super::kit::layout::status_rows;
use super::worker::Job;
use crate::irl::SoftPlan;
use crate::teach::eval::{oracle_cost_mean, oracle_mean, oracle_steps, test_rollouts};
use crate::teach::imperfect::{teacher_seed, SimulatedTeacher, TeacherKind};
use crate::teach::protocol::{Answer, Method, Need, Protocol, ProtocolConfig, Request};
use crate::teach::Teacher;
pub use crate::tui::ui::terrain::cost_text;
use crate::world::{StateId, Target, Trajectory, World};
use ratatui::layout::Rect;
use std::sync::Arc;

pub use draft::{line_steps, steps, Drawing, Marking};

/// Ticks the automated expert waits before answering in watch mode (a tick is ~50 ms).
pub const AUTO_PACE_TICKS: u32 = 6;

/// Ticks the rollout animation of one round's attempts lasts (about 1.5 s).
pub const ANIM_TICKS: usize = 30;

/// Why a drawing or marking key does nothing in watch mode (the expert answers; what a person
/// drew would be replaced by its answer), or `None` for a key that still acts there.
pub(super) fn watch_refusal(action: keys::Action) -> Option<&'static str> {
    use keys::Action as A;
    matches!(
        action,
        A::Move(_) | A::Undo | A::Clear | A::Confirm | A::Star | A::AcceptSuggested
    )
    .then_some(
        "Watch mode: the automated expert answers this, so drawing and marking keys do nothing (e lets it answer now).",
    )
}

/// What the App asks its runner to do (the only way `update` has effects outside the model).
#[derive(Debug, Clone)]
pub enum Effect {
    /// Train one round on the worker thread.
    Train(Job),
    /// Stop the running round after its current iteration.
    CancelTraining,
    /// Save the session (the hook a later issue fills).
    Save,
    /// Leave the TUI.
    Quit,
}

/// The screen the person is on, derived from the protocol and the App's own state.
#[derive(Debug, Clone, PartialEq)]
pub enum Screen {
    /// Drawing a full demonstration (`request` is `None`) or a requested partial one.
    Drawing {
        /// The request being answered, if this is a partial demonstration.
        request: Option<Request>,
    },
    /// Marking the critical subgoals.
    Marking,
    /// Picking the start of a demonstration nobody asked for (`m`, when the agent stopped
    /// asking too early): the marking cursor, Enter picks.
    PickStart,
    /// A training round runs (or failed and waits for `r`).
    Training,
    /// The protocol is finished.
    Done,
}

/// The demonstration being drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Draft {
    /// The path so far (starts at the requested state).
    pub traj: Trajectory,
    /// What it must reach: a goal state or a subgoal.
    pub to: Target,
}

/// Which overlay has the keys (they cannot be open together), or that the App has finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// No overlay: keys act on the screen.
    Normal,
    /// The help overlay is open.
    Help,
    /// The quit question is open.
    ConfirmQuit,
    /// The App has finished; the runner leaves.
    Quit,
}

/// The status bar: the latest message and the training thread's last error.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Status {
    /// The status bar's message.
    pub message: String,
    /// The training thread's last error, if any (training waits for `r`).
    pub error: Option<String>,
}

/// How the world is shown.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// Whether the reward heatmap is on.
    pub heatmap: bool,
    /// Whether the policy overlay is on.
    pub policy: bool,
    /// Whether colours are RGB (else the 256-colour fallback).
    pub truecolor: bool,
    /// Steps of the agent's latest attempts shown so far (the rollout animation).
    pub anim: usize,
    /// The terminal size the App believes in.
    pub size: Rect,
    /// Whether the test starts are drawn (in a quiet colour).
    pub test_starts: bool,
    /// Which test rollout of the latest evaluation is drawn, if one is.
    pub test_rollout: Option<usize>,
    /// Whether the person hid the summary at the end (Esc) to look at the map.
    pub summary_hidden: bool,
}

/// Watch mode: the automated expert answers every request, at a pace a person can follow.
#[derive(Debug, Clone, PartialEq)]
pub struct Watch {
    /// Whether the automated expert answers (watch mode).
    pub auto: bool,
    /// Ticks waited since its last answer.
    wait: u32,
}

/// What the worker has learned so far.
#[derive(Debug, Clone, Default)]
pub struct Learned {
    /// The learned reward, once the worker has one.
    pub reward: Option<Vec<f64>>,
    /// The latest policy.
    pub plan: Option<SoftPlan>,
    /// The latest policy's greedy rollout from each test start (what the latest evaluation
    /// judged), to draw on demand.
    pub tests: Vec<Trajectory>,
}

/// What the training panel shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrainView {
    /// Whether a round is running on the worker.
    pub running: bool,
    /// The round being (or last) trained.
    pub round: usize,
    /// Iteration within the round.
    pub iter: usize,
    /// Iterations per round.
    pub iters: usize,
    /// Latest negative log-likelihood of D.
    pub nll: Option<f64>,
    /// The round's first reported negative log-likelihood (what the latest is told against).
    pub nll_first: Option<f64>,
    /// Latest IRLFF lambda.
    pub lambda: Option<f64>,
    /// The round had nothing new to learn from and kept the reward (no iterations).
    pub steady: bool,
}

/// Teaching on after the agent stopped asking too early ([`Answer::ExtraDemo`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum More {
    /// The person picks the start with the marking cursor.
    Pick,
    /// The person draws from the picked start to the goal.
    Draw,
}

/// How far above the oracle's mean test cost the latest round may be and still count as taught
/// (the target the README's figures use: within 5%).
pub const WITHIN_ORACLE: f64 = 1.05;

/// A subtask by its ends: where it starts, and its star (`None`: the goal).
type Subtask = (StateId, Option<StateId>);

/// The whole state of a teaching session's screen.
pub struct App {
    world: Arc<World>,
    protocol: Protocol,
    mode: Mode,
    drawing: Drawing,
    marking: Marking,
    training: TrainView,
    learned: Learned,
    view: View,
    status: Status,
    watch: Watch,
    oracle: f64,
    /// Mean least cost of the test tasks (the oracle's steps on a unit-cost map).
    oracle_cost: f64,
    /// Each test task's least steps and least cost (the test rollouts are told against them).
    oracle_each: (Vec<usize>, Vec<f64>),
    signal: Option<i32>,
    /// Whether the person asked to finish while a round ran: it ends the session when it reports.
    finish_after: bool,
    /// Time spent in this sitting, as the runner measures it (the summary shows it).
    elapsed: std::time::Duration,
    /// Where the session was last saved.
    saved_to: Option<String>,
    /// Who answers in watch mode (the expert unless [`App::set_teacher`] says).
    teacher: SimulatedTeacher,
    /// The last subtask's least cost, `((from, to), cost)`: the request panel asks every frame.
    least_cost: std::cell::Cell<Option<(Subtask, f64)>>,
    /// Teaching on unasked: picking a start or drawing from it (no round starts meanwhile).
    more: Option<More>,
    /// Whether `m` came while a round ran: picking starts when it reports.
    more_after: bool,
}

impl App {
    /// A session on `world` with `method`; `auto` lets the automated expert answer everything.
    pub fn new(world: Arc<World>, method: Method, seed: u64, auto: bool) -> Self {
        let cfg = ProtocolConfig::for_world(&world);
        Self::with_config(world, method, cfg, seed, auto)
    }

    /// [`App::new`] with the protocol's settings `cfg` (e.g. `--protocol paper`).
    pub fn with_config(
        world: Arc<World>,
        method: Method,
        cfg: ProtocolConfig,
        seed: u64,
        auto: bool,
    ) -> Self {
        let protocol = Protocol::new(&world, method, cfg, seed);
        Self::resume(world, protocol, auto)
    }

    /// A session that goes on from `protocol` (a loaded save).
    pub fn resume(world: Arc<World>, protocol: Protocol, auto: bool) -> Self {
        let oracle = oracle_mean(&world);
        let oracle_cost = oracle_cost_mean(&world);
        let oracle_each = (
            oracle_steps(&world),
            crate::teach::eval::oracle_cost(&world),
        );
        let start = world.mdp.start;
        let mut app = App {
            world,
            protocol,
            mode: Mode::Normal,
            drawing: Drawing::default(),
            marking: Marking {
                marks: Vec::new(),
                suggested: Vec::new(),
                suggested_for: 0,
                cursor: start,
                on_wall: None,
            },
            training: TrainView::default(),
            learned: Learned::default(),
            view: View {
                heatmap: false,
                policy: false,
                truecolor: true,
                anim: usize::MAX,
                size: Rect::new(0, 0, 80, 24),
                test_starts: false,
                test_rollout: None,
                summary_hidden: false,
            },
            status: Status::default(),
            watch: Watch { auto, wait: 0 },
            oracle,
            oracle_cost,
            oracle_each,
            signal: None,
            finish_after: false,
            elapsed: std::time::Duration::ZERO,
            saved_to: None,
            teacher: TeacherKind::Expert.build(teacher_seed(0)),
            least_cost: std::cell::Cell::new(None),
            more: None,
            more_after: false,
        };
        // Line the draft up with the protocol; a round this would start (a save made between
        // rounds) is not sent from here, so it must not count as running: `start` sends it.
        let mut ignored = Vec::new();
        app.sync(&mut ignored);
        if ignored.iter().any(|c| matches!(c, Effect::Train(_))) {
            app.training = TrainView::default();
        }
        let parking = matches!(app.world.layout, crate::world::Geometry::Parking(_));
        app.status.message = if auto {
            "Watch mode: the automated expert teaches; press ? for keys.".into()
        } else if parking {
            // The lot draws no S and no G: name what it does draw.
            "Drive the car (magenta) into the empty bay (green outline); press ? for keys.".into()
        } else {
            "Draw a demonstration from S to the goal G; press ? for keys.".into()
        };
        app
    }

    /// Replace the status-bar message.
    pub fn set_message(&mut self, message: String) {
        self.status.message = message;
    }

    /// The commands the session needs right after it starts (e.g. a first training round).
    pub fn start(&mut self) -> Vec<Effect> {
        let mut cmds = Vec::new();
        self.sync(&mut cmds);
        cmds
    }

    /// Use 256-colour palettes instead of RGB (terminals without truecolor).
    pub fn set_truecolor(&mut self, on: bool) {
        self.view.truecolor = on;
    }

    /// Turn the reward heatmap on or off.
    pub fn set_heatmap(&mut self, on: bool) {
        self.view.heatmap = on;
    }

    /// Set the learned reward directly (tests and benchmarks).
    pub fn set_reward(&mut self, reward: Vec<f64>) {
        self.learned.reward = Some(reward);
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The protocol (what has reached it: demonstrations, subgoals, the curve).
    pub fn protocol(&self) -> &Protocol {
        &self.protocol
    }

    /// The demonstration being drawn, if any.
    pub fn draft(&self) -> Option<&Draft> {
        self.drawing.draft.as_ref()
    }

    /// Which overlay is open, or whether the App has finished.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The stars marked but not confirmed, which a save keeps (none off the marking screen).
    pub fn unconfirmed_stars(&self) -> &[StateId] {
        if self.screen() == Screen::Marking {
            &self.marking.marks
        } else {
            &[]
        }
    }

    /// Mark again the stars a save kept unconfirmed (a session resumed on the marking screen);
    /// stars that are no state of the map, and any off the marking screen, are dropped.
    pub fn restore_stars(&mut self, stars: &[StateId]) {
        if stars.is_empty() || self.screen() != Screen::Marking {
            return;
        }
        let n = self.world.mdp.n_states;
        for &s in stars {
            if (s as usize) < n && !self.marking.marks.contains(&s) {
                self.marking.marks.push(s);
            }
        }
        let k = self.marking.marks.len();
        self.status.message = format!(
            "{} {k} star{} marked before the save {} back, not yet confirmed: Space removes one, Enter confirms.",
            self.status.message,
            if k == 1 { "" } else { "s" },
            if k == 1 { "is" } else { "are" },
        );
    }

    /// The stars marked so far and the marking cursor.
    pub fn marking(&self) -> &Marking {
        &self.marking
    }

    /// The training panel's state.
    pub fn training(&self) -> &TrainView {
        &self.training
    }

    /// The learned reward and policy.
    pub fn learned(&self) -> &Learned {
        &self.learned
    }

    /// How the world is shown (overlays, colours, animation, size).
    pub fn view(&self) -> &View {
        &self.view
    }

    /// The status bar's message and the training error.
    pub fn status(&self) -> &Status {
        &self.status
    }

    /// Watch mode's state.
    pub fn watch(&self) -> &Watch {
        &self.watch
    }

    /// Mean shortest-path steps of the test tasks (the chart's oracle line).
    pub fn oracle(&self) -> f64 {
        self.oracle
    }

    /// Mean least cost of the test tasks (the oracle on a terrain map; its steps on unit costs).
    pub fn oracle_cost(&self) -> f64 {
        self.oracle_cost
    }

    /// Whether the App has finished.
    pub fn should_quit(&self) -> bool {
        self.mode == Mode::Quit
    }

    /// The signal that ended the session, if one did (the first one: later ones change nothing).
    pub fn signal(&self) -> Option<i32> {
        self.signal
    }

    /// The current screen.
    pub fn screen(&self) -> Screen {
        match self.more {
            Some(More::Pick) => return Screen::PickStart,
            Some(More::Draw) => return Screen::Drawing { request: None },
            None => {}
        }
        match self.protocol.need() {
            Need::FullDemo { .. } => Screen::Drawing { request: None },
            Need::PartialDemo(r) => Screen::Drawing { request: Some(r) },
            Need::Subgoals => Screen::Marking,
            Need::Train => Screen::Training,
            Need::Done => Screen::Done,
        }
    }

    /// Where the world is drawn for the current terminal size (`None`: the terminal is too small).
    pub fn geometry(&self) -> Option<ViewGeom> {
        self.geometry_in(self.view.size)
    }

    /// Where the world is drawn in `area`: the status bar takes the rows its message needs
    /// there (up to a third of the screen), the world and the panels the rest.
    pub fn geometry_in(&self, area: Rect) -> Option<ViewGeom> {
        let status = status_rows(&self.status.message, area.width, area.height / 3);
        view_geometry(&self.world, area, status)
    }

    /// Take one event; return what the runner must do. Never blocks, never does I/O.
    pub fn update(&mut self, event: Event) -> Vec<Effect> {
        let mut cmds = Vec::new();
        match event {
            // Input after a quit (a paste ending in Ctrl-C, say) must not change what is saved.
            Event::Key(_) | Event::Mouse(_) if self.should_quit() => {}
            Event::Key(k) => self.on_key(k, &mut cmds),
            Event::Mouse(m) => self.on_mouse(m),
            Event::Resize(w, h) => self.view.size = Rect::new(0, 0, w, h),
            Event::Tick => self.on_tick(),
            Event::Worker(msg) => self.on_worker(msg, &mut cmds),
            Event::Signal(sig) => {
                if self.signal.is_none() {
                    self.signal = Some(sig);
                }
                self.quit_and_save(&mut cmds);
            }
        }
        self.sync(&mut cmds);
        cmds
    }

    /// Bring the App's own state in line with what the protocol needs next.
    fn sync(&mut self, cmds: &mut Vec<Effect>) {
        if self.should_quit() {
            return;
        }
        if self.more.is_some() {
            if self.protocol.takes_extra_demo() {
                // The person teaches on: no round starts until the demonstration is given.
                return;
            }
            self.more = None;
        }
        match self.protocol.need() {
            Need::FullDemo { from } => self.ensure_draft(from, None),
            Need::PartialDemo(r) => self.ensure_draft(r.from, r.to),
            Need::Subgoals => {
                self.drawing.draft = None;
                self.suggest_stars();
            }
            Need::Train => {
                self.drawing.draft = None;
                // The next round waits until the person has seen the agent's tries (Tab skips).
                let seen = self.view.anim >= self.anim_total();
                if !self.training.running && self.status.error.is_none() && seen {
                    self.start_training(cmds);
                }
            }
            Need::Done => self.drawing.draft = None,
        }
    }

    fn ensure_draft(&mut self, from: StateId, to: Option<StateId>) {
        let to = Target::from(to);
        let fits = self
            .drawing
            .draft
            .as_ref()
            .is_some_and(|d| d.traj.first() == from && d.to == to);
        if !fits {
            self.drawing.draft = Some(Draft {
                traj: Trajectory::at(from),
                to,
            });
        }
    }

    fn start_training(&mut self, cmds: &mut Vec<Effect>) {
        let round = self.protocol.round();
        let failures = self.protocol.training_failures();
        self.training.running = true;
        self.training.round = round;
        self.training.iter = 0;
        self.training.nll_first = None;
        self.training.steady = self.protocol.steady_round();
        cmds.push(Effect::Train(Job {
            round,
            demos: self.protocol.demo_trajs(),
            failures,
            steady: self.training.steady,
        }));
    }

    fn on_worker(&mut self, msg: WorkerMsg, cmds: &mut Vec<Effect>) {
        match msg {
            WorkerMsg::Ready { reward } => {
                if self.learned.reward.is_none() {
                    self.learned.reward = Some(reward);
                }
            }
            WorkerMsg::Progress {
                round,
                iter,
                iters,
                nll,
                lambda,
            } => {
                if self.training.round != round || self.training.nll_first.is_none() {
                    self.training.nll_first = Some(nll);
                }
                self.training.round = round;
                self.training.iter = iter;
                self.training.iters = iters;
                self.training.nll = Some(nll);
                self.training.lambda = Some(lambda);
            }
            WorkerMsg::Trained {
                round,
                iters_run,
                reward,
                plan,
            } => {
                self.training.running = false;
                if self.protocol.need() != Need::Train {
                    self.status.message = format!("ignored a training result for round {round}");
                    return;
                }
                match self
                    .protocol
                    .answer(&self.world, Answer::Trained(plan.clone()))
                {
                    Ok(()) => {
                        self.learned.tests = test_rollouts(&self.world, &plan);
                        self.learned.reward = Some(reward);
                        self.learned.plan = Some(plan);
                        self.view.anim = 0;
                        let last = self.protocol.curve().last();
                        let mean = last.map_or(f64::NAN, |p| p.eval.mean_steps);
                        let done = if self.training.steady {
                            format!("Round {round} kept the reward (nothing new to learn from)")
                        } else {
                            format!("Round {round} trained ({iters_run} iterations)")
                        };
                        self.status.message = if self.world.mdp.unit_costs() {
                            format!(
                                "{done}: the test tasks take {mean:.1} steps (oracle {:.1}).",
                                self.oracle
                            )
                        } else {
                            // On a terrain map the true cost is what counts, told against the
                            // least cost (steps would compare with nothing on screen).
                            let cost = last.map_or(f64::NAN, |p| p.eval.mean_cost);
                            format!(
                                "{done}: the test tasks cost {cost:.1} on average (least {:.1}).",
                                self.oracle_cost
                            )
                        };
                        if let Need::PartialDemo(r) = self.protocol.need() {
                            self.status.message =
                                format!("{} {}", self.status.message, self.request_text(&r));
                        }
                        if self.finish_after {
                            self.finish_now(cmds);
                        } else if let Some(why) = self.more_offered() {
                            self.status.message = format!("{} {why}", self.status.message);
                            if std::mem::take(&mut self.more_after) {
                                self.teach_more(cmds);
                            }
                        } else if self.finish_offered() {
                            self.status.message = format!(
                                "{} Nothing to ask: f finishes now, or training goes on to round {}.",
                                self.status.message,
                                self.protocol.config().rounds
                            );
                        }
                    }
                    Err(e) => self.status.message = format!("the training result was refused: {e}"),
                }
            }
            WorkerMsg::Failed(why) => {
                self.training.running = false;
                self.status.message = format!("Training failed: {why} (press r to retry)");
                self.status.error = Some(why);
            }
            WorkerMsg::Saved { path, error } => {
                match error {
                    // Keep what the message says (e.g. how the round went) and add the save.
                    None => {
                        self.saved_to = Some(path.clone());
                        let note = format!(" Saved to {path}.");
                        if !self.status.message.ends_with(&note) {
                            self.status.message.push_str(&note);
                        }
                    }
                    Some(e) => {
                        self.status.message = format!(
                            "Saving failed: {e}. The session is still here: press Ctrl-S to retry."
                        )
                    }
                }
            }
        }
    }

    /// Whether finishing is offered: the latest round asked for nothing (every try reached its
    /// target) and the next one is still to train.
    pub fn finish_offered(&self) -> bool {
        let tries = self.protocol.last_attempts();
        !self.should_quit()
            && self.protocol.need() == Need::Train
            && !self.protocol.curve().is_empty()
            && !tries.is_empty()
            && tries.iter().all(|a| a.ok)
    }

    /// The latest test cost over the oracle's, when it is more than [`WITHIN_ORACLE`] times it
    /// (`None` before the first round, or within it).
    pub fn above_oracle(&self) -> Option<(f64, f64)> {
        let cost = self.protocol.curve().last()?.eval.mean_cost;
        let oracle = self.oracle_cost;
        (oracle > 0.0 && cost > WITHIN_ORACLE * oracle).then_some((cost, oracle))
    }

    /// Whether the agent stopped asking too early: the latest round asked for nothing (or the
    /// session is done) while the test cost is above the oracle's by more than 5%. `Some` is
    /// the sentence that says so and offers `m`.
    pub fn more_offered(&self) -> Option<String> {
        if self.should_quit() || self.watch.auto || !self.protocol.takes_extra_demo() {
            return None;
        }
        let asked_nothing = self.finish_offered() || self.protocol.need() == Need::Done;
        let (cost, oracle) = self.above_oracle().filter(|_| asked_nothing)?;
        let what = if self.world.mdp.unit_costs() {
            "steps"
        } else {
            "cost"
        };
        Some(format!(
            "The agent asks for nothing more, but its test {what} {} is {:.0}% above the oracle's {}: m teaches it from a start you pick{}.",
            cost_text(cost),
            (cost / oracle - 1.0) * 100.0,
            cost_text(oracle),
            if self.protocol.need() == Need::Done { "" } else { "; f finishes as it is" }
        ))
    }

    /// Teaching on ([`More`]), if the App is teaching on.
    pub fn more(&self) -> Option<More> {
        self.more
    }

    /// `m`: pick a start and draw a demonstration nobody asked for. A running round reports
    /// first (its result stands, so what is saved replays the same); then picking starts.
    pub(super) fn teach_more(&mut self, cmds: &mut Vec<Effect>) {
        let _ = cmds;
        if self.more_offered().is_none() {
            self.status.message = if self.above_oracle().is_none()
                && !self.protocol.curve().is_empty()
            {
                "m teaches on when the test cost is more than 5% above the oracle's; it is within it.".into()
            } else {
                "m teaches on once a round asks for nothing while the test cost is still above the oracle's.".into()
            };
            return;
        }
        if self.training.running {
            self.more_after = true;
            self.status.message =
                "m: the running round reports first, then you pick a start.".into();
            return;
        }
        self.more = Some(More::Pick);
        self.drawing.draft = None;
        self.marking.cursor = self.world.mdp.start;
        self.status.message =
            "Pick the start (arrows or click; not a test start), then Enter; Esc cancels.".into();
    }

    /// Enter on the start picking screen: a draft from the cursor, unless it is a test start,
    /// a goal, or cannot reach the goal.
    pub(super) fn pick_start(&mut self) {
        let s = self.marking.cursor;
        let label = self.world.state_label(s);
        let mdp = &self.world.mdp;
        if self.world.test_starts.contains(&s) {
            self.status.message = format!(
                "Refused: {label} is a test start; the test would learn its answer. Pick another."
            );
        } else if mdp.is_goal(s) {
            self.status.message =
                format!("Refused: {label} is the goal already. Pick another start.");
        } else if crate::world::paths::shortest_path(mdp, s, &mdp.goals).is_none() {
            self.status.message =
                format!("Refused: the goal cannot be reached from {label}. Pick another start.");
        } else {
            self.more = Some(More::Draw);
            self.drawing.draft = Some(Draft {
                traj: Trajectory::at(s),
                to: Target::from(None),
            });
            self.status.message = format!("Draw from {label} to the goal, then Enter (e: the expert draws it; Esc twice cancels).");
        }
    }

    /// Leave teaching on without giving anything; training goes on.
    pub(super) fn cancel_more(&mut self) {
        self.more = None;
        self.drawing.draft = None;
        self.status.message = "No demonstration given; training goes on.".into();
    }

    /// `f`: finish now if that is offered; a running round stops first and its result ends
    /// the session (so what is saved goes with the weights saved).
    pub(super) fn finish(&mut self, cmds: &mut Vec<Effect>) {
        if !self.finish_offered() {
            self.status.message = if self.protocol.need() == Need::Done {
                "The session is finished.".into()
            } else {
                "f finishes once a round asks for nothing; this one still needs you.".into()
            };
            return;
        }
        if self.training.running {
            self.finish_after = true;
            cmds.push(Effect::CancelTraining);
            self.status.message =
                "Finishing: the running round stops after its current iteration.".into();
        } else {
            self.finish_now(cmds);
        }
    }

    fn finish_now(&mut self, cmds: &mut Vec<Effect>) {
        self.finish_after = false;
        if self.protocol.need() != Need::Done {
            self.protocol.finish();
        }
        self.status.message = match self.protocol.curve().last() {
            Some(c) => format!(
                "Finished after round {} of {}.",
                c.round,
                self.protocol.config().rounds
            ),
            None => "Finished before any round was trained.".into(),
        };
        cmds.push(Effect::Save);
    }

    /// Tell the App how long this sitting has lasted (the runner measures; the summary shows).
    pub fn set_elapsed(&mut self, elapsed: std::time::Duration) {
        self.elapsed = elapsed;
    }

    /// How long this sitting has lasted.
    pub fn elapsed(&self) -> std::time::Duration {
        self.elapsed
    }

    /// Where the session was last saved, if it was.
    pub fn saved_to(&self) -> Option<&str> {
        self.saved_to.as_deref()
    }

    /// "star 2 (6, 9)", "the start (3, 2)" or a bare label.
    pub fn place_name(&self, s: StateId) -> String {
        let label = self.world.state_label(s);
        if let Some(i) = self.protocol.subgoals().iter().position(|&g| g == s) {
            format!("star {} {label}", i + 1)
        } else if s == self.world.mdp.start {
            format!("the start {label}")
        } else {
            label
        }
    }

    fn anim_total(&self) -> usize {
        self.protocol
            .last_attempts()
            .iter()
            .map(|a| a.traj.len() + 1)
            .sum()
    }

    fn on_tick(&mut self) {
        let total = self.anim_total();
        if self.view.anim < total {
            self.view.anim = self.view.anim.saturating_add((total / ANIM_TICKS).max(1));
        }
        if !self.watch.auto || self.mode != Mode::Normal {
            return;
        }
        self.watch.wait += 1;
        // Let the watcher see the agent's tries before the expert answers what they asked for.
        if self.watch.wait < AUTO_PACE_TICKS || self.view.anim < self.anim_total() {
            return;
        }
        let need = self.protocol.need();
        if matches!(need, Need::Train | Need::Done) {
            return;
        }
        self.watch.wait = 0;
        self.expert_answers(&need);
    }

    /// Let watch mode's answers come from `teacher` (a save records its kind and stream).
    pub fn set_teacher(&mut self, teacher: SimulatedTeacher) {
        if self.watch.auto && !teacher.kind().is_expert() {
            self.status.message = format!(
                "Watch mode: the automated teacher {} teaches; press ? for keys.",
                teacher.kind()
            );
        }
        self.teacher = teacher;
    }

    /// Watch mode's automated teacher.
    pub fn teacher(&self) -> &SimulatedTeacher {
        &self.teacher
    }

    pub(super) fn expert_answers(&mut self, need: &Need) {
        match self.teacher.answer(&self.world, need) {
            Some(answer) => {
                let what = match &answer {
                    Answer::Demo(t, _) => format!("a {}-step demonstration", t.len()),
                    Answer::Subgoals(g) => format!("{} subgoals", g.len()),
                    Answer::Trained(_) => "a plan".into(),
                    Answer::ExtraDemo(t, _) => format!("a {}-step extra demonstration", t.len()),
                };
                match self.protocol.answer(&self.world, answer) {
                    Ok(()) => {
                        self.drawing.draft = None;
                        self.status.message = if self.teacher.kind().is_expert() {
                            format!("The automated expert gave {what}.")
                        } else {
                            format!("The automated teacher {} gave {what}.", self.teacher.kind())
                        };
                    }
                    Err(e) => self.status.message = format!("the expert's answer was refused: {e}"),
                }
            }
            None => self.status.message = "The automated expert has no answer here.".into(),
        }
    }

    /// Ctrl-C and a signal: quit at once, and autosave what the last round did not (the running
    /// round stops after its current iteration).
    pub(super) fn quit_and_save(&mut self, cmds: &mut Vec<Effect>) {
        self.mode = Mode::Quit;
        cmds.push(Effect::CancelTraining);
        cmds.push(Effect::Save);
        cmds.push(Effect::Quit);
    }
}

#[cfg(test)]
mod tests;
