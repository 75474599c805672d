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
use candle_nn::Linear;
use std::collections::HashMap;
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
    /// `[9 * m * k * k]` u32: for each of the 3x3 taps, each of the `m` input crops and each
    /// output position, where the tap reads in the crops flattened to `[c, m * k_in^2 + 1]`
    /// (the last column a zero, read outside the crop): the conv's im2col as one gather.
    taps: Tensor,
    /// `[1, n, k, k]`: 1 where the output window lies inside the image (none if it always does).
    mask: Option<Tensor>,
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
    /// `[delta channels, patterns * k * k]`: the distinct input crops, channel-major.
    delta: Tensor,
    /// `[n]` u32: each state's crop in `delta`.
    pattern: Tensor,
    delta_channels: Range<usize>,
    layers: Vec<LayerPlan>,
    /// Distinct input crops.
    n_patterns: usize,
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
        // The input deltas, cropped to each state's window; states whose crops are equal (the
        // same agent footprint at the same phase of the window) share one.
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
        // Channel-major, `[dc, patterns * k0 * k0]`, as every windowed activation is kept.
        let mut delta_cm = Vec::with_capacity(n_patterns * crop);
        for ch in 0..dc {
            for one in &delta {
                delta_cm.extend_from_slice(&one[ch * k0 * k0..(ch + 1) * k0 * k0]);
            }
        }
        let (mut h, mut w, mut k) = (inputs.rows, inputs.cols, k0);
        let mut layers = Vec::new();
        for (l, &s) in strides.iter().enumerate() {
            let k_out = (k + 1) / s + 1;
            // The first conv runs on the distinct crops only.
            let taps = conv_taps(if l == 0 { n_patterns } else { n }, k, k_out, s);
            h = (h - 1) / s + 1;
            w = (w - 1) / s + 1;
            for o in rows.iter_mut().chain(cols.iter_mut()) {
                *o = (*o - 1).div_euclid(s as i64);
            }
            layers.push(Self::plan_layer(&rows, &cols, (h, w), k_out, taps, device)?);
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
            delta: Tensor::from_vec(delta_cm, (dc, n_patterns * k0 * k0), device)?,
            pattern: Tensor::from_vec(pattern, n, device)?,
            n_patterns,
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
        taps: Vec<u32>,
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
        let mut overhang = false;
        let mut gather = Vec::with_capacity(n * k * k);
        for s in 0..n {
            for i in 0..ki {
                for j in 0..ki {
                    let (y, x) = (rows[s] + i, cols[s] + j);
                    let inside = (0..h as i64).contains(&y) && (0..w as i64).contains(&x);
                    mask.push(if inside { 1f32 } else { 0.0 });
                    overhang |= !inside;
                    gather.push(((y + top as i64) * wc + x + left as i64) as u32);
                }
            }
        }
        let n_taps = taps.len();
        Ok(LayerPlan {
            taps: Tensor::from_vec(taps, n_taps, device)?,
            mask: if overhang {
                Some(Tensor::from_vec(mask, (1, n, k, k), device)?)
            } else {
                None
            },
            canvas: [top, bottom, left, right],
            gather: Tensor::from_vec(gather, n * k * k, device)?,
            k,
        })
    }

    /// Run `blocks` (one per planned stride) and FC1's linear part `fc1`: every state's FC1
    /// input `W x_s + b` `[n, fc1]` (before the ReLU), equal to the reference's per-state batch.
    pub fn forward(&self, blocks: &[ConvBlock], fc1: &Linear) -> candle_core::Result<Tensor> {
        let n = self.n;
        let mut bg = self.background.clone();
        // Deltas channel-major, `[c, m * k * k]` (m = the distinct crops at the input, then n).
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
            let cin = weight.dim(1)?;
            let cols = with_zero(&d)?
                .index_select(&plan.taps, 1)?
                .reshape((cin * 9, ()))?;
            let mut dz = weight.reshape((c, cin * 9))?.matmul(&cols)?;
            if l == 0 {
                // The distinct input crops went through the conv: give each state its own.
                dz = dz
                    .reshape((c, self.n_patterns, ()))?
                    .index_select(&self.pattern, 1)?;
            }
            let k = plan.k;
            let mut dz = dz.reshape((c, n, k, k))?;
            if let Some(mask) = &plan.mask {
                dz = dz.broadcast_mul(mask)?;
            }
            let zc = gather(&z, plan)?;
            // Batch statistics over n states x all positions, from the background and windows.
            let count = (n * h * w) as f64;
            let per_channel = |t: Tensor| t.reshape((c, 1, 1, 1));
            let sum = ((per_channel(z.sum_keepdim((0, 2, 3))?)? * n as f64)? + channel_sum(&dz)?)?;
            let mean = (sum / count)?;
            let mean_bg = mean.reshape((1, c, 1, 1))?;
            let z_cen = z.broadcast_sub(&mean_bg)?;
            let zc_cen = zc.broadcast_sub(&mean)?;
            let bg_sq = (per_channel(z_cen.sqr()?.sum_keepdim((0, 2, 3))?)? * n as f64)?;
            let cross = channel_sum(&(((&zc_cen * 2.0)? + &dz)? * &dz)?)?;
            let var = ((bg_sq + cross)? / count)?;
            let (scale, beta) = block.bn().scale_shift(&var.reshape((1, c, 1, 1))?, c)?;
            bg = z_cen.broadcast_mul(&scale)?.broadcast_add(&beta)?.relu()?;
            let (scale, beta) = (per_channel(scale)?, per_channel(beta)?);
            let affine = |x: &Tensor| x.broadcast_mul(&scale)?.broadcast_add(&beta)?.relu();
            let base = affine(&zc_cen)?;
            let full = affine(&(&zc_cen + &dz)?)?;
            d = (full - base)?.reshape((c, ()))?;
        }
        // FC1: W (b + delta_s) = W b + W delta_s, the deltas placed on the full final map.
        let c = d.dim(0)?;
        let plane = self.final_plane;
        let placed = with_zero(&d)?
            .index_select(&self.scatter, 1)?
            .reshape((c, n, plane))?;
        let w = fc1.weight();
        let f = w.dim(0)?;
        let w_cm = w.reshape((f, c, plane))?.permute((1, 2, 0))?.contiguous()?;
        let windows = placed.matmul(&w_cm)?.sum(0)?;
        let background = bg.reshape((1, c * plane))?.apply(fc1)?;
        windows.broadcast_add(&background)
    }
}

/// The im2col gather of a 3x3 conv with `stride` (zero padding 1 in the image) from `m`
/// input windows of side `k` to output windows of side `k_out`, their starts aligned as
/// [`aligned`] requires: output `(i, j)` of tap `(di, dj)` reads crop position
/// `(stride * i + di - 2, stride * j + dj - 2)`, or the zero column outside the crop.
fn conv_taps(m: usize, k: usize, k_out: usize, stride: usize) -> Vec<u32> {
    let zero = (m * k * k) as u32;
    let mut taps = Vec::with_capacity(9 * m * k_out * k_out);
    let at = |o: usize, d: usize| (stride * o + d).checked_sub(2).filter(|&x| x < k);
    for di in 0..3 {
        for dj in 0..3 {
            for s in 0..m {
                for i in 0..k_out {
                    for j in 0..k_out {
                        taps.push(match (at(i, di), at(j, dj)) {
                            (Some(r), Some(c)) => (s * k * k + r * k + c) as u32,
                            _ => zero,
                        });
                    }
                }
            }
        }
    }
    taps
}

/// `x` `[c, m * k * k]` with a zero column appended, for gathers that read zeros outside.
fn with_zero(x: &Tensor) -> candle_core::Result<Tensor> {
    let c = x.dim(0)?;
    Tensor::cat(&[x, &Tensor::zeros((c, 1), x.dtype(), x.device())?], 1)
}

/// Per-channel sum of `[c, n, k, k]` as `[1, c, 1, 1]`: each window first, then over states, so
/// f32 rounding grows with `k * k + n` rather than `n * k * k` terms in a row.
fn channel_sum(x: &Tensor) -> candle_core::Result<Tensor> {
    x.sum_keepdim((2, 3))?.sum_keepdim(1)
}

/// Each state's output window of the background `z` `[1, c, h, w]`, as `[c, n, k, k]`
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
        .reshape((c, n, k, k))
}
