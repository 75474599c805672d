//! What `hiirl info` reports about a map: its places, its goal, and the optimal steps, as data
//! (serialisable to JSON) so tests can read it without spawning the binary.

use super::paths::{self, Predecessors, UNREACHED};
use super::{Layout, Pose, StateId, World};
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
    pub actions: Vec<&'static str>,
    /// The start.
    pub start: PlaceInfo,
    /// The goal.
    pub goal: GoalInfo,
    /// Shortest steps from the start to a goal (`None`: unreachable).
    pub optimal_steps: Option<u32>,
    /// The critical subgoals.
    pub subgoals: Vec<PlaceInfo>,
    /// The test starts.
    pub test_starts: Vec<PlaceInfo>,
    /// The training starts.
    pub train_starts: Vec<PlaceInfo>,
    /// Shortest steps from each test start (`None`: unreachable).
    pub test_optimal_steps: Vec<Option<u32>>,
}

/// The summary place of state `s`.
fn place_info(world: &World, s: StateId) -> PlaceInfo {
    let (cell, pose) = match &world.layout {
        Layout::Grid(g) => (Some(g.cell_of(s)), None),
        Layout::Parking(p) => (None, p.poses.get(s as usize).copied()),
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
    let places = |v: &[StateId]| v.iter().map(|&s| place_info(world, s)).collect::<Vec<_>>();
    let (kind, size, target, tolerance) = match &world.layout {
        Layout::Grid(g) => (
            format!("grid {}x{}", g.rows, g.cols),
            (g.rows, g.cols),
            None,
            None,
        ),
        Layout::Parking(p) => (
            format!("parking {}x{}", p.width, p.height),
            (p.width, p.height),
            Some(p.target),
            Some(p.tolerance),
        ),
    };
    Info {
        name: world.name.clone(),
        description: world.description.clone(),
        kind,
        size,
        states: mdp.n_states,
        actions: world.action_names().to_vec(),
        start: place_info(world, mdp.start),
        goal: GoalInfo {
            count: mdp.goals.len(),
            states: places(&mdp.goals),
            target,
            tolerance,
        },
        optimal_steps: steps(mdp.start),
        subgoals: places(&world.subgoals),
        test_starts: places(&world.test_starts),
        train_starts: places(&world.train_starts),
        test_optimal_steps: world.test_starts.iter().map(|&s| steps(s)).collect(),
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
        assert_eq!(info.test_optimal_steps.len(), world.test_starts.len());
        // A forward search from the start finds as many steps as the backward one from the goals.
        let forward = crate::world::paths::step_min(&world.mdp, world.mdp.start, &world.mdp.goals);
        assert!(forward.is_some());
        assert_eq!(info.optimal_steps, forward);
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
