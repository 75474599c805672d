//! The App model: the protocol, the demonstration being drawn, the stars, the training view, and
//! [`App::update`], which turns one [`Event`] into state changes and [`Command`]s without any I/O.

use super::event::{Event, WorkerMsg};
use super::ui::geometry::{view_geometry, ViewGeom};
use super::worker::Job;
use crate::irl::SoftPlan;
use crate::teach::eval::oracle_mean;
use crate::teach::protocol::{Answer, Giver, Method, Need, Protocol, ProtocolConfig, Request};
use crate::teach::{AutoExpert, Teacher};
use crate::world::parking::{BACK, FORWARD, TURN_CCW, TURN_CW};
use crate::world::{paths, Layout, StateId, Trajectory, World};
use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyEventKind, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};
use ratatui::layout::Rect;
use std::sync::Arc;

/// Ticks the automated expert waits before answering in watch mode (a tick is ~50 ms).
pub const AUTO_PACE_TICKS: u32 = 6;

/// Ticks the rollout animation of one round's attempts lasts (about 1.5 s).
pub const ANIM_TICKS: usize = 30;

/// What the App asks its runner to do (the only way `update` has effects outside the model).
#[derive(Debug, Clone)]
pub enum Command {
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
    /// The subgoal it must reach, or `None` for a goal state.
    pub to: Option<StateId>,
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
    /// Latest IRLFF lambda.
    pub lambda: Option<f64>,
}

/// The whole state of a teaching session's screen.
pub struct App {
    world: Arc<World>,
    protocol: Protocol,
    draft: Option<Draft>,
    marks: Vec<StateId>,
    cursor: StateId,
    training: TrainView,
    reward: Option<Vec<f64>>,
    plan: Option<SoftPlan>,
    show_heat: bool,
    show_policy: bool,
    anim: usize,
    help: bool,
    confirm_quit: bool,
    message: String,
    error: Option<String>,
    auto: bool,
    truecolor: bool,
    size: Rect,
    dragging: bool,
    auto_wait: u32,
    oracle: f64,
    quit: bool,
    signal: Option<i32>,
}

impl App {
    /// A session on `world` with `method`; `auto` lets the automated expert answer everything.
    pub fn new(world: Arc<World>, method: Method, seed: u64, auto: bool) -> Self {
        let cfg = ProtocolConfig::for_world(&world);
        let protocol = Protocol::new(&world, method, cfg, seed);
        Self::resume(world, protocol, auto)
    }

    /// A session that goes on from `protocol` (a loaded save).
    pub fn resume(world: Arc<World>, protocol: Protocol, auto: bool) -> Self {
        let oracle = oracle_mean(&world);
        let start = world.mdp.start;
        let mut app = App {
            world,
            protocol,
            draft: None,
            marks: Vec::new(),
            cursor: start,
            training: TrainView::default(),
            reward: None,
            plan: None,
            show_heat: false,
            show_policy: false,
            anim: usize::MAX,
            help: false,
            confirm_quit: false,
            message: String::new(),
            error: None,
            auto,
            truecolor: true,
            size: Rect::new(0, 0, 80, 24),
            dragging: false,
            auto_wait: 0,
            oracle,
            quit: false,
            signal: None,
        };
        // Line the draft up with the protocol; a round this would start (a save made between
        // rounds) is not sent from here, so it must not count as running: `start` sends it.
        let mut ignored = Vec::new();
        app.sync(&mut ignored);
        if ignored.iter().any(|c| matches!(c, Command::Train(_))) {
            app.training = TrainView::default();
        }
        app.message = if auto {
            "Watch mode: the automated expert teaches; press ? for keys.".into()
        } else {
            "Draw a demonstration from S to the goal G; press ? for keys.".into()
        };
        app
    }

    /// Replace the status-bar message.
    pub fn set_message(&mut self, message: String) {
        self.message = message;
    }

    /// The commands the session needs right after it starts (e.g. a first training round).
    pub fn start(&mut self) -> Vec<Command> {
        let mut cmds = Vec::new();
        self.sync(&mut cmds);
        cmds
    }

    /// Use 256-colour palettes instead of RGB (terminals without truecolor).
    pub fn set_truecolor(&mut self, on: bool) {
        self.truecolor = on;
    }

    /// Turn the reward heatmap on or off.
    pub fn set_heatmap(&mut self, on: bool) {
        self.show_heat = on;
    }

    /// Set the learned reward directly (tests and benchmarks).
    pub fn set_reward(&mut self, reward: Vec<f64>) {
        self.reward = Some(reward);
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
        self.draft.as_ref()
    }

    /// The stars marked so far (while marking subgoals).
    pub fn marks(&self) -> &[StateId] {
        &self.marks
    }

    /// The marking cursor's state.
    pub fn cursor(&self) -> StateId {
        self.cursor
    }

    /// The training panel's state.
    pub fn training(&self) -> &TrainView {
        &self.training
    }

    /// The learned reward, once the worker has one.
    pub fn reward(&self) -> Option<&[f64]> {
        self.reward.as_deref()
    }

    /// The latest policy.
    pub fn plan(&self) -> Option<&SoftPlan> {
        self.plan.as_ref()
    }

    /// Whether the heatmap overlay is on.
    pub fn heatmap_on(&self) -> bool {
        self.show_heat
    }

    /// Whether the policy overlay is on.
    pub fn policy_on(&self) -> bool {
        self.show_policy
    }

    /// Whether colours are RGB (else the 256-colour fallback).
    pub fn truecolor(&self) -> bool {
        self.truecolor
    }

    /// Steps of the agent's latest attempts shown so far (the rollout animation).
    pub fn anim_steps(&self) -> usize {
        self.anim
    }

    /// Whether the help overlay is open.
    pub fn help_open(&self) -> bool {
        self.help
    }

    /// Whether the quit question is open.
    pub fn confirming_quit(&self) -> bool {
        self.confirm_quit
    }

    /// The status bar's message.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The training thread's last error, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Whether the automated expert answers (watch mode).
    pub fn auto(&self) -> bool {
        self.auto
    }

    /// The terminal size the App believes in.
    pub fn size(&self) -> Rect {
        self.size
    }

    /// Mean shortest-path steps of the test tasks (the chart's oracle line).
    pub fn oracle(&self) -> f64 {
        self.oracle
    }

    /// Whether the App has finished.
    pub fn should_quit(&self) -> bool {
        self.quit
    }

    /// The signal that ended the session, if one did (the first one: later ones change nothing).
    pub fn signal(&self) -> Option<i32> {
        self.signal
    }

    /// The current screen.
    pub fn screen(&self) -> Screen {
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
        view_geometry(&self.world, self.size)
    }

    /// Take one event; return what the runner must do. Never blocks, never does I/O.
    pub fn update(&mut self, event: Event) -> Vec<Command> {
        let mut cmds = Vec::new();
        match event {
            Event::Key(k) => self.on_key(k, &mut cmds),
            Event::Mouse(m) => self.on_mouse(m),
            Event::Resize(w, h) => self.size = Rect::new(0, 0, w, h),
            Event::Tick => self.on_tick(),
            Event::Worker(msg) => self.on_worker(msg),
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
    fn sync(&mut self, cmds: &mut Vec<Command>) {
        if self.quit {
            return;
        }
        match self.protocol.need() {
            Need::FullDemo { from } => self.ensure_draft(from, None),
            Need::PartialDemo(r) => self.ensure_draft(r.from, r.to),
            Need::Subgoals => self.draft = None,
            Need::Train => {
                self.draft = None;
                // The next round waits until the person has seen the agent's tries (Tab skips).
                let seen = self.anim >= self.anim_total();
                if !self.training.running && self.error.is_none() && seen {
                    self.start_training(cmds);
                }
            }
            Need::Done => self.draft = None,
        }
    }

    fn ensure_draft(&mut self, from: StateId, to: Option<StateId>) {
        let fits = self
            .draft
            .as_ref()
            .is_some_and(|d| d.traj.first() == from && d.to == to);
        if !fits {
            self.draft = Some(Draft {
                traj: Trajectory::at(from),
                to,
            });
        }
    }

    fn start_training(&mut self, cmds: &mut Vec<Command>) {
        let round = self.protocol.round();
        let failures = if self.protocol.method() == Method::MaxEnt {
            Vec::new()
        } else {
            self.protocol.failures().to_vec()
        };
        self.training.running = true;
        self.training.round = round;
        self.training.iter = 0;
        cmds.push(Command::Train(Job {
            round,
            demos: self.protocol.demo_trajs(),
            failures,
        }));
    }

    fn on_worker(&mut self, msg: WorkerMsg) {
        match msg {
            WorkerMsg::Ready { reward } => {
                if self.reward.is_none() {
                    self.reward = Some(reward);
                }
            }
            WorkerMsg::Progress {
                round,
                iter,
                iters,
                nll,
                lambda,
            } => {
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
                    self.message = format!("ignored a training result for round {round}");
                    return;
                }
                match self
                    .protocol
                    .answer(&self.world, Answer::Trained(plan.clone()))
                {
                    Ok(()) => {
                        self.reward = Some(reward);
                        self.plan = Some(plan);
                        self.anim = 0;
                        let mean = self
                            .protocol
                            .curve()
                            .last()
                            .map_or(f64::NAN, |p| p.eval.mean_steps);
                        self.message = format!(
                            "Round {round} trained ({iters_run} iterations): the test tasks take {mean:.1} steps (oracle {:.1}).",
                            self.oracle
                        );
                        if let Need::PartialDemo(r) = self.protocol.need() {
                            self.message = format!("{} {}", self.message, self.request_text(&r));
                        }
                    }
                    Err(e) => self.message = format!("the training result was refused: {e}"),
                }
            }
            WorkerMsg::Failed(why) => {
                self.training.running = false;
                self.message = format!("Training failed: {why} (press r to retry)");
                self.error = Some(why);
            }
            WorkerMsg::Saved { path, error } => {
                match error {
                    // Keep what the message says (e.g. how the round went) and add the save.
                    None => {
                        let note = format!(" Saved to {path}.");
                        if !self.message.ends_with(&note) {
                            self.message.push_str(&note);
                        }
                    }
                    Some(e) => {
                        self.message = format!(
                            "Saving failed: {e}. The session is still here: press Ctrl-S to retry."
                        )
                    }
                }
            }
        }
    }

    /// One plain sentence about a partial-demonstration request.
    pub fn request_text(&self, r: &Request) -> String {
        let w = &self.world;
        let to = match r.to {
            Some(t) => self.place_name(t),
            None => "the goal".into(),
        };
        format!(
            "The agent got stuck going from {} to {}: it ended at {} after {} steps. Draw the path from {} to {}.",
            self.place_name(r.from),
            to,
            w.state_label(r.attempt.last()),
            r.attempt.len(),
            self.place_name(r.from),
            to
        )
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
            .map(|(t, _)| t.len() + 1)
            .sum()
    }

    fn on_tick(&mut self) {
        let total = self.anim_total();
        if self.anim < total {
            self.anim = self.anim.saturating_add((total / ANIM_TICKS).max(1));
        }
        if !self.auto || self.help || self.confirm_quit {
            return;
        }
        self.auto_wait += 1;
        // Let the watcher see the agent's tries before the expert answers what they asked for.
        if self.auto_wait < AUTO_PACE_TICKS || self.anim < self.anim_total() {
            return;
        }
        let need = self.protocol.need();
        if matches!(need, Need::Train | Need::Done) {
            return;
        }
        self.auto_wait = 0;
        self.expert_answers(&need);
    }

    fn expert_answers(&mut self, need: &Need) {
        match AutoExpert.answer(&self.world, need) {
            Some(answer) => {
                let what = match &answer {
                    Answer::Demo(t, _) => format!("a {}-step demonstration", t.len()),
                    Answer::Subgoals(g) => format!("{} subgoals", g.len()),
                    Answer::Trained(_) => "a plan".into(),
                };
                match self.protocol.answer(&self.world, answer) {
                    Ok(()) => {
                        self.draft = None;
                        self.message = format!("The automated expert gave {what}.");
                    }
                    Err(e) => self.message = format!("the expert's answer was refused: {e}"),
                }
            }
            None => self.message = "The automated expert has no answer here.".into(),
        }
    }

    /// Ctrl-C and a signal: quit at once, and autosave what the last round did not (the running
    /// round stops after its current iteration).
    fn quit_and_save(&mut self, cmds: &mut Vec<Command>) {
        self.quit = true;
        cmds.push(Command::CancelTraining);
        cmds.push(Command::Save);
        cmds.push(Command::Quit);
    }

    fn on_key(&mut self, k: KeyEvent, cmds: &mut Vec<Command>) {
        if k.kind == KeyEventKind::Release {
            return;
        }
        if k.modifiers.contains(KeyModifiers::CONTROL) && k.code == KeyCode::Char('c') {
            self.quit_and_save(cmds);
            return;
        }
        if k.modifiers.contains(KeyModifiers::CONTROL) && k.code == KeyCode::Char('s') {
            self.message = if self.training.running {
                "Saving after this training round...".into()
            } else {
                "Saving...".into()
            };
            cmds.push(Command::Save);
            return;
        }
        if self.confirm_quit {
            match k.code {
                KeyCode::Char('y') | KeyCode::Char('Y') => {
                    self.quit = true;
                    cmds.push(Command::CancelTraining);
                    cmds.push(Command::Save);
                    cmds.push(Command::Quit);
                }
                KeyCode::Char('n') | KeyCode::Char('N') => {
                    self.quit = true;
                    cmds.push(Command::CancelTraining);
                    cmds.push(Command::Quit);
                }
                KeyCode::Esc | KeyCode::Char('c') => {
                    self.confirm_quit = false;
                    self.message = "Carry on.".into();
                }
                _ => {}
            }
            return;
        }
        if self.help {
            if matches!(
                k.code,
                KeyCode::Char('?') | KeyCode::Esc | KeyCode::Char('q')
            ) {
                self.help = false;
            }
            return;
        }
        match k.code {
            KeyCode::Char('?') => {
                self.help = true;
                return;
            }
            KeyCode::Char('q') => {
                self.confirm_quit = true;
                return;
            }
            KeyCode::Char('h') => {
                self.show_heat = !self.show_heat;
                self.message = if self.reward.is_none() {
                    "No reward yet: the heatmap appears once the net is built.".into()
                } else if self.show_heat {
                    "Heatmap of the learned reward: on (bright = high reward).".into()
                } else {
                    "Heatmap: off.".into()
                };
                return;
            }
            KeyCode::Char('p') => {
                self.show_policy = !self.show_policy;
                self.message = if self.plan.is_none() {
                    "No policy yet: it appears after the first training round.".into()
                } else if self.show_policy {
                    "Policy overlay: on (arrows = the agent's most likely move).".into()
                } else {
                    "Policy overlay: off.".into()
                };
                return;
            }
            KeyCode::Tab => {
                self.anim = usize::MAX;
                return;
            }
            _ => {}
        }
        match self.screen() {
            Screen::Drawing { .. } => self.drawing_key(k),
            Screen::Marking => self.marking_key(k),
            Screen::Training => match k.code {
                KeyCode::Char('c') if self.training.running => {
                    cmds.push(Command::CancelTraining);
                    self.message = "Stopping this round after the current iteration.".into();
                }
                KeyCode::Char('r') if self.error.is_some() => {
                    self.error = None;
                    self.message = "Retrying the training round.".into();
                }
                _ => {}
            },
            Screen::Done => {}
        }
    }

    /// The action a movement key means in this world, if any.
    fn key_action(&self, code: KeyCode) -> Option<usize> {
        let dir = match code {
            KeyCode::Up | KeyCode::Char('w') => 0,
            KeyCode::Down | KeyCode::Char('s') => 1,
            KeyCode::Left | KeyCode::Char('a') => 2,
            KeyCode::Right | KeyCode::Char('d') => 3,
            _ => return None,
        };
        Some(match self.world.layout {
            Layout::Grid(_) => [1, 2, 3, 4][dir],
            Layout::Parking(_) => [FORWARD, BACK, TURN_CCW, TURN_CW][dir],
        })
    }

    fn drawing_key(&mut self, k: KeyEvent) {
        if let Some(a) = self.key_action(k.code) {
            self.step_draft(a);
            return;
        }
        match k.code {
            KeyCode::Backspace => self.undo(),
            KeyCode::Esc => {
                if let Some(d) = &mut self.draft {
                    d.traj = Trajectory::at(d.traj.first());
                    self.message = "Demonstration cleared; start again.".into();
                }
            }
            KeyCode::Enter => self.finish_draft(),
            KeyCode::Char('e') => {
                let need = self.protocol.need();
                self.expert_answers(&need);
            }
            _ => {}
        }
    }

    fn undo(&mut self) {
        if let Some(d) = &mut self.draft {
            if d.traj.actions.pop().is_some() {
                d.traj.states.pop();
                self.message = format!("Undone; {} drawn.", steps(d.traj.len()));
            } else {
                self.message = "Nothing to undo.".into();
            }
        }
    }

    /// Try one step of the draft; a refused move leaves it unchanged and says why.
    fn step_draft(&mut self, a: usize) -> bool {
        let Some(d) = &mut self.draft else {
            return false;
        };
        let s = d.traj.last();
        let next = self.world.mdp.step(s, a);
        if next == s {
            self.message = refusal(&self.world, s, a);
            return false;
        }
        d.traj.push(&self.world.mdp, a);
        let at_end = match d.to {
            Some(t) => next == t,
            None => self.world.mdp.is_goal(next),
        };
        self.message = if at_end {
            format!("{}; there: press Enter to give it.", steps(d.traj.len()))
        } else {
            format!("{} drawn.", steps(d.traj.len()))
        };
        true
    }

    fn finish_draft(&mut self) {
        let Some(d) = self.draft.clone() else {
            return;
        };
        let end = d.traj.last();
        let arrived = match d.to {
            Some(t) => end == t,
            None => self.world.mdp.is_goal(end),
        };
        if !arrived {
            let target = match d.to {
                Some(t) => self.place_name(t),
                None => "the goal".into(),
            };
            self.message = format!(
                "Not there yet: the path ends at {}, it must reach {target}.",
                self.world.state_label(end)
            );
            return;
        }
        let steps = d.traj.len();
        match self
            .protocol
            .answer(&self.world, Answer::Demo(d.traj, Giver::Person))
        {
            Ok(()) => {
                self.draft = None;
                self.message = format!("Thank you: {steps} demonstration steps given.");
                if self.protocol.need() == Need::Subgoals {
                    self.message = format!(
                        "{} Now mark the critical subgoals (Space on a cell, or click), then Enter.",
                        self.message
                    );
                    self.cursor = self.world.mdp.start;
                }
            }
            Err(e) => self.message = format!("Refused: {e}"),
        }
    }

    fn marking_key(&mut self, k: KeyEvent) {
        match k.code {
            KeyCode::Char(' ') => self.toggle_mark(self.cursor),
            KeyCode::Enter => {
                let dist = paths::distances_from(&self.world.mdp, self.world.mdp.start);
                let mut goals = self.marks.clone();
                goals.sort_by_key(|&s| dist.get(s as usize).copied().unwrap_or(u32::MAX));
                let n = goals.len();
                match self.protocol.answer(&self.world, Answer::Subgoals(goals)) {
                    Ok(()) => {
                        self.marks.clear();
                        self.message = format!("{n} subgoals given; training starts.");
                    }
                    Err(e) => self.message = format!("Refused: {e}"),
                }
            }
            KeyCode::Char('e') => {
                self.marks = self.world.subgoals.clone();
                self.message = "The map's critical subgoals are marked; Enter confirms.".into();
            }
            code => {
                if let Some(a) = self.key_action(code) {
                    self.move_cursor(a);
                }
            }
        }
    }

    fn move_cursor(&mut self, a: usize) {
        match &self.world.layout {
            Layout::Grid(g) => {
                // The cursor walks over walls too (it is not the agent), skipping to the next free cell.
                let (r, c) = g.cell_of(self.cursor);
                let (dr, dc): (i64, i64) = match a {
                    1 => (-1, 0),
                    2 => (1, 0),
                    3 => (0, -1),
                    _ => (0, 1),
                };
                let (mut r, mut c) = (i64::from(r), i64::from(c));
                loop {
                    r += dr;
                    c += dc;
                    if r < 0 || c < 0 || r >= g.rows as i64 || c >= g.cols as i64 {
                        return;
                    }
                    if let Some(s) = g.state_at_cell(r as usize, c as usize) {
                        self.cursor = s;
                        return;
                    }
                }
            }
            Layout::Parking(_) => {
                let next = self.world.mdp.step(self.cursor, a);
                if next == self.cursor {
                    self.message = refusal(&self.world, self.cursor, a);
                } else {
                    self.cursor = next;
                }
            }
        }
    }

    fn toggle_mark(&mut self, s: StateId) {
        if let Some(i) = self.marks.iter().position(|&m| m == s) {
            self.marks.remove(i);
            self.message = format!("Star removed at {}.", self.world.state_label(s));
        } else {
            self.marks.push(s);
            self.message = format!(
                "Star at {} ({} marked).",
                self.world.state_label(s),
                self.marks.len()
            );
        }
    }

    fn on_mouse(&mut self, m: MouseEvent) {
        if self.help || self.confirm_quit {
            return;
        }
        let Some(geom) = self.geometry() else {
            return;
        };
        match m.kind {
            MouseEventKind::Down(MouseButton::Left) => {
                let Some(s) = geom.state_at(&self.world, m.column, m.row, self.cursor) else {
                    return;
                };
                match self.screen() {
                    Screen::Marking => {
                        self.cursor = s;
                        if matches!(self.world.layout, Layout::Grid(_)) {
                            self.toggle_mark(s);
                        }
                    }
                    Screen::Drawing { .. } => {
                        if matches!(self.world.layout, Layout::Grid(_)) {
                            self.dragging = true;
                            self.drag_to(s);
                        }
                    }
                    _ => {}
                }
            }
            MouseEventKind::Drag(MouseButton::Left) if self.dragging => {
                if let Some(s) = geom.state_at(&self.world, m.column, m.row, self.cursor) {
                    self.drag_to(s);
                } else if let Some((r, c)) = geom.cell_at(m.column, m.row) {
                    // Dragged onto a wall: walk towards it to report the refusal.
                    self.drag_to_cell(r, c);
                }
            }
            MouseEventKind::Up(MouseButton::Left) => self.dragging = false,
            _ => {}
        }
    }

    fn drag_to(&mut self, s: StateId) {
        let Layout::Grid(g) = &self.world.layout else {
            return;
        };
        let (r, c) = g.cell_of(s);
        self.drag_to_cell(r as usize, c as usize);
    }

    /// Extend the draft towards grid cell `(r, c)` along a 4-connected line (filling the gaps of
    /// a fast drag); stepping back onto the previous cell undoes instead.
    fn drag_to_cell(&mut self, r: usize, c: usize) {
        let world = Arc::clone(&self.world);
        let Layout::Grid(g) = &world.layout else {
            return;
        };
        let Some(d) = &self.draft else {
            return;
        };
        let (r0, c0) = g.cell_of(d.traj.last());
        for (dr, dc) in line_steps((r0 as i64, c0 as i64), (r as i64, c as i64)) {
            let Some(d) = &self.draft else {
                return;
            };
            let here = g.cell_of(d.traj.last());
            let next = (here.0 as i64 + dr, here.1 as i64 + dc);
            let prev = d
                .traj
                .states
                .len()
                .checked_sub(2)
                .map(|i| g.cell_of(d.traj.states[i]));
            if prev.is_some_and(|p| (p.0 as i64, p.1 as i64) == next) {
                self.undo();
                continue;
            }
            let a = match (dr, dc) {
                (-1, 0) => 1,
                (1, 0) => 2,
                (0, -1) => 3,
                _ => 4,
            };
            if !self.step_draft(a) {
                return;
            }
        }
    }
}

/// The unit steps of a 4-connected line from `a` to `b` (diagonal moves split in two).
pub fn line_steps(a: (i64, i64), b: (i64, i64)) -> Vec<(i64, i64)> {
    let (dr, dc) = (b.0 - a.0, b.1 - a.1);
    let (nr, nc) = (dr.abs(), dc.abs());
    let (sr, sc) = (dr.signum(), dc.signum());
    let mut out = Vec::with_capacity((nr + nc) as usize);
    let (mut ir, mut ic) = (0, 0);
    while ir < nr || ic < nc {
        // Step along the axis that lags behind the straight line from a to b.
        if ic >= nc || (ir < nr && (2 * ir + 1) * nc < (2 * ic + 1) * nr) {
            out.push((sr, 0));
            ir += 1;
        } else {
            out.push((0, sc));
            ic += 1;
        }
    }
    out
}

/// "1 step", "5 steps".
pub fn steps(n: usize) -> String {
    if n == 1 {
        "1 step".into()
    } else {
        format!("{n} steps")
    }
}

/// Why action `a` from `s` is refused, as a status-bar sentence.
fn refusal(world: &World, s: StateId, a: usize) -> String {
    match &world.layout {
        Layout::Grid(g) => {
            let (r, c) = g.cell_of(s);
            let (tr, tc) = match a {
                1 => (r as i64 - 1, c as i64),
                2 => (r as i64 + 1, c as i64),
                3 => (r as i64, c as i64 - 1),
                _ => (r as i64, c as i64 + 1),
            };
            format!("Refused: ({tr}, {tc}) is a wall.")
        }
        Layout::Parking(_) => format!(
            "Refused: {} would hit a line, a parked car or the edge of the lot.",
            world.action_names()[a]
        ),
    }
}
