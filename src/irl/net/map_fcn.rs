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
//! [`RewardNet::forward`] computes the same function as plain matrix products: each 3x3
//! convolution as a gather of its nine neighbours ([`super::ops::Im2col`], the first
//! block's gathered input built once) and one `matmul`, channels-first (`[c, h * w]`), batch
//! norm and ReLU fused ([`super::ops::BnRelu`]); FC1 gives
//! channels-last features, read out per state ([`super::ops::RowMix`] for the bilinear
//! poses), and FC2 runs on the read-out features only. candle's CPU `conv2d` backward is a
//! naive `conv_transpose2d`; [`MapFcn::forward_reference`] keeps that form for tests and bench.

use super::class_head::ClassHead;
use super::features::{coord, grid_planes, parking_planes, pose_centre};
use super::layers::BN_EPS;
use super::layers::{conv, ConvBlock, Params};
use super::ops::{BnRelu, Im2col, Relu, RowMix};
use super::{NetError, NetKind, NetOutput, NetShape, RewardNet};
use crate::world::grid::GridLayout;
use crate::world::{Geometry, ParkingLayout, StateId, World};
use candle_core::{Device, Tensor};
use candle_nn::Conv2d;

pub use super::features::PARKING_GRID;

/// Heading channels of the parking net (a pose's heading indexes them).
const HEADINGS: usize = 4;

/// How states read the output maps.
enum Readout {
    /// One output channel; state `s` reads flat cell `cells[s]`.
    Cell { cells: Tensor },
    /// Four heading channels; state `s` reads a bilinear mix of four `[heading, cell]` entries.
    /// `mix` reads the same corners from channels-last features (row `cell * headings +
    /// heading`); `heading` is each state's heading `[n]`.
    Bilinear {
        idx: [Tensor; 4],
        w: [Tensor; 4],
        mix: RowMix,
        heading: Tensor,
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
    /// The 3x3 neighbourhoods of a map's activations.
    im2col: Im2col,
    /// The first block's gathered input `[9 * planes, h * w]` (the input never changes).
    cols0: Tensor,
    /// `class-fcn`'s class head, added to the reward (none for map-fcn).
    head: Option<ClassHead>,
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
        Self::build(world, shape, device, false)
    }

    /// `class-fcn`: map-fcn with a [`ClassHead`] (its weights at zero, so the reward starts as
    /// map-fcn's from the same seed).
    pub fn with_class_head(
        world: &World,
        shape: NetShape,
        device: &Device,
    ) -> Result<Self, NetError> {
        Self::build(world, shape, device, true)
    }

    fn build(
        world: &World,
        shape: NetShape,
        device: &Device,
        class_head: bool,
    ) -> Result<Self, NetError> {
        let mut params = Params::new(device);
        let c = shape.channels;
        let k = shape.fc1;
        let MapInput {
            image: input,
            blocks: n_blocks,
            headings,
            readout,
        } = match &world.layout {
            Geometry::Grid(g) => grid_input(g, &world.mdp.goals, device)?,
            Geometry::Parking(p) => parking_input(p, device)?,
            Geometry::Table(_) => return Err(NetError::NoLayout("map-fcn")),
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
        let im2col = Im2col { h, w };
        let cols0 = im2col.apply(&input.reshape((cin, h * w))?)?.detach();
        let head = match class_head {
            true => Some(ClassHead::new(world, &mut params, device)?),
            false => None,
        };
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
            im2col,
            cols0,
            head,
        })
    }

    /// The net as candle's `conv2d` layers compute it, channels-first: the form the fast
    /// [`RewardNet::forward`] is tested against (tests/map_fcn.rs) and `hiirl bench` compares.
    pub fn forward_reference(&self) -> Result<NetOutput, NetError> {
        self.with_head(self.conv_reference()?)
    }

    /// The class head's reward and features added to the conv's output (none for map-fcn).
    fn with_head(&self, out: NetOutput) -> Result<NetOutput, NetError> {
        match &self.head {
            None => Ok(out),
            Some(head) => head.apply(&out.reward, &out.fc1),
        }
    }

    fn conv_reference(&self) -> Result<NetOutput, NetError> {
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
                penalty: None,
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
                    penalty: None,
                })
            }
        }
    }
}

/// A conv or 1x1 layer's weight `[cout, cin, kh, kw]` as `[cout, cin * kh * kw]` and its bias
/// as a `[cout, 1]` column.
fn as_matrix(layer: &Conv2d) -> candle_core::Result<(Tensor, Option<Tensor>)> {
    let w = layer.weight();
    let cout = w.dim(0)?;
    let bias = layer.bias().map(|b| b.reshape((cout, 1))).transpose()?;
    Ok((w.reshape((cout, w.elem_count() / cout))?, bias))
}

/// Bilinear read-out indices and weights of every parking pose's centre on the pooled grid.
fn bilinear_readout(p: &ParkingLayout, g: usize, device: &Device) -> Result<Readout, NetError> {
    let n = p.poses.len();
    let mut idx: [Vec<u32>; 4] = Default::default();
    let mut w: [Vec<f32>; 4] = Default::default();
    // Pose-major corners of channels-last rows, for the row mix.
    let mut mix_idx = Vec::with_capacity(4 * n);
    let mut mix_w = Vec::with_capacity(4 * n);
    let mut heading_of = Vec::with_capacity(n);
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
            mix_idx.push(((row * g + col) * HEADINGS + heading) as u32);
            mix_w.push(weight);
            w[k].push(weight);
        }
        heading_of.push(heading as u32);
    }
    let t = |v: &Vec<u32>| Tensor::from_vec(v.clone(), n, device);
    let f = |v: &Vec<f32>| Tensor::from_vec(v.clone(), n, device);
    Ok(Readout::Bilinear {
        idx: [t(&idx[0])?, t(&idx[1])?, t(&idx[2])?, t(&idx[3])?],
        w: [f(&w[0])?, f(&w[1])?, f(&w[2])?, f(&w[3])?],
        mix: RowMix::new(mix_idx, mix_w, 4, g * g * HEADINGS)
            .ok_or_else(|| NetError::Candle("parking read-out: a corner off the grid".into()))?,
        heading: Tensor::from_vec(heading_of, n, device)?,
    })
}

impl RewardNet for MapFcn {
    fn forward(&self) -> Result<NetOutput, NetError> {
        self.with_head(self.conv_forward()?)
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn kind(&self) -> Option<NetKind> {
        Some(match self.head {
            None => NetKind::MapFcn,
            Some(_) => NetKind::ClassFcn,
        })
    }

    fn fc1_width(&self) -> usize {
        self.fc1_width + self.head.as_ref().map_or(0, ClassHead::width)
    }
}

impl MapFcn {
    /// The convolutional reward and FC1 features, by matrix products.
    fn conv_forward(&self) -> Result<NetOutput, NetError> {
        let (h, w) = self.hw;
        let hw = h * w;
        let mut x: Option<Tensor> = None; // channels-first activations [c, hw]
        for b in &self.blocks {
            let cols = match &x {
                None => self.cols0.clone(),
                Some(x) => self.im2col.apply(x)?,
            };
            let (wm, bias) = as_matrix(b.conv())?;
            let mut y = wm.matmul(&cols)?;
            if let Some(bias) = bias {
                y = y.broadcast_add(&bias)?;
            }
            x = Some(BnRelu { eps: BN_EPS }.apply(&y, b.bn().gamma(), b.bn().beta())?);
        }
        let x = x.expect("at least one block");
        let k = self.fc1_width;
        let hd = self.headings;
        // FC1 channels-last, [hw, headings * k], its bias as a weight on a row of ones (a
        // broadcast bias would be differentiated by a strided sum over the rows).
        let (w1, b1) = as_matrix(&self.fc1)?;
        let (x, w1) = match b1 {
            Some(b1) => (
                Tensor::cat(&[&x, &Tensor::ones((1, hw), x.dtype(), x.device())?], 0)?,
                Tensor::cat(&[&w1, &b1], 1)?,
            ),
            None => (x, w1),
        };
        let feats = Relu::apply(&x.t()?.matmul(&w1.t()?)?)?;
        // Row `cell * headings + heading`.
        let feat_map = feats.reshape((hw * hd, k))?;
        let (w2, b2) = as_matrix(&self.fc2)?; // [headings, k], [headings, 1]
                                              // FC2 groups FC1 by heading: a state's reward is its features times its heading's row.
        match &self.readout {
            Readout::Cell { cells } => {
                let fc1 = feat_map.index_select(cells, 0)?;
                let mut reward = fc1.matmul(&w2.t()?)?.squeeze(1)?;
                if let Some(b2) = b2 {
                    reward = reward.broadcast_add(&b2.squeeze(1)?)?;
                }
                Ok(NetOutput {
                    reward,
                    fc1,
                    penalty: None,
                })
            }
            Readout::Bilinear { mix, heading, .. } => {
                let fc1 = mix.apply(&feat_map)?;
                let mut reward = (&fc1 * w2.index_select(heading, 0)?)?.sum(1)?;
                if let Some(b2) = b2 {
                    reward = (reward + b2.squeeze(1)?.index_select(heading, 0)?)?;
                }
                Ok(NetOutput {
                    reward,
                    fc1,
                    penalty: None,
                })
            }
        }
    }
}

/// The input image of a grid (wall, goal, row and column coordinates, one plane per terrain
/// class) and its per-cell read-out: three blocks, one heading.
fn grid_input(g: &GridLayout, goals: &[StateId], device: &Device) -> Result<MapInput, NetError> {
    let (h, w) = (g.rows, g.cols);
    let planes = grid_planes(g, goals);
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
    Ok(MapInput {
        image: Tensor::from_vec(data, (1, n_planes, h, w), device)?,
        blocks: 3,
        headings: 1,
        readout: Readout::Cell {
            cells: Tensor::from_vec(cells, n, device)?,
        },
    })
}

/// The input image of a parking lot (blocked, paint, target, coordinates on the
/// [`PARKING_GRID`]) and its bilinear read-out: two blocks, one output per heading.
fn parking_input(p: &ParkingLayout, device: &Device) -> Result<MapInput, NetError> {
    let g = PARKING_GRID;
    let planes = parking_planes(p, g);
    let mut data = Vec::with_capacity(5 * g * g);
    data.extend_from_slice(&planes.blocked);
    data.extend_from_slice(&planes.paint);
    data.extend_from_slice(&planes.target);
    data.extend((0..g).flat_map(|r| (0..g).map(move |_| coord(r, g))));
    data.extend((0..g).flat_map(|_| (0..g).map(|col| coord(col, g))));
    Ok(MapInput {
        image: Tensor::from_vec(data, (1, 5, g, g), device)?,
        blocks: 2,
        headings: HEADINGS,
        readout: bilinear_readout(p, g, device)?,
    })
}
