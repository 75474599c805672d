//! `state-cnn`: the paper's reward net, fed one image per state.
//!
//! Grid: each state is a `[3, H, W]` image (walls, goal, the agent's cell), as in the paper's
//! figures; three 3x3 conv + BN + ReLU blocks (strides 1, 2, 2 keep the cost down), then FC1
//! (ReLU) and FC2 to a scalar. Parking: the lot pooled to 32x32 with four planes (blocked,
//! target bay, the car's footprint, its front third so heading 0 and 2 differ), two blocks
//! (strides 1, 2). All states go through as one batch, so batch norm sees every state.

use super::layers::{ConvBlock, Dense};
use super::{NetError, NetKind, NetOutput, NetShape, RewardNet};
use crate::world::{Layout, ParkingLayout, Pose, World};
use candle_core::{Device, Tensor};
use candle_nn::VarMap;

/// Side of the pooled parking image of the per-state net.
pub const PARKING_IMAGE: usize = 32;

/// The per-state CNN.
pub struct StateCnn {
    varmap: VarMap,
    images: Tensor,
    blocks: Vec<ConvBlock>,
    fc1: Dense,
    fc2: Dense,
    fc1_width: usize,
}

impl StateCnn {
    /// Build the net and every state's image for `world` (weights are set by `init_weights`).
    pub fn new(world: &World, shape: NetShape) -> Result<Self, NetError> {
        let varmap = VarMap::new();
        let n = world.mdp.n_states;
        let (images, strides): (Tensor, &[usize]) = match &world.layout {
            Layout::Grid(g) => {
                let (h, w) = (g.rows, g.cols);
                let plane = h * w;
                let mut base = vec![0f32; 3 * plane];
                for (b, &wall) in base.iter_mut().zip(&g.walls) {
                    *b = if wall { 1.0 } else { 0.0 };
                }
                for &goal in &world.mdp.goals {
                    let (r, c) = g.cell_of(goal);
                    base[plane + r as usize * w + c as usize] = 1.0;
                }
                let mut data = Vec::with_capacity(n * 3 * plane);
                for s in 0..n {
                    let start = data.len();
                    data.extend_from_slice(&base);
                    let (r, c) = g.cells[s];
                    data[start + 2 * plane + r as usize * w + c as usize] = 1.0;
                }
                (
                    Tensor::from_vec(data, (n, 3, h, w), &Device::Cpu)?,
                    &[1, 2, 2],
                )
            }
            Layout::Parking(p) => {
                let g = PARKING_IMAGE;
                let planes = parking_planes(p, g);
                let plane = g * g;
                let mut data = Vec::with_capacity(n * 4 * plane);
                for pose in &p.poses {
                    data.extend_from_slice(&planes.blocked);
                    data.extend_from_slice(&planes.target);
                    let (car, front) = car_planes(p, pose, g);
                    data.extend_from_slice(&car);
                    data.extend_from_slice(&front);
                }
                (Tensor::from_vec(data, (n, 4, g, g), &Device::Cpu)?, &[1, 2])
            }
        };
        let (_, cin, mut h, mut w) = images.dims4()?;
        let c = shape.channels;
        let mut blocks = Vec::new();
        for (i, &stride) in strides.iter().enumerate() {
            let from = if i == 0 { cin } else { c };
            blocks.push(ConvBlock::new(
                &varmap,
                &format!("block{i}"),
                from,
                c,
                3,
                stride,
            )?);
            h = (h + 2 - 3) / stride + 1;
            w = (w + 2 - 3) / stride + 1;
        }
        let fc1 = Dense::new(&varmap, "fc1", c * h * w, shape.fc1)?;
        let fc2 = Dense::new(&varmap, "fc2", shape.fc1, 1)?;
        Ok(StateCnn {
            varmap,
            images,
            blocks,
            fc1,
            fc2,
            fc1_width: shape.fc1,
        })
    }
}

impl RewardNet for StateCnn {
    fn forward(&self) -> Result<NetOutput, NetError> {
        let mut x = self.images.clone();
        for b in &self.blocks {
            x = b.forward(&x)?;
        }
        let x = x.flatten_from(1)?;
        let fc1 = self.fc1.forward(&x)?.relu()?;
        let reward = self.fc2.forward(&fc1)?.flatten_all()?;
        Ok(NetOutput { reward, fc1 })
    }

    fn varmap(&self) -> &VarMap {
        &self.varmap
    }

    fn kind(&self) -> NetKind {
        NetKind::StateCnn
    }

    fn fc1_width(&self) -> usize {
        self.fc1_width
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
    let target = footprint(p, pose_rect(p, &p.target), g);
    ParkingPlanes {
        blocked,
        paint,
        target,
    }
}

/// The cell of pixel `(x, y)` on the `g x g` pooled grid.
fn cell_index(p: &ParkingLayout, g: usize, x: usize, y: usize) -> usize {
    let cx = (x * g / p.width.max(1)).min(g - 1);
    let cy = (y * g / p.height.max(1)).min(g - 1);
    cy * g + cx
}

/// The weight of one pixel in its pooled cell (so a full cell sums to 1).
fn cell_area(p: &ParkingLayout, g: usize) -> f32 {
    (g * g) as f32 / (p.width * p.height).max(1) as f32
}

/// The car's pixel rectangle `(x0, y0, x1, y1)`, inclusive, for `pose`.
pub fn pose_rect(p: &ParkingLayout, pose: &Pose) -> (i32, i32, i32, i32) {
    let (w, h) = if pose.heading.is_multiple_of(2) {
        (p.car_length, p.car_width)
    } else {
        (p.car_width, p.car_length)
    };
    (pose.x, pose.y, pose.x + w - 1, pose.y + h - 1)
}

/// The car's centre in pixels.
pub fn pose_centre(p: &ParkingLayout, pose: &Pose) -> (f32, f32) {
    let (x0, y0, x1, y1) = pose_rect(p, pose);
    ((x0 + x1) as f32 / 2.0 + 0.5, (y0 + y1) as f32 / 2.0 + 0.5)
}

/// The pooled coverage of the inclusive pixel rectangle `(x0, y0, x1, y1)`.
fn footprint(p: &ParkingLayout, rect: (i32, i32, i32, i32), g: usize) -> Vec<f32> {
    let mut out = vec![0f32; g * g];
    let per_cell = cell_area(p, g);
    let (x0, y0, x1, y1) = rect;
    for y in y0.max(0)..=y1.min(p.height as i32 - 1) {
        for x in x0.max(0)..=x1.min(p.width as i32 - 1) {
            out[cell_index(p, g, x as usize, y as usize)] += per_cell;
        }
    }
    out
}

/// The car's pooled footprint and the footprint of its front third (heading 0 faces +x, 1 +y).
fn car_planes(p: &ParkingLayout, pose: &Pose, g: usize) -> (Vec<f32>, Vec<f32>) {
    let (x0, y0, x1, y1) = pose_rect(p, pose);
    let third = p.car_length / 3;
    let front = match pose.heading % 4 {
        0 => (x1 - third + 1, y0, x1, y1),
        1 => (x0, y1 - third + 1, x1, y1),
        2 => (x0, y0, x0 + third - 1, y1),
        _ => (x0, y0, x1, y0 + third - 1),
    };
    (footprint(p, (x0, y0, x1, y1), g), footprint(p, front, g))
}
