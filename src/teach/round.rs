//! One training round, written once: what the protocol hands the trainer (D, F, and whether
//! the round is steady) and the train-then-plan that `Run` and the TUI's training thread both do.

use super::protocol::{regressions, Answer, Protocol, StartCheck};
use crate::irl::irlff::{IterReport, TrainError, Trainer};
use crate::irl::SoftPlan;
use crate::world::{Mdp, StateId, Trajectory};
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
    /// The checks the round's new reward must keep, or the reward before it is kept
    /// ([`Protocol::last_round_guard`]: the last round's, empty for the others).
    pub guard: Vec<StartCheck>,
}

impl RoundJob {
    /// The round `protocol` asks to train now (its `Need::Train`).
    pub fn of(protocol: &Protocol, mdp: &Mdp) -> Self {
        RoundJob {
            round: protocol.round(),
            demos: protocol.demo_trajs(),
            failures: protocol.training_failures(),
            steady: protocol.steady_round(),
            guard: protocol.last_round_guard(mdp),
        }
    }
}

/// A round trained: its iterations, the plan the agent acts on, and the starts whose check the
/// new reward failed where the one before passed (not empty: that reward was kept).
#[derive(Debug, Clone)]
pub struct Trained {
    /// Iterations run.
    pub iters: usize,
    /// The plan the agent acts on.
    pub plan: SoftPlan,
    /// The starts that made it keep the reward of the round before (empty: the new one stands).
    pub kept: Vec<StateId>,
}

impl Trained {
    /// What the protocol takes: the new plan, or the kept one with the starts that kept it.
    pub fn answer(self) -> Answer {
        if self.kept.is_empty() {
            Answer::Trained(self.plan)
        } else {
            Answer::Kept(self.plan, self.kept)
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
/// takes), kept to the job's guard ([`guarded`]).
pub fn train_and_plan(
    trainer: &mut Trainer,
    mdp: &Mdp,
    job: &RoundJob,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(&IterReport),
) -> Result<Trained, TrainError> {
    guarded(trainer, mdp, job, |t| {
        train_round(t, mdp, job, cancel, progress)
    })
}

/// Train with `train`, then plan; when the job has a guard and the new plan fails more of its
/// checks that the plan before passed than it passes of those the plan before failed
/// ([`regressions`]), go back to the reward before and plan on it (and when training fails).
/// The checkpoint leaves the trainer exactly as it was, so a round that keeps its guard trains
/// as one without.
pub fn guarded(
    trainer: &mut Trainer,
    mdp: &Mdp,
    job: &RoundJob,
    train: impl FnOnce(&mut Trainer) -> Result<usize, TrainError>,
) -> Result<Trained, TrainError> {
    if job.guard.is_empty() || job.steady {
        let iters = train(trainer)?;
        let plan = trainer.plan(mdp);
        return Ok(Trained {
            iters,
            plan,
            kept: Vec::new(),
        });
    }
    let before_round = trainer.checkpoint()?;
    let before = trainer.plan(mdp);
    trainer.rollback(&before_round)?;
    // A round that fails leaves the reward before it (the caller reports the error).
    let iters = match train(trainer) {
        Ok(n) => n,
        Err(e) => {
            trainer.rollback(&before_round)?;
            return Err(e);
        }
    };
    let mut plan = trainer.plan(mdp);
    let kept = regressions(mdp, &job.guard, &before, &plan);
    if !kept.is_empty() {
        trainer.rollback(&before_round)?;
        plan = trainer.plan(mdp);
    }
    Ok(Trained { iters, plan, kept })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::irlff::TrainConfig;
    use crate::irl::net::NetKind;
    use crate::world::{map_file::load_world, paths, World};

    /// grid12, a tabular trainer that learned the shortest path from the start, and the
    /// whole-task check from the start.
    fn taught() -> (World, Trainer, Trajectory, StartCheck) {
        let world = load_world("maps/grid12.ron".as_ref()).unwrap();
        let mdp = &world.mdp;
        let cfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
        let mut trainer = Trainer::new(&world, cfg, 1).unwrap();
        let demo = paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
        (trainer.train_round(
            mdp,
            std::slice::from_ref(&demo),
            &[],
            None,
            &mut |_: &IterReport| {},
        ))
        .unwrap();
        let check = StartCheck::new(mdp, mdp.start, None, 4, 3.0).unwrap();
        assert!(
            check.passes(mdp, &trainer.plan(mdp)),
            "the taught agent passes"
        );
        (world, trainer, demo, check)
    }

    fn job(demo: &Trajectory, guard: Vec<StartCheck>) -> RoundJob {
        RoundJob {
            round: 10,
            demos: vec![demo.clone()],
            failures: Vec::new(),
            steady: false,
            guard,
        }
    }

    /// A round whose new reward fails a guarded start the reward before passed goes back to
    /// that reward: the plan passes again, the trainer's reward is the one before to the bit,
    /// and the start is named.
    #[test]
    fn a_round_that_fails_a_guarded_start_keeps_the_reward_before() {
        let (world, mut trainer, demo, check) = taught();
        let mdp = &world.mdp;
        let before = trainer.reward().to_vec();
        // A "demonstration" that stays at the start: the reward learns to stay there.
        let mut stay = Trajectory::at(mdp.start);
        (0..30).for_each(|_| {
            stay.push(mdp, 0);
        });
        let out = guarded(&mut trainer, mdp, &job(&demo, vec![check.clone()]), |t| {
            let n = t.train_round(mdp, &[stay], &[], None, &mut |_: &IterReport| {})?;
            assert!(!check.passes(mdp, &t.plan(mdp)), "the spoiled reward fails");
            Ok(n)
        })
        .unwrap();
        assert_eq!(out.kept, vec![mdp.start]);
        assert!(check.passes(mdp, &out.plan));
        assert_eq!(trainer.reward(), before.as_slice());
        assert!(matches!(out.answer(), Answer::Kept(_, s) if s == vec![mdp.start]));
    }

    /// A round that keeps its guard trains exactly as one without a guard: the checkpoint and
    /// the extra plan before training leave the trainer as it was.
    #[test]
    fn a_round_that_keeps_its_guard_trains_as_one_without() {
        let (world, mut guarded_trainer, demo, check) = taught();
        let (_, mut plain_trainer, _, _) = taught();
        let mdp = &world.mdp;
        let train = |t: &mut Trainer| {
            t.train_round(
                mdp,
                std::slice::from_ref(&demo),
                &[],
                None,
                &mut |_: &IterReport| {},
            )
        };
        let a = guarded(&mut guarded_trainer, mdp, &job(&demo, vec![check]), train).unwrap();
        let b = guarded(&mut plain_trainer, mdp, &job(&demo, Vec::new()), train).unwrap();
        assert!(a.kept.is_empty());
        assert_eq!(guarded_trainer.reward(), plain_trainer.reward());
        assert_eq!(a.plan.reward, b.plan.reward);
        assert!(matches!(a.answer(), Answer::Trained(_)));
    }
}
