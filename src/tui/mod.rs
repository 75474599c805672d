//! The interactive terminal teaching session (`hiirl teach`): a person draws demonstrations and
//! marks subgoals while a training thread learns the reward, drawn with ratatui + crossterm.
//!
//! One [`app::App`] model takes one [`event::Event`] at a time in `update` (no I/O) and renders
//! through `impl Widget for &App`; the [`worker::Worker`] owns the trainer on its own thread and
//! reports over a channel; [`terminal::TerminalGuard`] restores the terminal on every way out;
//! `signals::SignalForwarder` turns SIGTERM, SIGHUP and SIGINT into events on the same channel,
//! and `input::InputForwarder` does so for the terminal's keys, mouse and resizes. [`run`] never
//! asks on stdin: what needs a person's answer comes back as an [`Outcome`].

pub mod app;
pub mod editor;
pub mod event;
pub mod geometry;
pub(crate) mod input;
pub mod kit;
pub mod signals;
pub mod terminal;
pub mod ui;
pub mod worker;

use crate::irl::irlff::TrainConfig;
use crate::irl::net::NetKind;
use crate::teach::Method;
use crate::world::map_file::MapSource;
use crate::world::MapError;
use app::{App, Effect};
use event::{Event, WorkerMsg};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};
use worker::Worker;

/// How often the App gets a [`Event::Tick`] (animations, watch-mode pace).
pub(crate) const TICK: Duration = Duration::from_millis(50);

/// The options of `hiirl teach`.
#[derive(Debug, Clone)]
pub struct TeachOptions {
    /// The map file.
    pub map: PathBuf,
    /// The teaching method.
    pub method: Method,
    /// The reward net (`None`: the protocol's own, [`ProtocolVariant::default_net`](crate::teach::ProtocolVariant::default_net)).
    pub net: Option<NetKind>,
    /// The seed of every random choice.
    pub seed: u64,
    /// The automated teacher of watch mode (seeded from the seed, see
    /// [`crate::teach::imperfect::teacher_seed`]).
    pub teacher: crate::teach::imperfect::TeacherKind,
    /// Watch mode: the automated expert answers every request.
    pub auto: bool,
    /// Go on from this saved session (its map, method and settings win over the others).
    pub load: Option<PathBuf>,
    /// Save to `saves/NAME.ron` (default: the loaded file, or `saves/<map>-<method>-<time>.ron`).
    pub save: Option<String>,
}

/// Why the teaching session could not run.
#[derive(Debug, thiserror::Error)]
pub enum TuiError {
    /// The map could not be loaded.
    #[error(transparent)]
    Map(#[from] MapError),
    /// The terminal could not be set up or drawn on.
    #[error("terminal: {0}")]
    Io(#[from] std::io::Error),
}

/// How a teaching session ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The person quit (`q`, Ctrl-C): exit code 0.
    Quit,
    /// A signal ended it, after the autosave: exit code 128 + the signal (143 for SIGTERM), so a
    /// script or service manager sees why, as if the signal had killed it.
    Signal(i32),
}

impl Ended {
    /// The process exit code this ending asks for, if it is not a plain success.
    pub fn exit_code(self) -> Option<i32> {
        match self {
            Ended::Quit => None,
            Ended::Signal(sig) => Some(signals::exit_code(sig)),
        }
    }
}

/// How long the quit waits for a round it cut short to report (it stops after one iteration).
const ROUND_WAIT: Duration = Duration::from_secs(60);

/// How [`run`] came back: the library never asks on stdin, the command does (`src/cli/teach.rs`).
#[derive(Debug)]
pub enum Outcome {
    /// The session ended (saved on quit if the person asked and the save worked).
    Ended(Ended),
    /// The save given in [`TeachOptions::load`] could not be read; the file was not touched.
    /// The command may offer a fresh session: [`run`] again without `load`.
    BadSave(crate::store::StoreError),
    /// Saving on quit failed: the session is still in memory, to save elsewhere or give up.
    Unsaved(Box<Unsaved>),
}

/// A session whose save on quit failed, held until the command has saved it elsewhere
/// ([`Unsaved::save_to`]) or given up ([`Unsaved::finish`]).
pub struct Unsaved {
    why: String,
    app: App,
    worker: Worker,
    saver: Saver,
    rx: Receiver<Event>,
    signals: signals::SignalForwarder,
}

impl std::fmt::Debug for Unsaved {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Unsaved")
            .field("why", &self.why)
            .field("path", &self.saver.path)
            .finish_non_exhaustive()
    }
}

impl Unsaved {
    /// Why the last save failed.
    pub fn why(&self) -> &str {
        &self.why
    }

    /// Whether there is a person to ask: not after a hang-up, and only with stdin a terminal.
    pub fn can_ask(&self) -> bool {
        self.app.signal() != Some(signals::SIGHUP) && std::io::stdin().is_terminal()
    }

    /// Run `ask` (a prompt at the cooked terminal) with signals ending the process at once, as a
    /// person at a prompt means Ctrl-C ("stop now").
    pub fn prompt<T>(&self, ask: impl FnOnce() -> T) -> T {
        self.signals.exit_on_signal(true);
        let answer = ask();
        self.signals.exit_on_signal(false);
        answer
    }

    /// Save the session to `path` instead; on failure [`Unsaved::why`] says why.
    pub fn save_to(&mut self, path: PathBuf) -> Result<String, String> {
        self.saver.path = path;
        self.saver.request(&self.worker, &self.app);
        wait_saved(&self.rx).inspect_err(|why| self.why.clone_from(why))
    }

    /// Stop the training thread and say how the session ended.
    pub fn finish(self) -> Ended {
        self.worker.shutdown();
        drop(self.signals);
        ended(&self.app)
    }
}

/// How the App's session ended: by a signal, or by the person.
fn ended(app: &App) -> Ended {
    match app.signal() {
        Some(sig) => Ended::Signal(sig),
        None => Ended::Quit,
    }
}

/// Run a teaching session in the terminal until the person quits or a signal comes.
///
/// The session autosaves after every round and, if the person says so, on quit; Ctrl-S saves now.
/// SIGTERM, SIGHUP and SIGINT act as Ctrl-C: autosave, restore the terminal, end with
/// [`Ended::Signal`]. A hang-up never waits on the terminal (no drawing). What needs a person's
/// answer (a save that cannot be read, a save that fails) comes back as an [`Outcome`].
pub fn run(opts: &TeachOptions) -> Result<Outcome, TuiError> {
    let (tx, rx) = channel();
    let signal_tx = tx.clone();
    let input_tx = tx.clone();
    let session = match &opts.load {
        Some(path) => match crate::store::load(path) {
            Ok(loaded) => resumed(path, loaded, opts.auto, tx)?,
            Err(e) => return Ok(Outcome::BadSave(e)),
        },
        None => fresh(opts, tx)?,
    };
    let Session {
        mut app,
        worker,
        mut saver,
    } = session;
    if let Some(name) = &opts.save {
        saver.path = crate::store::save_path(name);
    }
    app.set_truecolor(truecolor_supported());
    let signals = signals::SignalForwarder::start(signal_tx)?;
    // Whether a round was sent to the worker and has not reported yet.
    let mut in_flight = false;
    let looped = {
        let mut guard = terminal::TerminalGuard::enter()?;
        // Stopped (dropped) before the terminal is restored: nothing reads stdin after the loop.
        let input = input::InputForwarder::start(input_tx)?;
        event_loop(
            &mut guard.terminal,
            &mut app,
            &worker,
            &rx,
            &input,
            &saver,
            &mut in_flight,
        )
    };
    let quit_save = match looped {
        Ok(save) => save,
        Err(e) => {
            if !signalled_after_failure(&mut app, &rx, &mut in_flight) {
                worker.shutdown();
                return Err(e);
            }
            true
        }
    };
    if quit_save {
        if in_flight {
            worker.cancel();
            finish_round(&rx, &mut app);
        }
        saver.request(&worker, &app);
        match wait_saved(&rx) {
            // After a hang-up stderr may fail too: `say` ignores that.
            Ok(path) => say(format_args!("saved to {path}\n")),
            Err(why) => {
                // A full disk, a read-only folder: the session stays in memory for the command
                // to save elsewhere.
                return Ok(Outcome::Unsaved(Box::new(Unsaved {
                    why,
                    app,
                    worker,
                    saver,
                    rx,
                    signals,
                })));
            }
        }
    }
    worker.shutdown();
    drop(signals);
    Ok(Outcome::Ended(ended(&app)))
}

/// Write to stderr, ignoring failure (after a hang-up it has no terminal; `eprint!` would panic).
pub fn say(args: std::fmt::Arguments) {
    let _ = std::io::stderr().write_fmt(args);
}

/// A round the quit cut short still reports after its current iteration: take its result, so
/// the protocol saved goes with the weights saved (as Ctrl-S does by waiting for the round).
fn finish_round(rx: &Receiver<Event>, app: &mut App) {
    let until = Instant::now() + ROUND_WAIT;
    loop {
        match rx.recv_timeout(until.saturating_duration_since(Instant::now())) {
            Ok(ev) => {
                let last = ends_round(&ev);
                drop(app.update(ev));
                if last {
                    return;
                }
            }
            Err(_) => return,
        }
    }
}

/// Whether `ev` is the worker's answer to a training round (its result or its failure).
fn ends_round(ev: &Event) -> bool {
    matches!(
        ev,
        Event::Worker(WorkerMsg::Trained { .. } | WorkerMsg::Failed(_))
    )
}

/// Wait for the worker's next save report (other messages are dropped: the screen is closed).
fn wait_saved(rx: &Receiver<Event>) -> Result<String, String> {
    loop {
        match rx.recv_timeout(Duration::from_secs(120)) {
            Ok(Event::Worker(WorkerMsg::Saved { path, error: None })) => return Ok(path),
            Ok(Event::Worker(WorkerMsg::Saved {
                path,
                error: Some(e),
            })) => return Err(format!("saving to {path} failed: {e}")),
            Ok(_) => continue,
            Err(_) => return Err("the training thread did not answer the save".into()),
        }
    }
}

/// A session ready to run: the model, the training thread, where it saves.
struct Session {
    app: App,
    worker: Worker,
    saver: Saver,
}

/// Where the session saves.
struct Saver {
    path: PathBuf,
    map: Arc<MapSource>,
    seed: u64,
}

impl Saver {
    /// Queue a save of the App's protocol with the worker's trainer.
    fn request(&self, worker: &Worker, app: &App) {
        worker.set_teacher(app.teacher());
        worker.save(worker::SaveJob {
            path: self.path.clone(),
            map: Arc::clone(&self.map),
            protocol: app.protocol().clone(),
            seed: self.seed,
            marks: app.unconfirmed_stars().to_vec(),
            effort: Some(app.ledger().clone()),
        });
    }
}

/// A session resumed from the save at `path` (watch mode if `auto`).
fn resumed(
    path: &std::path::Path,
    loaded: crate::store::Loaded,
    auto: bool,
    tx: Sender<Event>,
) -> Result<Session, TuiError> {
    let seed = loaded.run.seed();
    // Which map it goes on with, when the map file has changed since (store::MapUse).
    let note = loaded
        .map_note()
        .map_or(String::new(), |n| format!(" Note: {n}."));
    refuse_table(&loaded.world, path)?;
    let world = Arc::new(loaded.world);
    let mut run = loaded.run;
    let teacher = run.take_teacher();
    let mut app = App::resume(Arc::clone(&world), run.protocol, auto);
    app.set_teacher(teacher);
    app.set_message(format!(
        "Resumed {} at round {}.{note}",
        path.display(),
        app.protocol().round_shown()
    ));
    app.restore_stars(&loaded.unconfirmed_stars);
    app.set_ledger(loaded.effort);
    let worker = Worker::spawn_resumed(
        Arc::clone(&world),
        run.trainer,
        loaded.lock,
        tx,
        Event::Worker,
    )?;
    Ok(Session {
        app,
        worker,
        saver: Saver {
            path: path.to_path_buf(),
            map: Arc::new(loaded.map),
            seed,
        },
    })
}

/// After the terminal failed: whether a signal came within a moment (a hang-up), so the
/// session quits as the signal asks (saving) instead of reporting the error; the worker's
/// reports meanwhile are taken in.
fn signalled_after_failure(app: &mut App, rx: &Receiver<Event>, in_flight: &mut bool) -> bool {
    // A hang-up can fail the terminal just before its SIGHUP is read: if a signal
    // follows the error, leave as the signal asks (save); otherwise report the error.
    if terminal::hung_up() {
        drop(app.update(Event::Signal(signals::SIGHUP)));
    }
    let until = Instant::now() + Duration::from_millis(300);
    while app.signal().is_none() {
        match rx.recv_timeout(until.saturating_duration_since(Instant::now())) {
            // The screen is gone: what the person typed before the failure is dropped.
            Ok(Event::Key(_) | Event::Mouse(_) | Event::Resize(..)) => {}
            Ok(ev) => {
                *in_flight &= !ends_round(&ev);
                drop(app.update(ev));
            }
            Err(_) => break,
        }
    }
    app.signal().is_some()
}

/// A fresh session from the options.
/// A table world has nothing to draw: refused before any screen, in a sentence.
fn refuse_table(world: &crate::world::World, path: &std::path::Path) -> Result<(), TuiError> {
    match world.layout.is_table() {
        true => Err(TuiError::Map(MapError::Invalid {
            path: path.display().to_string(),
            msg: crate::world::table::NOT_DRAWN.to_string(),
        })),
        false => Ok(()),
    }
}

fn fresh(opts: &TeachOptions, tx: Sender<Event>) -> Result<Session, TuiError> {
    let map = MapSource::read_or_bundled(&opts.map)?;
    let world = map.world()?;
    refuse_table(&world, &opts.map)?;
    let world = Arc::new(world);
    let protocol = crate::teach::ProtocolConfig::for_world(&world).protocol;
    let mut tcfg = TrainConfig::for_world_net(&world, opts.net.unwrap_or(protocol.default_net()));
    tcfg.act = protocol.default_act();
    let mut app = App::new(Arc::clone(&world), opts.method, opts.seed, opts.auto);
    app.set_teacher(
        opts.teacher
            .build(crate::teach::imperfect::teacher_seed(opts.seed)),
    );
    let worker = Worker::spawn(Arc::clone(&world), tcfg, opts.seed, tx, Event::Worker)?;
    let name = crate::store::default_name(&world, opts.method);
    Ok(Session {
        app,
        worker,
        saver: Saver {
            path: crate::store::save_path(&name),
            map: Arc::new(map),
            seed: opts.seed,
        },
    })
}

/// Whether the terminal advertises 24-bit colour (`COLORTERM=truecolor` or `24bit`).
pub(crate) fn truecolor_supported() -> bool {
    std::env::var("COLORTERM").is_ok_and(|v| v == "truecolor" || v == "24bit")
}

/// Draw, block on the one channel (keys, mouse, resizes, the worker, signals) until an event or
/// the next tick, update; returns whether the person asked to save.
fn event_loop(
    terminal: &mut terminal::Term,
    app: &mut App,
    worker: &Worker,
    rx: &Receiver<Event>,
    input: &input::InputForwarder,
    saver: &Saver,
    in_flight: &mut bool,
) -> Result<bool, TuiError> {
    let size = terminal.size()?;
    let mut save_asked = false;
    let mut save_pending = false;
    let mut rounds_seen = app.protocol().curve().len();
    let mut pending = app.update(Event::Resize(size.width, size.height));
    pending.extend(app.start());
    let mut last_tick = Instant::now();
    let started = last_tick;
    // Drawn after input and on every tick, as the terminal shows it; worker progress alone
    // waits for the next tick, so a fast round does not cost a frame per iteration.
    let mut redraw = true;
    loop {
        for cmd in pending.drain(..) {
            match cmd {
                Effect::Train(job) => {
                    *in_flight = true;
                    worker.train(job);
                }
                Effect::CancelTraining => worker.cancel(),
                // On quit the caller saves; otherwise save now, or after the running round
                // (so the protocol and the weights saved belong together).
                Effect::Save if app.should_quit() => save_asked = true,
                Effect::Save => save_pending = true,
                Effect::Quit => {}
            }
        }
        // A quit is seen before the next draw (after a hang-up there is no terminal to draw on).
        if app.should_quit() {
            return Ok(save_asked);
        }
        // Autosave after every trained round.
        let rounds = app.protocol().curve().len();
        if rounds > rounds_seen {
            rounds_seen = rounds;
            save_pending = true;
        }
        if save_pending && !app.training().running {
            save_pending = false;
            saver.request(worker, app);
        }
        if redraw {
            redraw = false;
            app.set_elapsed(started.elapsed());
            terminal.draw(|f| f.render_widget(&*app, f.area()))?;
        }
        let wait = TICK.saturating_sub(last_tick.elapsed());
        // Then everything else already queued (progress can come faster than frames), but
        // nothing after a quit (a paste ending in Ctrl-C must not change the save).
        pump(rx, wait, input, |ev| {
            redraw |= !matches!(ev, Event::Worker(_));
            *in_flight &= !ends_round(&ev);
            pending.extend(app.update(ev));
            app.should_quit()
        })?;
        if last_tick.elapsed() >= TICK {
            last_tick = Instant::now();
            redraw = true;
            pending.extend(app.update(Event::Tick));
        }
    }
}

/// Wait up to `wait` for the UI's next event, then give it and every event already queued to
/// `handle`, which says whether to stop taking more (after a quit nothing more may change what is
/// saved). A closed channel, or a failed read of the terminal, is an error. Teach and the editor
/// both loop on it.
fn pump(
    rx: &Receiver<Event>,
    wait: Duration,
    input: &input::InputForwarder,
    mut handle: impl FnMut(Event) -> bool,
) -> Result<(), TuiError> {
    match rx.recv_timeout(wait) {
        Ok(ev) => {
            let mut next = Some(ev);
            while let Some(ev) = next {
                next = if handle(ev) { None } else { rx.try_recv().ok() };
            }
        }
        Err(RecvTimeoutError::Timeout) => {}
        Err(RecvTimeoutError::Disconnected) => {
            return Err(TuiError::Io(std::io::Error::other(
                "the event channel closed",
            )))
        }
    }
    match input.take_error() {
        Some(e) => Err(TuiError::Io(e)),
        None => Ok(()),
    }
}
