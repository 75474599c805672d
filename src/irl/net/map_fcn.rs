//! `map-fcn`: the paper's layers run fully convolutionally over the map, once per forward pass.
//!
//! Grid: input `[1, 4 + K, H, W]` (wall, goal, row and column coordinates in [-1, 1], one plane
//! per terrain class, K = 0 on a plain map), three
//! 3x3 conv + BN + ReLU blocks, FC1 as a 1x1 conv with ReLU, FC2 as a 1x1 conv; a state's reward
//! and FC1 features are read at its cell. Parking: the 256x256 raster pooled to a 64x64 grid
//! (blocked fraction, paint fraction, target bay, x and y coordinates), two blocks, FC1 with one
//! group of features per heading, FC2 a grouped 1x1 conv giving four heading channels; a pose
//! reads its heading's channel at its centre, bilinearly, so 2-px moves change the reward.
//!
//! [`RewardNet::forward`] computes the same function channels-last (`[h * w, channels]`
//! matrices): each 3x3 convolution as a gather of its nine neighbours (a precomputed index,
//! `index_select`) and one `matmul`, so forward and backward are gemm plus a scatter-add, where
//! candle's CPU `conv2d` backward runs a naive `conv_transpose2d`; the first block's gathered
//! input is constant and built once. [`MapFcn::forward_reference`] keeps candle's `conv2d` form.

use super::features::{coord, grid_planes, parking_planes, pose_centre};
use super::layers::{conv, ConvBlock, Params};
use super::{NetError, NetKind, NetOutput, NetShape, RewardNet};
use crate::world::{Geometry, ParkingLayout, World};
use candle_core::{Device, Tensor};
use candle_nn::Conv2d;

/// Side of the pooled parking grid.
pub const PARKING_GRID: usize = 64;

/// Heading channels of the parking net (a pose's heading indexes them).
const HEADINGS: usize = 4;

/// How states read the output maps.
enum Readout {
    /// One output channel; state `s` reads flat cell `cells[s]`.
    Cell { cells: Tensor },
    /// Four heading channels; state `s` reads a bilinear mix of four `[heading, cell]` entries.
    /// `idx_cl` and `w_cl` (`[4 * n]`, corner-major) are the same corners channels-last: entry
    /// `cell * headings + heading`.
    Bilinear {
        idx: [Tensor; 4],
        w: [Tensor; 4],
        idx_cl: Tensor,
        w_cl: Tensor,
    },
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
    /// Map height and width.
    hw: (usize, usize),
    /// `[h * w * 9]`: for cell `p` and offset `o` (row-major over the 3x3 window), the row of
    /// the zero-padded `[h * w + 1, c]` activations it reads (`h * w`, the zero row, off the map).
    gather: Tensor,
    /// The first block's gathered input `[h * w, 9 * planes]` (the input never changes).
    cols0: Tensor,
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
                    headings: HEADINGS,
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
        let (_, _, h, w) = input.dims4()?;
        let index = gather_index(h, w);
        let gather = Tensor::from_vec(index, h * w * 9, device)?;
        let cols0 = gather_cols(&channels_last(&input)?, &gather, h * w)?;
        Ok(MapFcn {
            params,
            input,
            blocks,
            fc1,
            fc2,
            readout,
            fc1_width: k,
            headings,
            hw: (h, w),
            gather,
            cols0,
        })
    }

    /// The net as candle's `conv2d` layers compute it, channels-first: the form the fast
    /// [`RewardNet::forward`] is tested against (tests/map_fcn.rs) and `hiirl bench` compares.
    pub fn forward_reference(&self) -> Result<NetOutput, NetError> {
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
            Readout::Bilinear { idx, w, .. } => {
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
}

/// For every cell `p` of an `h x w` map and offset `o = 3 * (dy + 1) + (dx + 1)`, the row
/// `p' = (r + dy) * w + (c + dx)` it reads, or `h * w` (the zero row) off the map: 3x3 "same"
/// padding as a gather.
fn gather_index(h: usize, w: usize) -> Vec<u32> {
    let zero = (h * w) as u32;
    let mut index = Vec::with_capacity(h * w * 9);
    for r in 0..h as isize {
        for c in 0..w as isize {
            for dy in -1..=1isize {
                for dx in -1..=1isize {
                    let (rr, cc) = (r + dy, c + dx);
                    let inside = (0..h as isize).contains(&rr) && (0..w as isize).contains(&cc);
                    index.push(if inside {
                        (rr * w as isize + cc) as u32
                    } else {
                        zero
                    });
                }
            }
        }
    }
    index
}

/// `[1, c, h, w]` as the channels-last matrix `[h * w, c]`.
fn channels_last(x: &Tensor) -> candle_core::Result<Tensor> {
    let (_, c, h, w) = x.dims4()?;
    x.reshape((c, h * w))?.t()?.contiguous()
}

/// The 3x3 neighbourhoods of channels-last `x` (`[hw, c]`): `[hw, 9 * c]`, column `o * c + ci`.
fn gather_cols(x: &Tensor, gather: &Tensor, hw: usize) -> candle_core::Result<Tensor> {
    let c = x.dim(1)?;
    let zero = Tensor::zeros((1, c), x.dtype(), x.device())?;
    Tensor::cat(&[x, &zero], 0)?
        .index_select(gather, 0)?
        .reshape((hw, 9 * c))
}

/// A convolution's weight `[cout, cin, kh, kw]` as the matrix `[kh * kw * cin, cout]` that
/// multiplies gathered columns (row `o * cin + ci`).
fn weight_matrix(w: &Tensor) -> candle_core::Result<Tensor> {
    let (cout, cin, kh, kw) = w.dims4()?;
    w.permute((2, 3, 1, 0))?
        .contiguous()?
        .reshape((kh * kw * cin, cout))
}

/// Batch norm of channels-last `x` (`[hw, c]`) over its rows, as [`super::layers::BatchNorm`].
fn batch_norm_rows(x: &Tensor, bn: &super::layers::BatchNorm) -> candle_core::Result<Tensor> {
    let c = x.dim(1)?;
    let mean = x.mean_keepdim(0)?;
    let centred = x.broadcast_sub(&mean)?;
    let var = centred.sqr()?.mean_keepdim(0)?.reshape((1, c, 1, 1))?;
    let (scale, shift) = bn.scale_shift(&var, c)?;
    centred
        .broadcast_mul(&scale.reshape((1, c))?)?
        .broadcast_add(&shift.reshape((1, c))?)
}

/// Bilinear read-out indices and weights of every parking pose's centre on the pooled grid.
fn bilinear_readout(p: &ParkingLayout, g: usize, device: &Device) -> Result<Readout, NetError> {
    let n = p.poses.len();
    let mut idx: [Vec<u32>; 4] = Default::default();
    let mut w: [Vec<f32>; 4] = Default::default();
    let mut idx_cl: [Vec<u32>; 4] = Default::default();
    let scale_x = p.width as f32 / g as f32;
    let scale_y = p.height as f32 / g as f32;
    for pose in &p.poses {
        let (cx, cy) = pose_centre(p, *pose);
        let u = (cx / scale_x - 0.5).clamp(0.0, (g - 1) as f32);
        let v = (cy / scale_y - 0.5).clamp(0.0, (g - 1) as f32);
        let (u0, v0) = (u.floor() as usize, v.floor() as usize);
        let (u1, v1) = ((u0 + 1).min(g - 1), (v0 + 1).min(g - 1));
        let (fu, fv) = (u - u0 as f32, v - v0 as f32);
        let heading = pose.heading as usize;
        let base = heading * g * g;
        let corners = [
            (v0, u0, (1.0 - fu) * (1.0 - fv)),
            (v0, u1, fu * (1.0 - fv)),
            (v1, u0, (1.0 - fu) * fv),
            (v1, u1, fu * fv),
        ];
        for (k, &(row, col, weight)) in corners.iter().enumerate() {
            idx[k].push((base + row * g + col) as u32);
            idx_cl[k].push(((row * g + col) * HEADINGS + heading) as u32);
            w[k].push(weight);
        }
    }
    let t = |v: &Vec<u32>| Tensor::from_vec(v.clone(), n, device);
    let f = |v: &Vec<f32>| Tensor::from_vec(v.clone(), n, device);
    Ok(Readout::Bilinear {
        idx: [t(&idx[0])?, t(&idx[1])?, t(&idx[2])?, t(&idx[3])?],
        w: [f(&w[0])?, f(&w[1])?, f(&w[2])?, f(&w[3])?],
        idx_cl: Tensor::from_vec(idx_cl.concat(), 4 * n, device)?,
        w_cl: Tensor::from_vec(w.concat(), (4 * n, 1), device)?,
    })
}

impl RewardNet for MapFcn {
    fn forward(&self) -> Result<NetOutput, NetError> {
        let (h, w) = self.hw;
        let hw = h * w;
        let mut x: Option<Tensor> = None; // channels-last activations [hw, c]
        for b in &self.blocks {
            let cols = match &x {
                None => self.cols0.clone(),
                Some(x) => gather_cols(x, &self.gather, hw)?,
            };
            let conv = b.conv();
            let y = cols.matmul(&weight_matrix(conv.weight())?)?;
            let y = match conv.bias() {
                Some(bias) => y.broadcast_add(&bias.unsqueeze(0)?)?,
                None => y,
            };
            x = Some(batch_norm_rows(&y, b.bn())?.relu()?);
        }
        let x = x.expect("at least one block");
        let k = self.fc1_width;
        let hd = self.headings;
        let dense = |layer: &Conv2d, x: &Tensor| -> candle_core::Result<Tensor> {
            let wt = layer.weight();
            let (cout, cin) = (wt.dim(0)?, wt.dim(1)?);
            let y = x.matmul(&wt.reshape((cout, cin))?.t()?)?;
            match layer.bias() {
                Some(bias) => y.broadcast_add(&bias.unsqueeze(0)?),
                None => Ok(y),
            }
        };
        let feats = dense(&self.fc1, &x)?.relu()?; // [hw, headings * k]
                                                   // FC2 groups FC1 by heading: channel `j` reads features `j * k .. (j + 1) * k`.
        let w2 = self.fc2.weight().reshape((hd, k))?;
        let mut reward_map = if hd == 1 {
            feats.matmul(&w2.t()?)? // [hw, 1]
        } else {
            feats
                .reshape((hw, hd, k))?
                .broadcast_mul(&w2.unsqueeze(0)?)?
                .sum(2)? // [hw, headings]
        };
        if let Some(b2) = self.fc2.bias() {
            reward_map = reward_map.broadcast_add(&b2.unsqueeze(0)?)?;
        }
        // Entry `cell * headings + heading`.
        let reward_map = reward_map.flatten_all()?;
        let feat_map = feats.reshape((hw * hd, k))?;
        match &self.readout {
            Readout::Cell { cells } => Ok(NetOutput {
                reward: reward_map.index_select(cells, 0)?,
                fc1: feat_map.index_select(cells, 0)?,
            }),
            Readout::Bilinear { idx_cl, w_cl, .. } => {
                let n = idx_cl.dim(0)? / 4;
                let reward = reward_map
                    .index_select(idx_cl, 0)?
                    .mul(&w_cl.flatten_all()?)?
                    .reshape((4, n))?
                    .sum(0)?;
                let fc1 = feat_map
                    .index_select(idx_cl, 0)?
                    .broadcast_mul(w_cl)?
                    .reshape((4, n, k))?
                    .sum(0)?;
                Ok(NetOutput { reward, fc1 })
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
