//! The per-state CNN computed as one shared background plus a small window per state.
//!
//! Every state's image is the same background (walls, goal, terrain, bays) plus the agent's
//! planes, which are non-zero only near the agent. A 3x3 convolution is linear, so each
//! activation is `background + delta_s` where `delta_s` lives in a window around the agent that
//! grows by the receptive field at each layer: the background goes through the conv once, each
//! state's delta as a small crop `[n, c, k, k]`. Batch norm's per-channel statistics over all
//! states and positions decompose exactly into `n x` background terms plus window terms (the
//! sum of squares with the cross term `background x delta`); after the BN affine and ReLU, a
//! state's activation outside its window equals the background's, so the delta stays in the
//! window. At FC1 the deltas are scattered back onto the full final map and added to the
//! background. Everything is candle ops, so autograd gives the reference's gradients.
//!
//! Windows are placed in absolute coordinates that may overhang the image: positions outside
//! it are masked to zero after each convolution, and the background is read with zero padding
//! there, exactly as the reference's zero-padded convolutions see them. Window offsets are
//! aligned so that every strided convolution sees its crop at the same phase for every state.

use super::layers::ConvBlock;
use super::NetError;
use candle_core::{Device, Tensor};
use std::ops::Range;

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

/// One conv block's window geometry: the crop convolution's padding, the mask of positions
/// inside the image and the indices that read each state's window of the background.
struct LayerPlan {
    stride: usize,
    /// Zeros appended after each crop (before: 2) so the valid crop conv yields the output window.
    pad_after: usize,
    /// `[n, 1, k, k]`: 1 where the output window lies inside the image.
    mask: Tensor,
    /// Zero padding of the background canvas (top, bottom, left, right).
    canvas: [usize; 4],
    /// `[n * k * k]` u32: each window position in the padded background, flattened.
    gather: Tensor,
    /// Output window side.
    k: usize,
}

/// The windowed evaluation of the per-state CNN's conv blocks for one world.
pub struct Windowed {
    n: usize,
    background: Tensor,
    delta: Tensor,
    delta_channels: Range<usize>,
    layers: Vec<LayerPlan>,
    /// `[n * rows_L * cols_L]` u32 into the final deltas flattened to `[c, n * k * k + 1]`
    /// (the last column a zero): places each state's window on the full final map.
    scatter: Tensor,
    final_plane: usize,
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
        let n = inputs.states.len();
        let dc = inputs.delta_channels.len();
        // Bounding box of each state's entries (an empty difference gets an empty box at 0).
        let boxes: Vec<[i64; 4]> = inputs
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
            .collect();
        let mut rows: Vec<i64> = boxes.iter().map(|b| align_start(b[0], strides)).collect();
        let mut cols: Vec<i64> = boxes.iter().map(|b| align_start(b[2], strides)).collect();
        let k0 = boxes
            .iter()
            .zip(rows.iter().zip(&cols))
            .map(|(b, (&r, &c))| (b[1] - r).max(b[3] - c))
            .max()
            .unwrap_or(1)
            .max(1) as usize;
        // The input deltas, cropped to each state's window.
        let mut delta = vec![0f32; n * dc * k0 * k0];
        for (s, entries) in inputs.states.iter().enumerate() {
            for &(ch, r, c, v) in entries {
                let i = (r as i64 - rows[s]) as usize;
                let j = (c as i64 - cols[s]) as usize;
                delta[((s * dc + ch) * k0 + i) * k0 + j] = v;
            }
        }
        let (mut h, mut w, mut k) = (inputs.rows, inputs.cols, k0);
        let mut layers = Vec::new();
        for &s in strides {
            let k_out = (k + 1) / s + 1;
            let pad_after = s * (k_out - 1) + 1 - k;
            h = (h - 1) / s + 1;
            w = (w - 1) / s + 1;
            for o in rows.iter_mut().chain(cols.iter_mut()) {
                *o = (*o - 1).div_euclid(s as i64);
            }
            layers.push(Self::plan_layer(
                &rows,
                &cols,
                (h, w),
                k_out,
                s,
                pad_after,
                device,
            )?);
            k = k_out;
        }
        // Scatter indices of the final windows onto the full final map.
        let kk = k * k;
        let mut scatter = Vec::with_capacity(n * h * w);
        for s in 0..n {
            for y in 0..h as i64 {
                for x in 0..w as i64 {
                    let (i, j) = (y - rows[s], x - cols[s]);
                    let inside = (0..k as i64).contains(&i) && (0..k as i64).contains(&j);
                    scatter.push(if inside {
                        (s * kk) as u32 + (i * k as i64 + j) as u32
                    } else {
                        (n * kk) as u32
                    });
                }
            }
        }
        Ok(Windowed {
            n,
            background: Tensor::from_vec(
                inputs.background.clone(),
                (1, inputs.channels, inputs.rows, inputs.cols),
                device,
            )?,
            delta: Tensor::from_vec(delta, (n, dc, k0, k0), device)?,
            delta_channels: inputs.delta_channels.clone(),
            layers,
            scatter: Tensor::from_vec(scatter, n * h * w, device)?,
            final_plane: h * w,
        })
    }

    /// The mask and gather indices of one layer whose output windows start at `rows`, `cols`.
    fn plan_layer(
        rows: &[i64],
        cols: &[i64],
        (h, w): (usize, usize),
        k: usize,
        stride: usize,
        pad_after: usize,
        device: &Device,
    ) -> Result<LayerPlan, NetError> {
        let n = rows.len();
        let ki = k as i64;
        let over = |os: &[i64], size: usize| {
            let before = os.iter().map(|&o| (-o).max(0)).max().unwrap_or(0);
            let after = os
                .iter()
                .map(|&o| (o + ki - size as i64).max(0))
                .max()
                .unwrap_or(0);
            (before as usize, after as usize)
        };
        let (top, bottom) = over(rows, h);
        let (left, right) = over(cols, w);
        let wc = (w + left + right) as i64;
        let mut mask = Vec::with_capacity(n * k * k);
        let mut gather = Vec::with_capacity(n * k * k);
        for s in 0..n {
            for i in 0..ki {
                for j in 0..ki {
                    let (y, x) = (rows[s] + i, cols[s] + j);
                    let inside = (0..h as i64).contains(&y) && (0..w as i64).contains(&x);
                    mask.push(if inside { 1f32 } else { 0.0 });
                    gather.push(((y + top as i64) * wc + x + left as i64) as u32);
                }
            }
        }
        Ok(LayerPlan {
            stride,
            pad_after,
            mask: Tensor::from_vec(mask, (n, 1, k, k), device)?,
            canvas: [top, bottom, left, right],
            gather: Tensor::from_vec(gather, n * k * k, device)?,
            k,
        })
    }

    /// Run `blocks` (one per planned stride) and return every state's flattened final
    /// activation `[n, c * rows_L * cols_L]`, equal to the reference's per-state batch.
    pub fn forward(&self, blocks: &[ConvBlock]) -> candle_core::Result<Tensor> {
        let n = self.n;
        let mut bg = self.background.clone();
        let mut d = self.delta.clone();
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
            let (p, s) = (plan.pad_after, plan.stride);
            let dz = d
                .pad_with_zeros(2, 2, p)?
                .pad_with_zeros(3, 2, p)?
                .conv2d(&weight, 0, s, 1, 1)?
                .broadcast_mul(&plan.mask)?;
            let zc = gather(&z, plan)?;
            // Batch statistics over n states x all positions, from the background and windows.
            let count = (n * h * w) as f64;
            let sum = ((z.sum_keepdim((0, 2, 3))? * n as f64)? + channel_sum(&dz)?)?;
            let mean = (sum / count)?;
            let z_cen = z.broadcast_sub(&mean)?;
            let zc_cen = zc.broadcast_sub(&mean)?;
            let bg_sq = (z_cen.sqr()?.sum_keepdim((0, 2, 3))? * n as f64)?;
            let cross = channel_sum(&(((&zc_cen * 2.0)? + &dz)? * &dz)?)?;
            let var = ((bg_sq + cross)? / count)?;
            let (scale, beta) = block.bn().scale_shift(&var, c)?;
            let affine = |x: &Tensor| x.broadcast_mul(&scale)?.broadcast_add(&beta)?.relu();
            let base = affine(&zc_cen)?;
            let full = affine(&(&zc_cen + &dz)?)?;
            bg = affine(&z_cen)?;
            d = (full - base)?;
        }
        // FC1's input: the background plus each state's window placed on the full final map.
        let (_, c, k, _) = d.dims4()?;
        let flat = d.transpose(0, 1)?.contiguous()?.reshape((c, n * k * k))?;
        let flat = Tensor::cat(&[flat, Tensor::zeros((c, 1), d.dtype(), d.device())?], 1)?;
        let plane = self.final_plane;
        let placed = flat
            .index_select(&self.scatter, 1)?
            .reshape((c, n, plane))?
            .transpose(0, 1)?
            .contiguous()?
            .reshape((n, c * plane))?;
        placed.broadcast_add(&bg.reshape((1, c * plane))?)
    }
}

/// Per-channel sum of `[n, c, k, k]` as `[1, c, 1, 1]`: each window first, then over states, so
/// f32 rounding grows with `k * k + n` rather than `n * k * k` terms in a row.
fn channel_sum(x: &Tensor) -> candle_core::Result<Tensor> {
    x.sum_keepdim((2, 3))?.sum_keepdim(0)
}

/// Each state's output window of the background `z` `[1, c, h, w]`, as `[n, c, k, k]`
/// (zero where the window overhangs the image).
fn gather(z: &Tensor, plan: &LayerPlan) -> candle_core::Result<Tensor> {
    let [top, bottom, left, right] = plan.canvas;
    let c = z.dims4()?.1;
    let canvas = z
        .pad_with_zeros(2, top, bottom)?
        .pad_with_zeros(3, left, right)?;
    let (_, _, hc, wc) = canvas.dims4()?;
    let k = plan.k;
    let n = plan.gather.dims1()? / (k * k);
    canvas
        .reshape((c, hc * wc))?
        .index_select(&plan.gather, 1)?
        .reshape((c, n, k, k))?
        .transpose(0, 1)?
        .contiguous()
}
