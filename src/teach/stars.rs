//! Simulated imperfect stars: the states near a star that a careless person might mark instead.

use crate::world::{Geometry, StateId, Teachable};

/// The states other than `star` within `r` of it: grid cells at a Manhattan distance of at most
/// `r`; on the parking lot, poses whose eight corner coordinates differ from the star's by at
/// most `r` px in total (the measure of the subgoal tolerance). In state order.
pub fn near(world: &(impl Teachable + ?Sized), star: StateId, r: u32) -> Vec<StateId> {
    let r = i64::from(r);
    match world.layout() {
        Some(Geometry::Grid(g)) => {
            let (sr, sc) = g.cell_of(star);
            (0..world.mdp().n_states as StateId)
                .filter(|&s| {
                    let (cr, cc) = g.cell_of(s);
                    let d = (i64::from(cr) - i64::from(sr)).abs()
                        + (i64::from(cc) - i64::from(sc)).abs();
                    s != star && d <= r
                })
                .collect()
        }
        Some(Geometry::Parking(p)) => {
            let Some(at) = p.pose_of(star) else {
                return Vec::new();
            };
            (0..world.mdp().n_states as StateId)
                .filter(|&s| {
                    s != star
                        && p.pose_of(s)
                            .is_some_and(|pose| p.corner_distance(pose, at) <= r)
                })
                .collect()
        }
        Some(Geometry::Table(_)) | None => within_steps(world.mdp(), star, r),
    }
}

/// The states other than `star` that some path of at most `r` steps from `star` reaches (a
/// table world's only measure of nearness), in state order.
fn within_steps(mdp: &crate::world::Mdp, star: StateId, r: i64) -> Vec<StateId> {
    let mut dist = vec![i64::MAX; mdp.n_states];
    dist[star as usize] = 0;
    let mut frontier = vec![star];
    for d in 1..=r {
        let mut next = Vec::new();
        for s in frontier {
            for &t in mdp.successors(s) {
                if dist[t as usize] == i64::MAX {
                    dist[t as usize] = d;
                    next.push(t);
                }
            }
        }
        frontier = next;
    }
    (0..mdp.n_states as StateId)
        .filter(|&s| s != star && dist[s as usize] <= r)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_cells_are_within_the_manhattan_radius_and_exclude_the_star() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
        let world = crate::world::map_file::load_world(&path).unwrap();
        let Geometry::Grid(g) = &world.layout else {
            panic!("grid12 is a grid")
        };
        let star = world.task.subgoals[0];
        let (sr, sc) = g.cell_of(star);
        let one = near(&world, star, 1);
        assert!(!one.is_empty() && one.len() <= 4, "{one:?}");
        assert!(!one.contains(&star));
        for s in near(&world, star, 2) {
            let (r, c) = g.cell_of(s);
            assert!(r.abs_diff(sr) + c.abs_diff(sc) <= 2);
        }
        assert!(near(&world, star, 2).len() > one.len());
    }
}
