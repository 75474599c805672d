//! [`WindowTail`]: a window's change of `relu(bn(x))`, the forward and backward kernels that
//! [`super::WindowTailConv`] also runs a few states at a time.

use super::super::custom_op::{apply3, tensor, Kernel, Result, Slab, View};
use super::plan::Windows;
use super::UNROLLED;
use candle_core::{Shape, Tensor};
use std::sync::Arc;

/// A window's change of `relu(bn(x))`: from the background `z` `[h * w, c]`, the window deltas
/// `[sources * k * k, c]` and the batch norm `[3, c]` (mean, scale, shift), each state's
/// `relu(a (z - mean + delta) + b) - relu(a (z - mean) + b)` as `[n * k * k, c]`, zero at window
/// cells off the map. Outside its window a state's activation is the background's, so this is
/// all that differs.
#[derive(Debug, Clone)]
pub struct WindowTail(pub Arc<Windows>);

impl WindowTail {
    /// Apply to `z`, `delta` and `bn` (f32), differentiable in all three.
    pub fn apply(&self, z: &Tensor, delta: &Tensor, bn: &Tensor) -> candle_core::Result<Tensor> {
        apply3(self.clone(), z, delta, bn)
    }
}

pub(super) type BnRows<'a> = (&'a [f32], &'a [f32], &'a [f32]);

/// The `[3, c]` batch norm as (mean, scale, shift) rows.
pub(super) fn bn_rows(bn: &[f32], c: usize) -> candle_core::Result<BnRows<'_>> {
    if bn.len() != 3 * c {
        candle_core::bail!(
            "window tail: {} batch-norm values for {c} channels",
            bn.len()
        );
    }
    Ok((&bn[..c], &bn[c..2 * c], &bn[2 * c..]))
}

/// [`tail_forward_n`], its channel loops unrolled for the nets' [`UNROLLED`] channels.
pub(super) fn tail_forward(
    win: &Windows,
    zd: (&[f32], &[f32]),
    bn: BnRows<'_>,
    states: std::ops::Range<usize>,
    out: &mut [f32],
) {
    if bn.0.len() == UNROLLED {
        tail_forward_n::<UNROLLED>(win, zd, bn, states, out)
    } else {
        tail_forward_n::<0>(win, zd, bn, states, out)
    }
}

/// The tail of `states` into `out` (their rows, `[states.len() * k * k, c]`, zero on entry).
fn tail_forward_n<const N: usize>(
    win: &Windows,
    (z, dz): (&[f32], &[f32]),
    (mean, scale, shift): (&[f32], &[f32], &[f32]),
    states: std::ops::Range<usize>,
    out: &mut [f32],
) {
    // N > 0: the channel count, known to the compiler.
    let c = if N == 0 { mean.len() } else { N };
    let kk = win.k * win.k;
    for (s, dst) in states.zip(out.chunks_exact_mut((kk * c).max(1))) {
        let base = win.src(s) * kk;
        for r in win.runs(s) {
            let dst = &mut dst[r.q * c..(r.q + r.len) * c];
            let d = &dz[(base + r.q) * c..(base + r.q + r.len) * c];
            let zc = &z[r.p * c..(r.p + r.len) * c];
            for ((orow, drow), zrow) in dst
                .chunks_exact_mut(c)
                .zip(d.chunks_exact(c))
                .zip(zc.chunks_exact(c))
            {
                // Equal lengths, so the loop runs without bounds checks.
                let (orow, drow, zrow) = (&mut orow[..c], &drow[..c], &zrow[..c]);
                let (mean, scale, shift) = (&mean[..c], &scale[..c], &shift[..c]);
                for ch in 0..c {
                    let u0 = (zrow[ch] - mean[ch]) * scale[ch] + shift[ch];
                    let u1 = (zrow[ch] - mean[ch] + drow[ch]) * scale[ch] + shift[ch];
                    orow[ch] = u1.max(0.0) - u0.max(0.0);
                }
            }
        }
    }
}

/// The tail's gradients, accumulated over chunks of states.
pub(super) struct TailGrads {
    pub gz: Vec<f32>,
    pub gdz: Vec<f32>,
    /// Per channel, d/d scale and d/d shift.
    gscale: Vec<f64>,
    gshift: Vec<f64>,
}

impl TailGrads {
    pub fn new(z: usize, dz: usize, c: usize) -> Self {
        TailGrads {
            gz: vec![0f32; z],
            gdz: vec![0f32; dz],
            gscale: vec![0f64; c],
            gshift: vec![0f64; c],
        }
    }

    /// The `[3, c]` batch-norm gradient (mean, scale, shift): `d/d mean = -scale d/d shift`.
    pub fn bn(&self, scale: &[f32]) -> Vec<f32> {
        let gmean = self.gshift.iter().zip(scale).map(|(g, &a)| -g * a as f64);
        gmean
            .chain(self.gscale.iter().copied())
            .chain(self.gshift.iter().copied())
            .map(|v| v as f32)
            .collect()
    }
}

/// [`tail_backward_n`], its channel loops unrolled for the nets' [`UNROLLED`] channels.
pub(super) fn tail_backward(
    win: &Windows,
    zd: (&[f32], &[f32]),
    bn: BnRows<'_>,
    states: std::ops::Range<usize>,
    g: &[f32],
    acc: &mut TailGrads,
) {
    if bn.0.len() == UNROLLED {
        tail_backward_n::<UNROLLED>(win, zd, bn, states, g, acc)
    } else {
        tail_backward_n::<0>(win, zd, bn, states, g, acc)
    }
}

/// The backward of [`tail_forward`] for `states` with output gradient `g` (their rows); the
/// ReLUs pass the gradient where their input is `>= 0`, as candle's `relu` does.
fn tail_backward_n<const N: usize>(
    win: &Windows,
    (z, dz): (&[f32], &[f32]),
    (mean, scale, shift): (&[f32], &[f32], &[f32]),
    states: std::ops::Range<usize>,
    g: &[f32],
    acc: &mut TailGrads,
) {
    // N > 0: the channel count, known to the compiler.
    let c = if N == 0 { mean.len() } else { N };
    let kk = win.k * win.k;
    // Per state in f32 (a window's few hundred terms), then over states in f64.
    let mut lscale = vec![0f32; c];
    let mut lshift = vec![0f32; c];
    for (s, gs) in states.zip(g.chunks_exact((kk * c).max(1))) {
        let base = win.src(s) * kk;
        lscale.fill(0.0);
        lshift.fill(0.0);
        for r in win.runs(s) {
            let span = (base + r.q) * c..(base + r.q + r.len) * c;
            let zspan = r.p * c..(r.p + r.len) * c;
            let rows = acc.gdz[span.clone()]
                .chunks_exact_mut(c)
                .zip(acc.gz[zspan.clone()].chunks_exact_mut(c))
                .zip(dz[span].chunks_exact(c))
                .zip(z[zspan].chunks_exact(c))
                .zip(gs[r.q * c..(r.q + r.len) * c].chunks_exact(c));
            for ((((gd, gzr), drow), zrow), grow) in rows {
                tail_back_cell::<N>(
                    gd,
                    gzr,
                    &mut lscale,
                    &mut lshift,
                    (drow, zrow, grow),
                    (mean, scale, shift),
                );
            }
        }
        for ch in 0..c {
            acc.gscale[ch] += lscale[ch] as f64;
            acc.gshift[ch] += lshift[ch] as f64;
        }
    }
}

/// One window cell of [`tail_backward`] over its `c` channels (`N` if not 0), into the
/// gradients `gd`, `gz` and the per-channel sums `lscale`, `lshift`: separate arguments, so
/// the compiler knows they do not overlap and runs the channels as vector code.
#[inline(always)]
fn tail_back_cell<const N: usize>(
    gd: &mut [f32],
    gz: &mut [f32],
    lscale: &mut [f32],
    lshift: &mut [f32],
    (d, z, g): (&[f32], &[f32], &[f32]),
    (mean, scale, shift): BnRows<'_>,
) {
    let c = if N == 0 { gd.len() } else { N };
    // Equal lengths, so the loop runs without bounds checks.
    let (gd, gz, lscale, lshift) = (
        &mut gd[..c],
        &mut gz[..c],
        &mut lscale[..c],
        &mut lshift[..c],
    );
    let (d, z, g) = (&d[..c], &z[..c], &g[..c]);
    let (mean, scale, shift) = (&mean[..c], &scale[..c], &shift[..c]);
    for ch in 0..c {
        let x0 = z[ch] - mean[ch];
        let x1 = x0 + d[ch];
        // Masks as 0 / 1 factors rather than branches.
        let e0 = g[ch] * f32::from(u8::from(x0 * scale[ch] + shift[ch] >= 0.0));
        let e1 = g[ch] * f32::from(u8::from(x1 * scale[ch] + shift[ch] >= 0.0));
        gd[ch] += scale[ch] * e1;
        gz[ch] += scale[ch] * (e1 - e0);
        lscale[ch] += e1 * x1 - e0 * x0;
        lshift[ch] += e1 - e0;
    }
}

impl Kernel<3> for WindowTail {
    const NAME: &'static str = "window-tail";

    fn forward(&self, [z, dz, bn]: [Slab<'_>; 3]) -> Result<(Vec<f32>, Shape)> {
        let win = &self.0;
        let c = win.check(z.layout, dz.layout, "window tail")?;
        let (z, dz) = (z.v, dz.v);
        let bn = bn_rows(bn.v, c)?;
        let (n, kk) = (win.n(), win.k * win.k);
        let mut out = vec![0f32; n * kk * c];
        tail_forward(win, (z, dz), bn, 0..n, &mut out);
        Ok((out, Shape::from((n * kk, c))))
    }

    fn backward(&self, [z, delta, bn]: [&Tensor; 3], grad: &Tensor) -> Result<[Option<Tensor>; 3]> {
        let win = &self.0;
        let (vz, vd, vb, vg) = (View::of(z), View::of(delta), View::of(bn), View::of(grad));
        let (zs, dz, g) = (vz.f32()?, vd.f32()?, vg.f32()?);
        let c = win.check(vz.1, vd.1, "window tail backward")?;
        let rows = bn_rows(vb.f32()?, c)?;
        let mut acc = TailGrads::new(zs.len(), dz.len(), c);
        tail_backward(win, (zs, dz), rows, 0..win.n(), g, &mut acc);
        let gbn = acc.bn(rows.1);
        Ok([
            Some(tensor(acc.gz, z.dims(), z)?),
            Some(tensor(acc.gdz, delta.dims(), delta)?),
            Some(tensor(gbn, bn.dims(), bn)?),
        ])
    }
}
