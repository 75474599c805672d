//! The serde image of a map file: what the RON text says, before any checking.

use crate::world::parking::{CarSpec, Pose};
use serde::{Deserialize, Serialize};

/// The only map format version this build reads.
pub const FORMAT_VERSION: i64 = 1;

/// A map file as written: the serde image of the RON text, before validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// Format version; must be [`FORMAT_VERSION`].
    pub version: i64,
    /// Short name (e.g. `grid12`).
    pub name: String,
    /// One sentence about the map.
    #[serde(default)]
    pub description: String,
    /// The environment itself.
    pub world: WorldSpec,
    /// Critical subgoals, in the order a path from the start meets them.
    #[serde(default)]
    pub subgoals: Vec<Place>,
    /// Start places of the test tasks (non-empty, disjoint from the training starts).
    pub test_starts: Vec<Place>,
    /// Start places for demonstrations; the map's start is always the first one,
    /// whether or not it is listed.
    #[serde(default)]
    pub train_starts: Vec<Place>,
    /// Optional per-map overrides of the teaching and training defaults.
    #[serde(default)]
    pub settings: Settings,
}

/// Per-map overrides of the defaults (`settings: (step_thr: Some(10), gamma: Some(0.99))`);
/// the command line overrides these in turn.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Extra steps beyond `step_min` before the agent struggles.
    pub step_thr: Option<u32>,
    /// Extra cost beyond the optimal cost before a subtask attempt struggles (default 3).
    pub cost_thr: Option<f64>,
    /// How near a subgoal counts as reaching it: on grids a radius in cells (default 0, the cell
    /// itself); on the parking lot the summed corner distance in px (default: the success
    /// tolerance, as for the goal).
    pub subgoal_tolerance: Option<u32>,
    /// Discount factor of the planner.
    pub gamma: Option<f64>,
    /// Adam learning rate.
    pub lr: Option<f64>,
    /// Training iterations per round.
    pub iters: Option<usize>,
    /// IRLFF's initial lambda.
    pub lambda: Option<f64>,
    /// IRLFF's lambda annealing factor.
    pub alpha_lambda: Option<f64>,
    /// IRLFF's lambda floor.
    pub lambda_min: Option<f64>,
}

/// The environment of a map file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum WorldSpec {
    /// A grid world: one string per row, legend `#` wall, `.` free, `S` start, `G` goal, plus
    /// the map's terrain classes.
    Grid {
        /// The rows, top to bottom.
        cells: Vec<String>,
        /// Terrain classes (`terrain: [(char: 'm', name: "mud", cost: 4.0)]`): a cell drawn with
        /// a class's character costs its `cost` to enter. `.`, `S` and `G` are always plain,
        /// cost 1, and no class may use them or `#`. Empty on the unit-cost maps.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        terrain: Vec<TerrainSpec>,
    },
    /// The parking lot: a raster and a car that drives on it.
    Parking(ParkingSpec),
    /// A deterministic MDP given as its table, with no layout: `next[state]` lists the state
    /// each action leads to, as many actions in every row as in the first (write the state
    /// itself for an action that does nothing). Places are written `State(id)`.
    Table(TableSpec),
}

/// A table world as a map file writes it:
/// `Table(next: [[0, 1, 0, 0, 0], [1, 2, 0, 1, 1], [2, 2, 2, 2, 2]], start: 0, goals: [2])`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// One row per state, one next state per action (as many in each row as in the first).
    pub next: Vec<Vec<i64>>,
    /// The cost of entering each state (one per state; 1 everywhere when left out).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cost: Vec<f64>,
    /// A label per state for `info` and messages (`s0`, `s1`, ... when left out).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub labels: Vec<String>,
    /// The start state.
    pub start: i64,
    /// The goal states (absorbing; at least one).
    pub goals: Vec<i64>,
}

/// One terrain class as a map file writes it: `(char: 'm', name: "mud", cost: 4.0)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainSpec {
    /// The cell character that draws the class.
    pub char: char,
    /// Its name, shown by `info` and the legend.
    pub name: String,
    /// The cost of entering one of its cells; optional in the syntax so that a missing cost is
    /// refused at the class with a sentence rather than a parse error.
    #[serde(default, deserialize_with = "plain_some")]
    pub cost: Option<f64>,
}

/// A number written plainly (`cost: 4.0`, not `Some(4.0)`), read as `Some`.
fn plain_some<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    f64::deserialize(d).map(Some)
}

/// The parking lot of a map file, written `Parking(car: .., step: .., ..)` (the newtype is
/// unwrapped, see `ron_options`; the serde name `Parking` keeps error messages as they were).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Parking")]
pub struct ParkingSpec {
    /// The car's size.
    pub car: CarSpec,
    /// Pixels moved by one forward or back action.
    pub step: i32,
    /// The car's start pose.
    pub start: Pose,
    /// The target pose (the empty bay).
    pub target: Pose,
    /// Success tolerance: summed absolute corner differences to the target.
    pub tolerance: i32,
    /// The raster rows, top to bottom (y grows downward); legend `.` `y` `#` `C`.
    pub raster: Vec<String>,
}

/// A place of the teaching protocol: a grid cell `Cell(row, col)` (0-based) or a car pose
/// `Pose(x: .., y: .., heading: ..)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Place {
    /// A grid cell, `(row, col)`, 0-based.
    Cell(u32, u32),
    /// A car pose, written `Pose(x: .., y: .., heading: ..)` (the newtype is unwrapped, see
    /// `ron_options`).
    Pose(Pose),
    /// A state of a table world, by its index.
    State(u32),
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Place::Cell(r, c) => write!(f, "Cell({r}, {c})"),
            Place::Pose(Pose { x, y, heading }) => {
                write!(f, "Pose(x: {x}, y: {y}, heading: {heading})")
            }
            Place::State(s) => write!(f, "State({s})"),
        }
    }
}

impl Place {
    /// The place as teach's screens write it, `(1, 2)` or `(x 30, y 30, h 0)`, as
    /// `World::state_label` does (`Display` writes the map file's syntax, `Cell(1, 2)`).
    pub fn label(&self) -> String {
        match *self {
            Place::Cell(r, c) => format!("({r}, {c})"),
            Place::Pose(Pose { x, y, heading }) => format!("(x {x}, y {y}, h {heading})"),
            Place::State(s) => format!("state {s}"),
        }
    }
}

/// A pose as a map file writes it, for messages.
pub(super) fn pose_label(p: Pose) -> String {
    Place::Pose(p).to_string()
}

/// The RON options a map file is read with: `Place::Pose` and `WorldSpec::Parking` are
/// newtypes written without their extra parentheses, as the format has always written them.
pub(super) fn ron_options() -> ron::Options {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse<T: serde::de::DeserializeOwned>(src: &str) -> Result<T, String> {
        ron_options().from_str(src).map_err(|e| e.code.to_string())
    }

    #[test]
    fn pose_places_are_written_without_newtype_parentheses() {
        assert_eq!(
            parse::<Place>("Pose(x: 1, y: 2, heading: 3)"),
            Ok(Place::Pose(Pose::new(1, 2, 3)))
        );
        assert_eq!(parse::<Place>("Cell(4, 5)"), Ok(Place::Cell(4, 5)));
        let err = parse::<Place>("Pose(x: 1, y: 2, heading: 3, z: 4)").unwrap_err();
        assert!(
            err.contains("Unexpected field named `z` in `Pose`"),
            "{err}"
        );
    }

    #[test]
    fn parking_spec_keeps_its_written_form_and_names() {
        let src = "Parking(car: (length: 2, width: 1), step: 1, start: (x: 0, y: 0, heading: 0), \
                   target: (x: 1, y: 0, heading: 2), tolerance: 3, raster: [\"...\"])";
        let Ok(WorldSpec::Parking(spec)) = parse::<WorldSpec>(src) else {
            panic!("parking spec did not parse: {:?}", parse::<WorldSpec>(src));
        };
        assert_eq!(
            spec.car,
            CarSpec {
                length: 2,
                width: 1
            }
        );
        assert_eq!(spec.target, Pose::new(1, 0, 2));
        assert_eq!((spec.step, spec.tolerance), (1, 3));
        let extra = parse::<WorldSpec>(&src.replace("step: 1,", "step: 1, steps: 2,")).unwrap_err();
        assert!(extra.contains("`steps` in `Parking`"), "{extra}");
        let car = parse::<WorldSpec>(&src.replace("width: 1)", "width: 1, h: 2)")).unwrap_err();
        assert!(car.contains("`h` in `CarFile`"), "{car}");
    }
}
