//! Generated worlds nobody tuned (`hiirl generate`): objectworld-style terrain grids on demand.
//!
//! Two families, each deterministic in its seed (ChaCha8):
//! - `open`: mud blobs (cost 5) on a plain field without walls, so no state is a bottleneck;
//!   its stars are every 6th state of the start's least-cost route, as a person marks them.
//! - `gated`: mud zones above a wall belt whose single gap every route takes; its star is the
//!   gap.
//!
//! The start is the top-left corner; the test starts lie in regions the start's route does not
//! cross (the top-right corner, and for `open` the bottom-left), each with training starts
//! drawn beside them, as the bundled terrain maps have them. The text is a map file of format 1,
//! checked by the real loader before it is returned.

use super::map_file::parse_world;
use super::{paths, Geometry, MapError, World};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Which kind of world to generate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Mud blobs, no walls, no bottleneck; stars every 6th state of the start's route.
    Open,
    /// Mud zones above a wall belt with one gap; the star is the gap.
    Gated,
}

impl Family {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Family::Open => "open",
            Family::Gated => "gated",
        }
    }
}

/// Allowed columns and rows of a generated world.
pub const SIZE: std::ops::RangeInclusive<usize> = 8..=64;

/// The cost of a mud cell.
pub const MUD_COST: f64 = 5.0;

/// The stars of an `open` world: every this many states of the start's route.
pub const OPEN_STAR_EVERY: usize = 6;

/// Why a world could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// The size is out of range.
    #[error("the size {cols}x{rows} is out of range: columns and rows must be from {} to {}", SIZE.start(), SIZE.end())]
    Size {
        /// Columns asked for.
        cols: usize,
        /// Rows asked for.
        rows: usize,
    },
    /// The generated text did not load (a bug of the generator).
    #[error("the generated map does not load: {0}")]
    Invalid(#[from] MapError),
}

/// The map file text of the `family` world of `seed`, `cols` x `rows` cells.
pub fn generate(
    family: Family,
    seed: u64,
    cols: usize,
    rows: usize,
) -> Result<String, GenerateError> {
    if !SIZE.contains(&cols) || !SIZE.contains(&rows) {
        return Err(GenerateError::Size { cols, rows });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6765_6e65_7261_7465);
    let (mut cells, gap) = lay_cells(family, cols, rows, &mut rng);
    // The goal: bottom-right on `open`; on `gated` the bottom corner away from the gap, so the
    // route turns at it.
    let goal = match gap {
        Some((_, g)) if g < cols / 2 => (rows - 1, cols - 1),
        Some(_) => (rows - 1, 0),
        None => (rows - 1, cols - 1),
    };
    for &(r, c) in &[(0, 0), goal] {
        cells[r][c] = b'.';
    }
    cells[0][0] = b'S';
    cells[goal.0][goal.1] = b'G';
    // The start's least-cost route (on the world with a provisional test start), which the
    // test starts keep away from.
    let provisional = [(0, cols - 1)];
    let text = |stars: &[(usize, usize)], test: &[(usize, usize)], train: &[(usize, usize)]| {
        map_text(family, seed, cols, rows, &cells, stars, test, train)
    };
    let route = route_cells(&parse_world(&text(&[], &provisional, &[]), "generated")?);
    let (mut test, train) = pick_starts(family, &cells, goal, &route, &mut rng);
    if test.is_empty() {
        test.push(provisional[0]);
    }
    let stars = match (family, gap) {
        (Family::Gated, Some(g)) => vec![g],
        _ => (1..route.len().saturating_sub(1))
            .filter(|i| i % OPEN_STAR_EVERY == 0)
            .map(|i| route[i])
            .collect(),
    };
    let out = text(&stars, &test, &train);
    parse_world(&out, "generated")?;
    Ok(out)
}

/// The cells before the start and goal are marked: on `gated` a wall belt two thirds down with
/// one gap (its cell returned), then mud blobs (above the belt on `gated`).
fn lay_cells(
    family: Family,
    cols: usize,
    rows: usize,
    rng: &mut ChaCha8Rng,
) -> (Vec<Vec<u8>>, Option<(usize, usize)>) {
    let mut cells = vec![vec![b'.'; cols]; rows];
    let (belt, gap) = match family {
        Family::Open => (None, None),
        Family::Gated => {
            let belt = rows * 2 / 3;
            let gap = rng.random_range(1..cols - 1);
            for (c, cell) in cells[belt].iter_mut().enumerate() {
                if c != gap {
                    *cell = b'#';
                }
            }
            (Some(belt), Some((belt, gap)))
        }
    };
    // Mud blobs: discs of radius 1 or 2 around random centres (above the belt on `gated`).
    let mud_rows = belt.unwrap_or(rows);
    let blobs = rows * cols / 20;
    for _ in 0..blobs {
        let (r0, c0) = (rng.random_range(0..mud_rows), rng.random_range(0..cols));
        let radius: i64 = rng.random_range(1..=2);
        for (r, row) in cells.iter_mut().enumerate().take(mud_rows) {
            for (c, cell) in row.iter_mut().enumerate() {
                let (dr, dc) = (r as i64 - r0 as i64, c as i64 - c0 as i64);
                if dr * dr + dc * dc <= radius * radius && *cell == b'.' {
                    *cell = b'm';
                }
            }
        }
    }
    (cells, gap)
}

/// The cells of the start's least-cost route in `world` (none if the goal is out of reach).
fn route_cells(world: &World) -> Vec<(usize, usize)> {
    let Geometry::Grid(layout) = &world.layout else {
        unreachable!("a generated world is a grid")
    };
    paths::shortest_path(&world.mdp, world.mdp.start, &world.mdp.goals)
        .map(|t| t.states)
        .unwrap_or_default()
        .into_iter()
        .map(|s| {
            let (r, c) = layout.cell_of(s);
            (r as usize, c as usize)
        })
        .collect()
}

/// A grid cell, `(row, column)`.
type Cell = (usize, usize);

/// Test starts and the training starts beside them (after the map's start), in corners the
/// start's `route` misses: at least 3 cells from it where the corner allows, else off it.
fn pick_starts(
    family: Family,
    cells: &[Vec<u8>],
    goal: (usize, usize),
    route: &[(usize, usize)],
    rng: &mut ChaCha8Rng,
) -> (Vec<Cell>, Vec<Cell>) {
    let (rows, cols) = (cells.len(), cells[0].len());
    let off_route = |(r, c): (usize, usize), d: usize| {
        route
            .iter()
            .all(|&(rr, rc)| r.abs_diff(rr) + c.abs_diff(rc) >= d)
    };
    let (qr, qc) = (rows.div_ceil(4).max(2), cols.div_ceil(4).max(2));
    let mut blocks = vec![(0..qr, cols - qc..cols)];
    if family == Family::Open {
        blocks.push((rows - qr..rows, 0..qc));
    }
    let (mut test, mut train) = (Vec::new(), vec![(0, 0)]);
    for (rr, cc) in blocks {
        let free: Vec<(usize, usize)> = rr
            .flat_map(|r| cc.clone().map(move |c| (r, c)))
            .filter(|&(r, c)| cells[r][c] == b'.' && (r, c) != (0, 0) && (r, c) != goal)
            .collect();
        let mut far: Vec<(usize, usize)> =
            free.iter().copied().filter(|&p| off_route(p, 3)).collect();
        if far.len() < 5 {
            far = free.iter().copied().filter(|&p| off_route(p, 1)).collect();
        }
        far.shuffle(rng);
        test.extend(far.iter().take(3));
        train.extend(far.iter().skip(3).take(2));
    }
    (test, train)
}

/// The RON text of a generated map.
#[allow(clippy::too_many_arguments)]
fn map_text(
    family: Family,
    seed: u64,
    cols: usize,
    rows: usize,
    cells: &[Vec<u8>],
    stars: &[(usize, usize)],
    test: &[(usize, usize)],
    train: &[(usize, usize)],
) -> String {
    let places = |v: &[(usize, usize)]| {
        v.iter()
            .map(|(r, c)| format!("Cell({r}, {c})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let what = match family {
        Family::Open => format!(
            "mud blobs (cost {MUD_COST}) on an open field without walls; stars every {OPEN_STAR_EVERY}th state of the start's route"
        ),
        Family::Gated => format!(
            "mud zones (cost {MUD_COST}) above a wall belt with one gap, every route's bottleneck; the star is the gap"
        ),
    };
    let mut s = String::new();
    s.push_str(&format!(
        "// Generated by `hiirl generate {} --seed {seed} --size {cols}x{rows}` (hiirl map format version 1).\n(\n",
        family.name()
    ));
    s.push_str("    version: 1,\n");
    s.push_str(&format!("    name: \"{}-{seed}\",\n", family.name()));
    s.push_str(&format!(
        "    description: \"A generated {cols}x{rows} world (seed {seed}): {what}.\",\n"
    ));
    s.push_str("    world: Grid(\n        cells: [\n");
    for row in cells {
        s.push_str(&format!(
            "            \"{}\",\n",
            String::from_utf8_lossy(row)
        ));
    }
    s.push_str(&format!(
        "        ],\n        terrain: [(char: 'm', name: \"mud\", cost: {MUD_COST:?})],\n    ),\n"
    ));
    s.push_str(&format!("    subgoals: [{}],\n", places(stars)));
    s.push_str(&format!("    test_starts: [{}],\n", places(test)));
    s.push_str(&format!("    train_starts: [{}],\n", places(train)));
    s.push_str("    settings: (step_thr: Some(4), cost_thr: Some(3.0)),\n)\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_family_loads_is_deterministic_and_differs_by_seed() {
        for family in [Family::Open, Family::Gated] {
            let a = generate(family, 3, 16, 16).unwrap();
            assert_eq!(a, generate(family, 3, 16, 16).unwrap());
            assert_ne!(a, generate(family, 4, 16, 16).unwrap());
            let w = parse_world(&a, "t").unwrap();
            assert!(!w.subgoals.is_empty(), "{a}");
            assert!(w.test_starts.len() >= 3);
            assert!(!w.mdp.unit_costs(), "mud costs");
        }
        let w = parse_world(&generate(Family::Gated, 1, 20, 12).unwrap(), "t").unwrap();
        let Geometry::Grid(g) = &w.layout else {
            panic!()
        };
        assert_eq!((g.cols, g.rows), (20, 12));
        assert!(generate(Family::Open, 1, 7, 16).is_err());
    }

    #[test]
    fn the_gated_star_is_on_every_route_and_open_has_no_walls() {
        let w = parse_world(&generate(Family::Gated, 5, 16, 16).unwrap(), "t").unwrap();
        let preds = paths::Predecessors::new(&w.mdp);
        let to_goal = paths::costs_to(&w.mdp, &preds, &w.mdp.goals);
        let to_star = paths::costs_to(&w.mdp, &preds, &w.subgoals);
        // Every start reaches the goal only through the gap: removing the gap's cell cuts it.
        for &s in w.test_starts.iter().chain(&w.train_starts) {
            assert!(to_goal[s as usize].is_finite() && to_star[s as usize].is_finite());
        }
        let Geometry::Grid(g) = &w.layout else {
            panic!()
        };
        let (gr, _) = g.cell_of(w.subgoals[0]);
        let belt_walls = (0..g.cols).filter(|&c| g.is_wall(gr as usize, c)).count();
        assert_eq!(belt_walls, g.cols - 1);
        let o = parse_world(&generate(Family::Open, 5, 16, 16).unwrap(), "t").unwrap();
        let Geometry::Grid(og) = &o.layout else {
            panic!()
        };
        assert!(og.walls.iter().all(|w| !w));
        assert!(o.subgoals.len() >= 2);
    }
}
