//! The map being edited ([`MapDoc`]): the map file's contents in an editable form, and the pretty
//! RON text it is written as, with the map format's comments (the style of `maps/grid12.ron`).

use crate::world::map_file::FORMAT_VERSION;
use crate::world::map_file::{MapFile, ParkingSpec, Place, Settings, TerrainSpec, WorldSpec};
use serde::Serialize;

/// The cell characters the legend keeps for itself.
pub(crate) const WALL: char = '#';
/// A free (plain) cell.
pub(crate) const FREE: char = '.';
/// The start cell.
pub(crate) const START: char = 'S';
/// The goal cell.
pub(crate) const GOAL: char = 'G';

/// The car's (width, height) on the raster at `heading`: its length lies along headings 0 and 2.
pub(crate) fn car_extent(spec: &ParkingSpec, heading: u8) -> (i32, i32) {
    if heading.is_multiple_of(2) {
        (spec.car.length, spec.car.width)
    } else {
        (spec.car.width, spec.car.length)
    }
}

/// An inline place list longer than this is written one place per line.
const INLINE_MAX: usize = 96;

/// The environment being edited: grid cells (editable) or a parking lot (read-only here).
#[derive(Debug, Clone, PartialEq)]
pub enum DocWorld {
    /// A grid: its rows as characters, and its terrain classes.
    Grid {
        /// The rows, top to bottom (as written; a file may have ragged rows, which the loader
        /// refuses and the editor shows).
        cells: Vec<Vec<char>>,
        /// The terrain classes, as the file lists them.
        terrain: Vec<TerrainSpec>,
    },
    /// The parking lot, written back as it was read.
    Parking(ParkingSpec),
}

/// Which of the three place lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaceList {
    /// Critical subgoals (stars).
    Subgoals,
    /// Starts of the test tasks.
    TestStarts,
    /// Starts of demonstrations.
    TrainStarts,
}

impl PlaceList {
    /// The list's name at the start of a message.
    pub fn label(self) -> &'static str {
        match self {
            PlaceList::Subgoals => "Star",
            PlaceList::TestStarts => "Test start",
            PlaceList::TrainStarts => "Training start",
        }
    }
}

/// A map file in editable form.
#[derive(Debug, Clone, PartialEq)]
pub struct MapDoc {
    /// The comment lines the file began with (kept on save), empty for a new map.
    pub header: Vec<String>,
    /// The map's name.
    pub name: String,
    /// Its one-sentence description.
    pub description: String,
    /// The world.
    pub world: DocWorld,
    /// Critical subgoals, in path order.
    pub subgoals: Vec<Place>,
    /// Test starts.
    pub test_starts: Vec<Place>,
    /// Training starts.
    pub train_starts: Vec<Place>,
    /// The map's settings, written back as they were.
    pub settings: Settings,
}

impl MapDoc {
    /// A new grid of `cols` x `rows` free cells, the start top-left and the goal bottom-right.
    pub(crate) fn new_grid(name: &str, cols: usize, rows: usize) -> Self {
        let (cols, rows) = (cols.max(1), rows.max(1));
        let mut cells = vec![vec![FREE; cols]; rows];
        cells[0][0] = START;
        // Bottom-right, or beside the start on a one-row or one-column grid.
        let (gr, gc) = if rows * cols > 1 {
            (rows - 1, cols - 1)
        } else {
            (0, 0)
        };
        cells[gr][gc] = GOAL;
        MapDoc {
            header: Vec::new(),
            name: name.to_string(),
            description: String::new(),
            world: DocWorld::Grid {
                cells,
                terrain: Vec::new(),
            },
            subgoals: Vec::new(),
            test_starts: Vec::new(),
            train_starts: Vec::new(),
            settings: Settings::default(),
        }
    }

    /// The editable form of a parsed map file; `text` gives its leading comment lines. A table
    /// map has nothing to draw: it is refused with the sentence to show.
    pub(crate) fn from_file(file: MapFile, text: &str) -> Result<Self, String> {
        let header = text
            .trim_start_matches('\u{feff}')
            .lines()
            .map(str::trim)
            .take_while(|l| l.starts_with("//"))
            .map(str::to_string)
            .collect();
        let world = match file.world {
            WorldSpec::Grid { cells, terrain } => DocWorld::Grid {
                cells: cells.iter().map(|r| r.chars().collect()).collect(),
                terrain,
            },
            WorldSpec::Parking(spec) => DocWorld::Parking(spec),
            WorldSpec::Table(_) => return Err(crate::world::table::NOT_DRAWN.to_string()),
        };
        Ok(MapDoc {
            header,
            name: file.name,
            description: file.description,
            world,
            subgoals: file.subgoals,
            test_starts: file.test_starts,
            train_starts: file.train_starts,
            settings: file.settings,
        })
    }

    /// Whether this is a parking map (read-only but for its places).
    pub(crate) fn is_parking(&self) -> bool {
        matches!(self.world, DocWorld::Parking(_))
    }

    /// The grid's (rows, columns; the longest row), `(0, 0)` for a parking map.
    pub fn grid_size(&self) -> (usize, usize) {
        match &self.world {
            DocWorld::Grid { cells, .. } => {
                (cells.len(), cells.iter().map(Vec::len).max().unwrap_or(0))
            }
            DocWorld::Parking(_) => (0, 0),
        }
    }

    /// The grid character at `(r, c)`, if there is one.
    pub fn cell(&self, r: usize, c: usize) -> Option<char> {
        match &self.world {
            DocWorld::Grid { cells, .. } => cells.get(r)?.get(c).copied(),
            DocWorld::Parking(_) => None,
        }
    }

    /// The grid's terrain classes (none on a parking map).
    pub fn terrain(&self) -> &[TerrainSpec] {
        match &self.world {
            DocWorld::Grid { terrain, .. } => terrain,
            DocWorld::Parking(_) => &[],
        }
    }

    /// How many grid cells hold `ch`.
    pub(crate) fn count_cells(&self, ch: char) -> usize {
        match &self.world {
            DocWorld::Grid { cells, .. } => cells.iter().flatten().filter(|&&x| x == ch).count(),
            DocWorld::Parking(_) => 0,
        }
    }

    /// The grid's terrain classes, to change (`None` on a parking map).
    pub(crate) fn terrain_mut(&mut self) -> Option<&mut Vec<TerrainSpec>> {
        match &mut self.world {
            DocWorld::Grid { terrain, .. } => Some(terrain),
            DocWorld::Parking(_) => None,
        }
    }

    /// What a grid of `cols` x `rows` would cut off that must stay: the start, the goal, and
    /// places of the three lists outside it, as the person reads them ("the goal at (4, 5)").
    pub(crate) fn cut_off(&self, cols: usize, rows: usize) -> Vec<String> {
        let mut out = Vec::new();
        if let DocWorld::Grid { cells, .. } = &self.world {
            for (r, row) in cells.iter().enumerate() {
                for (c, &x) in row.iter().enumerate() {
                    let what = match x {
                        START => "the start",
                        GOAL => "the goal",
                        _ => continue,
                    };
                    if r >= rows || c >= cols {
                        out.push(format!("{what} at ({r}, {c})"));
                    }
                }
            }
        }
        for which in [
            PlaceList::Subgoals,
            PlaceList::TestStarts,
            PlaceList::TrainStarts,
        ] {
            for place in self.list(which) {
                if let Place::Cell(r, c) = *place {
                    if r as usize >= rows || c as usize >= cols {
                        let (what, at) = (which.label().to_lowercase(), place.label());
                        out.push(format!("a {what} at {at}"));
                    }
                }
            }
        }
        out
    }

    /// Make the grid `cols` x `rows`, cutting or adding columns on the right and rows at the
    /// bottom (new cells are free; every row gets the new width); whether anything changed.
    pub fn resize(&mut self, cols: usize, rows: usize) -> bool {
        let DocWorld::Grid { cells, .. } = &mut self.world else {
            return false;
        };
        let before = cells.clone();
        cells.truncate(rows);
        for row in cells.iter_mut() {
            row.resize(cols, FREE);
        }
        cells.resize(rows, vec![FREE; cols]);
        *cells != before
    }

    /// Set grid cell `(r, c)` to `ch`; whether anything changed.
    pub(crate) fn set_cell(&mut self, r: usize, c: usize, ch: char) -> bool {
        let DocWorld::Grid { cells, .. } = &mut self.world else {
            return false;
        };
        match cells.get_mut(r).and_then(|row| row.get_mut(c)) {
            Some(cell) if *cell != ch => {
                *cell = ch;
                true
            }
            _ => false,
        }
    }

    /// Move the one `S` or `G` (`which`) to `(r, c)`: every other cell of it becomes free.
    pub(crate) fn place_marker(&mut self, which: char, r: usize, c: usize) -> bool {
        if self.cell(r, c).is_none() {
            return false;
        }
        let DocWorld::Grid { cells, .. } = &mut self.world else {
            return false;
        };
        for row in cells.iter_mut() {
            for cell in row.iter_mut().filter(|x| **x == which) {
                *cell = FREE;
            }
        }
        self.set_cell(r, c, which);
        true
    }

    /// The list `which`.
    pub fn list(&self, which: PlaceList) -> &[Place] {
        match which {
            PlaceList::Subgoals => &self.subgoals,
            PlaceList::TestStarts => &self.test_starts,
            PlaceList::TrainStarts => &self.train_starts,
        }
    }

    /// Add `place` to list `which`, or remove it if it is there; whether it is there now.
    pub(crate) fn toggle(&mut self, which: PlaceList, place: Place) -> bool {
        let list = match which {
            PlaceList::Subgoals => &mut self.subgoals,
            PlaceList::TestStarts => &mut self.test_starts,
            PlaceList::TrainStarts => &mut self.train_starts,
        };
        if let Some(i) = list.iter().position(|p| *p == place) {
            list.remove(i);
            false
        } else {
            list.push(place);
            true
        }
    }

    /// The map file text: pretty RON with the format's comments, header lines kept.
    pub fn to_ron(&self) -> String {
        let mut o = String::new();
        if self.header.is_empty() {
            o.push_str(&format!(
                "// Map {} (hiirl map format version {FORMAT_VERSION}).\n// Drawn with `hiirl edit`.\n",
                self.name.replace(['\n', '\r'], " ")
            ));
        } else {
            for line in &self.header {
                o.push_str(line);
                o.push('\n');
            }
        }
        o.push_str(&format!("(\n    version: {FORMAT_VERSION},\n"));
        o.push_str(&format!("    name: {},\n", ron_value(&self.name)));
        o.push_str(&format!(
            "    description: {},\n",
            ron_value(&self.description)
        ));
        match &self.world {
            DocWorld::Grid { cells, terrain } => write_grid(&mut o, cells, terrain),
            DocWorld::Parking(spec) => write_parking(&mut o, spec),
        }
        write_list(
            &mut o,
            "subgoals",
            "Critical subgoals (stars): the places every good path passes, in the order a path from the start meets them.",
            &self.subgoals,
        );
        write_list(
            &mut o,
            "test_starts",
            "Test tasks start here; test and training starts are disjoint.",
            &self.test_starts,
        );
        write_list(
            &mut o,
            "train_starts",
            "Training starts: the map's start is always the first one, whether or not it is listed.",
            &self.train_starts,
        );
        if let Some(settings) = settings_text(&self.settings) {
            o.push_str("    // Per-map overrides of the teaching and training defaults.\n");
            o.push_str(&format!("    settings: ({settings}),\n"));
        }
        o.push_str(")\n");
        o
    }
}

/// A value in RON syntax (strings and characters escaped as RON reads them back).
fn ron_value<T: Serialize + ?Sized>(v: &T) -> String {
    ron::to_string(v).unwrap_or_else(|_| "\"\"".to_string())
}

fn write_grid(o: &mut String, cells: &[Vec<char>], terrain: &[TerrainSpec]) {
    o.push_str("    world: Grid(\n");
    if terrain.is_empty() {
        o.push_str("        // Row 0 at the top; columns from 0 on the left; legend: '#' wall, '.' free, 'S' start, 'G' goal.\n");
    } else {
        o.push_str("        // Row 0 at the top; columns from 0 on the left; legend: '#' wall, '.' plain (cost 1), 'S' start, 'G' goal (both plain),\n        // and the terrain classes below.\n");
    }
    o.push_str("        cells: [\n");
    for (r, row) in cells.iter().enumerate() {
        let text: String = row.iter().collect();
        o.push_str(&format!("            {}, // {r}\n", ron_value(&text)));
    }
    o.push_str("        ],\n");
    if !terrain.is_empty() {
        o.push_str("        // Entering a cell costs its class's cost (a stay re-enters its own cell); the learners never see the costs.\n");
        o.push_str("        terrain: [\n");
        for t in terrain {
            let cost = t
                .cost
                .map_or_else(String::new, |c| format!(", cost: {}", ron_value(&c)));
            o.push_str(&format!(
                "            (char: {}, name: {}{cost}),\n",
                ron_value(&t.char),
                ron_value(&t.name)
            ));
        }
        o.push_str("        ],\n");
    }
    o.push_str("    ),\n");
}

fn pose_text(p: crate::world::Pose) -> String {
    format!("(x: {}, y: {}, heading: {})", p.x, p.y, p.heading)
}

fn write_parking(o: &mut String, s: &ParkingSpec) {
    o.push_str("    world: Parking(\n");
    o.push_str("        // The car's size and the pixels one forward or back action moves; poses give the car's top-left pixel\n        // and its heading in quarter turns (0 right, 1 down, 2 left, 3 up); the target is reached within the tolerance\n        // (summed absolute corner differences).\n");
    o.push_str(&format!(
        "        car: (length: {}, width: {}),\n        step: {},\n        start: {},\n        target: {},\n        tolerance: {},\n",
        s.car.length,
        s.car.width,
        s.step,
        pose_text(s.start),
        pose_text(s.target),
        s.tolerance
    ));
    o.push_str("        // Raster legend: '.' asphalt, 'y' yellow centre-line paint (does not block), '#' white line or wall (blocks),\n        // 'C' parked car (blocks). Made by docs/tools/convert_parking.py; `hiirl edit` does not paint it.\n");
    o.push_str("        raster: [\n");
    for row in &s.raster {
        o.push_str(&format!("            {},\n", ron_value(row)));
    }
    o.push_str("        ],\n    ),\n");
}

fn write_list(o: &mut String, key: &str, comment: &str, places: &[Place]) {
    o.push_str(&format!("    // {comment}\n"));
    let items: Vec<String> = places.iter().map(Place::to_string).collect();
    let inline = format!("    {key}: [{}],\n", items.join(", "));
    if inline.len() <= INLINE_MAX || items.is_empty() {
        o.push_str(&inline);
    } else {
        o.push_str(&format!("    {key}: [\n"));
        for item in items {
            o.push_str(&format!("        {item},\n"));
        }
        o.push_str("    ],\n");
    }
}

/// The settings the map gives, `key: Some(value)` comma-separated; `None` when there are none.
/// Derived from `Settings`' own serde form, so a field added there is never dropped here.
fn settings_text(s: &Settings) -> Option<String> {
    // The compact RON form is `(step_thr:Some(5),cost_thr:None,...)`: every value is a
    // number in `Some(..)` or `None`, so the top-level commas separate the fields.
    let text = ron_value(s);
    let body = text.strip_prefix('(')?.strip_suffix(')')?;
    let parts: Vec<String> = body
        .split(',')
        .filter_map(|field| field.split_once(':'))
        .filter(|(_, v)| v.trim() != "None")
        .map(|(k, v)| format!("{}: {}", k.trim(), v.trim()))
        .collect();
    (!parts.is_empty()).then(|| parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::map_file::parse_world;

    #[test]
    fn a_new_grid_with_a_test_start_writes_a_map_that_loads() {
        let mut doc = MapDoc::new_grid("a \"quoted\" name", 5, 3);
        assert!(doc.toggle(PlaceList::TestStarts, Place::Cell(1, 1)));
        doc.settings.step_thr = Some(4);
        let text = doc.to_ron();
        let w = parse_world(&text, "t").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(w.name, "a \"quoted\" name");
        assert_eq!(w.mdp.n_states, 15);
        assert_eq!(w.settings.step_thr, Some(4));
        assert!(text.contains("// Row 0 at the top"), "{text}");
    }

    #[test]
    fn markers_move_and_toggles_undo_themselves() {
        let mut doc = MapDoc::new_grid("m", 4, 4);
        assert!(doc.place_marker(START, 2, 2));
        assert_eq!(doc.cell(0, 0), Some(FREE));
        assert_eq!(doc.cell(2, 2), Some(START));
        assert!(!doc.place_marker(GOAL, 9, 9));
        assert!(doc.toggle(PlaceList::Subgoals, Place::Cell(1, 1)));
        assert!(!doc.toggle(PlaceList::Subgoals, Place::Cell(1, 1)));
        assert!(doc.subgoals.is_empty());
    }

    #[test]
    fn resize_pads_with_free_cells_and_cut_off_names_what_would_go() {
        let mut doc = MapDoc::new_grid("m", 4, 3);
        doc.toggle(PlaceList::TestStarts, Place::Cell(1, 3));
        assert_eq!(doc.cut_off(4, 3), Vec::<String>::new());
        assert_eq!(
            doc.cut_off(3, 2),
            ["the goal at (2, 3)", "a test start at (1, 3)"]
        );
        assert!(doc.resize(6, 5));
        assert_eq!(doc.grid_size(), (5, 6));
        assert_eq!(doc.cell(2, 3), Some(GOAL));
        assert_eq!(doc.count_cells(FREE), 6 * 5 - 2);
        assert!(!doc.resize(6, 5), "the same size changes nothing");
        doc.set_cell(4, 5, '~');
        assert_eq!(doc.count_cells('~'), 1);
        assert!(doc.resize(4, 3));
        assert_eq!(doc.count_cells('~'), 0);
        assert_eq!(doc.grid_size(), (3, 4));
    }
}
