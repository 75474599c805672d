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
