//! Generated worlds nobody tuned (`hiirl generate`): terrain grids of several shapes on demand.
//!
//! Six families, each deterministic in its seed (ChaCha8):
//! - `open`: mud blobs (cost 5) on a plain field without walls, so no state is a bottleneck;
//!   its stars are every 6th state of the start's least-cost route, as a person marks them.
//! - `gated`: mud zones above a wall belt whose single gap every route takes; its star is the
//!   gap.
//! - `rooms`: 3x3 rooms joined by doors (a spanning tree of doors and two more, so some pairs
//!   of rooms have two ways between them), mud inside; the stars are the doors the start's route
//!   takes.
//! - `maze`: a maze of corridors with extra openings (loops, so there are several routes) and
//!   mud in its corridors; stars every 6th state of the start's route.
//! - `classes`: sand (2), mud (5) and swamp (10) blobs on an open field; stars every 6th state.
//! - `tworoutes`: a wall block between a short corridor crossed by a mud strip and a longer
//!   plain detour, their costs 2 apart (which is cheaper is the seed's); stars every 6th state.
//!
//! The start is the top-left corner; the test starts lie in regions the start's route does not
//! cross (corners, or on `tworoutes` where the two routes' trade-off decides), each with
//! training starts drawn beside them, as the bundled terrain maps have them. The text is a map
//! file of format 1, checked by the real loader before it is returned.

mod open;
mod shapes;
mod starts;
#[cfg(test)]
mod tests;
mod tworoutes;

use super::map_file::parse_world;
use super::{paths, Geometry, MapError, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::ops::Range;

/// Which kind of world to generate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Mud blobs, no walls, no bottleneck; stars every 6th state of the start's route.
    Open,
    /// Mud zones above a wall belt with one gap; the star is the gap.
    Gated,
    /// Rooms joined by doors, mud inside; the stars are the doors the start's route takes.
    Rooms,
    /// A maze with loops and mud in its corridors; stars every 6th state of the route.
    Maze,
    /// Sand, mud and swamp of different costs on an open field; stars every 6th state.
    Classes,
    /// A short route through a mud strip and a plain detour of nearly equal cost.
    TwoRoutes,
}

impl Family {
    /// Every family, in the CLI's order.
    pub const ALL: [Family; 6] = [
        Family::Open,
        Family::Gated,
        Family::Rooms,
        Family::Maze,
        Family::Classes,
        Family::TwoRoutes,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Family::Open => "open",
            Family::Gated => "gated",
            Family::Rooms => "rooms",
            Family::Maze => "maze",
            Family::Classes => "classes",
            Family::TwoRoutes => "tworoutes",
        }
    }
}

/// Allowed columns and rows of a generated world.
pub const SIZE: std::ops::RangeInclusive<usize> = 8..=64;

/// The cost of a mud cell.
pub const MUD_COST: f64 = 5.0;

/// The cost of a sand cell (`classes`).
pub const SAND_COST: f64 = 2.0;

/// The cost of a swamp cell (`classes`).
pub const SWAMP_COST: f64 = 10.0;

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

/// A grid cell, `(row, column)`.
type Cell = (usize, usize);

/// A rectangle of cells where test starts are drawn: rows, columns.
type Block = (Range<usize>, Range<usize>);

/// A terrain class of a generated map: its character, name and cost.
type Class = (char, &'static str, f64);

/// The mud class every family but `classes` uses.
const MUD: Class = ('m', "mud", MUD_COST);

/// Where a family's stars come from.
enum Stars {
    /// Every this many states of the start's least-cost route.
    EveryKth(usize),
    /// These cells, as they are (the gap of `gated`).
    Fixed(Vec<Cell>),
    /// Those of these cells the start's route takes, in the order it meets them (doors).
    OnRoute(Vec<Cell>),
}

/// A family's laid-out world before the starts are drawn.
struct Laid {
    /// The cells (`#` wall, `.` plain, a class's character); S and G are marked afterwards.
    cells: Vec<Vec<u8>>,
    /// The goal's cell.
    goal: Cell,
    /// The terrain classes the cells use.
    terrain: Vec<Class>,
    /// Where the stars come from.
    stars: Stars,
    /// Where the test starts (and the training starts beside them) are drawn.
    blocks: Vec<Block>,
    /// What the map's description says of it.
    what: String,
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
    let mut laid = match family {
        Family::Open | Family::Gated => open::lay(family, cols, rows, &mut rng),
        Family::Rooms => shapes::rooms(cols, rows, &mut rng),
        Family::Maze => shapes::maze(cols, rows, &mut rng),
        Family::Classes => shapes::classes(cols, rows, &mut rng),
        Family::TwoRoutes => tworoutes::lay(cols, rows, &mut rng),
    };
    let goal = laid.goal;
    for &(r, c) in &[(0, 0), goal] {
        laid.cells[r][c] = b'.';
    }
    laid.cells[0][0] = b'S';
    laid.cells[goal.0][goal.1] = b'G';
    // The start's least-cost route (on the world with a provisional test start), which the
    // test starts keep away from.
    let provisional = [provisional_start(family, &laid.cells)];
    let text = |stars: &[Cell], test: &[Cell], train: &[Cell]| {
        map_text(family, seed, &laid, stars, test, train)
    };
    let route = route_cells(&parse_world(&text(&[], &provisional, &[]), "generated")?);
    let widen = !matches!(family, Family::Open | Family::Gated | Family::TwoRoutes);
    let (mut test, mut train) =
        starts::pick(&laid.cells, goal, &route, &laid.blocks, widen, &mut rng);
    if test.is_empty() {
        if matches!(family, Family::Open | Family::Gated) {
            test.push(provisional[0]);
        } else {
            (test, train) = starts::anywhere(&laid.cells, goal, &route, &mut rng);
        }
    }
    let stars = match &laid.stars {
        Stars::Fixed(cells) => cells.clone(),
        Stars::OnRoute(cells) => route
            .iter()
            .copied()
            .filter(|p| cells.contains(p))
            .collect(),
        Stars::EveryKth(k) => (1..route.len().saturating_sub(1))
            .filter(|i| i % k == 0)
            .map(|i| route[i])
            .collect(),
    };
    let out = text(&stars, &test, &train);
    parse_world(&out, "generated")?;
    Ok(out)
}

/// A test start that lets the world load while the route is found: the top-right corner on
/// `open` and `gated` (as they always had it), else the first plain cell from it leftward and
/// down.
fn provisional_start(family: Family, cells: &[Vec<u8>]) -> Cell {
    let cols = cells[0].len();
    if matches!(family, Family::Open | Family::Gated) {
        return (0, cols - 1);
    }
    (0..cells.len())
        .flat_map(|r| (0..cols).rev().map(move |c| (r, c)))
        .find(|&(r, c)| cells[r][c] != b'#' && cells[r][c] != b'S' && cells[r][c] != b'G')
        .expect("a generated world has a free cell besides the start and goal")
}

/// The cells of the start's least-cost route in `world` (none if the goal is out of reach).
fn route_cells(world: &World) -> Vec<Cell> {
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

/// The RON text of a generated map.
fn map_text(
    family: Family,
    seed: u64,
    laid: &Laid,
    stars: &[Cell],
    test: &[Cell],
    train: &[Cell],
) -> String {
    let (rows, cols) = (laid.cells.len(), laid.cells[0].len());
    let places = |v: &[Cell]| {
        v.iter()
            .map(|(r, c)| format!("Cell({r}, {c})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let what = &laid.what;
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
    for row in &laid.cells {
        s.push_str(&format!(
            "            \"{}\",\n",
            String::from_utf8_lossy(row)
        ));
    }
    let terrain = laid
        .terrain
        .iter()
        .map(|(ch, name, cost)| format!("(char: '{ch}', name: \"{name}\", cost: {cost:?})"))
        .collect::<Vec<_>>()
        .join(", ");
    s.push_str(&format!(
        "        ],\n        terrain: [{terrain}],\n    ),\n"
    ));
    s.push_str(&format!("    subgoals: [{}],\n", places(stars)));
    s.push_str(&format!("    test_starts: [{}],\n", places(test)));
    s.push_str(&format!("    train_starts: [{}],\n", places(train)));
    s.push_str("    settings: (step_thr: Some(4), cost_thr: Some(3.0)),\n)\n");
    s
}
