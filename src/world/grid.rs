//! Grid worlds: walls and free cells, five actions, moves into walls stay put.

use super::StateId;

/// Names of the grid actions, indexed by action.
pub const ACTION_NAMES: [&str; 5] = ["stay", "up", "down", "left", "right"];

/// The geometry of a grid world.
#[derive(Debug, Clone)]
pub struct GridLayout {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// `walls[r * cols + c]` is true for a wall cell.
    pub walls: Vec<bool>,
    /// Cell of each state, `(row, col)`.
    pub cells: Vec<(u32, u32)>,
    /// State id of each cell, `None` for walls.
    pub state_at: Vec<Option<StateId>>,
}

impl GridLayout {
    /// The `(row, col)` of state `s`.
    pub fn cell_of(&self, s: StateId) -> (u32, u32) {
        self.cells[s as usize]
    }
}
