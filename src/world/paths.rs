//! Shortest paths over the next-state table: the automated expert, `step_min` and the oracle.
//!
//! Distances in steps are breadth-first; costs (the MDP's hidden entry costs) are Dijkstra's.
//! On a unit-cost map the two agree exactly, and so do the expert's paths.

use super::{Mdp, StateId, Trajectory};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

/// Marks a state that a search did not reach.
pub const UNREACHED: u32 = u32::MAX;

/// Breadth-first distances (in steps) from `from` to every state; `UNREACHED` where none.
pub fn distances_from(mdp: &Mdp, from: StateId) -> Vec<u32> {
    distances_from_within(mdp, from, |_| true)
}

/// [`distances_from`] entering only the states `pass` lets through (the agent's suggestions
/// search over the terrain the demonstrations entered); `UNREACHED` where none.
pub fn distances_from_within(mdp: &Mdp, from: StateId, pass: impl Fn(StateId) -> bool) -> Vec<u32> {
    let mut dist = vec![UNREACHED; mdp.n_states];
    let mut queue = VecDeque::with_capacity(mdp.n_states);
    dist[from as usize] = 0;
    queue.push_back(from);
    while let Some(s) = queue.pop_front() {
        let d = dist[s as usize] + 1;
        for &t in mdp.successors(s) {
            if pass(t) && dist[t as usize] == UNREACHED {
                dist[t as usize] = d;
                queue.push_back(t);
            }
        }
    }
    dist
}

/// The reverse graph: for each state, the (predecessor, action) pairs that lead into it.
pub struct Predecessors {
    offsets: Vec<u32>,
    entries: Vec<(StateId, u8)>,
}

impl Predecessors {
    /// Build the reverse adjacency of `mdp` (self-loops included).
    pub fn new(mdp: &Mdp) -> Self {
        let mut counts = vec![0u32; mdp.n_states + 1];
        for &t in &mdp.next {
            counts[t as usize + 1] += 1;
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut entries = vec![(0, 0); mdp.next.len()];
        for s in 0..mdp.n_states {
            for a in 0..mdp.n_actions {
                let t = mdp.next[s * mdp.n_actions + a] as usize;
                entries[fill[t] as usize] = (s as StateId, a as u8);
                fill[t] += 1;
            }
        }
        Predecessors {
            offsets: counts,
            entries,
        }
    }

    /// The (predecessor, action) pairs leading into `s`.
    pub fn of(&self, s: StateId) -> &[(StateId, u8)] {
        let s = s as usize;
        &self.entries[self.offsets[s] as usize..self.offsets[s + 1] as usize]
    }
}

/// Breadth-first distances from every state *to* the nearest of `targets`; `UNREACHED` where none.
pub fn distances_to(mdp: &Mdp, preds: &Predecessors, targets: &[StateId]) -> Vec<u32> {
    distances_to_within(mdp, preds, targets, |_| true)
}

/// [`distances_to`] through only the states `pass` lets through (a target it refuses is no
/// target); `UNREACHED` where none.
pub fn distances_to_within(
    mdp: &Mdp,
    preds: &Predecessors,
    targets: &[StateId],
    pass: impl Fn(StateId) -> bool,
) -> Vec<u32> {
    let mut dist = vec![UNREACHED; mdp.n_states];
    let mut queue = VecDeque::with_capacity(mdp.n_states);
    for &t in targets {
        if pass(t) && dist[t as usize] == UNREACHED {
            dist[t as usize] = 0;
            queue.push_back(t);
        }
    }
    while let Some(s) = queue.pop_front() {
        let d = dist[s as usize] + 1;
        for &(p, _) in preds.of(s) {
            if pass(p) && dist[p as usize] == UNREACHED {
                dist[p as usize] = d;
                queue.push_back(p);
            }
        }
    }
    dist
}

/// A total order on non-negative finite costs, for Dijkstra's heap.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cost(f64);

impl Eq for Cost {}

impl PartialOrd for Cost {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Cost {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Breadth-first step counts as costs: `f64::INFINITY` where a state was not reached.
fn as_costs(steps: Vec<u32>) -> Vec<f64> {
    steps
        .into_iter()
        .map(|d| {
            if d == UNREACHED {
                f64::INFINITY
            } else {
                f64::from(d)
            }
        })
        .collect()
}

/// Dijkstra's least cost from every state *to* the nearest of `targets`, where an action costs
/// the entry cost of the state it leads to; `f64::INFINITY` where none is reachable.
///
/// On a unit-cost map this is the breadth-first distance (computed as such, which is cheaper).
pub fn costs_to(mdp: &Mdp, preds: &Predecessors, targets: &[StateId]) -> Vec<f64> {
    if mdp.unit_costs() {
        return as_costs(distances_to(mdp, preds, targets));
    }
    dijkstra_to(mdp, preds, targets)
}

/// Dijkstra's least cost to the nearest of `targets`, whatever the costs (see [`costs_to`],
/// which takes the breadth-first shortcut on a unit-cost map).
pub fn dijkstra_to(mdp: &Mdp, preds: &Predecessors, targets: &[StateId]) -> Vec<f64> {
    let mut cost = vec![f64::INFINITY; mdp.n_states];
    let mut done = vec![false; mdp.n_states];
    let mut heap = BinaryHeap::new();
    for &t in targets {
        if cost[t as usize] != 0.0 {
            cost[t as usize] = 0.0;
            heap.push(Reverse((Cost(0.0), t)));
        }
    }
    while let Some(Reverse((Cost(c), s))) = heap.pop() {
        if done[s as usize] {
            continue;
        }
        done[s as usize] = true;
        // Every predecessor pays the cost of entering `s`.
        let d = c + mdp.cost[s as usize];
        for &(p, _) in preds.of(s) {
            if d < cost[p as usize] {
                cost[p as usize] = d;
                heap.push(Reverse((Cost(d), p)));
            }
        }
    }
    cost
}

/// The least cost from `from` to every state (an action costs the entry cost of the state it
/// leads to; breadth-first on a unit-cost map); `f64::INFINITY` where none is reachable.
pub fn costs_from(mdp: &Mdp, from: StateId) -> Vec<f64> {
    if mdp.unit_costs() {
        return as_costs(distances_from(mdp, from));
    }
    let mut cost = vec![f64::INFINITY; mdp.n_states];
    let mut done = vec![false; mdp.n_states];
    let mut heap = BinaryHeap::new();
    cost[from as usize] = 0.0;
    heap.push(Reverse((Cost(0.0), from)));
    while let Some(Reverse((Cost(c), s))) = heap.pop() {
        if done[s as usize] {
            continue;
        }
        done[s as usize] = true;
        for &t in mdp.successors(s) {
            let d = c + mdp.cost[t as usize];
            if d < cost[t as usize] {
                cost[t as usize] = d;
                heap.push(Reverse((Cost(d), t)));
            }
        }
    }
    cost
}

/// A least-cost path from `from` to the nearest of `targets` (by the MDP's entry costs; on a
/// unit-cost map a shortest path), or `None` if none is reachable.
///
/// Ties are broken by the lowest action index at every step, so the expert is deterministic.
pub fn shortest_path(mdp: &Mdp, from: StateId, targets: &[StateId]) -> Option<Trajectory> {
    let preds = Predecessors::new(mdp);
    let cost = costs_to(mdp, &preds, targets);
    path_along_cost(mdp, &cost, from)
}

/// The expert's action at `s` on a cost-to-target field: the lowest action whose successor's
/// cost-to-go plus its entry cost is `field[s]`; when rounding leaves none exact, the one
/// (lowest first on ties) whose successor plus entry cost comes nearest. Only successors with a
/// strictly smaller cost-to-go count, so a walk along it never goes round in circles. `None` at
/// a target or where nothing leads on.
pub fn downhill_action(mdp: &Mdp, field: &[f64], s: StateId) -> Option<usize> {
    let here = field[s as usize];
    if here == 0.0 || !here.is_finite() {
        return None;
    }
    let downhill = |a: &usize| {
        let t = mdp.step(s, *a);
        t != s && field[t as usize] < here
    };
    let via = |a: usize| {
        let t = mdp.step(s, a) as usize;
        field[t] + mdp.cost[t]
    };
    (0..mdp.n_actions)
        .filter(downhill)
        .find(|&a| via(a) == here)
        .or_else(|| {
            (0..mdp.n_actions)
                .filter(downhill)
                .min_by(|&a, &b| via(a).total_cmp(&via(b)))
        })
}

/// Follow a cost-to-target field (from [`costs_to`]) downhill from `from`, lowest action first.
pub fn path_along_cost(mdp: &Mdp, field: &[f64], from: StateId) -> Option<Trajectory> {
    if !field[from as usize].is_finite() {
        return None;
    }
    let mut traj = Trajectory::at(from);
    // A strictly downhill walk visits each state at most once.
    for _ in 0..=mdp.n_states {
        let s = traj.last();
        if field[s as usize] == 0.0 {
            return Some(traj);
        }
        traj.push(mdp, downhill_action(mdp, field, s)?);
    }
    None
}

/// The least cost from `from` to the nearest of `targets`, or `None` if none is reachable.
pub fn cost_min(mdp: &Mdp, from: StateId, targets: &[StateId]) -> Option<f64> {
    let preds = Predecessors::new(mdp);
    let c = costs_to(mdp, &preds, targets)[from as usize];
    c.is_finite().then_some(c)
}

/// Follow a distance-to-target field downhill from `from`, lowest action first on ties.
pub fn path_along(mdp: &Mdp, dist_to: &[u32], from: StateId) -> Option<Trajectory> {
    if dist_to[from as usize] == UNREACHED {
        return None;
    }
    let mut traj = Trajectory::at(from);
    let mut s = from;
    while dist_to[s as usize] > 0 {
        let want = dist_to[s as usize] - 1;
        let a = (0..mdp.n_actions)
            .find(|&a| dist_to[mdp.step(s, a) as usize] == want)
            .expect("a BFS distance field always has a downhill neighbour");
        s = traj.push(mdp, a);
    }
    Some(traj)
}

/// The number of steps of a shortest path from `from` to the nearest of `targets`.
pub fn step_min(mdp: &Mdp, from: StateId, targets: &[StateId]) -> Option<u32> {
    let d = distances_from(mdp, from);
    targets
        .iter()
        .map(|&t| d[t as usize])
        .filter(|&d| d != UNREACHED)
        .min()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::grid;

    fn rows(src: &[&str]) -> Vec<Vec<u8>> {
        src.iter().map(|r| r.as_bytes().to_vec()).collect()
    }

    #[test]
    fn dijkstra_on_unit_costs_is_the_bfs_distance() {
        let (mdp, _) = grid::build(&rows(&["S..#", ".#.G", "...#", "#..."]));
        let preds = Predecessors::new(&mdp);
        let bfs = distances_to(&mdp, &preds, &mdp.goals);
        let dij = dijkstra_to(&mdp, &preds, &mdp.goals);
        for (d, c) in bfs.iter().zip(&dij) {
            let want = if *d == UNREACHED {
                f64::INFINITY
            } else {
                f64::from(*d)
            };
            assert_eq!(*c, want);
        }
    }

    #[test]
    fn dijkstra_goes_round_the_mud_and_bfs_through_it() {
        let mud = grid::Terrain {
            ch: 'm',
            name: "mud".into(),
            cost: 4.0,
        };
        let map = rows(&["SmG", "..."]);
        let (mdp, _) = grid::build_terrain(&map, &[mud]);
        let p = shortest_path(&mdp, mdp.start, &mdp.goals).expect("reachable");
        // Through the mud: 2 steps costing 5; round it: 4 steps costing 4.
        assert_eq!(p.len(), 4);
        assert_eq!(mdp.path_cost(&p.states), 4.0);
        assert_eq!(cost_min(&mdp, mdp.start, &mdp.goals), Some(4.0));
        assert_eq!(step_min(&mdp, mdp.start, &mdp.goals), Some(2));
        let (plain, _) = grid::build(&map);
        let q = shortest_path(&plain, plain.start, &plain.goals).expect("reachable");
        assert_eq!(q.len(), 2);
    }

    #[test]
    fn the_expert_never_circles_and_plans_on_the_smallest_cost_beside_the_largest() {
        // H6: with 1e-300 (below the spacing of a cost-to-go near 1) the walk used to step
        // back and forth; now every walk either reaches the goal or is None (an error for the
        // caller), never a path that stops short.
        let ice = |cost| grid::Terrain {
            ch: 'w',
            name: "ice".into(),
            cost,
        };
        let map = rows(&["SwwwwwwwwwwG", "............"]);
        let (mdp, _) = grid::build_terrain(&map, &[ice(1e-300)]);
        for from in 0..mdp.n_states as StateId {
            if let Some(p) = shortest_path(&mdp, from, &mdp.goals) {
                assert!(mdp.goals.contains(&p.last()), "from {from}: {:?}", p.states);
            }
        }
        // The smallest cost allowed next to the largest: every state reaches the goal.
        let hill = grid::Terrain {
            ch: 'h',
            name: "hill".into(),
            cost: crate::world::limits::MAX_COST,
        };
        let map = rows(&["SwwwwwwwwwwG", "hhhhhhhhhhhh", "hhhhhhhhhhhh"]);
        let (mdp, _) = grid::build_terrain(&map, &[ice(crate::world::limits::MIN_COST), hill]);
        for from in 0..mdp.n_states as StateId {
            let p = shortest_path(&mdp, from, &mdp.goals)
                .unwrap_or_else(|| panic!("no path from state {from}"));
            assert!(mdp.goals.contains(&p.last()), "from {from}: {:?}", p.states);
        }
    }
}
