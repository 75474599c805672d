//! The test tasks in view: the test starts on and off, and the latest evaluation's rollout from
//! each test start, one at a time, told against the oracle.

use super::{steps, App};
use crate::tui::kit::terrain::cost_text;

impl App {
    /// Toggle the test starts (drawn in a quiet colour).
    pub(super) fn toggle_test_starts(&mut self) {
        self.view.test_starts = !self.view.test_starts;
        self.status.message = if self.view.test_starts {
            format!(
                "Test starts: on ({} in grey; the chart's figures are measured from them).",
                self.world.task.test_starts.len()
            )
        } else {
            "Test starts: off.".into()
        };
    }

    /// Show the next test rollout of the latest evaluation (after the last: none).
    pub(super) fn next_test_rollout(&mut self) {
        let n = self.learned.tests.len();
        if n == 0 {
            self.view.test_rollout = None;
            self.status.message =
                "No test rollouts yet: they come with the first training round.".into();
            return;
        }
        self.view.test_rollout = match self.view.test_rollout {
            None => Some(0),
            Some(i) if i + 1 < n => Some(i + 1),
            Some(_) => None,
        };
        self.status.message = match self.view.test_rollout {
            Some(i) => self.test_rollout_text(i),
            None => "Test rollouts: hidden (n shows them again).".into(),
        };
    }

    /// "Test 2/5 from (1, 3): reached the goal in 12 steps (oracle 10)." (on a terrain map "at cost
    /// 16 (least 14)").
    pub(crate) fn test_rollout_text(&self, i: usize) -> String {
        let Some(run) = self.learned.tests.get(i) else {
            return String::new();
        };
        let mdp = &self.world.mdp;
        let n = self.learned.tests.len();
        let from = self.world.state_label(run.first());
        let what = if mdp.unit_costs() {
            let oracle = self.oracle_each.0.get(i).copied().unwrap_or(0);
            if mdp.is_goal(run.last()) {
                format!("reached the goal in {} (oracle {oracle})", steps(run.len()))
            } else {
                format!(
                    "stopped at {} after {} without reaching the goal (oracle {oracle})",
                    self.world.state_label(run.last()),
                    steps(run.len())
                )
            }
        } else {
            // On a terrain map the figure that counts is the cost, told against the least one.
            let best = self.oracle_each.1.get(i).copied().unwrap_or(0.0);
            let cost = cost_text(mdp.path_cost(&run.states));
            if mdp.is_goal(run.last()) {
                format!(
                    "reached the goal at cost {cost} (least {})",
                    cost_text(best)
                )
            } else {
                format!(
                    "stopped at {} at cost {cost} without reaching the goal (least {})",
                    self.world.state_label(run.last()),
                    cost_text(best)
                )
            }
        };
        format!("Test {}/{n} from {from}: {what}; n: next.", i + 1)
    }
}
