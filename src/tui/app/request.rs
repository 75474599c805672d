//! What the App says about a partial-demonstration request: the sentence and, on terrain, the
//! attempt's cost against the subtask's least cost.

use super::{cost_text, App};
use crate::teach::Request;
use crate::world::Target;

impl App {
    /// One plain sentence about a partial-demonstration request.
    pub fn request_text(&self, r: &Request) -> String {
        let w = &self.world;
        let to = Target::from(r.to).label(|t| self.place_name(t));
        // On a terrain map an attempt may reach its target and still struggle on cost: say it.
        let cost = self.attempt_cost(r).map_or(String::new(), |(c, best)| {
            format!(", cost {} (best {})", cost_text(c), cost_text(best))
        });
        format!(
            "The agent got stuck going from {} to {}: it ended at {} after {} steps{cost}. Draw the path from {} to {}.",
            self.place_name(r.from),
            to,
            w.state_label(r.attempt.last()),
            r.attempt.len(),
            self.place_name(r.from),
            to
        )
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
