//! What a round's end does: the training job sent, the worker's reports taken in, the offers to
//! finish or to teach on, and the finish itself.

use super::{App, Draft, Effect, More};
use crate::irl::SoftPlan;
use crate::teach::eval::test_rollouts;
use crate::teach::protocol::Need;
use crate::teach::verdict::WITHIN_ORACLE;
use crate::tui::event::WorkerMsg;
use crate::tui::kit::terrain::cost_text;
use crate::tui::worker::Job;
use crate::world::{Target, Trajectory};

impl App {
    pub(super) fn start_training(&mut self, cmds: &mut Vec<Effect>) {
        let job = Job::of(&self.protocol, &self.world.mdp);
        self.training.running = true;
        self.training.round = job.round;
        self.training.iter = 0;
        self.training.nll_first = None;
        self.training.steady = job.steady;
        cmds.push(Effect::Train(job));
    }

    pub(super) fn on_worker(&mut self, msg: WorkerMsg, cmds: &mut Vec<Effect>) {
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
                kept,
            } => {
                self.training.running = false;
                if self.protocol.need() != Need::Train {
                    self.status.message = format!("ignored a training result for round {round}");
                    return;
                }
                let answer = crate::teach::round::Trained {
                    iters: iters_run,
                    plan: plan.clone(),
                    kept,
                }
                .answer();
                match self.protocol.answer(&self.world, answer) {
                    Ok(()) => self.on_trained(round, iters_run, reward, plan, cmds),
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

    /// A round's result the protocol took: the tries to animate, the round's figures and what
    /// comes next (a request, the teach-on or finish offer) in the status line.
    fn on_trained(
        &mut self,
        round: usize,
        iters_run: usize,
        reward: Vec<f64>,
        plan: SoftPlan,
        cmds: &mut Vec<Effect>,
    ) {
        self.learned.tests = test_rollouts(&self.world, &plan);
        self.learned.reward = Some(reward);
        self.learned.plan = Some(plan);
        self.view.anim = 0;
        let last = self.protocol.curve().last();
        let mean = last.map_or(f64::NAN, |p| p.eval.mean_steps);
        let kept = last.map(|p| p.kept.as_slice()).unwrap_or_default();
        let done = if self.training.steady {
            format!("Round {round} kept the reward (nothing new to learn from)")
        } else if !kept.is_empty() {
            let from: Vec<String> = kept.iter().map(|&s| self.world.state_label(s)).collect();
            format!(
                "Round {round} trained ({iters_run} iterations), but the new reward failed from {}, \
                 which the one before passed: it keeps the reward of the round before",
                from.join(", ")
            )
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
            self.status.message = format!("{} {}", self.status.message, self.request_text(&r));
        }
        if self.finish_after {
            self.finish_now(cmds);
        } else if let Some(why) = self.more_offered() {
            self.status.message = format!("{} {why}", self.status.message);
            if std::mem::take(&mut self.more_after) {
                self.teach_more(cmds);
            }
        } else if let Some((offer, _)) = self.finish_offer() {
            self.status.message = format!("{} Nothing to ask{offer}", self.status.message);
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
    pub(crate) fn above_oracle(&self) -> Option<(f64, f64)> {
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
        self.marking.on_wall = None;
        self.status.message =
            "Pick the start (arrows or click; not a test start), then Enter; Esc cancels.".into();
    }

    /// Enter on the start picking screen: a draft from the cursor, unless it is a test start,
    /// a goal, or cannot reach the goal.
    pub(super) fn pick_start(&mut self) {
        let s = self.marking.cursor;
        let label = self.world.state_label(s);
        let mdp = &self.world.mdp;
        if self.world.task.test_starts.contains(&s) {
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

    pub(super) fn finish_now(&mut self, cmds: &mut Vec<Effect>) {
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
}
