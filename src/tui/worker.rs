//! The training thread: owns the [`Trainer`], trains one round per job, reports over a channel.
//!
//! The UI thread never trains. A job carries D and F; the thread answers with progress per
//! iteration, then the reward and the plan (or an error). A panic inside training is caught and
//! reported as [`WorkerMsg::Failed`]; the trainer is then considered broken and later jobs fail
//! with the same message instead of running on half-updated weights.

use super::event::WorkerMsg;
use crate::irl::irlff::{IterReport, TrainConfig, TrainError, Trainer};
use crate::store::SessionLock;
use crate::teach::imperfect::{SimulatedTeacher, TeacherKind};
use crate::world::World;
use rand_chacha::ChaCha8Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;

/// The name of the training thread (the panic hook leaves the terminal alone for it).
pub(crate) const WORKER_THREAD: &str = "hiirl-train";

/// A round to train (the protocol's D and F, and whether it keeps the reward): the library's
/// one form of it, [`RoundJob`](crate::teach::round::RoundJob).
pub use crate::teach::round::RoundJob as Job;

/// How the worker trains one round: [`train_round`] normally; tests pass one that fails or panics.
pub(crate) type RoundFn = fn(
    &mut Trainer,
    &World,
    &Job,
    &AtomicBool,
    &mut dyn FnMut(&IterReport),
) -> Result<usize, TrainError>;

/// One IRLFF round on the job's D and F ([`crate::teach::round::train_round`]).
pub fn train_round(
    trainer: &mut Trainer,
    world: &World,
    job: &Job,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(&IterReport),
) -> Result<usize, TrainError> {
    crate::teach::round::train_round(trainer, &world.mdp, job, Some(cancel), progress)
}

/// A save to make with the worker's trainer: the protocol as the UI has it now.
#[derive(Debug, Clone)]
pub struct SaveJob {
    /// The session file.
    pub path: std::path::PathBuf,
    /// The map the session runs on, as read when it was opened (saving never re-reads it).
    pub map: Arc<crate::store::MapSource>,
    /// The protocol to save.
    pub protocol: crate::teach::Protocol,
    /// The session's seed.
    pub seed: u64,
    /// Stars marked but not yet confirmed (kept so a resumed session shows them again).
    pub marks: Vec<crate::world::StateId>,
    /// The person's effort ledger.
    pub effort: Option<crate::teach::effort::Ledger>,
}

/// What the training thread starts from: the world, how to build or resume the trainer, and
/// how to train a round.
struct Setup {
    world: Arc<World>,
    cfg: TrainConfig,
    seed: u64,
    /// A loaded session's trainer and the lock of its file (`None`: build from `cfg`, `seed`).
    initial: Option<(Trainer, Option<SessionLock>)>,
    round_fn: RoundFn,
}

enum ToWorker {
    Train(Job),
    Save(Box<SaveJob>),
    /// The watch mode's teacher as it stands: later saves record it (kind and stream).
    Teacher(TeacherKind, Box<ChaCha8Rng>),
    Quit,
}

/// The handle the UI keeps: send jobs, cancel the running one, stop the thread.
pub struct Worker {
    tx: Sender<ToWorker>,
    cancel: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl Worker {
    /// Start the training thread for `world`; it builds the trainer from `cfg` and `seed` and
    /// reports on `out` (wrapped by `wrap`, so the caller can fold it into its own event type).
    pub fn spawn<E: Send + 'static>(
        world: Arc<World>,
        cfg: TrainConfig,
        seed: u64,
        out: Sender<E>,
        wrap: fn(WorkerMsg) -> E,
    ) -> std::io::Result<Self> {
        Self::spawn_with(world, cfg, seed, out, wrap, train_round)
    }

    /// Start the training thread with an existing trainer (a loaded session's) and the lock of
    /// its session file, which the thread holds (and moves to wherever it saves) until it ends.
    pub fn spawn_resumed<E: Send + 'static>(
        world: Arc<World>,
        trainer: Trainer,
        lock: Option<SessionLock>,
        out: Sender<E>,
        wrap: fn(WorkerMsg) -> E,
    ) -> std::io::Result<Self> {
        let setup = Setup {
            world,
            cfg: *trainer.config(),
            seed: 0,
            initial: Some((trainer, lock)),
            round_fn: train_round,
        };
        Self::start(setup, out, wrap)
    }

    /// [`Worker::spawn`] with another way to train a round (tests inject failures and panics).
    pub fn spawn_with<E: Send + 'static>(
        world: Arc<World>,
        cfg: TrainConfig,
        seed: u64,
        out: Sender<E>,
        wrap: fn(WorkerMsg) -> E,
        round_fn: RoundFn,
    ) -> std::io::Result<Self> {
        let setup = Setup {
            world,
            cfg,
            seed,
            initial: None,
            round_fn,
        };
        Self::start(setup, out, wrap)
    }

    fn start<E: Send + 'static>(
        setup: Setup,
        out: Sender<E>,
        wrap: fn(WorkerMsg) -> E,
    ) -> std::io::Result<Self> {
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&cancel);
        let handle = std::thread::Builder::new()
            .name(WORKER_THREAD.into())
            .spawn(move || {
                // The training's candle kernels leave the UI thread a core.
                let threads = crate::threads::choose(crate::threads::Use::Teach);
                crate::threads::run_on(threads, WORKER_THREAD, move || {
                    worker_loop(setup, &rx, &flag, &|m| {
                        let _ = out.send(wrap(m));
                    })
                })
            })?;
        Ok(Worker {
            tx,
            cancel,
            handle: Some(handle),
        })
    }

    /// Queue a training round.
    pub fn train(&self, job: Job) {
        self.cancel.store(false, Ordering::Relaxed);
        let _ = self.tx.send(ToWorker::Train(job));
    }

    /// Queue a save; it runs after any queued training, with the trainer as that leaves it.
    pub fn save(&self, job: SaveJob) {
        let _ = self.tx.send(ToWorker::Save(Box::new(job)));
    }

    /// Record the session's automated teacher for the saves queued after this (the expert
    /// until told otherwise): the UI thread owns the teacher, the saves happen here.
    pub(crate) fn set_teacher(&self, teacher: &SimulatedTeacher) {
        let _ = self.tx.send(ToWorker::Teacher(
            teacher.kind(),
            Box::new(teacher.rng().clone()),
        ));
    }

    /// Ask the running round to stop after its current iteration (it still reports a result).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Cancel, stop the thread and wait for it.
    pub fn shutdown(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
        let _ = self.tx.send(ToWorker::Quit);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The text of a panic payload.
pub(crate) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// The training thread: build (or take) the trainer, then answer jobs until told to quit.
fn worker_loop(
    setup: Setup,
    rx: &Receiver<ToWorker>,
    cancel: &AtomicBool,
    send: &dyn Fn(WorkerMsg),
) {
    let Setup {
        world,
        cfg,
        seed,
        initial,
        round_fn,
    } = setup;
    let world = world.as_ref();
    let (initial, mut lock) = match initial {
        Some((t, l)) => (Some(t), l),
        None => (None, None),
    };
    let mut trainer = build_trainer(world, cfg, seed, initial, send);
    let mut broken: Option<String> = None;
    // The teacher the next save records (its seed does not matter: `Teacher` sets the stream).
    let mut teacher = TeacherKind::Expert.build(0);
    while let Ok(msg) = rx.recv() {
        let job = match msg {
            ToWorker::Train(job) => job,
            ToWorker::Teacher(kind, rng) => {
                teacher = kind.build(0);
                teacher.set_rng(*rng);
                continue;
            }
            ToWorker::Save(s) => {
                save_session(&s, trainer.as_ref(), &teacher, &mut lock, send);
                continue;
            }
            ToWorker::Quit => return,
        };
        let Some(t) = trainer.as_mut() else {
            send(WorkerMsg::Failed(
                "training is unavailable (the net was not built)".into(),
            ));
            continue;
        };
        if let Some(why) = &broken {
            send(WorkerMsg::Failed(why.clone()));
            continue;
        }
        train_job(t, world, &job, round_fn, cancel, &mut broken, send);
    }
}

/// The trainer the loop starts from: the one resumed, or a new one (a failure or a panic while
/// building it reported, and no trainer).
fn build_trainer(
    world: &World,
    cfg: TrainConfig,
    seed: u64,
    initial: Option<Trainer>,
    send: &dyn Fn(WorkerMsg),
) -> Option<Trainer> {
    let built = match initial {
        Some(t) => Ok(Ok(t)),
        None => catch_unwind(AssertUnwindSafe(|| Trainer::new(world, cfg, seed))),
    };
    match built {
        Ok(Ok(t)) => {
            send(WorkerMsg::Ready {
                reward: t.reward().to_vec(),
            });
            Some(t)
        }
        Ok(Err(e)) => {
            send(WorkerMsg::Failed(format!(
                "the reward net could not be built: {e}"
            )));
            None
        }
        Err(p) => {
            send(WorkerMsg::Failed(format!(
                "the training thread panicked while building the net: {}",
                panic_text(p.as_ref())
            )));
            None
        }
    }
}

/// Save the session with the worker's trainer and report how it went.
fn save_session(
    s: &SaveJob,
    trainer: Option<&Trainer>,
    teacher: &crate::teach::imperfect::SimulatedTeacher,
    lock: &mut Option<crate::store::SessionLock>,
    send: &dyn Fn(WorkerMsg),
) {
    let error = match trainer {
        Some(t) => crate::store::save_parts(
            &s.path,
            &s.map,
            &s.protocol,
            t,
            s.seed,
            teacher,
            crate::store::Aside {
                marks: &s.marks,
                effort: s.effort.as_ref(),
            },
            lock,
        )
        .err()
        .map(|e| e.to_string()),
        None => Some("there is no trained net to save".into()),
    };
    send(WorkerMsg::Saved {
        path: s.path.display().to_string(),
        error,
    });
}

/// Train one job's round, catching a panic (after which the net is broken: later rounds are
/// refused with the same reason), and report the result.
fn train_job(
    t: &mut Trainer,
    world: &World,
    job: &Job,
    round_fn: RoundFn,
    cancel: &AtomicBool,
    broken: &mut Option<String>,
    send: &dyn Fn(WorkerMsg),
) {
    let round = job.round;
    let result = catch_unwind(AssertUnwindSafe(|| {
        crate::teach::round::guarded(t, &world.mdp, job, |t| {
            round_fn(t, world, job, cancel, &mut |r| {
                send(WorkerMsg::Progress {
                    round,
                    iter: r.iter,
                    iters: r.iters,
                    nll: r.nll,
                    lambda: r.lambda,
                })
            })
        })
    }));
    match result {
        Ok(Ok(trained)) => send(WorkerMsg::Trained {
            round,
            iters_run: trained.iters,
            reward: t.reward().to_vec(),
            plan: trained.plan,
            kept: trained.kept,
        }),
        Ok(Err(e)) => send(WorkerMsg::Failed(format!(
            "training round {round} failed: {e}"
        ))),
        Err(p) => {
            let why = format!(
                "the training thread panicked in round {round}: {}",
                panic_text(p.as_ref())
            );
            *broken = Some(why.clone());
            send(WorkerMsg::Failed(why));
        }
    }
}
