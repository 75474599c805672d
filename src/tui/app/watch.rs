//! The clock's side of the App: the rollout animation's ticks, and watch mode's automated
//! expert answering at its pace.

use super::{App, Mode, ANIM_TICKS, AUTO_PACE_TICKS};
use crate::teach::imperfect::SimulatedTeacher;
use crate::teach::protocol::{Answer, Need};
use crate::teach::Teacher;
use crate::tui::kit::terrain::cost_text;

impl App {
    pub(super) fn anim_total(&self) -> usize {
        self.protocol
            .last_attempts()
            .iter()
            .map(|a| a.traj.len() + 1)
            .sum()
    }

    pub(super) fn on_tick(&mut self) {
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
    pub(crate) fn set_teacher(&mut self, teacher: SimulatedTeacher) {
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
                    Answer::Trained(_) | Answer::Kept(..) => "a plan".into(),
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
}

impl App {
    /// What the finish offer says after "Nothing to ask" (`None`: not offered), and whether it
    /// warns: a round that
    /// asked for nothing while the test figure is still more than 5% above the oracle's warns,
    /// in watch mode too (where `m` is not offered), rather than invite finishing.
    pub fn finish_offer(&self) -> Option<(String, bool)> {
        if !self.finish_offered() {
            return None;
        }
        let last = self.protocol.config().rounds;
        Some(match self.above_oracle() {
            Some((cost, oracle)) => {
                let what = if self.world.mdp.unit_costs() {
                    "steps"
                } else {
                    "cost"
                };
                (
                    format!(
                        ", but the test {what} {} is {:.0}% above the oracle's {}: f finishes as it is, or training goes on to round {last}.",
                        cost_text(cost),
                        (cost / oracle - 1.0) * 100.0,
                        cost_text(oracle)
                    ),
                    true,
                )
            }
            None => (
                format!(": f finishes now, or training goes on to round {last}."),
                false,
            ),
        })
    }
}
