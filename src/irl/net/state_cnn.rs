//! `state-cnn`: the paper's reward net, fed one image per state.
//!
//! Grid: each state is a `[3 + K, H, W]` image (walls, goal, the agent's cell, then one plane per
//! terrain class, K = 0 on a plain map), as in the paper's
//! figures; three 3x3 conv + BN + ReLU blocks (strides 1, 2, 2 keep the cost down), then FC1
//! (ReLU) and FC2 to a scalar. Parking: the lot pooled to 32x32 with four planes (blocked,
//! target bay, the car's footprint, its front third so heading 0 and 2 differ), two blocks
//! (strides 1, 2). Batch norm sees every state, as if all states went through as one batch;
//! they are computed as one shared background plus a window per state ([`super::window`]).

use super::features::{car_planes, grid_planes, parking_planes};
use super::layers::{dense, linear_to_dtype, ConvBlock, Params};
use super::window::{SparseInputs, Windowed};
use super::{NetError, NetKind, NetOutput, NetShape, RewardNet};
use crate::world::{Geometry, World};
use candle_core::{DType, Device, Tensor};
use candle_nn::Linear;

/// Side of the pooled parking image of the per-state net.
pub const PARKING_IMAGE: usize = 32;

/// The per-state CNN.
///
/// [`RewardNet::forward`] evaluates it through [`Windowed`] (the shared background once, each
/// state's agent window as a small crop); [`StateCnn::forward_reference`] runs every state's
/// full image through the same layers, as the net always did, to check the windowed form against.
pub struct StateCnn {
    params: Params,
    windowed: Windowed,
    blocks: Vec<ConvBlock>,
    fc1: Linear,
    fc2: Linear,
    fc1_width: usize,
}

/// The conv strides of the grid net (three blocks) and the parking net (two).
const GRID_STRIDES: [usize; 3] = [1, 2, 2];
const PARKING_STRIDES: [usize; 2] = [1, 2];

/// Every state's input as the shared background plus the agent's planes, and the net's strides.
fn sparse_inputs(world: &World) -> Result<(SparseInputs, &'static [usize]), NetError> {
    match &world.layout {
        Geometry::Grid(g) => {
            let (h, w) = (g.rows, g.cols);
            let planes = grid_planes(g, &world.mdp.goals);
            // Wall, goal and agent planes, then one per terrain class (none on a plain map).
            let mut background = Vec::with_capacity((3 + planes.terrain.len()) * h * w);
            background.extend_from_slice(&planes.wall);
            background.extend_from_slice(&planes.goal);
            background.resize(background.len() + h * w, 0.0);
            for t in &planes.terrain {
                background.extend_from_slice(t);
            }
            let states = g
                .cells
                .iter()
                .map(|&(r, c)| vec![(0, r as usize, c as usize, 1.0)])
                .collect();
            let inputs = SparseInputs {
                background,
                channels: 3 + planes.terrain.len(),
                rows: h,
                cols: w,
                delta_channels: 2..3,
                states,
            };
            Ok((inputs, &GRID_STRIDES))
        }
        Geometry::Parking(p) => {
            let g = PARKING_IMAGE;
            let planes = parking_planes(p, g);
            let mut background = Vec::with_capacity(4 * g * g);
            background.extend_from_slice(&planes.blocked);
            background.extend_from_slice(&planes.target);
            background.resize(4 * g * g, 0.0);
            let states = p
                .poses
                .iter()
                .map(|&pose| {
                    let car = car_planes(p, pose, g);
                    let mut entries = Vec::new();
                    for (ch, plane) in [&car.body, &car.front].into_iter().enumerate() {
                        for (i, &v) in plane.iter().enumerate() {
                            if v != 0.0 {
                                entries.push((ch, i / g, i % g, v));
                            }
                        }
                    }
                    entries
                })
                .collect();
            let inputs = SparseInputs {
                background,
                channels: 4,
                rows: g,
                cols: g,
                delta_channels: 2..4,
                states,
            };
            Ok((inputs, &PARKING_STRIDES))
        }
        Geometry::Table(_) => Err(NetError::NoLayout("state-cnn")),
    }
}

/// Every state's full image, `[n, channels, rows, cols]`: the reference form's input, built as
/// the net always built it.
fn reference_images(world: &World, device: &Device) -> Result<Tensor, NetError> {
    let n = world.mdp.n_states;
    Ok(match &world.layout {
        Geometry::Grid(g) => {
            let (h, w) = (g.rows, g.cols);
            let plane = h * w;
            let planes = grid_planes(g, &world.mdp.goals);
            let n_planes = 3 + planes.terrain.len();
            let mut data = Vec::with_capacity(n * n_planes * plane);
            for s in 0..n {
                data.extend_from_slice(&planes.wall);
                data.extend_from_slice(&planes.goal);
                let start = data.len();
                data.resize(start + plane, 0.0);
                let (r, c) = g.cells[s];
                data[start + r as usize * w + c as usize] = 1.0;
                for t in &planes.terrain {
                    data.extend_from_slice(t);
                }
            }
            Tensor::from_vec(data, (n, n_planes, h, w), device)?
        }
        Geometry::Parking(p) => {
            let g = PARKING_IMAGE;
            let planes = parking_planes(p, g);
            let plane = g * g;
            let mut data = Vec::with_capacity(n * 4 * plane);
            for &pose in &p.poses {
                data.extend_from_slice(&planes.blocked);
                data.extend_from_slice(&planes.target);
                let car = car_planes(p, pose, g);
                data.extend_from_slice(&car.body);
                data.extend_from_slice(&car.front);
            }
            Tensor::from_vec(data, (n, 4, g, g), device)?
        }
        Geometry::Table(_) => return Err(NetError::NoLayout("state-cnn")),
    })
}

impl StateCnn {
    /// Build the net and plan every state's window for `world` on `device` (weights are set
    /// by [`Params::init`]).
    pub fn new(world: &World, shape: NetShape, device: &Device) -> Result<Self, NetError> {
        let mut params = Params::new(device);
        let (inputs, strides) = sparse_inputs(world)?;
        let windowed = Windowed::new(&inputs, strides, device)?;
        let (cin, mut h, mut w) = (inputs.channels, inputs.rows, inputs.cols);
        let c = shape.channels;
        let mut blocks = Vec::new();
        for (i, &stride) in strides.iter().enumerate() {
            let from = if i == 0 { cin } else { c };
            blocks.push(ConvBlock::new(
                &mut params,
                &format!("block{i}"),
                (from, c),
                3,
                stride,
            )?);
            h = (h + 2 - 3) / stride + 1;
            w = (w + 2 - 3) / stride + 1;
        }
        let fc1 = dense(&mut params, "fc1", c * h * w, shape.fc1)?;
        let fc2 = dense(&mut params, "fc2", shape.fc1, 1)?;
        Ok(StateCnn {
            params,
            windowed,
            blocks,
            fc1,
            fc2,
            fc1_width: shape.fc1,
        })
    }

    /// The net as it was first written: every state's full image of `world` (the world the
    /// net was built for) through the conv blocks as one batch, computed in `dtype` (`F32` is
    /// the original; `F64` shows how far f32 rounding takes either form from the exact
    /// values). Slow (seconds per step beyond grid16); kept to test and time
    /// [`RewardNet::forward`] against. The outputs are in `dtype`; gradients reach the weights.
    pub fn forward_reference(&self, world: &World, dtype: DType) -> Result<NetOutput, NetError> {
        let mut x = reference_images(world, self.params.device())?.to_dtype(dtype)?;
        for b in &self.blocks {
            x = x.apply(&b.to_dtype(dtype)?)?;
        }
        let fc1 = x
            .flatten_from(1)?
            .apply(&linear_to_dtype(&self.fc1, dtype)?)?
            .relu()?;
        let reward = fc1
            .apply(&linear_to_dtype(&self.fc2, dtype)?)?
            .flatten_all()?;
        Ok(NetOutput {
            reward,
            fc1,
            penalty: None,
        })
    }
}

impl RewardNet for StateCnn {
    fn forward(&self) -> Result<NetOutput, NetError> {
        let fc1 = self.windowed.forward(&self.blocks, &self.fc1)?.relu()?;
        let reward = fc1.apply(&self.fc2)?.flatten_all()?;
        Ok(NetOutput {
            reward,
            fc1,
            penalty: None,
        })
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn kind(&self) -> Option<NetKind> {
        Some(NetKind::StateCnn)
    }

    fn fc1_width(&self) -> usize {
        self.fc1_width
    }
}
