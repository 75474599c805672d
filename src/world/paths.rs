//! Shortest paths over the next-state table: the automated expert, `step_min` and the oracle.

use super::{Mdp, StateId, Trajectory, N_ACTIONS};
use std::collections::VecDeque;

/// Marks a state that a search did not reach.
pub const UNREACHED: u32 = u32::MAX;

/// Breadth-first distances (in steps) from `from` to every state; `UNREACHED` where none.
pub fn distances_from(mdp: &Mdp, from: StateId) -> Vec<u32> {
    let mut dist = vec![UNREACHED; mdp.n_states];
    let mut queue = VecDeque::with_capacity(mdp.n_states);
    dist[from as usize] = 0;
    queue.push_back(from);
    while let Some(s) = queue.pop_front() {
        let d = dist[s as usize] + 1;
        for &t in mdp.successors(s) {
            if dist[t as usize] == UNREACHED {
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
            for a in 0..N_ACTIONS {
                let t = mdp.next[s * N_ACTIONS + a] as usize;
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
    let mut dist = vec![UNREACHED; mdp.n_states];
    let mut queue = VecDeque::with_capacity(mdp.n_states);
    for &t in targets {
        if dist[t as usize] == UNREACHED {
            dist[t as usize] = 0;
            queue.push_back(t);
        }
    }
    while let Some(s) = queue.pop_front() {
        let d = dist[s as usize] + 1;
        for &(p, _) in preds.of(s) {
            if dist[p as usize] == UNREACHED {
                dist[p as usize] = d;
                queue.push_back(p);
            }
        }
    }
    dist
}

/// A shortest path from `from` to the nearest of `targets`, or `None` if none is reachable.
///
/// Ties are broken by the lowest action index at every step, so the expert is deterministic.
pub fn shortest_path(mdp: &Mdp, from: StateId, targets: &[StateId]) -> Option<Trajectory> {
    let preds = Predecessors::new(mdp);
    let dist = distances_to(mdp, &preds, targets);
    path_along(mdp, &dist, from)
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
        let a = (0..N_ACTIONS)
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
