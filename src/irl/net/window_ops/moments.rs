//! [`WindowMoments`]: batch norm's mean and variance over every state and position, from the
//! background map and the windows' deltas.

use super::super::custom_op::{apply2, tensor, Kernel, Result, Slab, View};
use super::plan::Windows;
use super::UNROLLED;
use candle_core::{Shape, Tensor};
use std::sync::Arc;

/// Batch norm's per-channel mean and biased variance `[2, c]` over every state's activation
/// `x_s = z + delta_s` at every map position, from the background `z` `[h * w, c]` and the
/// window deltas `[sources * k * k, c]` (zero outside the windows; window cells off the map are
/// not positions and are ignored). Sums in f64, the variance centred at the mean:
/// `n sum (z - mean)^2 + sum_windows (2 (z - mean) + delta) delta`.
#[derive(Debug, Clone)]
pub struct WindowMoments(pub Arc<Windows>);

impl WindowMoments {
    /// Apply to `z` and `delta` (f32), differentiable in both.
    pub fn apply(&self, z: &Tensor, delta: &Tensor) -> candle_core::Result<Tensor> {
        apply2(self.clone(), z, delta)
    }

    /// Per channel `(mean, var)` in f64.
    fn moments(&self, z: &[f32], dz: &[f32], c: usize) -> (Vec<f64>, Vec<f64>) {
        if c == UNROLLED {
            self.moments_n::<UNROLLED>(z, dz, c)
        } else {
            self.moments_n::<0>(z, dz, c)
        }
    }

    /// [`WindowMoments::moments`] with `N > 0` channels known to the compiler.
    fn moments_n<const N: usize>(&self, z: &[f32], dz: &[f32], c: usize) -> (Vec<f64>, Vec<f64>) {
        let c = if N == 0 { c } else { N };
        let win = &self.0;
        let (n, kk) = (win.n(), win.k * win.k);
        let count = (n * win.plane()) as f64;
        let mut sum = vec![0f64; c];
        for row in z.chunks_exact(c) {
            for (a, &v) in sum.iter_mut().zip(row) {
                *a += v as f64;
            }
        }
        for a in &mut sum {
            *a *= n as f64;
        }
        let mut wsum = vec![0f64; c];
        for s in 0..n {
            let base = win.src(s) * kk;
            for r in win.runs(s) {
                let d = &dz[(base + r.q) * c..(base + r.q + r.len) * c];
                for row in d.chunks_exact(c) {
                    for (a, &v) in wsum.iter_mut().zip(row) {
                        *a += v as f64;
                    }
                }
            }
        }
        let mean: Vec<f64> = sum
            .iter()
            .zip(&wsum)
            .map(|(a, b)| (a + b) / count)
            .collect();
        let mut sq = vec![0f64; c];
        for row in z.chunks_exact(c) {
            for ((a, &v), m) in sq.iter_mut().zip(row).zip(&mean) {
                *a += (v as f64 - m).powi(2);
            }
        }
        for a in &mut sq {
            *a *= n as f64;
        }
        let mut cross = vec![0f64; c];
        for s in 0..n {
            let base = win.src(s) * kk;
            for r in win.runs(s) {
                let d = &dz[(base + r.q) * c..(base + r.q + r.len) * c];
                let zc = &z[r.p * c..(r.p + r.len) * c];
                for (drow, zrow) in d.chunks_exact(c).zip(zc.chunks_exact(c)) {
                    for (((a, &dv), &zv), m) in cross.iter_mut().zip(drow).zip(zrow).zip(&mean) {
                        let dv = dv as f64;
                        *a += (2.0 * (zv as f64 - m) + dv) * dv;
                    }
                }
            }
        }
        let var = sq
            .iter()
            .zip(&cross)
            .map(|(a, b)| (a + b) / count)
            .collect();
        (mean, var)
    }
}

impl Kernel<2> for WindowMoments {
    const NAME: &'static str = "window-moments";

    fn forward(&self, [z, dz]: [Slab<'_>; 2]) -> Result<(Vec<f32>, Shape)> {
        let c = self.0.check(z.layout, dz.layout, "window moments")?;
        let (mean, var) = self.moments(z.v, dz.v, c);
        let out = mean.iter().chain(&var).map(|&v| v as f32).collect();
        Ok((out, Shape::from((2, c))))
    }

    /// `d mean / d x = 1 / N` and `d var / d x = 2 (x - mean) / N` for every activation `x`;
    /// the background `z` at `p` is in all `n` states' activations there.
    fn backward(&self, [z, delta]: [&Tensor; 2], grad: &Tensor) -> Result<[Option<Tensor>; 2]> {
        let win = &self.0;
        let (vz, vd, vg) = (View::of(z), View::of(delta), View::of(grad));
        let (zs, dz, g) = (vz.f32()?, vd.f32()?, vg.f32()?);
        let c = win.check(vz.1, vd.1, "window moments backward")?;
        let (mean, _) = self.moments(zs, dz, c);
        let (n, kk) = (win.n(), win.k * win.k);
        let count = (n * win.plane()) as f64;
        let gm: Vec<f64> = g[..c].iter().map(|&v| v as f64 / count).collect();
        let gv: Vec<f64> = g[c..2 * c]
            .iter()
            .map(|&v| 2.0 * v as f64 / count)
            .collect();
        // The windows' deltas summed over the states covering each position, and their gradient.
        let mut covered = vec![0f32; zs.len()];
        let mut gdz = vec![0f32; dz.len()];
        for s in 0..n {
            let base = win.src(s) * kk;
            for r in win.runs(s) {
                let span = (base + r.q) * c..(base + r.q + r.len) * c;
                let zspan = r.p * c..(r.p + r.len) * c;
                for (a, &v) in covered[zspan.clone()].iter_mut().zip(&dz[span.clone()]) {
                    *a += v;
                }
                let rows = gdz[span.clone()]
                    .chunks_exact_mut(c)
                    .zip(dz[span].chunks_exact(c))
                    .zip(zs[zspan].chunks_exact(c));
                for ((grow, drow), zrow) in rows {
                    // Equal lengths, so the loop runs without bounds checks.
                    let (grow, drow, zrow) = (&mut grow[..c], &drow[..c], &zrow[..c]);
                    let (gm, gv, mean) = (&gm[..c], &gv[..c], &mean[..c]);
                    for ch in 0..c {
                        let x = zrow[ch] as f64 + drow[ch] as f64 - mean[ch];
                        grow[ch] += (gm[ch] + gv[ch] * x) as f32;
                    }
                }
            }
        }
        let mut gz = vec![0f32; zs.len()];
        for ((grow, zrow), crow) in gz
            .chunks_exact_mut(c)
            .zip(zs.chunks_exact(c))
            .zip(covered.chunks_exact(c))
        {
            for ch in 0..c {
                let x = n as f64 * (zrow[ch] as f64 - mean[ch]) + crow[ch] as f64;
                grow[ch] = (n as f64 * gm[ch] + gv[ch] * x) as f32;
            }
        }
        Ok([
            Some(tensor(gz, z.dims(), z)?),
            Some(tensor(gdz, delta.dims(), delta)?),
        ])
    }
}
