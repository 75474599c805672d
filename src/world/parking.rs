//! The parking lot: a car rectangle on a raster, 2-px moves and 90-degree turns (reference dynamics).

use super::StateId;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Names of the parking actions, indexed by action.
pub const ACTION_NAMES: [&str; 5] = ["stay", "forward", "back", "turn cw", "turn ccw"];

/// A car pose: the top-left pixel of the car's bounding rectangle and its heading (h * 90 degrees, 0 faces +x).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Pose {
    /// Leftmost pixel column of the car.
    pub x: i32,
    /// Topmost pixel row of the car.
    pub y: i32,
    /// Heading in quarter turns, 0..4.
    pub heading: u8,
}

/// The geometry of the parking lot.
#[derive(Debug, Clone)]
pub struct ParkingLayout {
    /// Raster width in pixels.
    pub width: usize,
    /// Raster height in pixels.
    pub height: usize,
    /// Row-major raster of `.`, `y`, `#`, `C` bytes.
    pub raster: Vec<u8>,
    /// Car length along its heading, in pixels.
    pub car_length: i32,
    /// Car width across its heading, in pixels.
    pub car_width: i32,
    /// Pose of each state.
    pub poses: Vec<Pose>,
    /// State id of each reachable pose.
    pub index: HashMap<Pose, StateId>,
    /// The target pose (the empty bay).
    pub target: Pose,
    /// Success tolerance on the summed corner differences.
    pub tolerance: i32,
}

// ---- Placeholder API (added by the map-file work; replaced by the real dynamics at merge) ----

/// The car's size in pixels: `length` along its heading, `width` across it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CarSpec {
    /// Length along the heading, in pixels.
    pub length: i32,
    /// Width across the heading, in pixels.
    pub width: i32,
}

/// Why the parking lot could not be built (placeholder).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ParkingError(pub String);

/// Build the parking MDP from a raster (placeholder: always fails until the real dynamics land).
#[allow(clippy::too_many_arguments)]
pub fn build(
    raster: Vec<u8>,
    width: usize,
    height: usize,
    car: CarSpec,
    step: i32,
    start: Pose,
    target: Pose,
    tolerance: i32,
) -> Result<(super::Mdp, ParkingLayout), ParkingError> {
    let _ = (raster, width, height, car, step, start, target, tolerance);
    Err(ParkingError("parking not implemented yet".to_string()))
}

impl ParkingLayout {
    /// Why `pose` is not a legal car pose, or `None` if it is (placeholder: always `None`).
    pub fn collision_reason(&self, pose: Pose) -> Option<String> {
        let _ = pose;
        None
    }

    /// The state of a reachable pose.
    pub fn state_of(&self, pose: Pose) -> Option<StateId> {
        self.index.get(&pose).copied()
    }
}
