//! The App model: the protocol, the demonstration being drawn, the stars, the training view, and
//! [`App::update`], which turns one [`Event`] into state changes and [`Effect`]s without any I/O.
//! Drawing lives in `draft`, marking in `marking`, the key table and its handling in [`keys`],
//! the end of a round in `rounds`, the clock and watch mode in `watch`, the test tasks on show
//! in `test_tasks`.

pub(crate) mod draft;
mod effort;
pub mod keys;
pub(crate) mod marking;
mod request;
mod rounds;
mod test_tasks;
mod watch;

use super::event::Event;
use super::geometry::{view_geometry, ViewGeom};
use super::kit::layout::status_rows;
use super::worker::Job;
use crate::irl::SoftPlan;
use crate::teach::eval::{oracle_cost_mean, oracle_mean, oracle_steps};
use crate::teach::imperfect::{teacher_seed, SimulatedTeacher, TeacherKind};
use crate::teach::protocol::{Method, Need, Protocol, ProtocolConfig, Request};
use crate::world::{StateId, Target, Trajectory, World};
use ratatui::layout::Rect;
use std::sync::Arc;

pub use draft::{steps, Drawing};
pub use marking::Marking;

/// Ticks the automated expert waits before answering in watch mode (a tick is ~50 ms).
pub(crate) const AUTO_PACE_TICKS: u32 = 6;

/// Ticks the rollout animation of one round's attempts lasts (about 1.5 s).
pub(crate) const ANIM_TICKS: usize = 30;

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
    /// The first row of the help shown (it scrolls when the screen cannot hold it).
    pub help_scroll: u16,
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

/// Teaching on after the agent stopped asking too early ([`crate::teach::protocol::Answer::ExtraDemo`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum More {
    /// The person picks the start with the marking cursor.
    Pick,
    /// The person draws from the picked start to the goal.
    Draw,
}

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
    /// The person's effort ledger and what it is timing now.
    effort: effort::Tracker,
}

impl App {
    /// A session on `world` with `method`; `auto` lets the automated expert answer everything.
    pub fn new(world: Arc<World>, method: Method, seed: u64, auto: bool) -> Self {
        let mut cfg = ProtocolConfig::for_world(&world);
        cfg.ask = cfg.protocol.default_ask();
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
                help_scroll: 0,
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
            effort: effort::Tracker::default(),
        };
        // Line the draft up with the protocol; a round this would start (a save made between
        // rounds) is not sent from here, so it must not count as running: `start` sends it.
        let mut ignored = Vec::new();
        app.sync(&mut ignored);
        if ignored.iter().any(|c| matches!(c, Effect::Train(_))) {
            app.training = TrainView::default();
        }
        app.effort_screen();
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
        let before = self.effort_before(&event);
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
        self.effort_after(before);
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

    /// Tell the App how long this sitting has lasted (the runner measures; the summary shows).
    pub fn set_elapsed(&mut self, elapsed: std::time::Duration) {
        self.elapsed = elapsed;
    }

    /// How long this sitting has lasted.
    pub fn elapsed(&self) -> std::time::Duration {
        self.elapsed
    }

    /// Where the session was last saved, if it was.
    pub(crate) fn saved_to(&self) -> Option<&str> {
        self.saved_to.as_deref()
    }

    /// "star 2 (6, 9)", "the start (3, 2)" or a bare label.
    pub(crate) fn place_name(&self, s: StateId) -> String {
        let label = self.world.state_label(s);
        if let Some(i) = self.protocol.subgoals().iter().position(|&g| g == s) {
            format!("star {} {label}", i + 1)
        } else if s == self.world.mdp.start {
            format!("the start {label}")
        } else {
            label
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
