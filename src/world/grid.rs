//! Grid worlds: walls and free cells, five actions, moves into walls stay put.

use super::{Mdp, StateId, N_ACTIONS};

/// Names of the grid actions, indexed by action.
pub const ACTION_NAMES: [&str; 5] = ["stay", "up", "down", "left", "right"];

/// The wall character of a map file's `cells` rows; every other byte is a free cell.
pub const WALL: u8 = b'#';
/// The start character (a free cell).
pub const START: u8 = b'S';
/// The goal character (a free cell).
pub const GOAL: u8 = b'G';

/// Row and column offsets of the five actions (stay, up, down, left, right).
const MOVES: [(i64, i64); N_ACTIONS] = [
    (0, 0),
    Dir::Up.offset(),
    Dir::Down.offset(),
    Dir::Left.offset(),
    Dir::Right.offset(),
];

/// A grid move: actions 1-4 (action 0 stays put), so code says `Dir::Up` rather than `1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// One row up (action 1).
    Up = 1,
    /// One row down (action 2).
    Down = 2,
    /// One column left (action 3).
    Left = 3,
    /// One column right (action 4).
    Right = 4,
}

impl Dir {
    /// The four moves, in action order.
    pub const ALL: [Dir; 4] = [Dir::Up, Dir::Down, Dir::Left, Dir::Right];

    /// The action index of this move.
    pub const fn action(self) -> usize {
        self as usize
    }

    /// The move action `a` makes (`None` for stay or an action off the table).
    pub fn from_action(a: usize) -> Option<Dir> {
        Dir::ALL.into_iter().find(|d| d.action() == a)
    }

    /// Row and column offset of the move.
    pub const fn offset(self) -> (i64, i64) {
        match self {
            Dir::Up => (-1, 0),
            Dir::Down => (1, 0),
            Dir::Left => (0, -1),
            Dir::Right => (0, 1),
        }
    }

    /// The move with this unit offset, if it is one.
    pub fn from_offset(offset: (i64, i64)) -> Option<Dir> {
        Dir::ALL.into_iter().find(|d| d.offset() == offset)
    }

    /// The cell one move from `(r, c)` (it may be off the grid: negative or too large).
    pub fn from_cell(self, (r, c): (u32, u32)) -> (i64, i64) {
        let (dr, dc) = self.offset();
        (i64::from(r) + dr, i64::from(c) + dc)
    }
}

/// A terrain class of a grid map: its cell character, its name and the cost of entering it.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    /// The cell character that draws it (never `#`, `.`, `S` or `G`).
    pub ch: char,
    /// Its name (e.g. `mud`).
    pub name: String,
    /// The cost of entering one of its cells (finite, greater than 0).
    pub cost: f64,
}

/// The entry cost of a plain cell (`.`, `S`, `G`): costs are then steps.
pub const PLAIN_COST: f64 = 1.0;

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
    /// The map's terrain classes, in the order it lists them (empty on a plain map).
    pub terrains: Vec<Terrain>,
    /// Terrain of each state: `None` for plain, else an index into `terrains`.
    pub terrain: Vec<Option<u8>>,
}

impl GridLayout {
    /// The `(row, col)` of state `s`.
    pub fn cell_of(&self, s: StateId) -> (u32, u32) {
        self.cells[s as usize]
    }

    /// The state at cell `(r, c)`, or `None` for a wall or a cell off the grid.
    pub fn state_at_cell(&self, r: usize, c: usize) -> Option<StateId> {
        if r >= self.rows || c >= self.cols {
            return None;
        }
        self.state_at.get(r * self.cols + c).copied().flatten()
    }

    /// Whether `(r, c)` is a wall; cells off the grid count as walls (nothing can enter them).
    pub fn is_wall(&self, r: usize, c: usize) -> bool {
        if r >= self.rows || c >= self.cols {
            return true;
        }
        self.walls.get(r * self.cols + c).copied().unwrap_or(true)
    }

    /// The terrain class of state `s`, `None` for a plain cell.
    pub fn terrain_of(&self, s: StateId) -> Option<&Terrain> {
        let k = self.terrain.get(s as usize).copied().flatten()?;
        self.terrains.get(usize::from(k))
    }
}

/// Build the MDP and layout of a grid from its rows of cell bytes (`#` wall, anything else free).
///
/// States are the free cells in row-major order. Action `a` moves by `MOVES[a]`
/// (stay, up, down, left, right); a move into a wall or off the grid stays put.
/// The start is the first `S` cell and the goals are the `G` cells. The map loader validates
/// the rows first (one start, one goal, equal lengths); for robustness this function never
/// panics on other input: short rows are padded with walls, a missing start becomes state 0.
pub fn build(rows: &[Vec<u8>]) -> (Mdp, GridLayout) {
    build_terrain(rows, &[])
}

/// As [`build`], with terrain classes: a cell whose byte is a class's character (ASCII) has
/// that class and its entry cost; every other free cell is plain ([`PLAIN_COST`]). The map
/// loader refuses classes that shadow `#`, `.`, `S`, `G` or each other; here the first wins.
pub fn build_terrain(rows: &[Vec<u8>], terrains: &[Terrain]) -> (Mdp, GridLayout) {
    let class_of = |b: u8| {
        terrains
            .iter()
            .position(|t| t.ch.is_ascii() && t.ch as u32 == u32::from(b))
            .and_then(|k| u8::try_from(k).ok())
    };
    let mut terrain = Vec::new();
    let mut cost = Vec::new();
    let n_rows = rows.len();
    let n_cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let mut walls = vec![true; n_rows * n_cols];
    let mut cells = Vec::new();
    let mut state_at = vec![None; n_rows * n_cols];
    let mut start = None;
    let mut goals = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        for (c, &b) in row.iter().enumerate() {
            if b == WALL {
                continue;
            }
            let s = cells.len() as StateId;
            walls[r * n_cols + c] = false;
            state_at[r * n_cols + c] = Some(s);
            cells.push((r as u32, c as u32));
            let k = if b == START || b == GOAL {
                None
            } else {
                class_of(b)
            };
            terrain.push(k);
            cost.push(k.map_or(PLAIN_COST, |k| terrains[usize::from(k)].cost));
            if b == START && start.is_none() {
                start = Some(s);
            }
            if b == GOAL {
                goals.push(s);
            }
        }
    }
    let layout = GridLayout {
        rows: n_rows,
        cols: n_cols,
        walls,
        cells,
        state_at,
        terrains: terrains.to_vec(),
        terrain,
    };
    let mut next = Vec::with_capacity(layout.cells.len() * N_ACTIONS);
    for (s, &(r, c)) in layout.cells.iter().enumerate() {
        for &(dr, dc) in &MOVES {
            let (nr, nc) = (r as i64 + dr, c as i64 + dc);
            let target = if nr < 0 || nc < 0 {
                None
            } else {
                layout.state_at_cell(nr as usize, nc as usize)
            };
            next.push(target.unwrap_or(s as StateId));
        }
    }
    let mdp = Mdp::new(next, start.unwrap_or(0), goals).with_costs(cost);
    (mdp, layout)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(src: &[&str]) -> Vec<Vec<u8>> {
        src.iter().map(|r| r.as_bytes().to_vec()).collect()
    }

    #[test]
    fn states_are_free_cells_row_major() {
        let (mdp, g) = build(&rows(&["#S.", ".#G"]));
        assert_eq!(mdp.n_states, 4);
        assert_eq!(g.cells, vec![(0, 1), (0, 2), (1, 0), (1, 2)]);
        assert_eq!(mdp.start, 0);
        assert_eq!(mdp.goals, vec![3]);
        assert_eq!(g.state_at_cell(1, 0), Some(2));
        assert_eq!(g.state_at_cell(1, 1), None);
        assert_eq!(g.state_at_cell(5, 0), None);
        assert!(g.is_wall(0, 0));
        assert!(!g.is_wall(0, 1));
        assert!(g.is_wall(0, 3));
    }

    #[test]
    fn moves_into_walls_or_off_grid_stay() {
        let (mdp, _) = build(&rows(&["#S.", ".#G"]));
        // State 0 is (0, 1): up is off the grid, down is a wall, left is a wall, right is (0, 2).
        assert_eq!(mdp.successors(0), &[0, 0, 0, 0, 1]);
        // State 1 is (0, 2): down is (1, 2), right is off the grid.
        assert_eq!(mdp.successors(1), &[1, 1, 3, 0, 1]);
        // State 2 is (1, 0) is isolated.
        assert_eq!(mdp.successors(2), &[2, 2, 2, 2, 2]);
    }

    #[test]
    fn directions_agree_with_the_action_table() {
        let (mdp, g) = build(&rows(&["...", "...", "..."]));
        let centre = g.state_at_cell(1, 1).unwrap_or(0);
        for d in Dir::ALL {
            assert_eq!(Dir::from_action(d.action()), Some(d));
            assert_eq!(Dir::from_offset(d.offset()), Some(d));
            let (r, c) = d.from_cell(g.cell_of(centre));
            let next = mdp.step(centre, d.action());
            assert_eq!(g.cell_of(next), (r as u32, c as u32), "{d:?}");
            assert_eq!(ACTION_NAMES[d.action()], format!("{d:?}").to_lowercase());
        }
        assert_eq!(Dir::from_action(0), None);
        assert_eq!(Dir::from_offset((1, 1)), None);
    }

    #[test]
    fn terrain_cells_carry_their_class_and_cost() {
        let mud = Terrain {
            ch: 'm',
            name: "mud".into(),
            cost: 4.0,
        };
        let (mdp, g) = build_terrain(&rows(&["Sm.", "#mG"]), &[mud]);
        assert_eq!(mdp.cost, vec![1.0, 4.0, 1.0, 4.0, 1.0]);
        assert_eq!(g.terrain_of(1).map(|t| t.name.as_str()), Some("mud"));
        assert_eq!(g.terrain_of(0), None);
        // Moving right from S enters mud; a stay on mud re-enters it.
        assert_eq!(mdp.step_cost(0, 4), 4.0);
        assert_eq!(mdp.step_cost(1, 0), 4.0);
        let (plain, _) = build(&rows(&["Sm.", "#mG"]));
        assert!(plain.unit_costs());
    }

    #[test]
    fn ragged_or_empty_input_does_not_panic() {
        let (mdp, g) = build(&rows(&["S..", "", "#G"]));
        assert_eq!(g.cols, 3);
        assert_eq!(mdp.n_states, 4);
        let (mdp, _) = build(&[]);
        assert_eq!(mdp.n_states, 0);
    }
}
