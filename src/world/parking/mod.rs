//! The parking lot: a car rectangle on a raster, 2-px moves and 90-degree turns (reference dynamics).
//!
//! The rules are those of the reference environment of Pan et al. (AAMAS 2018), as written down in
//! the project's reference notes: the car is an axis-aligned rectangle given by four labelled corner
//! pixels and a heading `h` in `0..4` (angle `h * 90` degrees, `h = 0` faces +x, y grows downward).
//! Forward and back move every corner by `step` pixels along the heading; a turn rotates the corners
//! by 90 degrees about a rounded centre. A move that leaves the frame or covers a `#` (white line or
//! wall) or `C` (parked car) pixel is refused and the car stays. `y` (yellow paint) and `.` do not
//! block. [`build`] enumerates every pose reachable from the start into a tabular [`Mdp`].
//!
//! Action mapping (`ACTION_NAMES`): 0 stay, 1 forward, 2 back, 3 "turn cw" = the reference's
//! "turn left" (+90 degrees, `h + 1`), 4 "turn ccw" = the reference's "turn right" (-90 degrees,
//! `h - 1`). With y pointing down, +90 degrees is clockwise on screen, hence the names.

use super::{Mdp, StateId, N_ACTIONS};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

mod error;
pub use error::ParkingError;

/// Names of the parking actions, indexed by action.
///
/// Action 3 ("turn cw") is the reference's "turn left" (+90 degrees, heading `h + 1`) and action 4
/// ("turn ccw") its "turn right" (-90 degrees, heading `h - 1`): with y growing downward a +90 degree
/// rotation is clockwise on screen.
pub const ACTION_NAMES: [&str; 5] = ["stay", "forward", "back", "turn cw", "turn ccw"];

/// Action index: stay where the car is.
pub const STAY: usize = 0;
/// Action index: move `step` px along the heading.
pub const FORWARD: usize = 1;
/// Action index: move `step` px against the heading.
pub const BACK: usize = 2;
/// Action index: rotate +90 degrees (heading + 1; clockwise on screen; the reference's "turn left").
pub const TURN_CW: usize = 3;
/// Action index: rotate -90 degrees (heading - 1; counter-clockwise on screen; the reference's "turn right").
pub const TURN_CCW: usize = 4;

/// Number of distinct headings (quarter turns).
pub const N_HEADINGS: u8 = 4;

/// A car pose: the top-left pixel of the car's bounding rectangle and its heading (h * 90 degrees, 0 faces +x).
///
/// Map files write it as `(x: 30, y: 30, heading: 0)`; unknown fields are refused there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Leftmost pixel column of the car.
    pub x: i32,
    /// Topmost pixel row of the car.
    pub y: i32,
    /// Heading in quarter turns, 0..4.
    pub heading: u8,
}

impl Pose {
    /// A pose from its top-left pixel and heading.
    pub fn new(x: i32, y: i32, heading: u8) -> Self {
        Pose { x, y, heading }
    }

    /// The order of state ids: by heading, then row, then column (the derived `Ord` is x, y, heading).
    pub fn state_order_key(&self) -> (u8, i32, i32) {
        (self.heading, self.y, self.x)
    }
}

/// The car's size: `length` along its heading (x at heading 0) and `width` across it, in pixels.
///
/// Map files write it as `(length: 80, width: 50)`; the serde name stays `CarFile`, the name
/// map files may give it (`car: CarFile(..)`) and that their error messages have always shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "CarFile")]
pub struct CarSpec {
    /// Length along the heading, in pixels (80 in the reference).
    pub length: i32,
    /// Width across the heading, in pixels (50 in the reference).
    pub width: i32,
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
    /// Pixels moved by one forward or back action.
    pub step: i32,
    /// Summed-area table of blocking pixels, `(width + 1) * (height + 1)`, so a rectangle test is O(1).
    blocked_sum: Vec<u64>,
}

/// Unit direction of each heading (y grows downward): `round(cos a), round(sin a)` for `a = h * 90` degrees.
const DIRECTION: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// Whether a raster byte blocks the car.
fn is_blocking(b: u8) -> bool {
    b == b'#' || b == b'C'
}

/// What a blocking raster byte is, for messages.
fn pixel_name(b: u8) -> &'static str {
    match b {
        b'#' => "a white line or wall ('#')",
        b'C' => "a parked car ('C')",
        b'y' => "yellow paint ('y')",
        _ => "asphalt ('.')",
    }
}

/// `round(sum / 4)` with ties to even, as numpy's `round` on the corners' mean.
fn round_quarter_half_even(sum: i64) -> i64 {
    let q = sum.div_euclid(4);
    match sum.rem_euclid(4) {
        0 | 1 => q,
        3 => q + 1,
        _ => {
            if q % 2 == 0 {
                q
            } else {
                q + 1
            }
        }
    }
}

/// Saturating conversion to `i32` (coordinates far outside any frame stay far outside).
fn sat_i32(v: i64) -> i32 {
    v.clamp(i32::MIN as i64, i32::MAX as i64) as i32
}

impl ParkingLayout {
    /// The lot's geometry without any states yet: validates the raster, the car, the step and the target.
    ///
    /// [`build`] takes the result and enumerates the reachable poses into `poses` and `index`.
    pub fn new(
        raster: Vec<u8>,
        width: usize,
        height: usize,
        car: CarSpec,
        step: i32,
        target: Pose,
        tolerance: i32,
    ) -> Result<Self, ParkingError> {
        if width == 0 || height == 0 {
            return Err(ParkingError::EmptyRaster { width, height });
        }
        let expected = width.saturating_mul(height);
        if raster.len() != expected {
            return Err(ParkingError::RasterSize {
                width,
                height,
                expected,
                got: raster.len(),
            });
        }
        if let Some(i) = raster
            .iter()
            .position(|b| !matches!(b, b'.' | b'y' | b'#' | b'C'))
        {
            return Err(ParkingError::BadPixel {
                x: i % width,
                y: i / width,
                found: raster[i] as char,
            });
        }
        if car.length < 1 || car.width < 1 {
            return Err(ParkingError::BadCar {
                length: car.length,
                width: car.width,
            });
        }
        if step < 1 {
            return Err(ParkingError::BadStep { step });
        }
        if tolerance < 0 {
            return Err(ParkingError::BadTolerance { tolerance });
        }
        let stride = width + 1;
        let mut blocked_sum = vec![0u64; stride * (height + 1)];
        for y in 0..height {
            let mut row = 0u64;
            for x in 0..width {
                row += u64::from(is_blocking(raster[y * width + x]));
                blocked_sum[(y + 1) * stride + x + 1] = blocked_sum[y * stride + x + 1] + row;
            }
        }
        let layout = ParkingLayout {
            width,
            height,
            raster,
            car_length: car.length,
            car_width: car.width,
            poses: Vec::new(),
            index: HashMap::new(),
            target,
            tolerance,
            step,
            blocked_sum,
        };
        if let Some(reason) = layout.collision_reason(target) {
            return Err(ParkingError::BadTarget {
                pose: target,
                reason,
            });
        }
        Ok(layout)
    }

    /// The car's size as a [`CarSpec`].
    pub fn car(&self) -> CarSpec {
        CarSpec {
            length: self.car_length,
            width: self.car_width,
        }
    }

    /// Number of reachable states (poses).
    pub fn n_states(&self) -> usize {
        self.poses.len()
    }

    /// The raster byte at `(x, y)`, or `None` outside the frame.
    pub fn pixel(&self, x: i32, y: i32) -> Option<u8> {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return None;
        }
        self.raster
            .get(y as usize * self.width + x as usize)
            .copied()
    }

    /// Size `(dx, dy)` of the car's bounding rectangle at `heading`: length along x at headings 0 and 2.
    pub fn extent(&self, heading: u8) -> (i32, i32) {
        if heading.is_multiple_of(2) {
            (self.car_length, self.car_width)
        } else {
            (self.car_width, self.car_length)
        }
    }

    /// The four labelled corners in `i64`, so no pose can overflow.
    fn corners_wide(&self, pose: Pose) -> [(i64, i64); 4] {
        let (dx, dy) = self.extent(pose.heading);
        let (x0, y0) = (i64::from(pose.x), i64::from(pose.y));
        let (x1, y1) = (x0 + i64::from(dx) - 1, y0 + i64::from(dy) - 1);
        // Corner k at heading 0 is the rear-left, front-left, rear-right, front-right pixel
        // ((x0,y0), (x1,y0), (x0,y1), (x1,y1)); each quarter turn carries the labels along.
        match pose.heading % N_HEADINGS {
            0 => [(x0, y0), (x1, y0), (x0, y1), (x1, y1)],
            1 => [(x1, y0), (x1, y1), (x0, y0), (x0, y1)],
            2 => [(x1, y1), (x0, y1), (x1, y0), (x0, y0)],
            _ => [(x0, y1), (x0, y0), (x1, y1), (x1, y0)],
        }
    }

    /// The car's four corner pixels in the reference's order `[c1, c2, c3, c4]`.
    ///
    /// At heading 0 they are `(x, y)`, `(x + length - 1, y)`, `(x, y + width - 1)`,
    /// `(x + length - 1, y + width - 1)` (the reference's start `[30, 109, 30, 109]`, `[30, 30, 79, 79]`);
    /// the labels rotate with the car, so at a given heading the labelling is fixed. A heading
    /// outside `0..4` is read modulo 4 here (such a pose always [`collides`](Self::collides)).
    /// Coordinates saturate at the `i32` range.
    pub fn corners(&self, pose: Pose) -> [(i32, i32); 4] {
        self.corners_wide(pose)
            .map(|(x, y)| (sat_i32(x), sat_i32(y)))
    }

    /// The geometric centre of the car (the mean of its corners), e.g. for drawing or reward features.
    pub fn center(&self, pose: Pose) -> (f32, f32) {
        let (dx, dy) = self.extent(pose.heading);
        (
            (f64::from(pose.x) + f64::from(dx - 1) / 2.0) as f32,
            (f64::from(pose.y) + f64::from(dy - 1) / 2.0) as f32,
        )
    }

    /// The pixel a turn rotates about: the corners' mean x and mean y, each rounded half to even.
    pub fn pivot(&self, pose: Pose) -> (i32, i32) {
        let (px, py) = self.pivot_wide(pose);
        (sat_i32(px), sat_i32(py))
    }

    fn pivot_wide(&self, pose: Pose) -> (i64, i64) {
        let c = self.corners_wide(pose);
        (
            round_quarter_half_even(c.iter().map(|p| p.0).sum()),
            round_quarter_half_even(c.iter().map(|p| p.1).sum()),
        )
    }

    /// Whether the bounding rectangle `[x0, x1] x [y0, y1]` (inside the frame) holds a blocking pixel.
    fn rect_blocked(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> bool {
        let s = self.width + 1;
        let at = |x: usize, y: usize| self.blocked_sum[y * s + x];
        at(x1 + 1, y1 + 1) + at(x0, y0) > at(x0, y1 + 1) + at(x1 + 1, y0)
    }

    /// The pose's rectangle as in-frame pixel bounds, or `None` if any corner is outside the frame.
    fn in_frame(&self, pose: Pose) -> Option<(usize, usize, usize, usize)> {
        if pose.heading >= N_HEADINGS {
            return None;
        }
        let (dx, dy) = self.extent(pose.heading);
        let (x0, y0) = (i64::from(pose.x), i64::from(pose.y));
        let (x1, y1) = (x0 + i64::from(dx) - 1, y0 + i64::from(dy) - 1);
        let inside = x0 >= 0 && y0 >= 0 && x1 < self.width as i64 && y1 < self.height as i64;
        inside.then_some((x0 as usize, y0 as usize, x1 as usize, y1 as usize))
    }

    /// Whether the car cannot be at `pose`: a corner outside the frame, a `#` or `C` pixel under
    /// the rectangle, or a heading outside `0..4`. O(1) thanks to the summed-area table.
    pub fn collides(&self, pose: Pose) -> bool {
        match self.in_frame(pose) {
            None => true,
            Some((x0, y0, x1, y1)) => self.rect_blocked(x0, y0, x1, y1),
        }
    }

    /// Why the car cannot be at `pose`, as the end of a sentence (e.g. "covers a parked car ('C') at
    /// x 120, y 40"), or `None` if the pose is collision-free. The pixel named is the first blocking
    /// one in reading order (top row first, left to right).
    pub fn collision_reason(&self, pose: Pose) -> Option<String> {
        if pose.heading >= N_HEADINGS {
            return Some(format!(
                "has heading {}, but a heading is 0, 1, 2 or 3 quarter turns",
                pose.heading
            ));
        }
        let Some((x0, y0, x1, y1)) = self.in_frame(pose) else {
            let (fw, fh) = (self.width as i64, self.height as i64);
            let outside = self
                .corners_wide(pose)
                .into_iter()
                .find(|&(x, y)| x < 0 || y < 0 || x >= fw || y >= fh)
                .unwrap_or((i64::from(pose.x), i64::from(pose.y)));
            return Some(format!(
                "leaves the {}x{} frame: its corner at x {}, y {} is outside (x must stay in 0 to {} and y in 0 to {})",
                self.width,
                self.height,
                outside.0,
                outside.1,
                self.width - 1,
                self.height - 1
            ));
        };
        if !self.rect_blocked(x0, y0, x1, y1) {
            return None;
        }
        for y in y0..=y1 {
            for x in x0..=x1 {
                let b = self.raster[y * self.width + x];
                if is_blocking(b) {
                    return Some(format!("covers {} at x {x}, y {y}", pixel_name(b)));
                }
            }
        }
        None
    }

    /// The pose reached by `action` from `pose`, or `None` if the move is refused (it would leave the
    /// frame or cover a blocking pixel) or `action` is not 0..5. `STAY` always gives `Some(pose)`.
    pub fn moved(&self, pose: Pose, action: usize) -> Option<Pose> {
        if pose.heading >= N_HEADINGS {
            return None;
        }
        let next = match action {
            STAY => return Some(pose),
            FORWARD | BACK => {
                let (ux, uy) = DIRECTION[pose.heading as usize];
                let sign = if action == FORWARD { 1 } else { -1 };
                let step = i64::from(self.step) * sign;
                Pose {
                    x: i32::try_from(i64::from(pose.x) + ux * step).ok()?,
                    y: i32::try_from(i64::from(pose.y) + uy * step).ok()?,
                    heading: pose.heading,
                }
            }
            TURN_CW | TURN_CCW => {
                let (px, py) = self.pivot_wide(pose);
                // +90 degrees maps (dx, dy) to (-dy, dx) about the pivot, -90 degrees to (dy, -dx).
                // The pivot is an integer pixel, so the rotated corners are exact integers and
                // the reference's half-to-even rounding of each corner leaves them unchanged.
                let rotated = self.corners_wide(pose).map(|(x, y)| {
                    if action == TURN_CW {
                        (px - (y - py), py + (x - px))
                    } else {
                        (px + (y - py), py - (x - px))
                    }
                });
                let heading = if action == TURN_CW {
                    (pose.heading + 1) % N_HEADINGS
                } else {
                    (pose.heading + N_HEADINGS - 1) % N_HEADINGS
                };
                let min_x = rotated.iter().map(|c| c.0).min()?;
                let min_y = rotated.iter().map(|c| c.1).min()?;
                Pose {
                    x: i32::try_from(min_x).ok()?,
                    y: i32::try_from(min_y).ok()?,
                    heading,
                }
            }
            _ => return None,
        };
        (!self.collides(next)).then_some(next)
    }

    /// The pose after `action` under the reference rules: a refused move leaves the car where it is.
    pub fn step_pose(&self, pose: Pose, action: usize) -> Pose {
        self.moved(pose, action).unwrap_or(pose)
    }

    /// Sum of the absolute differences of the eight corner coordinates of two poses (labels matched).
    pub fn corner_distance(&self, a: Pose, b: Pose) -> i64 {
        self.corners_wide(a)
            .iter()
            .zip(self.corners_wide(b).iter())
            .map(|(p, q)| (p.0 - q.0).abs() + (p.1 - q.1).abs())
            .sum()
    }

    /// The reference success rule: same heading as the target and the eight corner coordinates within
    /// `tolerance` px of the target's in total.
    pub fn is_success(&self, pose: Pose) -> bool {
        pose.heading == self.target.heading
            && self.corner_distance(pose, self.target) <= i64::from(self.tolerance)
    }

    /// The state id of a reachable pose, `None` if the pose is not a state.
    pub fn state_of(&self, pose: Pose) -> Option<StateId> {
        self.index.get(&pose).copied()
    }

    /// The pose of state `s`, `None` if there is no such state.
    pub fn pose_of(&self, s: StateId) -> Option<Pose> {
        self.poses.get(s as usize).copied()
    }

    /// The state id of `pose`, or a sentence end saying why it is not a state (for validating a map's
    /// subgoal, test and train poses): the collision reason, or that it is unreachable, naming the
    /// nearest reachable pose with the same heading.
    pub fn locate(&self, pose: Pose) -> Result<StateId, String> {
        if let Some(s) = self.state_of(pose) {
            return Ok(s);
        }
        if let Some(reason) = self.collision_reason(pose) {
            return Err(reason);
        }
        let nearest = self
            .poses
            .iter()
            .filter(|p| p.heading == pose.heading)
            .min_by_key(|p| {
                (i64::from(p.x) - i64::from(pose.x)).abs()
                    + (i64::from(p.y) - i64::from(pose.y)).abs()
            });
        Err(match nearest {
            Some(p) => format!(
                "is free but not reachable from the start (moves are {} px and turns shift the car); the nearest reachable pose with heading {} is x {}, y {}",
                self.step, pose.heading, p.x, p.y
            ),
            None => format!(
                "is free but not reachable from the start; no reachable pose has heading {}",
                pose.heading
            ),
        })
    }
}

/// Build the parking MDP on `layout` (from [`ParkingLayout::new`], which checks the raster, car,
/// step and target): every pose reachable from `start` by breadth-first search is a state.
///
/// State ids follow the order of (heading, y, x); `next[s * 5 + a]` applies the reference dynamics
/// (a refused move stays); the goal set is every reachable pose satisfying
/// [`ParkingLayout::is_success`]. The returned layout is `layout` with `poses` and `index` filled.
pub fn build(mut layout: ParkingLayout, start: Pose) -> Result<(Mdp, ParkingLayout), ParkingError> {
    let (width, height) = (layout.width, layout.height);
    let (target, tolerance) = (layout.target, layout.tolerance);
    if let Some(reason) = layout.collision_reason(start) {
        return Err(ParkingError::BadStart {
            pose: start,
            reason,
        });
    }

    // Breadth-first search over poses, remembering each pose's successors by discovery number.
    // Every free pose lies inside the frame, so a dense (heading, y, x) table replaces hashing.
    const NONE: u32 = u32::MAX;
    let slot_of = |p: Pose| (usize::from(p.heading) * height + p.y as usize) * width + p.x as usize;
    let mut found = vec![NONE; usize::from(N_HEADINGS) * width * height];
    let mut order: Vec<Pose> = vec![start];
    let mut succ: Vec<[u32; N_ACTIONS]> = Vec::new();
    found[slot_of(start)] = 0;
    let mut head = 0;
    while let Some(&pose) = order.get(head) {
        head += 1;
        let mut row = [0u32; N_ACTIONS];
        for (a, slot) in row.iter_mut().enumerate() {
            let next = layout.step_pose(pose, a);
            let k = slot_of(next);
            if found[k] == NONE {
                found[k] = order.len() as u32;
                order.push(next);
            }
            *slot = found[k];
        }
        succ.push(row);
    }

    // Renumber in (heading, y, x) order.
    let mut sorted: Vec<u32> = (0..order.len() as u32).collect();
    sorted.sort_by_key(|&i| order[i as usize].state_order_key());
    let mut id_of = vec![0 as StateId; order.len()];
    for (id, &i) in sorted.iter().enumerate() {
        id_of[i as usize] = id as StateId;
    }
    let poses: Vec<Pose> = sorted.iter().map(|&i| order[i as usize]).collect();
    let mut next = vec![0 as StateId; poses.len() * N_ACTIONS];
    for (i, row) in succ.iter().enumerate() {
        let s = id_of[i] as usize;
        for (a, &t) in row.iter().enumerate() {
            next[s * N_ACTIONS + a] = id_of[t as usize];
        }
    }
    let goals: Vec<StateId> = poses
        .iter()
        .enumerate()
        .filter(|(_, p)| layout.is_success(**p))
        .map(|(s, _)| s as StateId)
        .collect();
    if goals.is_empty() {
        return Err(ParkingError::NoGoal {
            reachable: poses.len(),
            target,
            tolerance,
        });
    }
    layout.index = poses
        .iter()
        .enumerate()
        .map(|(s, &p)| (p, s as StateId))
        .collect();
    layout.poses = poses;
    let start_id = id_of[0];
    Ok((Mdp::new(next, start_id, goals), layout))
}
