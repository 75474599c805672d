//! The verdict on a run's whole learning curve, in one set of words for every front end: the
//! final ratio to the oracle and the demonstration steps to a *stable* oracle (issue 28, P3).
//!
//! A run that touches the oracle and leaves it again has not reached it: `replay`, `teach`'s
//! summary, `hiirl sessions` and `summary.md` all judge by [`WITHIN_ORACLE`] and print these
//! words, so one figure has one name wherever it shows.

use super::protocol::CurvePoint;
use crate::world::World;
use serde::Serialize;

/// How far above the oracle a test figure may be and still count as the oracle's (within 5%):
/// the one threshold every verdict, offer and table judges by.
pub const WITHIN_ORACLE: f64 = 1.05;

/// The name of the last point's test figure over the oracle's.
pub const FINAL_RATIO: &str = "final ratio";

/// The name of the demonstration steps from which every point stays within the oracle.
pub const STEPS_TO_STABLE: &str = "steps to stable oracle";

/// What [`STEPS_TO_STABLE`] reads when the last point is not within the oracle.
pub const NEVER: &str = "never";

/// Whether `value` is within [`WITHIN_ORACLE`] of `oracle`.
pub fn within_oracle(value: f64, oracle: f64) -> bool {
    value <= oracle * WITHIN_ORACLE
}

/// The threshold in words: "5%".
pub fn within_words() -> String {
    format!("{:.0}%", (WITHIN_ORACLE - 1.0) * 100.0)
}

/// Demonstration steps at the first `[demo steps, mean test cost]` point within
/// [`WITHIN_ORACLE`] of the oracle's mean cost, if any (first touch).
pub fn steps_to_oracle(cost_curve: &[(usize, f64)], oracle_cost: f64) -> Option<usize> {
    cost_curve
        .iter()
        .find(|(_, c)| within_oracle(*c, oracle_cost))
        .map(|(d, _)| *d)
}

/// Demonstration steps at the first `[demo steps, mean test cost]` point from which every later
/// point stays within [`WITHIN_ORACLE`] of the oracle's mean cost; `None` if the last one is
/// above it. A run that touches the oracle and then collapses does not count as having reached it.
pub fn steps_to_stable_oracle(cost_curve: &[(usize, f64)], oracle_cost: f64) -> Option<usize> {
    let tail = cost_curve
        .iter()
        .rev()
        .take_while(|(_, c)| within_oracle(*c, oracle_cost))
        .count();
    (tail > 0).then(|| cost_curve[cost_curve.len() - tail].0)
}

/// What a run's test figure measures: the true cost on a terrain map, else steps (the two are
/// equal on a unit-cost map, so judging is the same; only the words differ).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Measure {
    /// Steps to the goal (maps without terrain).
    Steps,
    /// The true cost of the route (terrain maps).
    Cost,
}

impl Measure {
    /// The measure of `world`'s test figures.
    pub fn of_world(world: &World) -> Self {
        if world.mdp.unit_costs() {
            Measure::Steps
        } else {
            Measure::Cost
        }
    }

    /// "cost" or "steps".
    pub fn name(self) -> &'static str {
        match self {
            Measure::Steps => "steps",
            Measure::Cost => "cost",
        }
    }

    /// A figure in words, as the chart and `sessions` write it: "cost 46.5", "40.2 steps".
    pub fn figure(self, v: f64) -> String {
        match self {
            Measure::Steps => format!("{v:.1} steps"),
            Measure::Cost => format!("cost {v:.1}"),
        }
    }
}

/// The verdict on a learning curve against its oracle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// What the figures measure.
    pub measure: Measure,
    /// The oracle's mean figure over the test starts.
    pub oracle: f64,
    /// The last point: `(demonstration steps, mean test figure)`; `None` before any round.
    pub last: Option<(usize, f64)>,
    /// [`steps_to_stable_oracle`] of the curve.
    pub steps_to_stable_oracle: Option<usize>,
    /// [`steps_to_oracle`] of the curve (first touch; not the verdict).
    pub steps_to_first_oracle: Option<usize>,
}

impl Verdict {
    /// The verdict on `curve` (`[demonstration steps, mean test figure]`) against `oracle`.
    pub fn new(measure: Measure, curve: &[(usize, f64)], oracle: f64) -> Self {
        Verdict {
            measure,
            oracle,
            last: curve.last().copied(),
            steps_to_stable_oracle: steps_to_stable_oracle(curve, oracle),
            steps_to_first_oracle: steps_to_oracle(curve, oracle),
        }
    }

    /// The verdict on a protocol's curve, judged on the mean test cost against `oracle_cost`
    /// (the mean least cost; on a unit-cost map the cost is the steps).
    pub fn of_points(measure: Measure, points: &[CurvePoint], oracle_cost: f64) -> Self {
        let curve: Vec<(usize, f64)> = points
            .iter()
            .map(|p| (p.demo_steps, p.eval.mean_cost))
            .collect();
        Verdict::new(measure, &curve, oracle_cost)
    }

    /// The verdict on a protocol's curve on `world` (its oracle computed here).
    pub fn of_curve(world: &World, points: &[CurvePoint]) -> Self {
        let oracle = super::eval::oracle_cost_mean(world);
        Verdict::of_points(Measure::of_world(world), points, oracle)
    }

    /// The last point's figure over the oracle's (`None` before any round or without an oracle).
    pub fn final_ratio(&self) -> Option<f64> {
        self.last
            .filter(|_| self.oracle > 0.0)
            .map(|(_, v)| v / self.oracle)
    }

    /// The [`FINAL_RATIO`] as a table cell: "1.14", or "-" before any round.
    pub fn ratio_cell(&self) -> String {
        self.final_ratio()
            .map_or("-".to_string(), |r| format!("{r:.2}"))
    }

    /// The [`STEPS_TO_STABLE`] as a table cell: "71", or [`NEVER`].
    pub fn stable_cell(&self) -> String {
        self.steps_to_stable_oracle
            .map_or(NEVER.to_string(), |d| d.to_string())
    }

    /// The [`FINAL_RATIO`] judged: "1.14 (more than 5% above the oracle at the end)".
    pub fn ratio_text(&self) -> String {
        let Some((_, v)) = self.last else {
            return "- (no round trained)".into();
        };
        let w = within_words();
        if within_oracle(v, self.oracle) {
            format!("{} (within {w} of the oracle)", self.ratio_cell())
        } else {
            format!(
                "{} (more than {w} above the oracle at the end)",
                self.ratio_cell()
            )
        }
    }

    /// [`Verdict::ratio_text`] with the figures that decided it: "1.14 (test cost 46.5 against
    /// the oracle's 40.8: more than 5% above it at the end)".
    pub fn ratio_detail(&self) -> String {
        let Some((_, v)) = self.last else {
            return self.ratio_text();
        };
        let w = within_words();
        let judged = if within_oracle(v, self.oracle) {
            format!("within {w} of it")
        } else {
            format!("more than {w} above it at the end")
        };
        format!(
            "{} (test {} {v:.1} against the oracle's {:.1}: {judged})",
            self.ratio_cell(),
            self.measure.name(),
            self.oracle
        )
    }

    /// The [`STEPS_TO_STABLE`] with what it means: "71 (within 5% from there to the end)", or
    /// "never (within 5% at 71 steps, then above it)" for a run that touched and left.
    pub fn stable_text(&self) -> String {
        let w = within_words();
        match (self.steps_to_stable_oracle, self.steps_to_first_oracle) {
            _ if self.last.is_none() => format!("{NEVER} (no round trained)"),
            (Some(d), _) => format!("{d} (within {w} from there to the end)"),
            (None, Some(f)) => format!("{NEVER} (within {w} at {f} steps, then above it)"),
            (None, None) => format!("{NEVER} (no round within {w})"),
        }
    }

    /// The verdict as `(name, value)` rows, for a front end to lay out: the final ratio, then
    /// the steps to a stable oracle (short enough for a dialog at 80 columns).
    pub fn rows(&self) -> [(&'static str, String); 2] {
        [
            (FINAL_RATIO, self.ratio_text()),
            (STEPS_TO_STABLE, self.stable_text()),
        ]
    }

    /// [`Verdict::rows`] with the figures in the final ratio ([`Verdict::ratio_detail`]), for a
    /// text summary that has the room.
    pub fn detailed_rows(&self) -> [(&'static str, String); 2] {
        [
            (FINAL_RATIO, self.ratio_detail()),
            (STEPS_TO_STABLE, self.stable_text()),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_curve_that_touches_the_oracle_and_leaves_it_is_never_stable() {
        let v = Verdict::new(Measure::Cost, &[(27, 74.0), (71, 41.0), (101, 46.5)], 40.8);
        assert_eq!(v.steps_to_first_oracle, Some(71));
        assert_eq!(v.steps_to_stable_oracle, None);
        assert_eq!(v.ratio_cell(), "1.14");
        assert_eq!(v.stable_cell(), NEVER);
        assert_eq!(
            v.ratio_text(),
            "1.14 (more than 5% above the oracle at the end)"
        );
        assert_eq!(
            v.ratio_detail(),
            "1.14 (test cost 46.5 against the oracle's 40.8: more than 5% above it at the end)"
        );
        assert_eq!(
            v.stable_text(),
            "never (within 5% at 71 steps, then above it)"
        );
    }

    #[test]
    fn a_curve_that_stays_is_stable_from_its_first_point_of_the_tail() {
        let v = Verdict::new(
            Measure::Steps,
            &[(24, 26.0), (30, 40.0), (36, 27.0), (40, 26.0)],
            26.0,
        );
        assert_eq!(v.steps_to_first_oracle, Some(24));
        assert_eq!(v.steps_to_stable_oracle, Some(36));
        assert_eq!(v.rows()[1].1, "36 (within 5% from there to the end)");
        assert_eq!(v.ratio_text(), "1.00 (within 5% of the oracle)");
        assert!(v.ratio_detail().contains("test steps 26.0"));
    }

    #[test]
    fn no_round_has_no_ratio_and_the_threshold_is_one_constant() {
        let v = Verdict::new(Measure::Cost, &[], 40.8);
        assert_eq!((v.final_ratio(), v.ratio_cell()), (None, "-".to_string()));
        assert_eq!(v.stable_text(), "never (no round trained)");
        assert_eq!(within_words(), "5%");
        assert!(within_oracle(40.8 * WITHIN_ORACLE, 40.8));
        assert!(!within_oracle(40.8 * WITHIN_ORACLE + 1e-9, 40.8));
    }
}
