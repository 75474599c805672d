//! One training round, written once: what the protocol hands the trainer (D, F, and whether
//! the round is steady) and the train-then-plan that `Run` and the TUI's training thread both do.

use super::protocol::Protocol;
use crate::irl::irlff::{IterReport, TrainError, Trainer};
use crate::irl::SoftPlan;
use crate::world::{Mdp, Trajectory};
use std::sync::atomic::AtomicBool;

/// A round to train: the protocol's D and F at its start, and whether it keeps the reward.
#[derive(Debug, Clone, PartialEq)]
pub struct RoundJob {
    /// The protocol's round (echoed in the reports).
    pub round: usize,
    /// The demonstrations D.
    pub demos: Vec<Trajectory>,
    /// The failure experience F.
    pub failures: Vec<Trajectory>,
    /// Nothing new since the last round (`robust`): keep the reward as it is, no iterations.
    pub steady: bool,
}

impl RoundJob {
    /// The round `protocol` asks to train now (its `Need::Train`).
    pub fn of(protocol: &Protocol) -> Self {
        RoundJob {
            round: protocol.round(),
            demos: protocol.demo_trajs(),
            failures: protocol.training_failures(),
            steady: protocol.steady_round(),
        }
    }
}

/// Train `job` on `mdp` (no iterations when steady: under `paper` more iterations on the same
/// data with a fresh optimiser raised the test cost by more than 20% in 3.4% of such rounds,
/// docs/protocol.md, "Protocol variants"); `cancel` stops it between iterations. Returns the
/// iterations run.
pub fn train_round(
    trainer: &mut Trainer,
    mdp: &Mdp,
    job: &RoundJob,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(&IterReport),
) -> Result<usize, TrainError> {
    if job.steady {
        return Ok(0);
    }
    trainer.train_round(mdp, &job.demos, &job.failures, cancel, progress)
}

/// [`train_round`], then the plan the agent acts on (what the protocol's `Answer::Trained`
/// takes).
pub fn train_and_plan(
    trainer: &mut Trainer,
    mdp: &Mdp,
    job: &RoundJob,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(&IterReport),
) -> Result<(usize, SoftPlan), TrainError> {
    let iters = train_round(trainer, mdp, job, cancel, progress)?;
    Ok((iters, trainer.plan(mdp)))
}
