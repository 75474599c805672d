//! The input planes of both reward nets: grid walls and goals, parking rasters pooled to a grid,
//! car footprints and coordinates, built in one place so the two nets cannot disagree.

use crate::world::grid::GridLayout;
use crate::world::{Geometry, ParkingLayout, Pose, StateId, World};

/// The static planes of a grid map, row-major `rows * cols`: 1 where true, else 0.
pub struct GridPlanes {
    /// Walls.
    pub wall: Vec<f32>,
    /// Goal cells.
    pub goal: Vec<f32>,
    /// One plane per terrain class of the map, in its order (none on a plain map, so the
    /// plain maps' nets are unchanged): 1 on that class's cells. The class is visible to the
    /// nets; its cost is not.
    pub terrain: Vec<Vec<f32>>,
}

/// The wall, goal and terrain planes of grid `g` whose goal states are `goals`.
pub fn grid_planes(g: &GridLayout, goals: &[StateId]) -> GridPlanes {
    let wall = g.walls.iter().map(|&w| if w { 1.0 } else { 0.0 }).collect();
    let mut goal = vec![0f32; g.rows * g.cols];
    for &s in goals {
        let (r, c) = g.cell_of(s);
        goal[r as usize * g.cols + c as usize] = 1.0;
    }
    let mut terrain = vec![vec![0f32; g.rows * g.cols]; g.terrains.len()];
    for (s, k) in g.terrain.iter().enumerate() {
        if let Some(plane) = k.and_then(|k| terrain.get_mut(usize::from(k))) {
            let (r, c) = g.cells[s];
            plane[r as usize * g.cols + c as usize] = 1.0;
        }
    }
    GridPlanes {
        wall,
        goal,
        terrain,
    }
}

/// Position `i` of `n` mapped to [-1, 1] (0 when there is one position).
pub fn coord(i: usize, n: usize) -> f32 {
    if n <= 1 {
        0.0
    } else {
        2.0 * i as f32 / (n - 1) as f32 - 1.0
    }
}

/// The static planes of the parking lot pooled to `g x g` cells.
pub struct ParkingPlanes {
    /// Fraction of each cell covered by `#` or `C`.
    pub blocked: Vec<f32>,
    /// Fraction of each cell covered by yellow paint.
    pub paint: Vec<f32>,
    /// Fraction of each cell covered by the target pose's footprint.
    pub target: Vec<f32>,
}

/// Pool the parking raster to `g x g` cells.
pub fn parking_planes(p: &ParkingLayout, g: usize) -> ParkingPlanes {
    let mut blocked = vec![0f32; g * g];
    let mut paint = vec![0f32; g * g];
    let per_cell = cell_area(p, g);
    for y in 0..p.height {
        for x in 0..p.width {
            let i = cell_index(p, g, x, y);
            match p.raster[y * p.width + x] {
                b'#' | b'C' => blocked[i] += per_cell,
                b'y' => paint[i] += per_cell,
                _ => {}
            }
        }
    }
    let target = footprint(p, PixelRect::of(p, p.target), g);
    ParkingPlanes {
        blocked,
        paint,
        target,
    }
}

/// The cell of pixel `(x, y)` on the `g x g` pooled grid.
pub(crate) fn cell_index(p: &ParkingLayout, g: usize, x: usize, y: usize) -> usize {
    let cx = (x * g / p.width.max(1)).min(g - 1);
    let cy = (y * g / p.height.max(1)).min(g - 1);
    cy * g + cx
}

/// The weight of one pixel in its pooled cell (so a full cell sums to 1).
fn cell_area(p: &ParkingLayout, g: usize) -> f32 {
    (g * g) as f32 / (p.width * p.height).max(1) as f32
}

/// An inclusive rectangle of pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// Leftmost column.
    pub x0: i32,
    /// Topmost row.
    pub y0: i32,
    /// Rightmost column.
    pub x1: i32,
    /// Bottom row.
    pub y1: i32,
}

impl PixelRect {
    /// The car's pixels at `pose` (its size from [`ParkingLayout::extent`]).
    pub fn of(p: &ParkingLayout, pose: Pose) -> Self {
        let (w, h) = p.extent(pose.heading);
        PixelRect {
            x0: pose.x,
            y0: pose.y,
            x1: pose.x + w - 1,
            y1: pose.y + h - 1,
        }
    }
}

/// The car's centre in continuous pixel coordinates, where pixel `i` covers `[i, i + 1)`.
///
/// [`ParkingLayout::center`] counts in pixel indices (pixel `i`'s centre is `i`); the pooled grid
/// is continuous, so the half pixel is meant. The sum is exact in f32 for any lot that fits in
/// memory, so this gives the very values the nets have always read.
pub fn pose_centre(p: &ParkingLayout, pose: Pose) -> (f32, f32) {
    let (cx, cy) = p.center(pose);
    (cx + 0.5, cy + 0.5)
}

/// The pooled coverage of the pixels in `rect` (clipped to the lot).
fn footprint(p: &ParkingLayout, rect: PixelRect, g: usize) -> Vec<f32> {
    let mut out = vec![0f32; g * g];
    let per_cell = cell_area(p, g);
    for y in rect.y0.max(0)..=rect.y1.min(p.height as i32 - 1) {
        for x in rect.x0.max(0)..=rect.x1.min(p.width as i32 - 1) {
            out[cell_index(p, g, x as usize, y as usize)] += per_cell;
        }
    }
    out
}

/// The pooled footprints of a car: all of it, and its front third (so heading 0 and 2 differ).
pub struct CarPlanes {
    /// The whole car.
    pub body: Vec<f32>,
    /// The front third (heading 0 faces +x, 1 +y).
    pub front: Vec<f32>,
}

/// The car's pooled footprint and that of its front third at `pose`.
pub fn car_planes(p: &ParkingLayout, pose: Pose, g: usize) -> CarPlanes {
    let body = PixelRect::of(p, pose);
    let PixelRect { x0, y0, x1, y1 } = body;
    let third = p.car_length / 3;
    let front = match pose.heading % 4 {
        0 => PixelRect {
            x0: x1 - third + 1,
            ..body
        },
        1 => PixelRect {
            y0: y1 - third + 1,
            ..body
        },
        2 => PixelRect {
            x1: x0 + third - 1,
            ..body
        },
        _ => PixelRect {
            y1: y0 + third - 1,
            ..body
        },
    };
    CarPlanes {
        body: footprint(p, body, g),
        front: footprint(p, front, g),
    }
}

/// Side of the pooled parking grid the nets read the lot on.
pub const PARKING_GRID: usize = 64;

/// The feature rows of every state, `n x k`, row-major (the `linear` net's and
/// `class-fcn`'s class head): a constant, the goal and one indicator per terrain class on a
/// grid; a constant, the goal bay and the share of paint and of obstacles under the car's
/// centre on the parking lot.
pub fn feature_rows(world: &World) -> (Vec<f64>, usize) {
    let mdp = &world.mdp;
    match &world.layout {
        Geometry::Grid(g) => {
            let planes = grid_planes(g, &mdp.goals);
            let k = 2 + planes.terrain.len();
            let mut f = vec![0.0; mdp.n_states * k];
            for s in 0..mdp.n_states {
                let row = &mut f[s * k..(s + 1) * k];
                row[0] = 1.0;
                if mdp.is_goal[s] {
                    row[1] = 1.0;
                }
                if let Some(t) = g.terrain[s] {
                    row[2 + usize::from(t)] = 1.0;
                }
            }
            (f, k)
        }
        Geometry::Parking(p) => {
            let planes = parking_planes(p, PARKING_GRID);
            let k = 4;
            let mut f = vec![0.0; mdp.n_states * k];
            for (s, &pose) in p.poses.iter().enumerate() {
                let (cx, cy) = pose_centre(p, pose);
                let (x, y) = (cx.max(0.0) as usize, cy.max(0.0) as usize);
                let i = cell_index(p, PARKING_GRID, x.min(p.width - 1), y.min(p.height - 1));
                let row = &mut f[s * k..(s + 1) * k];
                row[0] = 1.0;
                row[1] = if mdp.is_goal[s] { 1.0 } else { 0.0 };
                row[2] = f64::from(planes.paint[i]);
                row[3] = f64::from(planes.blocked[i]);
            }
            (f, k)
        }
        // A table world has no classes: a constant and the goal.
        Geometry::Table(_) => {
            let k = 2;
            let mut f = vec![0.0; mdp.n_states * k];
            for s in 0..mdp.n_states {
                f[s * k] = 1.0;
                f[s * k + 1] = if mdp.is_goal[s] { 1.0 } else { 0.0 };
            }
            (f, k)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinates_span_minus_one_to_one() {
        assert_eq!(coord(0, 5), -1.0);
        assert_eq!(coord(2, 5), 0.0);
        assert_eq!(coord(4, 5), 1.0);
        assert_eq!(coord(0, 1), 0.0);
    }

    #[test]
    fn one_plane_per_terrain_class_and_none_on_a_plain_grid() {
        use crate::world::grid::{build, build_terrain, Terrain};
        let rows: Vec<Vec<u8>> = ["Sm~", "#mG"]
            .iter()
            .map(|r| r.as_bytes().to_vec())
            .collect();
        let class = |ch, name: &str, cost| Terrain {
            ch,
            name: name.into(),
            cost,
        };
        let terrains = [class('m', "mud", 4.0), class('~', "water", 20.0)];
        let (mdp, g) = build_terrain(&rows, &terrains);
        let p = grid_planes(&g, &mdp.goals);
        assert_eq!(p.terrain.len(), 2);
        assert_eq!(p.terrain[0], vec![0.0, 1.0, 0.0, 0.0, 1.0, 0.0]);
        assert_eq!(p.terrain[1], vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let (mdp, g) = build(&rows);
        assert!(grid_planes(&g, &mdp.goals).terrain.is_empty());
    }

    /// Both nets read the terrain planes: their first convolution takes K more input channels.
    #[test]
    fn the_nets_take_the_terrain_planes_as_inputs() {
        use crate::irl::net::{build_net, sorted_vars, NetKind, NetShape};
        let load = |name: &str| {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("maps")
                .join(name);
            crate::world::map_file::load_world(&path).expect("a bundled map")
        };
        let first_conv_inputs = |kind, world: &crate::world::World| {
            let net = build_net(kind, world, NetShape::default(), 1).expect("net");
            let out = net.forward().expect("forward");
            assert_eq!(out.reward.dims(), &[world.mdp.n_states]);
            sorted_vars(net.varmap())
                .into_iter()
                .find(|(name, v)| name.starts_with("block0") && v.as_tensor().rank() == 4)
                .map(|(_, v)| v.as_tensor().dims()[1])
                .expect("a first convolution")
        };
        let terrain = load("terrain16.ron");
        let plain = load("grid16.ron");
        assert_eq!(first_conv_inputs(NetKind::MapFcn, &plain), 4);
        assert_eq!(first_conv_inputs(NetKind::MapFcn, &terrain), 7);
        assert_eq!(first_conv_inputs(NetKind::StateCnn, &plain), 3);
        assert_eq!(first_conv_inputs(NetKind::StateCnn, &terrain), 6);
    }
}
