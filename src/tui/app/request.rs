//! What the App says about a partial-demonstration request: the sentence and, on terrain, the
//! attempt's cost against the subtask's least cost.

use super::App;
use crate::teach::protocol::Struggle;
use crate::teach::Request;
use crate::tui::kit::terrain::cost_text;
use crate::world::Target;

impl App {
    /// One plain sentence about a partial-demonstration request: whether the agent got stuck
    /// or reached the target too dearly (the protocol's [`Struggle`]).
    pub fn request_text(&self, r: &Request) -> String {
        let w = &self.world;
        let to = Target::from(r.to).label(|t| self.place_name(t));
        let from = self.place_name(r.from);
        match r.struggle(w) {
            Struggle::TooCostly { cost, best } => format!(
                "The agent reached {to} from {from} at cost {}, best {}: too dear. Draw a cheaper path from {from} to {to}.",
                cost_text(cost),
                cost_text(best)
            ),
            Struggle::Stuck { at, steps } => format!(
                "The agent got stuck going from {from} to {to}: it ended at {} after {steps} steps. Draw the path from {from} to {to}.",
                w.state_label(at)
            ),
            Struggle::Unsure { disagreement } => format!(
                "The agent is unsure from {from}: rewards that fit what it saw would go {disagreement} cells apart. Draw the path from {from} to {to}."
            ),
        }
    }

    /// On a terrain map, the true cost of the request's failed attempt and the least cost of
    /// its subtask (what the person teaching should beat); `None` on a unit-cost map.
    pub fn attempt_cost(&self, r: &Request) -> Option<(f64, f64)> {
        let mdp = &self.world.mdp;
        if mdp.unit_costs() {
            return None;
        }
        let key = (r.from, r.to);
        let best = match self.least_cost.get() {
            Some((k, best)) if k == key => best,
            _ => {
                let targets = Target::from(r.to).states(mdp);
                let best = crate::world::paths::cost_min(mdp, r.from, &targets)?;
                self.least_cost.set(Some((key, best)));
                best
            }
        };
        Some((mdp.path_cost(&r.attempt.states), best))
    }
}
