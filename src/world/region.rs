//! Subgoal regions: the states that count as reaching a subgoal, as a tolerance counts for the goal.
//!
//! A subgoal is one state, but an agent on another equally good path may pass beside it. On the
//! parking lot a subgoal is reached within the success tolerance of its pose (same heading, the
//! eight corner coordinates within `tolerance` px in total), exactly as the goal is; on grids it
//! is the cell itself unless the map sets `subgoal_tolerance`, a Chebyshev radius in cells.

use super::{Geometry, StateId};

/// For every state `s`, the other states within `tolerance` of it (empty lists when `tolerance`
/// is 0: then every subgoal is exactly its own state).
///
/// Grids: the free cells within `tolerance` rows and columns. Parking: the poses with the same
/// heading whose corners are within `tolerance` px of `s`'s in total (the success rule).
pub fn near_lists(layout: &Geometry, tolerance: u32) -> Vec<Vec<StateId>> {
    if tolerance == 0 {
        return Vec::new();
    }
    match layout {
        Geometry::Grid(g) => {
            let t = i64::from(tolerance);
            (0..g.cells.len() as StateId)
                .map(|s| {
                    let (r, c) = g.cell_of(s);
                    let mut near = Vec::new();
                    for dr in -t..=t {
                        for dc in -t..=t {
                            let (rr, cc) = (i64::from(r) + dr, i64::from(c) + dc);
                            if (dr, dc) == (0, 0) || rr < 0 || cc < 0 {
                                continue;
                            }
                            if let Some(n) = g.state_at_cell(rr as usize, cc as usize) {
                                near.push(n);
                            }
                        }
                    }
                    near.sort_unstable();
                    near
                })
                .collect()
        }
        // A table world has no measure of nearness: each subgoal is its own state.
        Geometry::Table(_) => Vec::new(),
        Geometry::Parking(p) => {
            // Two poses of one heading are translations of each other, so their corner distance
            // is 4 (|dx| + |dy|): only offsets with |dx| + |dy| <= tolerance / 4 can be near.
            let k = i32::try_from(tolerance / 4).unwrap_or(i32::MAX);
            p.poses
                .iter()
                .enumerate()
                .map(|(s, &pose)| {
                    let mut near = Vec::new();
                    for dx in -k..=k {
                        let rest = k - dx.abs();
                        for dy in -rest..=rest {
                            if (dx, dy) == (0, 0) {
                                continue;
                            }
                            let other = super::Pose {
                                x: pose.x + dx,
                                y: pose.y + dy,
                                heading: pose.heading,
                            };
                            if let Some(n) = p.state_of(other) {
                                if n as usize != s
                                    && p.corner_distance(pose, other) <= i64::from(tolerance)
                                {
                                    near.push(n);
                                }
                            }
                        }
                    }
                    near.sort_unstable();
                    near
                })
                .collect()
        }
    }
}
