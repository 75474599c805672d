//! `state-cnn`: the paper's reward net, fed one image per state.
//!
//! Grid: each state is a `[3 + K, H, W]` image (walls, goal, the agent's cell, then one plane per
//! terrain class, K = 0 on a plain map), as in the paper's
//! figures; three 3x3 conv + BN + ReLU blocks (strides 1, 2, 2 keep the cost down), then FC1
//! (ReLU) and FC2 to a scalar. Parking: the lot pooled to 32x32 with four planes (blocked,
//! target bay, the car's footprint, its front third so heading 0 and 2 differ), two blocks
//! (strides 1, 2). All states go through as one batch, so batch norm sees every state.

use super::features::{car_planes, grid_planes, parking_planes};
use super::layers::{dense, ConvBlock, Params};
use super::{NetError, NetKind, NetOutput, NetShape, RewardNet};
use crate::world::{Geometry, World};
use candle_core::{Device, Tensor};
use candle_nn::Linear;

/// Side of the pooled parking image of the per-state net.
pub const PARKING_IMAGE: usize = 32;

/// The per-state CNN.
pub struct StateCnn {
    params: Params,
    images: Tensor,
    blocks: Vec<ConvBlock>,
    fc1: Linear,
    fc2: Linear,
    fc1_width: usize,
}

impl StateCnn {
    /// Build the net and every state's image for `world` on `device` (weights are set by
    /// [`Params::init`]).
    pub fn new(world: &World, shape: NetShape, device: &Device) -> Result<Self, NetError> {
        let mut params = Params::new(device);
        let n = world.mdp.n_states;
        let (images, strides): (Tensor, &[usize]) = match &world.layout {
            Geometry::Grid(g) => {
                let (h, w) = (g.rows, g.cols);
                let plane = h * w;
                let planes = grid_planes(g, &world.mdp.goals);
                // Wall, goal and agent planes, then one per terrain class (none on a plain map).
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
                (
                    Tensor::from_vec(data, (n, n_planes, h, w), device)?,
                    &[1, 2, 2],
                )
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
                (Tensor::from_vec(data, (n, 4, g, g), device)?, &[1, 2])
            }
        };
        let (_, cin, mut h, mut w) = images.dims4()?;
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
            x = x.apply(b)?;
        }
        let fc1 = x.flatten_from(1)?.apply(&self.fc1)?.relu()?;
        let reward = fc1.apply(&self.fc2)?.flatten_all()?;
        Ok(NetOutput { reward, fc1 })
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn kind(&self) -> NetKind {
        NetKind::StateCnn
    }

    fn fc1_width(&self) -> usize {
        self.fc1_width
    }
}
