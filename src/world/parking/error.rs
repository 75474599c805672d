//! Why a parking world cannot be built: one error type whose messages a map author can act on.

use super::Pose;

/// Why a parking world cannot be built; every message is a sentence a map author can act on.
#[derive(Debug, thiserror::Error)]
pub enum ParkingError {
    /// The raster has no pixels at all.
    #[error(
        "the raster is empty ({width} x {height} pixels); it needs at least one row and one column"
    )]
    EmptyRaster {
        /// Width as given.
        width: usize,
        /// Height as given.
        height: usize,
    },
    /// The raster's byte count does not match its stated width and height.
    #[error("the raster holds {got} pixels, but a {width} x {height} raster needs {expected}")]
    RasterSize {
        /// Width as given.
        width: usize,
        /// Height as given.
        height: usize,
        /// `width * height` (saturated).
        expected: usize,
        /// Pixels actually given.
        got: usize,
    },
    /// A raster pixel is not one of the four known codes.
    #[error("the raster pixel at x {x}, y {y} is {found:?}, but a pixel must be '.' (asphalt), 'y' (yellow paint), '#' (white line or wall) or 'C' (parked car)")]
    BadPixel {
        /// Column of the pixel.
        x: usize,
        /// Row of the pixel.
        y: usize,
        /// The character found (bytes above 127 are shown as their Latin-1 character).
        found: char,
    },
    /// The car's size is not positive.
    #[error("the car must be at least 1 px long and 1 px wide, but it is {length} x {width}")]
    BadCar {
        /// Length as given.
        length: i32,
        /// Width as given.
        width: i32,
    },
    /// The move step is not positive.
    #[error("the step must be at least 1 px, but it is {step}")]
    BadStep {
        /// Step as given.
        step: i32,
    },
    /// The success tolerance is negative.
    #[error("the tolerance must be at least 0 px, but it is {tolerance}")]
    BadTolerance {
        /// Tolerance as given.
        tolerance: i32,
    },
    /// The start pose is not a valid, collision-free place for the car.
    #[error("the start pose (x {}, y {}, heading {}) {reason}", pose.x, pose.y, pose.heading)]
    BadStart {
        /// The start pose.
        pose: Pose,
        /// What is wrong with it (from [`ParkingLayout::collision_reason`](super::ParkingLayout::collision_reason)).
        reason: String,
    },
    /// The target pose is not a valid, collision-free place for the car.
    #[error("the target pose (x {}, y {}, heading {}) {reason}", pose.x, pose.y, pose.heading)]
    BadTarget {
        /// The target pose.
        pose: Pose,
        /// What is wrong with it (from [`ParkingLayout::collision_reason`](super::ParkingLayout::collision_reason)).
        reason: String,
    },
    /// No pose reachable from the start satisfies the success rule.
    #[error("none of the {reachable} poses reachable from the start satisfies the success rule (heading {} and the eight corner coordinates within {tolerance} px in total of the target's at x {}, y {})", target.heading, target.x, target.y)]
    NoGoal {
        /// Number of reachable poses.
        reachable: usize,
        /// The target pose.
        target: Pose,
        /// The success tolerance.
        tolerance: i32,
    },
}
