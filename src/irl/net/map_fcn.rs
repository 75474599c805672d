//! `map-fcn`: the paper's layers run fully convolutionally over the map, once per forward pass.
//!
//! Grid: input `[1, 4 + K, H, W]` (wall, goal, row and column coordinates in [-1, 1], one plane
//! per terrain class, K = 0 on a plain map), three
//! 3x3 conv + BN + ReLU blocks, FC1 as a 1x1 conv with ReLU, FC2 as a 1x1 conv; a state's reward
//! and FC1 features are read at its cell. Parking: the 256x256 raster pooled to a 64x64 grid
//! (blocked fraction, paint fraction, target bay, x and y coordinates), two blocks, FC1 with one
//! group of features per heading, FC2 a grouped 1x1 conv giving four heading channels; a pose
//! reads its heading's channel at its centre, bilinearly, so 2-px moves change the reward.

use super::features::{coord, grid_planes, parking_planes, pose_centre};
use super::layers::{conv, ConvBlock, Params};
use super::{NetError, NetKind, NetOutput, NetShape, RewardNet};
use crate::world::{Geometry, ParkingLayout, World};
use candle_core::{Device, Tensor};
use candle_nn::Conv2d;

/// Side of the pooled parking grid.
pub const PARKING_GRID: usize = 64;

/// How states read the output maps.
enum Readout {
    /// One output channel; state `s` reads flat cell `cells[s]`.
    Cell { cells: Tensor },
    /// Four heading channels; state `s` reads a bilinear mix of four `[heading, cell]` entries.
    Bilinear { idx: [Tensor; 4], w: [Tensor; 4] },
}

/// The fully convolutional reward net.
pub struct MapFcn {
    params: Params,
    input: Tensor,
    blocks: Vec<ConvBlock>,
    fc1: Conv2d,
    fc2: Conv2d,
    readout: Readout,
    fc1_width: usize,
    headings: usize,
}

/// What a world gives the net: its input image, how deep the net is, and how states read out.
struct MapInput {
    /// `[1, planes, h, w]`.
    image: Tensor,
    /// Conv blocks before FC1.
    blocks: usize,
    /// Output channels, one per heading (1 on a grid).
    headings: usize,
    readout: Readout,
}

impl MapFcn {
    /// Build the net and its fixed input for `world` on `device` (weights are set by
    /// [`Params::init`]).
    pub fn new(world: &World, shape: NetShape, device: &Device) -> Result<Self, NetError> {
        let mut params = Params::new(device);
        let c = shape.channels;
        let k = shape.fc1;
        let MapInput {
            image: input,
            blocks: n_blocks,
            headings,
            readout,
        } = match &world.layout {
            Geometry::Grid(g) => {
                let (h, w) = (g.rows, g.cols);
                let planes = grid_planes(g, &world.mdp.goals);
                let n_planes = 4 + planes.terrain.len();
                let mut data = Vec::with_capacity(n_planes * h * w);
                data.extend_from_slice(&planes.wall);
                data.extend_from_slice(&planes.goal);
                data.extend((0..h).flat_map(|r| (0..w).map(move |_| coord(r, h))));
                data.extend((0..h).flat_map(|_| (0..w).map(|col| coord(col, w))));
                // One plane per terrain class after the four of a plain map.
                for plane in &planes.terrain {
                    data.extend_from_slice(plane);
                }
                let cells: Vec<u32> = g.cells.iter().map(|&(r, col)| r * w as u32 + col).collect();
                let n = cells.len();
                MapInput {
                    image: Tensor::from_vec(data, (1, n_planes, h, w), device)?,
                    blocks: 3,
                    headings: 1,
                    readout: Readout::Cell {
                        cells: Tensor::from_vec(cells, n, device)?,
                    },
                }
            }
            Geometry::Parking(p) => {
                let g = PARKING_GRID;
                let planes = parking_planes(p, g);
                let mut data = Vec::with_capacity(5 * g * g);
                data.extend_from_slice(&planes.blocked);
                data.extend_from_slice(&planes.paint);
                data.extend_from_slice(&planes.target);
                data.extend((0..g).flat_map(|r| (0..g).map(move |_| coord(r, g))));
                data.extend((0..g).flat_map(|_| (0..g).map(|col| coord(col, g))));
                MapInput {
                    image: Tensor::from_vec(data, (1, 5, g, g), device)?,
                    blocks: 2,
                    headings: 4,
                    readout: bilinear_readout(p, g, device)?,
                }
            }
        };
        let cin = input.dims4()?.1;
        let mut blocks = Vec::with_capacity(n_blocks);
        for i in 0..n_blocks {
            let from = if i == 0 { cin } else { c };
            blocks.push(ConvBlock::new(
                &mut params,
                &format!("block{i}"),
                (from, c),
                3,
                1,
            )?);
        }
        let fc1 = conv(&mut params, "fc1", (c, k * headings), 1, 1, 1)?;
        let fc2 = conv(&mut params, "fc2", (k * headings, headings), 1, 1, headings)?;
        Ok(MapFcn {
            params,
            input,
            blocks,
            fc1,
            fc2,
            readout,
            fc1_width: k,
            headings,
        })
    }
}

/// Bilinear read-out indices and weights of every parking pose's centre on the pooled grid.
fn bilinear_readout(p: &ParkingLayout, g: usize, device: &Device) -> Result<Readout, NetError> {
    let n = p.poses.len();
    let mut idx: [Vec<u32>; 4] = Default::default();
    let mut w: [Vec<f32>; 4] = Default::default();
    let scale_x = p.width as f32 / g as f32;
    let scale_y = p.height as f32 / g as f32;
    for pose in &p.poses {
        let (cx, cy) = pose_centre(p, *pose);
        let u = (cx / scale_x - 0.5).clamp(0.0, (g - 1) as f32);
        let v = (cy / scale_y - 0.5).clamp(0.0, (g - 1) as f32);
        let (u0, v0) = (u.floor() as usize, v.floor() as usize);
        let (u1, v1) = ((u0 + 1).min(g - 1), (v0 + 1).min(g - 1));
        let (fu, fv) = (u - u0 as f32, v - v0 as f32);
        let base = pose.heading as usize * g * g;
        let corners = [
            (v0, u0, (1.0 - fu) * (1.0 - fv)),
            (v0, u1, fu * (1.0 - fv)),
            (v1, u0, (1.0 - fu) * fv),
            (v1, u1, fu * fv),
        ];
        for (k, &(row, col, weight)) in corners.iter().enumerate() {
            idx[k].push((base + row * g + col) as u32);
            w[k].push(weight);
        }
    }
    let t = |v: &Vec<u32>| Tensor::from_vec(v.clone(), n, device);
    let f = |v: &Vec<f32>| Tensor::from_vec(v.clone(), n, device);
    Ok(Readout::Bilinear {
        idx: [t(&idx[0])?, t(&idx[1])?, t(&idx[2])?, t(&idx[3])?],
        w: [f(&w[0])?, f(&w[1])?, f(&w[2])?, f(&w[3])?],
    })
}

impl RewardNet for MapFcn {
    fn forward(&self) -> Result<NetOutput, NetError> {
        let mut x = self.input.clone();
        for b in &self.blocks {
            x = x.apply(b)?;
        }
        let feats = x.apply(&self.fc1)?.relu()?; // [1, headings * k, h, w]
        let out = feats.apply(&self.fc2)?; // [1, headings, h, w]
        let (_, _, h, w) = out.dims4()?;
        let k = self.fc1_width;
        let hd = self.headings;
        // [headings * h * w] rewards and [headings * h * w, k] features, heading-major.
        let reward_map = out.flatten_all()?;
        let feat_map = feats
            .reshape((hd, k, h * w))?
            .transpose(1, 2)?
            .reshape((hd * h * w, k))?
            .contiguous()?;
        match &self.readout {
            Readout::Cell { cells } => Ok(NetOutput {
                reward: reward_map.index_select(cells, 0)?,
                fc1: feat_map.index_select(cells, 0)?,
            }),
            Readout::Bilinear { idx, w } => {
                let mut reward: Option<Tensor> = None;
                let mut fc1: Option<Tensor> = None;
                for (i, wt) in idx.iter().zip(w) {
                    let r = (reward_map.index_select(i, 0)? * wt)?;
                    let f = feat_map
                        .index_select(i, 0)?
                        .broadcast_mul(&wt.unsqueeze(1)?)?;
                    reward = Some(match reward {
                        None => r,
                        Some(acc) => (acc + r)?,
                    });
                    fc1 = Some(match fc1 {
                        None => f,
                        Some(acc) => (acc + f)?,
                    });
                }
                Ok(NetOutput {
                    reward: reward.expect("four corners"),
                    fc1: fc1.expect("four corners"),
                })
            }
        }
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn kind(&self) -> NetKind {
        NetKind::MapFcn
    }

    fn fc1_width(&self) -> usize {
        self.fc1_width
    }
}
