//! [`WindowConv`]: a strided 3x3 conv inside each window, built and multiplied a few windows
//! at a time.

use super::super::custom_op::{apply2, tensor, Kernel, Result, Slab, View};
use candle_core::{Layout, Shape, Tensor};

/// A 3x3 conv with `stride` and no bias from `m` input windows of side `k_in` (`[m * k_in^2,
/// cin]`) to output windows of side `k_out` (`[m * k_out^2, cout]`) with a weight `[9 * cin,
/// cout]` (row `3 * di + dj` tap-major, then input channel: a `[cout, cin, 3, 3]` weight permuted
/// to `[3, 3, cin, cout]`): output `(i, j)` of tap `(di, dj)` reads window position
/// `(stride * i + di - 2, stride * j + dj - 2)`, zero outside the window. Window starts must be
/// aligned so every state's conv sees its window at the same phase (see `super::window`).
///
/// The im2col is built and multiplied a few windows at a time, each way, so that no
/// `[m * k_out^2, 9 * cin]` matrix (nor its gradient) is ever held whole.
#[derive(Debug, Clone, Copy)]
pub struct WindowConv {
    /// Windows.
    pub m: usize,
    /// Input window side.
    pub k_in: usize,
    /// Output window side.
    pub k_out: usize,
    /// The conv's stride.
    pub stride: usize,
}

/// Output rows of the im2col built at a time: `[4096, 9 * 16]` is 2.4 MB.
pub(super) const CHUNK_ROWS: usize = 4096;

impl WindowConv {
    /// Apply to `x` `[m * k_in^2, cin]` and `weight` `[9 * cin, cout]` (f32), differentiable
    /// in both.
    pub fn apply(&self, x: &Tensor, weight: &Tensor) -> candle_core::Result<Tensor> {
        apply2(*self, x, weight)
    }

    /// For each output position and tap, the input position it reads (within one window).
    pub(super) fn reads(&self) -> Vec<Option<usize>> {
        let at = |o: usize, d: usize| {
            (self.stride * o + d)
                .checked_sub(2)
                .filter(|&x| x < self.k_in)
        };
        let mut reads = Vec::with_capacity(self.k_out * self.k_out * 9);
        for i in 0..self.k_out {
            for j in 0..self.k_out {
                for di in 0..3 {
                    for dj in 0..3 {
                        reads.push(match (at(i, di), at(j, dj)) {
                            (Some(r), Some(c)) => Some(r * self.k_in + c),
                            _ => None,
                        });
                    }
                }
            }
        }
        reads
    }

    /// Check `x` `[m * k_in^2, cin]` and `weight` `[9 * cin, cout]`; give `(cin, cout)`.
    fn dims(&self, lx: &Layout, lw: &Layout) -> candle_core::Result<(usize, usize)> {
        let (r, cin) = lx.shape().dims2()?;
        let (r9, cout) = lw.shape().dims2()?;
        if cin == 0 || cout == 0 || r != self.m * self.k_in * self.k_in || r9 != 9 * cin {
            candle_core::bail!(
                "window conv: input [{r}, {cin}] and weight [{r9}, {cout}] do not fit {} windows of {}",
                self.m,
                self.k_in
            );
        }
        Ok((cin, cout))
    }

    /// The windows handled together, and each chunk's range of windows.
    pub(super) fn chunks(&self) -> impl Iterator<Item = std::ops::Range<usize>> {
        let per = (CHUNK_ROWS / (self.k_out * self.k_out).max(1)).max(1);
        let m = self.m;
        (0..m.div_ceil(per)).map(move |i| i * per..((i + 1) * per).min(m))
    }

    /// The im2col `[windows * k_out^2, 9 * cin]` of the `windows` windows at the start of `x`.
    fn im2col(
        &self,
        x: &[f32],
        cin: usize,
        windows: usize,
        reads: &[Option<usize>],
    ) -> candle_core::Result<Tensor> {
        let (ki, ko) = (self.k_in * self.k_in, self.k_out * self.k_out);
        let rows = windows * ko;
        let mut cols = vec![0f32; rows * 9 * cin];
        for (src, dst) in x
            .chunks_exact((ki * cin).max(1))
            .zip(cols.chunks_exact_mut((ko * 9 * cin).max(1)))
        {
            for (d, r) in dst.chunks_exact_mut(cin.max(1)).zip(reads) {
                if let Some(r) = r {
                    d.copy_from_slice(&src[r * cin..(r + 1) * cin]);
                }
            }
        }
        Tensor::from_vec(cols, (rows, 9 * cin), &candle_core::Device::Cpu)
    }

    /// `windows` as [`WindowConv::im2col`] of `x`, times `weight`, into `out` (their rows).
    pub(super) fn forward_chunk(
        &self,
        x: &[f32],
        cin: usize,
        weight: &Tensor,
        reads: &[Option<usize>],
        out: &mut [f32],
    ) -> candle_core::Result<()> {
        let windows = x.len() / (self.k_in * self.k_in * cin).max(1);
        let y = self.im2col(x, cin, windows, reads)?.matmul(weight)?;
        out.copy_from_slice(View::of(&y).f32()?);
        Ok(())
    }

    /// The backward of [`WindowConv::forward_chunk`] for output gradient `gy` (the chunk's
    /// rows): the weight's gradient added to `gw`, the input's to `gx` (the chunk's rows).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn backward_chunk(
        &self,
        x: &[f32],
        cin: usize,
        weight_t: &Tensor,
        reads: &[Option<usize>],
        gy: &[f32],
        gx: &mut [f32],
        gw: &mut [f32],
    ) -> candle_core::Result<()> {
        let (ki, ko) = (self.k_in * self.k_in, self.k_out * self.k_out);
        let windows = x.len() / (ki * cin).max(1);
        let rows = windows * ko;
        let cout = gy.len() / rows.max(1);
        let gy = Tensor::from_slice(gy, (rows, cout), &candle_core::Device::Cpu)?;
        let cols = self.im2col(x, cin, windows, reads)?;
        let gw_part = cols.t()?.matmul(&gy)?;
        for (a, b) in gw.iter_mut().zip(View::of(&gw_part.contiguous()?).f32()?) {
            *a += b;
        }
        // The columns' gradient added back where each column was read.
        let gcols = gy.matmul(weight_t)?;
        let view = View::of(&gcols);
        for (dst, src) in gx
            .chunks_exact_mut((ki * cin).max(1))
            .zip(view.f32()?.chunks_exact((ko * 9 * cin).max(1)))
        {
            for (gs, r) in src.chunks_exact(cin.max(1)).zip(reads) {
                if let Some(r) = r {
                    for (a, b) in dst[r * cin..(r + 1) * cin].iter_mut().zip(gs) {
                        *a += b;
                    }
                }
            }
        }
        Ok(())
    }
}

impl Kernel<2> for WindowConv {
    const NAME: &'static str = "window-conv";

    fn forward(&self, [x, wt]: [Slab<'_>; 2]) -> Result<(Vec<f32>, Shape)> {
        let (cin, cout) = self.dims(x.layout, wt.layout)?;
        let (x, wt) = (x.v, wt.v);
        let weight = Tensor::from_slice(wt, (9 * cin, cout), &candle_core::Device::Cpu)?;
        let (ki, ko) = (self.k_in * self.k_in, self.k_out * self.k_out);
        let reads = self.reads();
        let mut out = vec![0f32; self.m * ko * cout];
        for w in self.chunks() {
            let xs = &x[w.start * ki * cin..w.end * ki * cin];
            let dst = &mut out[w.start * ko * cout..w.end * ko * cout];
            self.forward_chunk(xs, cin, &weight, &reads, dst)?;
        }
        Ok((out, Shape::from((self.m * ko, cout))))
    }

    fn backward(&self, [x, weight]: [&Tensor; 2], grad: &Tensor) -> Result<[Option<Tensor>; 2]> {
        let (vx, vg) = (View::of(x), View::of(grad));
        let (xs, g) = (vx.f32()?, vg.f32()?);
        let (cin, cout) = self.dims(vx.1, weight.layout())?;
        let (ki, ko) = (self.k_in * self.k_in, self.k_out * self.k_out);
        let reads = self.reads();
        let weight_t = weight.t()?;
        let mut gx = vec![0f32; xs.len()];
        let mut gw = vec![0f32; 9 * cin * cout];
        for w in self.chunks() {
            let (xr, yr) = (
                w.start * ki * cin..w.end * ki * cin,
                w.start * ko * cout..w.end * ko * cout,
            );
            self.backward_chunk(
                &xs[xr.clone()],
                cin,
                &weight_t,
                &reads,
                &g[yr],
                &mut gx[xr],
                &mut gw,
            )?;
        }
        Ok([
            Some(tensor(gx, x.dims(), x)?),
            Some(tensor(gw, weight.dims(), weight)?),
        ])
    }
}
