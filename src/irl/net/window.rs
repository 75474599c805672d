//! The per-state CNN computed as one shared background plus a small window per state.
//!
//! Every state's image is the same background (walls, goal, terrain, bays) plus the agent's
//! planes, which are non-zero only near the agent. A 3x3 convolution is linear, so each
//! activation is `background + delta_s` where `delta_s` lives in a window around the agent that
//! grows by the receptive field at each layer: the background goes through the conv once, each
//! state's delta as a small crop (kept position-major, `[n * k * k, c]`). Batch norm's per-channel statistics over all
//! states and positions decompose exactly into `n x` background terms plus window terms (the
//! sum of squares with the cross term `background x delta`); after the BN affine and ReLU, a
//! state's activation outside its window equals the background's, so the delta stays in the
//! window. At FC1 each state's window meets only the slice of FC1's weight at its place, added
//! to the background's FC1. The window steps are custom ops with their own backward
//! ([`super::window_ops`]), the rest candle ops, so autograd gives the reference's gradients.
//!
//! Windows are placed in absolute coordinates that may overhang the image: window cells outside
//! it are no positions of the image (they do not count in batch norm, their delta is zero), as
//! the reference's zero-padded convolutions see them. Window offsets are aligned so that every
//! strided convolution sees its crop at the same phase for every state.

use super::layers::ConvBlock;
use super::window_ops::{WindowConv, WindowFc, WindowMoments, WindowTail, WindowTailConv, Windows};
use super::NetError;
use candle_core::{Device, Tensor};
use candle_nn::Linear;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;

/// Where one state's image differs from the background: `(channel, row, col, value)`, the
/// channel counted within [`SparseInputs::delta_channels`].
pub type Entries = Vec<(usize, usize, usize, f32)>;

/// The net's input split into the shared background and each state's sparse difference.
pub struct SparseInputs {
    /// The background image, `[channels, rows, cols]` row-major.
    pub background: Vec<f32>,
    /// Input channels.
    pub channels: usize,
    /// Image rows.
    pub rows: usize,
    /// Image columns.
    pub cols: usize,
    /// The input channels where states differ (the agent's planes); zero elsewhere.
    pub delta_channels: Range<usize>,
    /// Each state's non-zero differences from the background.
    pub states: Vec<Entries>,
}

/// One conv block's window geometry: the crop convolution and each state's output window.
struct LayerPlan {
    /// The conv inside the input windows.
    conv: WindowConv,
    /// Each state's output window on the layer's map (and, at the first layer, its crop).
    windows: Arc<Windows>,
}

/// The windowed evaluation of the per-state CNN's conv blocks for one world.
pub struct Windowed {
    background: Tensor,
    /// `[patterns * k * k, delta channels]`: the distinct input crops, position-major.
    delta: Tensor,
    delta_channels: Range<usize>,
    layers: Vec<LayerPlan>,
}

/// Whether a window starting at input row `o` keeps every strided conv at the same phase:
/// each layer's input window must start at `1 mod stride`, so its output starts at `(o - 1) / s`.
fn aligned(mut o: i64, strides: &[usize]) -> bool {
    for &s in strides {
        let s = s as i64;
        if (o - 1).rem_euclid(s) != 0 {
            return false;
        }
        o = (o - 1).div_euclid(s);
    }
    true
}

/// The largest aligned window start at or before `t`.
fn align_start(t: i64, strides: &[usize]) -> i64 {
    let period: i64 = strides.iter().map(|&s| s as i64).product::<i64>().max(1);
    (0..period)
        .map(|back| t - back)
        .find(|&o| aligned(o, strides))
        .unwrap_or(t)
}

impl Windowed {
    /// Plan the windows of `inputs` through 3x3 conv blocks with `strides` on `device`.
    pub fn new(
        inputs: &SparseInputs,
        strides: &[usize],
        device: &Device,
    ) -> Result<Self, NetError> {
        let boxes = state_boxes(inputs);
        let mut rows: Vec<i64> = boxes.iter().map(|b| align_start(b[0], strides)).collect();
        let mut cols: Vec<i64> = boxes.iter().map(|b| align_start(b[2], strides)).collect();
        let k0 = boxes
            .iter()
            .zip(rows.iter().zip(&cols))
            .map(|(b, (&r, &c))| (b[1] - r).max(b[3] - c))
            .max()
            .unwrap_or(1)
            .max(1) as usize;
        let (delta_pm, pattern, n_patterns) = distinct_crops(inputs, (&rows, &cols), k0);
        let layers = plan_layers(
            inputs,
            strides,
            (&mut rows, &mut cols),
            k0,
            pattern,
            n_patterns,
        )?;
        let dc = inputs.delta_channels.len();
        Ok(Windowed {
            background: Tensor::from_vec(
                inputs.background.clone(),
                (1, inputs.channels, inputs.rows, inputs.cols),
                device,
            )?,
            delta: Tensor::from_vec(delta_pm, (n_patterns * k0 * k0, dc), device)?,
            delta_channels: inputs.delta_channels.clone(),
            layers,
        })
    }

    /// Run `blocks` (one per planned stride) and FC1's linear part `fc1`: every state's FC1
    /// input `W x_s + b` `[n, fc1]` (before the ReLU), equal to the reference's per-state batch.
    pub fn forward(&self, blocks: &[ConvBlock], fc1: &Linear) -> candle_core::Result<Tensor> {
        let mut bg = self.background.clone();
        // The previous layer's background map `[h * w, c]`, conv deltas `[m * k * k, c]` (m =
        // the distinct crops at the first layer, then n), batch norm `[3, c]` and windows: its
        // tail is computed inside this layer's conv, never held whole.
        let mut prev: Option<(Tensor, Tensor, Tensor, &LayerPlan)> = None;
        for (l, (block, plan)) in blocks.iter().zip(&self.layers).enumerate() {
            let conv = block.conv();
            let z = bg.apply(conv)?;
            let (_, c, h, w) = z.dims4()?;
            let weight = if l == 0 {
                conv.weight()
                    .narrow(1, self.delta_channels.start, self.delta_channels.len())?
            } else {
                conv.weight().clone()
            };
            let cin = weight.dim(1)?;
            // `[cout, cin, 3, 3]` as `[9 * cin, cout]`, rows tap-major, then input channel.
            let weight = weight
                .permute((2, 3, 1, 0))?
                .contiguous()?
                .reshape((9 * cin, c))?;
            let dz = match &prev {
                None => plan.conv.apply(&self.delta, &weight)?,
                Some((zm, dz, bn, before)) => WindowTailConv {
                    tail: before.windows.clone(),
                    conv: plan.conv,
                }
                .apply(&Tensor::cat(&[zm, bn], 0)?, dz, &weight)?,
            };
            let zm = z
                .squeeze(0)?
                .permute((1, 2, 0))?
                .contiguous()?
                .reshape((h * w, c))?;
            let moments = WindowMoments(plan.windows.clone()).apply(&zm, &dz)?;
            let mean = moments.narrow(0, 0, 1)?;
            let var = moments.narrow(0, 1, 1)?.reshape((1, c, 1, 1))?;
            let (scale, beta) = block.bn().scale_shift(&var, c)?;
            bg = z
                .broadcast_sub(&mean.reshape((1, c, 1, 1))?)?
                .broadcast_mul(&scale)?
                .broadcast_add(&beta)?
                .relu()?;
            let bn = Tensor::cat(&[mean, scale.reshape((1, c))?, beta.reshape((1, c))?], 0)?;
            prev = Some((zm, dz, bn, plan));
        }
        let Some((zm, dz, bn, last)) = prev else {
            candle_core::bail!("windowed net without conv blocks");
        };
        let d = WindowTail(last.windows.clone()).apply(&zm, &dz, &bn)?;
        // FC1: W (b + delta_s) = W b + W delta_s, each window against the weight at its place.
        let (_, c, h, w) = bg.dims4()?;
        let plane = h * w;
        let background = bg.reshape((1, c * plane))?.apply(fc1)?;
        let weight = fc1.weight();
        let f = weight.dim(0)?;
        let by_place = weight
            .reshape((f, c, plane))?
            .permute((2, 1, 0))?
            .contiguous()?
            .reshape((plane * c, f))?;
        WindowFc(last.windows.clone())
            .apply(&d, &by_place)?
            .broadcast_add(&background)
    }
}

/// Bounding box `[r0, r1, c0, c1]` of each state's entries (an empty difference gets an empty
/// box at 0).
fn state_boxes(inputs: &SparseInputs) -> Vec<[i64; 4]> {
    inputs
        .states
        .iter()
        .map(|e| {
            if e.is_empty() {
                return [0, 0, 0, 0];
            }
            let r0 = e.iter().map(|x| x.1).min().unwrap_or(0) as i64;
            let r1 = e.iter().map(|x| x.1).max().unwrap_or(0) as i64 + 1;
            let c0 = e.iter().map(|x| x.2).min().unwrap_or(0) as i64;
            let c1 = e.iter().map(|x| x.2).max().unwrap_or(0) as i64 + 1;
            [r0, r1, c0, c1]
        })
        .collect()
}

/// The input deltas, cropped to each state's `k0 x k0` window at `rows`, `cols`; states whose
/// crops are equal (the same agent footprint at the same phase of the window) share one.
/// Gives the distinct crops position-major, `[patterns * k0 * k0, dc]` as every windowed
/// activation is kept, each state's crop and the number of crops.
fn distinct_crops(
    inputs: &SparseInputs,
    (rows, cols): (&[i64], &[i64]),
    k0: usize,
) -> (Vec<f32>, Vec<u32>, usize) {
    let n = inputs.states.len();
    let dc = inputs.delta_channels.len();
    let crop = dc * k0 * k0;
    let mut delta = Vec::new();
    let mut seen: HashMap<Vec<u32>, u32> = HashMap::new();
    let mut pattern = Vec::with_capacity(n);
    for (s, entries) in inputs.states.iter().enumerate() {
        let mut one = vec![0f32; crop];
        for &(ch, r, c, v) in entries {
            let i = (r as i64 - rows[s]) as usize;
            let j = (c as i64 - cols[s]) as usize;
            one[(ch * k0 + i) * k0 + j] = v;
        }
        let key: Vec<u32> = one.iter().map(|x| x.to_bits()).collect();
        let next = seen.len() as u32;
        let id = *seen.entry(key).or_insert_with(|| {
            delta.push(one);
            next
        });
        pattern.push(id);
    }
    let n_patterns = delta.len();
    let kk0 = k0 * k0;
    let mut delta_pm = vec![0f32; n_patterns * crop];
    for (id, one) in delta.iter().enumerate() {
        for ch in 0..dc {
            for q in 0..kk0 {
                delta_pm[(id * kk0 + q) * dc + ch] = one[ch * kk0 + q];
            }
        }
    }
    (delta_pm, pattern, n_patterns)
}

/// Each conv block's plan for `strides`: its windows on its output map (the origins `rows`,
/// `cols` moved down each layer), the first conv on the distinct crops only.
fn plan_layers(
    inputs: &SparseInputs,
    strides: &[usize],
    (rows, cols): (&mut [i64], &mut [i64]),
    k0: usize,
    pattern: Vec<u32>,
    n_patterns: usize,
) -> Result<Vec<LayerPlan>, NetError> {
    let n = inputs.states.len();
    let (mut h, mut w, mut k) = (inputs.rows, inputs.cols, k0);
    let mut layers = Vec::new();
    let mut source = Some((pattern, n_patterns));
    for &s in strides {
        let k_out = (k + 1) / s + 1;
        h = (h - 1) / s + 1;
        w = (w - 1) / s + 1;
        for o in rows.iter_mut().chain(cols.iter_mut()) {
            *o = (*o - 1).div_euclid(s as i64);
        }
        let m = source.as_ref().map_or(n, |x| x.1);
        let origins: Vec<(i64, i64)> = rows.iter().copied().zip(cols.iter().copied()).collect();
        let windows = Windows::new((h, w), k_out, &origins, source.take())
            .ok_or_else(|| NetError::Candle("window plan does not fit".into()))?;
        layers.push(LayerPlan {
            conv: WindowConv {
                m,
                k_in: k,
                k_out,
                stride: s,
            },
            windows: Arc::new(windows),
        });
        k = k_out;
    }
    Ok(layers)
}
