//! What `hiirl info` reports about a map: its places, its goal, and the optimal steps, as data
//! (serialisable to JSON) so tests can read it without spawning the binary. On terrain maps it
//! also lists the terrain classes and the optimal costs (on unit-cost maps cost equals steps).

use super::paths::{self, Predecessors, UNREACHED};
use super::{Geometry, Pose, StateId, World};
use serde::Serialize;

/// A place of the summary: its state id, a label, and its cell or pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlaceInfo {
    /// The state.
    pub state: StateId,
    /// The state's label (as the TUI shows it).
    pub label: String,
    /// The grid cell `(row, col)`, on a grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cell: Option<(u32, u32)>,
    /// The pose, in the parking lot.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pose: Option<Pose>,
}

/// The goal of the summary: the goal states and, for the parking lot, the target pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalInfo {
    /// How many goal states there are.
    pub count: usize,
    /// The goal states.
    pub states: Vec<PlaceInfo>,
    /// The parking lot's target pose.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<Pose>,
    /// The parking lot's tolerance around the target.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<i32>,
}

/// A terrain class of the summary: its character, name, entry cost and how many cells it has.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TerrainInfo {
    /// The cell character that draws it in the map file.
    pub char: char,
    /// Its name.
    pub name: String,
    /// The cost of entering one of its cells.
    pub cost: f64,
    /// How many cells of the map are of this class.
    pub cells: usize,
}

/// Everything `hiirl info` reports about a map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Info {
    /// The map's name.
    pub name: String,
    /// The map's description.
    pub description: String,
    /// `grid RxC` or `parking WxH`.
    pub kind: String,
    /// Rows and columns, or width and height.
    pub size: (usize, usize),
    /// Number of states.
    pub states: usize,
    /// The action names.
    pub actions: Vec<String>,
    /// The start.
    pub start: PlaceInfo,
    /// The goal.
    pub goal: GoalInfo,
    /// Shortest steps from the start to a goal (`None`: unreachable).
    pub optimal_steps: Option<u32>,
    /// The critical subgoals.
    pub subgoals: Vec<PlaceInfo>,
    /// How many states count as reaching each subgoal (1 when subgoals are exact).
    pub subgoal_region_sizes: Vec<usize>,
    /// The test starts.
    pub test_starts: Vec<PlaceInfo>,
    /// The training starts.
    pub train_starts: Vec<PlaceInfo>,
    /// Shortest steps from each test start (`None`: unreachable).
    pub test_optimal_steps: Vec<Option<u32>>,
    /// The terrain classes, in the map's order (empty on a plain map or the parking lot).
    pub terrain: Vec<TerrainInfo>,
    /// Least cost from the start to a goal (`None`: unreachable); the steps on a unit-cost map.
    pub optimal_cost: Option<f64>,
    /// Least cost from each test start (`None`: unreachable).
    pub test_optimal_cost: Vec<Option<f64>>,
    /// The oracle's mean cost over the test starts (what evaluation compares against).
    pub oracle_cost_mean: f64,
}

/// The summary place of state `s`.
fn place_info(world: &World, s: StateId) -> PlaceInfo {
    let (cell, pose) = match &world.layout {
        Geometry::Grid(g) => (Some(g.cell_of(s)), None),
        Geometry::Parking(p) => (None, p.poses.get(s as usize).copied()),
        Geometry::Table(_) => (None, None),
    };
    PlaceInfo {
        state: s,
        label: world.state_label(s),
        cell,
        pose,
    }
}

/// Summarise `world` (one backward search from the goals gives every optimal step count).
pub fn summarise(world: &World) -> Info {
    let mdp = &world.mdp;
    let preds = Predecessors::new(mdp);
    let to_goal = paths::distances_to(mdp, &preds, &mdp.goals);
    let steps = |s: StateId| to_goal.get(s as usize).copied().filter(|&d| d != UNREACHED);
    let to_goal_cost = paths::costs_to(mdp, &preds, &mdp.goals);
    let cost = |s: StateId| {
        to_goal_cost
            .get(s as usize)
            .copied()
            .filter(|c| c.is_finite())
    };
    let places = |v: &[StateId]| v.iter().map(|&s| place_info(world, s)).collect::<Vec<_>>();
    let test_optimal_cost: Vec<Option<f64>> =
        world.task.test_starts.iter().map(|&s| cost(s)).collect();
    let (kind, size, target, tolerance) = kind_and_size(world);
    Info {
        name: world.name.clone(),
        description: world.description.clone(),
        kind,
        size,
        states: mdp.n_states,
        actions: world.action_names(),
        start: place_info(world, mdp.start),
        goal: GoalInfo {
            count: mdp.goals.len(),
            states: places(&mdp.goals),
            target,
            tolerance,
        },
        optimal_steps: steps(mdp.start),
        subgoals: places(&world.task.subgoals),
        subgoal_region_sizes: world
            .task
            .subgoals
            .iter()
            .map(|&g| mdp.region(g).len())
            .collect(),
        test_starts: places(&world.task.test_starts),
        train_starts: places(&world.task.train_starts),
        test_optimal_steps: world.task.test_starts.iter().map(|&s| steps(s)).collect(),
        terrain: terrain_info(world),
        optimal_cost: cost(mdp.start),
        test_optimal_cost,
        oracle_cost_mean: oracle_cost_mean(world, &to_goal_cost),
    }
}

/// Each terrain class of a grid and how many cells it has (none on a parking lot).
fn terrain_info(world: &World) -> Vec<TerrainInfo> {
    match &world.layout {
        Geometry::Grid(g) => g
            .terrains
            .iter()
            .enumerate()
            .map(|(k, t)| TerrainInfo {
                char: t.ch,
                name: t.name.clone(),
                cost: t.cost,
                cells: g
                    .terrain
                    .iter()
                    .filter(|&&x| x.map(usize::from) == Some(k))
                    .count(),
            })
            .collect(),
        Geometry::Parking(_) | Geometry::Table(_) => Vec::new(),
    }
}

/// The mean least cost to the goal over the test starts (`to_goal_cost` per state), as
/// `teach::eval::oracle_cost_mean` computes it (an unreachable test start makes it infinite).
fn oracle_cost_mean(world: &World, to_goal_cost: &[f64]) -> f64 {
    world
        .task
        .test_starts
        .iter()
        .map(|&s| {
            to_goal_cost
                .get(s as usize)
                .copied()
                .unwrap_or(f64::INFINITY)
        })
        .sum::<f64>()
        / world.task.test_starts.len().max(1) as f64
}

/// The world's kind and size as `info` prints them, with a parking lot's target and tolerance.
fn kind_and_size(world: &World) -> (String, (usize, usize), Option<Pose>, Option<i32>) {
    match &world.layout {
        Geometry::Grid(g) => (
            // Columns x rows, as `--size`, the editor and the parking lot's width x height say.
            format!("grid {}x{}", g.cols, g.rows),
            (g.rows, g.cols),
            None,
            None,
        ),
        Geometry::Parking(p) => (
            format!("parking {}x{}", p.width, p.height),
            (p.width, p.height),
            Some(p.target),
            Some(p.tolerance),
        ),
        Geometry::Table(t) => (
            format!("table of {} states", t.labels.len()),
            (t.labels.len(), world.mdp.n_actions),
            None,
            None,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::map_file::load_world;
    use std::path::Path;

    fn map(name: &str) -> World {
        load_world(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("maps")
                .join(name),
        )
        .unwrap()
    }

    #[test]
    fn a_grid_summary_has_cells_and_the_optimal_steps_of_a_shortest_path() {
        let world = map("grid12.ron");
        let info = summarise(&world);
        assert_eq!(info.states, world.mdp.n_states);
        assert!(info.kind.starts_with("grid "), "{}", info.kind);
        assert!(info.start.cell.is_some() && info.start.pose.is_none());
        assert_eq!(info.test_optimal_steps.len(), world.task.test_starts.len());
        // A forward search from the start finds as many steps as the backward one from the goals.
        let forward = crate::world::paths::step_min(&world.mdp, world.mdp.start, &world.mdp.goals);
        assert!(forward.is_some());
        assert_eq!(info.optimal_steps, forward);
    }

    #[test]
    fn a_terrain_summary_counts_the_classes_and_its_costs_exceed_its_steps() {
        let world = map("terrain16.ron");
        let info = summarise(&world);
        let Geometry::Grid(g) = &world.layout else {
            panic!("terrain16 is a grid")
        };
        assert_eq!(info.terrain.len(), g.terrains.len());
        let counted: usize = info.terrain.iter().map(|t| t.cells).sum();
        let non_plain = (0..world.mdp.n_states as StateId)
            .filter(|&s| g.terrain_of(s).is_some())
            .count();
        assert_eq!(counted, non_plain);
        let mud = info.terrain.iter().find(|t| t.name == "mud").expect("mud");
        assert_eq!((mud.char, mud.cost), ('m', 4.0));
        let forward = crate::world::paths::cost_min(&world.mdp, world.mdp.start, &world.mdp.goals);
        assert_eq!(info.optimal_cost, forward);
        assert_eq!(
            info.oracle_cost_mean,
            crate::teach::eval::oracle_cost_mean(&world)
        );
        for (c, d) in info.test_optimal_cost.iter().zip(&info.test_optimal_steps) {
            assert!(c.expect("reachable") >= f64::from(d.expect("reachable")));
        }
    }

    #[test]
    fn a_plain_summary_has_no_terrain_and_costs_equal_to_steps() {
        let info = summarise(&map("grid12.ron"));
        assert!(info.terrain.is_empty());
        assert_eq!(info.optimal_cost, info.optimal_steps.map(f64::from));
    }

    #[test]
    fn a_parking_summary_has_poses_a_target_and_a_tolerance() {
        let info = summarise(&map("parking.ron"));
        assert!(info.kind.starts_with("parking "), "{}", info.kind);
        assert!(info.start.pose.is_some() && info.start.cell.is_none());
        assert!(info.goal.target.is_some() && info.goal.tolerance.is_some());
        assert_eq!(info.goal.count, info.goal.states.len());
    }
}
