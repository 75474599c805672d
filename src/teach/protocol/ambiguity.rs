//! Where the learned reward is ambiguous: the states from which rewards that explain the
//! demonstrations equally well would drive different routes, so a demonstration there teaches
//! something (HI-IRL's idea of asking only where it matters, aimed at the reward's ambiguity).
//!
//! The plausible rewards are one family around the learned one: its costs (each state's reward
//! below the goal's) with their contrasts sharpened or flattened, `c_b = m (c / m)^b` for a few
//! exponents `b` (`m` the median cost, so a typical step keeps its cost). A demonstration that
//! goes round costly ground rules out the flatter ones, one that crosses it the sharper ones:
//! an exponent stays plausible while every demonstration is within [`SLACK`] of its least cost
//! under it. The routes of the plausible exponents are then compared from every state.

use crate::world::{paths, Mdp, StateId, Trajectory};

/// The exponents tried, flattest to sharpest (1: the learned reward itself). 1.5 sits between
/// the learned reward and the square: on generated `tworoutes` worlds (development seeds 1-20)
/// the demonstrations often rule out 2 while 1 still crosses mud the test starts should go
/// round, and without 1.5 nothing was left to disagree (81.7% of HI-IRL runs within 5% of the
/// oracle; 95.0% with it, docs/results/suite).
const EXPONENTS: [f64; 6] = [0.25, 0.5, 1.0, 1.5, 2.0, 4.0];

/// A demonstration costing at most this share more than the least cost under a reward is
/// explained by it.
const SLACK: f64 = 0.02;

/// The least cost of a step, so that a state the reward ranks above the goal still costs something.
const FLOOR: f64 = 1e-3;

/// A state to ask a demonstration from, with the agent's own route from it.
#[derive(Debug, Clone)]
pub struct Query {
    /// Where the demonstration should start.
    pub from: StateId,
    /// How many states the plausible routes from it do not share.
    pub disagreement: usize,
    /// Where the plausible routes from it meet again after they part (on the learned reward's
    /// route), or `None` when they part to the end.
    pub rejoin: Option<StateId>,
}

/// The first state of `route` after it leaves some other route that every route holds again.
fn rejoin_of(route: &[StateId], others: &[Vec<StateId>]) -> Option<StateId> {
    let on_all = |x: StateId| others.iter().all(|o| o.contains(&x));
    let parted = route.iter().position(|&x| !on_all(x))?;
    route[parted..].iter().copied().find(|&x| on_all(x))
}

/// The entry costs of `reward` under exponent `b` (goals cost nothing).
fn costs(mdp: &Mdp, reward: &[f64], b: f64) -> Vec<f64> {
    let top = mdp
        .goals
        .iter()
        .map(|&g| reward[g as usize])
        .fold(f64::NEG_INFINITY, f64::max);
    let raw: Vec<f64> = (0..mdp.n_states)
        .map(|s| (top - reward[s]).max(FLOOR))
        .collect();
    let mut sorted: Vec<f64> = (0..mdp.n_states)
        .filter(|&s| !mdp.is_goal[s])
        .map(|s| raw[s])
        .collect();
    sorted.sort_by(f64::total_cmp);
    let m = sorted
        .get(sorted.len() / 2)
        .copied()
        .unwrap_or(1.0)
        .max(FLOOR);
    raw.iter().map(|&c| m * (c / m).powf(b)).collect()
}

/// Whether every demonstration is within [`SLACK`] of the least cost to its own end under `mdp`'s costs.
fn explains(mdp: &Mdp, demos: &[Trajectory]) -> bool {
    demos.iter().all(|d| {
        let best = paths::costs_from(mdp, d.first())[d.last() as usize];
        let cost = mdp.path_cost(&d.states);
        cost <= best * (1.0 + SLACK) + 1e-9
    })
}

/// The state, among `candidates`, from which the plausible rewards' routes to a goal differ the
/// most (ties: the lowest state id), or `None` when they agree everywhere (or the reward is
/// unknown). The learned reward itself always counts as plausible.
pub fn most_ambiguous(
    mdp: &Mdp,
    reward: &[f64],
    demos: &[Trajectory],
    candidates: &[StateId],
) -> Option<Query> {
    if reward.len() != mdp.n_states || candidates.is_empty() {
        return None;
    }
    let preds = paths::Predecessors::new(mdp);
    let mut fields: Vec<(Mdp, Vec<f64>)> = Vec::new();
    let mut learned = 0;
    for b in EXPONENTS {
        let mut m = mdp.clone();
        m.cost = costs(mdp, reward, b);
        if b == 1.0 {
            learned = fields.len();
        }
        if b == 1.0 || explains(&m, demos) {
            let field = paths::dijkstra_to(&m, &preds, &m.goals);
            fields.push((m, field));
        }
    }
    if fields.len() < 2 {
        return None;
    }
    let mut best: Option<Query> = None;
    // `mark[s] == stamp`: `s` is on the route last stamped (a fresh stamp per route, no clearing).
    let mut mark = vec![0usize; mdp.n_states];
    let mut stamp = 0;
    let mut outside = |stamped: &[StateId], other: &[StateId]| {
        stamp += 1;
        stamped.iter().for_each(|&x| mark[x as usize] = stamp);
        other.iter().filter(|&&x| mark[x as usize] != stamp).count()
    };
    for &s in candidates {
        let all: Vec<Option<Vec<StateId>>> = (fields.iter())
            .map(|(m, f)| paths::path_along_cost(m, f, s).map(|t| t.states))
            .collect();
        let own = all[learned].clone();
        let routes: Vec<Vec<StateId>> = all.into_iter().flatten().collect();
        let mut score = 0;
        for i in 0..routes.len() {
            for j in i + 1..routes.len() {
                let only_i = outside(&routes[j], &routes[i]);
                let only_j = outside(&routes[i], &routes[j]);
                score = score.max(only_i + only_j);
            }
        }
        if score > 0 && best.as_ref().is_none_or(|b| score > b.disagreement) {
            best = Some(Query {
                from: s,
                disagreement: score,
                rejoin: own.as_deref().and_then(|me| rejoin_of(me, &routes)),
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::map_file::parse_world;
    use crate::world::Geometry;

    /// A 3x7 field: the straight route from the left crosses a mud cell, a detour of two more
    /// steps goes round it.
    fn field() -> crate::world::World {
        let text = r#"(
    version: 1,
    name: "detour",
    world: Grid(
        cells: [
            "S......",
            "...m..G",
            ".......",
        ],
        terrain: [(char: 'm', name: "mud", cost: 5.0)],
    ),
    test_starts: [Cell(2, 5)],
)"#;
        parse_world(text, "detour").unwrap()
    }

    /// Routes that part and meet again rejoin at the first shared state after they part; routes
    /// that never part, or part to the end, have none.
    #[test]
    fn routes_rejoin_at_the_first_shared_state_after_they_part() {
        let own = [1, 2, 3, 4, 5, 9];
        let other = vec![1, 7, 8, 4, 5, 9];
        assert_eq!(rejoin_of(&own, &[own.to_vec(), other.clone()]), Some(4));
        assert_eq!(rejoin_of(&own, &[own.to_vec()]), None);
        assert_eq!(rejoin_of(&own, &[vec![1, 7, 8]]), None);
    }

    /// A reward without contrast (one value everywhere but the goal) drives the same routes under
    /// every exponent: nothing is ambiguous.
    #[test]
    fn a_flat_reward_is_never_ambiguous() {
        let w = field();
        let r: Vec<f64> = (0..w.mdp.n_states)
            .map(|s| if w.mdp.is_goal[s] { 0.0 } else { -1.0 })
            .collect();
        let all: Vec<StateId> = (0..w.mdp.n_states as StateId).collect();
        assert!(most_ambiguous(&w.mdp, &r, &[], &all).is_none());
    }

    /// A mild penalty on mud (1.5x a step) takes the straight route through it, a sharp one goes
    /// round: the start of the row through the mud is ambiguous; a demonstration through the
    /// mud rules the sharp exponents out and with them the ambiguity.
    #[test]
    fn the_trade_off_is_ambiguous_until_a_demonstration_decides_it() {
        let w = field();
        let mdp = &w.mdp;
        let r: Vec<f64> = (0..mdp.n_states)
            .map(|s| match (mdp.is_goal[s], mdp.cost[s] > 1.0) {
                (true, _) => 0.0,
                (_, true) => -1.5,
                _ => -1.0,
            })
            .collect();
        let Geometry::Grid(g) = &w.layout else {
            panic!("a grid")
        };
        let row1 = g.state_at_cell(1, 0).unwrap();
        let q = most_ambiguous(mdp, &r, &[], &[row1]).expect("ambiguous");
        assert_eq!(q.from, row1);
        assert!(q.disagreement >= 2);
        // The piece asked for ends where the routes through and round the mud meet again:
        // past the mud cell (1, 3), before the goal.
        let rejoin = q.rejoin.expect("the routes meet again");
        let (row, col) = g.cells[rejoin as usize];
        assert!(col > 3 && !mdp.is_goal[rejoin as usize], "({row}, {col})");
        // The expert's own route, had mud been cheap: straight through.
        let mut through = Trajectory::at(row1);
        for _ in 0..6 {
            through.push(mdp, crate::world::grid::Dir::Right as usize);
        }
        assert!(mdp.is_goal[through.last() as usize]);
        assert!(most_ambiguous(mdp, &r, &[through], &[row1]).is_none());
    }
}
