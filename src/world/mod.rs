//! The environments: grid worlds and the parking lot, each loaded from a map file into one tabular MDP.

pub mod error;
pub mod generate;
pub mod grid;
pub mod limits;
pub mod map_file;
pub mod mdp;
pub mod parking;
pub mod paths;
pub mod region;
pub mod summary;
pub mod table;
pub mod target;
pub mod task;
pub mod teachable;
pub mod trajectory;

pub use error::MapError;
pub use mdp::{Mdp, StateId, N_ACTIONS};
pub use parking::{ParkingLayout, Pose};
pub use target::Target;
pub use task::Task;
pub use teachable::Teachable;
pub use trajectory::Trajectory;

use grid::GridLayout;

/// What a renderer and the reward net need to know about a world beyond its MDP.
#[derive(Debug, Clone)]
pub enum Geometry {
    /// A grid world: cells, walls, and the cell of each state.
    Grid(GridLayout),
    /// The parking lot: the raster, the car, and the pose of each state.
    Parking(ParkingLayout),
    /// A table world: only the MDP, with a label per state; nothing to draw.
    Table(table::TableLayout),
}

/// A loaded, validated world: the MDP plus the map's teaching protocol facts.
#[derive(Debug, Clone)]
pub struct World {
    /// Short name from the map file (e.g. `grid12`).
    pub name: String,
    /// Free-text description from the map file.
    pub description: String,
    /// The tabular MDP.
    pub mdp: Mdp,
    /// Geometry for rendering and for the reward net's inputs.
    pub layout: Geometry,
    /// The teaching task: the stars, the test tasks' starts and the training starts (the
    /// map's start first).
    pub task: Task,
    /// The map file's overrides of the teaching and training defaults.
    pub settings: map_file::Settings,
}

impl Geometry {
    /// Whether this is a table world's (no picture: the TUI cannot draw it, and only the
    /// `tabular` and `linear` rewards read it).
    pub fn is_table(&self) -> bool {
        matches!(self, Geometry::Table(_))
    }
}

impl World {
    /// Names of this world's actions, indexed by action (a table world's are `a0`, `a1`, ...).
    pub fn action_names(&self) -> Vec<String> {
        let named = |names: &[&str]| names.iter().map(|a| a.to_string()).collect();
        match self.layout {
            Geometry::Grid(_) => named(&grid::ACTION_NAMES),
            Geometry::Parking(_) => named(&parking::ACTION_NAMES),
            Geometry::Table(_) => (0..self.mdp.n_actions).map(table::action_name).collect(),
        }
    }

    /// A short human-readable label of a state: `(row, col)` on a grid, `x,y,heading` for a car pose.
    pub fn state_label(&self, s: StateId) -> String {
        match &self.layout {
            Geometry::Grid(g) => {
                let (r, c) = g.cell_of(s);
                format!("({r}, {c})")
            }
            Geometry::Parking(p) => {
                let pose = p.poses[s as usize];
                format!("(x {}, y {}, h {})", pose.x, pose.y, pose.heading)
            }
            Geometry::Table(t) => t.label(s),
        }
    }
}
