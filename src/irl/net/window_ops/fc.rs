//! [`WindowFc`]: FC1 of the windows, each read against the slice of FC1's weight at its
//! place on the map.

use super::super::custom_op::{apply2, tensor, Kernel, Result, Slab, View};
use super::plan::Windows;
use candle_core::{Layout, Shape, Tensor};
use std::sync::Arc;

/// FC1 of the windows: from each state's window `[n * k * k, c]` of the final map (one window
/// per state) and FC1's weight laid out by map position `[h * w * c, f]` (row `p * c + ch`),
/// `out[s] = sum_{q, ch} window_s[q, ch] weight[p_s(q) * c + ch]` `[n, f]`, window cells off the
/// map skipped: the product with the window placed on the full map, without placing it.
#[derive(Debug, Clone)]
pub struct WindowFc(pub Arc<Windows>);

impl WindowFc {
    /// Apply to `windows` and `weight` (f32), differentiable in both.
    pub fn apply(&self, windows: &Tensor, weight: &Tensor) -> candle_core::Result<Tensor> {
        apply2(self.clone(), windows, weight)
    }

    /// Check `windows` `[n * k * k, c]` and `weight` `[h * w * c, f]`; give `(c, f)`.
    fn dims(&self, lw: &Layout, lf: &Layout) -> candle_core::Result<(usize, usize)> {
        let win = &self.0;
        let (r, c) = lw.shape().dims2()?;
        let (p, f) = lf.shape().dims2()?;
        if c == 0 || f == 0 || r != win.n() * win.k * win.k || p != win.plane() * c {
            candle_core::bail!("window fc: windows [{r}, {c}] and weight [{p}, {f}] do not fit");
        }
        Ok((c, f))
    }
}

impl Kernel<2> for WindowFc {
    const NAME: &'static str = "window-fc";

    fn forward(&self, [x, wt]: [Slab<'_>; 2]) -> Result<(Vec<f32>, Shape)> {
        let win = &self.0;
        let (c, f) = self.dims(x.layout, wt.layout)?;
        let (x, wt) = (x.v, wt.v);
        let (n, kk) = (win.n(), win.k * win.k);
        let mut out = vec![0f32; n * f];
        for (s, o) in out.chunks_exact_mut(f.max(1)).enumerate() {
            for r in win.runs(s) {
                let xs = &x[(s * kk + r.q) * c..(s * kk + r.q + r.len) * c];
                let ws = &wt[r.p * c * f..(r.p + r.len) * c * f];
                for (&v, wrow) in xs.iter().zip(ws.chunks_exact(f)) {
                    if v != 0.0 {
                        for (a, &b) in o.iter_mut().zip(wrow) {
                            *a += v * b;
                        }
                    }
                }
            }
        }
        Ok((out, Shape::from((n, f))))
    }

    fn backward(
        &self,
        [windows, weight]: [&Tensor; 2],
        grad: &Tensor,
    ) -> Result<[Option<Tensor>; 2]> {
        let win = &self.0;
        let (vx, vw, vg) = (View::of(windows), View::of(weight), View::of(grad));
        let (x, wt, g) = (vx.f32()?, vw.f32()?, vg.f32()?);
        let (c, f) = self.dims(vx.1, vw.1)?;
        let kk = win.k * win.k;
        let mut gx = vec![0f32; x.len()];
        let mut gw = vec![0f32; wt.len()];
        // Subnormal gradients (below 1.2e-38: states the policy hardly reaches, whose
        // visitation is that small) flushed to zero, as each product with one takes the CPU's
        // slow path: on parking that took a training step from 0.52 s to 0.37 s. States with
        // no gradient left are skipped.
        let g: Vec<f32> = g
            .iter()
            .map(|&v| if v.is_subnormal() { 0.0 } else { v })
            .collect();
        for (s, gs) in g.chunks_exact(f.max(1)).enumerate() {
            if gs.iter().all(|&v| v == 0.0) {
                continue;
            }
            for r in win.runs(s) {
                let span = (s * kk + r.q) * c..(s * kk + r.q + r.len) * c;
                let wspan = r.p * c * f..(r.p + r.len) * c * f;
                let rows = gx[span.clone()]
                    .iter_mut()
                    .zip(&x[span])
                    .zip(wt[wspan.clone()].chunks_exact(f))
                    .zip(gw[wspan].chunks_exact_mut(f));
                for (((gxv, &v), wrow), gwrow) in rows {
                    *gxv = dot(wrow, gs);
                    if v != 0.0 {
                        for (a, &b) in gwrow.iter_mut().zip(gs) {
                            *a += v * b;
                        }
                    }
                }
            }
        }
        Ok([
            Some(tensor(gx, windows.dims(), windows)?),
            Some(tensor(gw, weight.dims(), weight)?),
        ])
    }
}

/// `sum a[i] b[i]` in eight interleaved partial sums, so that it runs as vector code.
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    let (a8, b8) = (a.chunks_exact(8), b.chunks_exact(8));
    let rest: f32 = a8
        .remainder()
        .iter()
        .zip(b8.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a8.zip(b8) {
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    acc.iter().sum::<f32>() + rest
}
