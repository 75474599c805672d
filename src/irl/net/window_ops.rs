//! The windowed per-state CNN's steps ([`super::window`]) as candle custom ops with their own
//! backward, each one pass over the windows each way: [`WindowConv`], a strided 3x3 conv inside
//! each window (im2col and matrix product a few windows at a time); [`WindowMoments`], batch
//! norm's mean and variance over every state and position from the background and the windows;
//! [`WindowTail`], a window's change of `relu(bn(x))`; [`WindowTailConv`], the tail and the next
//! layer's conv together, so the tails are never held whole; [`WindowFc`], FC1 of the windows,
//! each read against the slice of FC1's weight at its place on the map.
//!
//! Windows are kept position-major, `[states * k * k, channels]`, and the background map
//! `[h * w, channels]`, so a row of a window and the stretch of map under it are one contiguous
//! run of memory. Built from candle ops, the same steps gathered through index lists, expanded
//! every window to the full map at FC1 and allocated a zero gradient per operand: most of a
//! parking step was memory traffic, not arithmetic.

use super::ops::f32_slice;
#[cfg(test)]
use candle_core::DType;
use candle_core::{CpuStorage, CustomOp2, CustomOp3, Layout, Shape, Storage, Tensor};
use std::sync::Arc;

/// One stretch of a window row inside the map: window position `q`, map position `p`, `len`
/// cells.
#[derive(Debug, Clone, Copy)]
struct Run {
    q: usize,
    p: usize,
    len: usize,
}

/// Where each state's `k x k` window lies on one layer's `h x w` output map, and which row of a
/// delta tensor holds it.
#[derive(Debug)]
pub struct Windows {
    h: usize,
    w: usize,
    k: usize,
    /// The runs of every state, state `s`'s at `starts[s]..starts[s + 1]`.
    runs: Vec<Run>,
    starts: Vec<usize>,
    /// Each state's window in the delta (`None`: state `s` reads window `s`).
    source: Option<Vec<u32>>,
    /// Windows in the delta.
    sources: usize,
}

impl Windows {
    /// Windows of side `k` starting at `origins` (row, column; they may overhang the map) on an
    /// `h x w` map; state `s` reads delta window `source[s]` of `sources` (or `s` of
    /// `origins.len()`). `None` if a source is out of range or the lengths disagree.
    pub fn new(
        (h, w): (usize, usize),
        k: usize,
        origins: &[(i64, i64)],
        source: Option<(Vec<u32>, usize)>,
    ) -> Option<Self> {
        let n = origins.len();
        if let Some((src, m)) = &source {
            if src.len() != n || src.iter().any(|&r| r as usize >= *m) {
                return None;
            }
        }
        let mut runs = Vec::new();
        let mut starts = Vec::with_capacity(n + 1);
        starts.push(0);
        let (hi, wi, ki) = (h as i64, w as i64, k as i64);
        for &(r0, c0) in origins {
            // Columns j with 0 <= c0 + j < w.
            let (j0, j1) = ((-c0).max(0), (wi - c0).min(ki));
            for i in 0..ki {
                let y = r0 + i;
                if j1 > j0 && (0..hi).contains(&y) {
                    runs.push(Run {
                        q: (i * ki + j0) as usize,
                        p: (y * wi + c0 + j0) as usize,
                        len: (j1 - j0) as usize,
                    });
                }
            }
            starts.push(runs.len());
        }
        let (source, sources) = match source {
            Some((s, m)) => (Some(s), m),
            None => (None, n),
        };
        Some(Windows {
            h,
            w,
            k,
            runs,
            starts,
            source,
            sources,
        })
    }

    /// States.
    pub fn n(&self) -> usize {
        self.starts.len() - 1
    }

    /// Window side.
    pub fn k(&self) -> usize {
        self.k
    }

    /// Cells of the map.
    fn plane(&self) -> usize {
        self.h * self.w
    }

    /// State `s`'s runs.
    fn runs(&self, s: usize) -> &[Run] {
        &self.runs[self.starts[s]..self.starts[s + 1]]
    }

    /// The delta window state `s` reads.
    fn src(&self, s: usize) -> usize {
        self.source.as_ref().map_or(s, |v| v[s] as usize)
    }

    /// Check `map` `[h * w, c]` and a delta `[sources * k * k, c]`; give `c`.
    fn check(&self, map: &Layout, delta: &Layout, what: &str) -> candle_core::Result<usize> {
        let (p, c) = map.shape().dims2()?;
        let (r, c2) = delta.shape().dims2()?;
        if c == 0 || p != self.plane() || c2 != c || r != self.sources * self.k * self.k {
            candle_core::bail!(
                "{what}: map [{p}, {c}] and delta [{r}, {c2}] do not fit {} windows of {} on {}x{}",
                self.sources,
                self.k,
                self.h,
                self.w
            );
        }
        Ok(c)
    }
}

/// A tensor's storage held for reading (the backward passes read their arguments in place).
struct View<'a>(candle_core::StorageRef<'a>, &'a Layout);

impl<'a> View<'a> {
    fn of(t: &'a Tensor) -> Self {
        let (s, l) = t.storage_and_layout();
        View(s, l)
    }

    fn f32(&self) -> candle_core::Result<&[f32]> {
        match &*self.0 {
            Storage::Cpu(c) => f32_slice(c, self.1),
            _ => candle_core::bail!("window ops: CPU tensors only"),
        }
    }
}

fn tensor(v: Vec<f32>, shape: &[usize], like: &Tensor) -> candle_core::Result<Tensor> {
    Tensor::from_vec(v, shape, like.device())
}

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
const CHUNK_ROWS: usize = 4096;

impl WindowConv {
    /// Apply to `x` `[m * k_in^2, cin]` and `weight` `[9 * cin, cout]` (f32), differentiable
    /// in both.
    pub fn apply(&self, x: &Tensor, weight: &Tensor) -> candle_core::Result<Tensor> {
        x.contiguous()?.apply_op2(&weight.contiguous()?, *self)
    }

    /// For each output position and tap, the input position it reads (within one window).
    fn reads(&self) -> Vec<Option<usize>> {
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
    fn chunks(&self) -> impl Iterator<Item = std::ops::Range<usize>> {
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
    fn forward_chunk(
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
    fn backward_chunk(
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

impl CustomOp2 for WindowConv {
    fn name(&self) -> &'static str {
        "window-conv"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (cin, cout) = self.dims(l1, l2)?;
        let (x, wt) = (f32_slice(s1, l1)?, f32_slice(s2, l2)?);
        let weight = Tensor::from_slice(wt, (9 * cin, cout), &candle_core::Device::Cpu)?;
        let (ki, ko) = (self.k_in * self.k_in, self.k_out * self.k_out);
        let reads = self.reads();
        let mut out = vec![0f32; self.m * ko * cout];
        for w in self.chunks() {
            let xs = &x[w.start * ki * cin..w.end * ki * cin];
            let dst = &mut out[w.start * ko * cout..w.end * ko * cout];
            self.forward_chunk(xs, cin, &weight, &reads, dst)?;
        }
        Ok((CpuStorage::F32(out), Shape::from((self.m * ko, cout))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        weight: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let grad = grad.contiguous()?;
        let (vx, vg) = (View::of(x), View::of(&grad));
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
        Ok((
            Some(tensor(gx, x.dims(), x)?),
            Some(tensor(gw, weight.dims(), weight)?),
        ))
    }
}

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
        z.contiguous()?
            .apply_op2(&delta.contiguous()?, self.clone())
    }

    /// Per channel `(mean, var)` in f64.
    fn moments(&self, z: &[f32], dz: &[f32], c: usize) -> (Vec<f64>, Vec<f64>) {
        if c == 16 {
            self.moments_n::<16>(z, dz, c)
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

impl CustomOp2 for WindowMoments {
    fn name(&self) -> &'static str {
        "window-moments"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let c = self.0.check(l1, l2, "window moments")?;
        let (mean, var) = self.moments(f32_slice(s1, l1)?, f32_slice(s2, l2)?, c);
        let out = mean.iter().chain(&var).map(|&v| v as f32).collect();
        Ok((CpuStorage::F32(out), Shape::from((2, c))))
    }

    /// `d mean / d x = 1 / N` and `d var / d x = 2 (x - mean) / N` for every activation `x`;
    /// the background `z` at `p` is in all `n` states' activations there.
    fn bwd(
        &self,
        z: &Tensor,
        delta: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let win = &self.0;
        let grad = grad.contiguous()?;
        let (vz, vd, vg) = (View::of(z), View::of(delta), View::of(&grad));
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
        Ok((
            Some(tensor(gz, z.dims(), z)?),
            Some(tensor(gdz, delta.dims(), delta)?),
        ))
    }
}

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
        z.contiguous()?
            .apply_op3(&delta.contiguous()?, &bn.contiguous()?, self.clone())
    }
}

type BnRows<'a> = (&'a [f32], &'a [f32], &'a [f32]);

/// The `[3, c]` batch norm as (mean, scale, shift) rows.
fn bn_rows(bn: &[f32], c: usize) -> candle_core::Result<BnRows<'_>> {
    if bn.len() != 3 * c {
        candle_core::bail!(
            "window tail: {} batch-norm values for {c} channels",
            bn.len()
        );
    }
    Ok((&bn[..c], &bn[c..2 * c], &bn[2 * c..]))
}

/// [`tail_forward_n`], its channel loops unrolled for the nets' 16 channels.
fn tail_forward(
    win: &Windows,
    zd: (&[f32], &[f32]),
    bn: BnRows<'_>,
    states: std::ops::Range<usize>,
    out: &mut [f32],
) {
    if bn.0.len() == 16 {
        tail_forward_n::<16>(win, zd, bn, states, out)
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
struct TailGrads {
    gz: Vec<f32>,
    gdz: Vec<f32>,
    /// Per channel, d/d scale and d/d shift.
    gscale: Vec<f64>,
    gshift: Vec<f64>,
}

impl TailGrads {
    fn new(z: usize, dz: usize, c: usize) -> Self {
        TailGrads {
            gz: vec![0f32; z],
            gdz: vec![0f32; dz],
            gscale: vec![0f64; c],
            gshift: vec![0f64; c],
        }
    }

    /// The `[3, c]` batch-norm gradient (mean, scale, shift): `d/d mean = -scale d/d shift`.
    fn bn(&self, scale: &[f32]) -> Vec<f32> {
        let gmean = self.gshift.iter().zip(scale).map(|(g, &a)| -g * a as f64);
        gmean
            .chain(self.gscale.iter().copied())
            .chain(self.gshift.iter().copied())
            .map(|v| v as f32)
            .collect()
    }
}

/// [`tail_backward_n`], its channel loops unrolled for the nets' 16 channels.
fn tail_backward(
    win: &Windows,
    zd: (&[f32], &[f32]),
    bn: BnRows<'_>,
    states: std::ops::Range<usize>,
    g: &[f32],
    acc: &mut TailGrads,
) {
    if bn.0.len() == 16 {
        tail_backward_n::<16>(win, zd, bn, states, g, acc)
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

impl CustomOp3 for WindowTail {
    fn name(&self) -> &'static str {
        "window-tail"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let win = &self.0;
        let c = win.check(l1, l2, "window tail")?;
        let (z, dz) = (f32_slice(s1, l1)?, f32_slice(s2, l2)?);
        let bn = bn_rows(f32_slice(s3, l3)?, c)?;
        let (n, kk) = (win.n(), win.k * win.k);
        let mut out = vec![0f32; n * kk * c];
        tail_forward(win, (z, dz), bn, 0..n, &mut out);
        Ok((CpuStorage::F32(out), Shape::from((n * kk, c))))
    }

    fn bwd(
        &self,
        z: &Tensor,
        delta: &Tensor,
        bn: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let win = &self.0;
        let grad = grad.contiguous()?;
        let (vz, vd, vb, vg) = (View::of(z), View::of(delta), View::of(bn), View::of(&grad));
        let (zs, dz, g) = (vz.f32()?, vd.f32()?, vg.f32()?);
        let c = win.check(vz.1, vd.1, "window tail backward")?;
        let rows = bn_rows(vb.f32()?, c)?;
        let mut acc = TailGrads::new(zs.len(), dz.len(), c);
        tail_backward(win, (zs, dz), rows, 0..win.n(), g, &mut acc);
        let gbn = acc.bn(rows.1);
        Ok((
            Some(tensor(acc.gz, z.dims(), z)?),
            Some(tensor(acc.gdz, delta.dims(), delta)?),
            Some(tensor(gbn, bn.dims(), bn)?),
        ))
    }
}

/// [`WindowTail`] followed by [`WindowConv`] (the next layer's conv of the tails), a few
/// states at a time: the tails `[n * k * k, c]` are never held whole, nor their gradient. Takes
/// the background map with its batch norm below it, `[h * w + 3, c]` (the last three rows the
/// mean, scale and shift), the deltas and the conv's weight `[9 * c, cout]`.
#[derive(Debug, Clone)]
pub struct WindowTailConv {
    /// The tails' windows.
    pub tail: Arc<Windows>,
    /// The conv of the tails (its `m` the states).
    pub conv: WindowConv,
}

impl WindowTailConv {
    /// Apply to `map_bn`, `delta` and `weight` (f32), differentiable in all three.
    pub fn apply(
        &self,
        map_bn: &Tensor,
        delta: &Tensor,
        weight: &Tensor,
    ) -> candle_core::Result<Tensor> {
        map_bn
            .contiguous()?
            .apply_op3(&delta.contiguous()?, &weight.contiguous()?, self.clone())
    }

    /// Check the arguments; give `(c, cout)` and the map and batch-norm rows' split point.
    fn dims(&self, l1: &Layout, l2: &Layout, l3: &Layout) -> candle_core::Result<(usize, usize)> {
        let win = &self.tail;
        let (rows, c) = l1.shape().dims2()?;
        let (r, c2) = l2.shape().dims2()?;
        let (r9, cout) = l3.shape().dims2()?;
        let fits = c > 0
            && cout > 0
            && rows == win.plane() + 3
            && c2 == c
            && r == win.sources * win.k * win.k
            && r9 == 9 * c
            && self.conv.m == win.n()
            && self.conv.k_in == win.k;
        if !fits {
            candle_core::bail!("window tail conv: [{rows}, {c}], [{r}, {c2}] and [{r9}, {cout}] do not fit the plan");
        }
        Ok((c, cout))
    }

    /// The map and the batch-norm rows of `map_bn`.
    fn split<'a>(
        &self,
        map_bn: &'a [f32],
        c: usize,
    ) -> candle_core::Result<(&'a [f32], BnRows<'a>)> {
        let (map, bn) = map_bn.split_at(self.tail.plane() * c);
        Ok((map, bn_rows(bn, c)?))
    }
}

impl CustomOp3 for WindowTailConv {
    fn name(&self) -> &'static str {
        "window-tail-conv"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (c, cout) = self.dims(l1, l2, l3)?;
        let (z, bn) = self.split(f32_slice(s1, l1)?, c)?;
        let dz = f32_slice(s2, l2)?;
        let weight =
            Tensor::from_slice(f32_slice(s3, l3)?, (9 * c, cout), &candle_core::Device::Cpu)?;
        let conv = &self.conv;
        let (ki, ko) = (conv.k_in * conv.k_in, conv.k_out * conv.k_out);
        let reads = conv.reads();
        let mut out = vec![0f32; conv.m * ko * cout];
        let mut tails = Vec::new();
        for w in conv.chunks() {
            tails.clear();
            tails.resize(w.len() * ki * c, 0.0);
            let dst = &mut out[w.start * ko * cout..w.end * ko * cout];
            tail_forward(&self.tail, (z, dz), bn, w, &mut tails);
            conv.forward_chunk(&tails, c, &weight, &reads, dst)?;
        }
        Ok((CpuStorage::F32(out), Shape::from((conv.m * ko, cout))))
    }

    fn bwd(
        &self,
        map_bn: &Tensor,
        delta: &Tensor,
        weight: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let grad = grad.contiguous()?;
        let (vm, vd, vg) = (View::of(map_bn), View::of(delta), View::of(&grad));
        let (c, cout) = self.dims(vm.1, vd.1, weight.layout())?;
        let (z, bn) = self.split(vm.f32()?, c)?;
        let (dz, g) = (vd.f32()?, vg.f32()?);
        let conv = &self.conv;
        let (ki, ko) = (conv.k_in * conv.k_in, conv.k_out * conv.k_out);
        let reads = conv.reads();
        let weight_t = weight.t()?;
        let mut acc = TailGrads::new(z.len(), dz.len(), c);
        let mut gw = vec![0f32; 9 * c * cout];
        let (mut tails, mut gtails) = (Vec::new(), Vec::new());
        for w in conv.chunks() {
            tails.clear();
            tails.resize(w.len() * ki * c, 0.0);
            gtails.clear();
            gtails.resize(w.len() * ki * c, 0.0);
            tail_forward(&self.tail, (z, dz), bn, w.clone(), &mut tails);
            let gy = &g[w.start * ko * cout..w.end * ko * cout];
            conv.backward_chunk(&tails, c, &weight_t, &reads, gy, &mut gtails, &mut gw)?;
            tail_backward(&self.tail, (z, dz), bn, w, &gtails, &mut acc);
        }
        let mut gmap = acc.gz.clone();
        gmap.extend(acc.bn(bn.1));
        Ok((
            Some(tensor(gmap, map_bn.dims(), map_bn)?),
            Some(tensor(acc.gdz, delta.dims(), delta)?),
            Some(tensor(gw, weight.dims(), weight)?),
        ))
    }
}

/// FC1 of the windows: from each state's window `[n * k * k, c]` of the final map (one window
/// per state) and FC1's weight laid out by map position `[h * w * c, f]` (row `p * c + ch`),
/// `out[s] = sum_{q, ch} window_s[q, ch] weight[p_s(q) * c + ch]` `[n, f]`, window cells off the
/// map skipped: the product with the window placed on the full map, without placing it.
#[derive(Debug, Clone)]
pub struct WindowFc(pub Arc<Windows>);

impl WindowFc {
    /// Apply to `windows` and `weight` (f32), differentiable in both.
    pub fn apply(&self, windows: &Tensor, weight: &Tensor) -> candle_core::Result<Tensor> {
        windows
            .contiguous()?
            .apply_op2(&weight.contiguous()?, self.clone())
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

impl CustomOp2 for WindowFc {
    fn name(&self) -> &'static str {
        "window-fc"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let win = &self.0;
        let (c, f) = self.dims(l1, l2)?;
        let (x, wt) = (f32_slice(s1, l1)?, f32_slice(s2, l2)?);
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
        Ok((CpuStorage::F32(out), Shape::from((n, f))))
    }

    fn bwd(
        &self,
        windows: &Tensor,
        weight: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let win = &self.0;
        let grad = grad.contiguous()?;
        let (vx, vw, vg) = (View::of(windows), View::of(weight), View::of(&grad));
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
        Ok((
            Some(tensor(gx, windows.dims(), windows)?),
            Some(tensor(gw, weight.dims(), weight)?),
        ))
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

#[cfg(test)]
mod tests {
    //! Each op against its definition written with plain candle ops (dense 0/1 placement
    //! matrices), forward and every gradient through candle's autograd.
    use super::*;
    use candle_core::{Device, Var};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const H: usize = 5;
    const W: usize = 6;
    const K: usize = 3;
    /// Windows overhanging every side, and one inside.
    const ORIGINS: [(i64, i64); 5] = [(-1, -1), (3, 4), (0, 2), (2, -2), (1, 1)];
    /// States 1 and 4 share delta window 1; window 3 of 4 is read by no state.
    const SOURCE: [u32; 5] = [0, 1, 2, 0, 1];

    fn random(rng: &mut ChaCha8Rng, dims: &[usize]) -> Var {
        let v: Vec<f32> = (0..dims.iter().product())
            .map(|_| rng.random_range(-1f32..1.0))
            .collect();
        Var::from_tensor(&Tensor::from_vec(v, dims, &Device::Cpu).unwrap()).unwrap()
    }

    fn windows(shared: bool) -> Arc<Windows> {
        let source = shared.then(|| (SOURCE.to_vec(), 4));
        Arc::new(Windows::new((H, W), K, &ORIGINS, source).unwrap())
    }

    /// `[rows, cols]` with a one at each `(row, col)`.
    fn ones(rows: usize, cols: usize, at: &[(usize, usize)]) -> Tensor {
        let mut v = vec![0f32; rows * cols];
        for &(r, c) in at {
            v[r * cols + c] = 1.0;
        }
        Tensor::from_vec(v, (rows, cols), &Device::Cpu).unwrap()
    }

    /// Every window cell on the map: `(state, window cell q, map cell p, delta row)`.
    fn cells(win: &Windows) -> Vec<(usize, usize, usize, usize)> {
        let mut out = Vec::new();
        for (s, &(r0, c0)) in ORIGINS.iter().enumerate() {
            for q in 0..K * K {
                let (y, x) = (r0 + (q / K) as i64, c0 + (q % K) as i64);
                if (0..H as i64).contains(&y) && (0..W as i64).contains(&x) {
                    let p = (y * W as i64 + x) as usize;
                    out.push((s, q, p, win.src(s) * K * K + q));
                }
            }
        }
        out
    }

    /// Each state's full activations `[n * h * w, c]`: the background plus its placed delta.
    fn activations(win: &Windows, z: &Tensor, delta: &Tensor) -> Tensor {
        let n = ORIGINS.len();
        let at: Vec<_> = cells(win)
            .iter()
            .map(|&(s, _, p, d)| (s * H * W + p, d))
            .collect();
        let place = ones(n * H * W, delta.dim(0).unwrap(), &at);
        let bg = Tensor::cat(&vec![z; n], 0).unwrap();
        (bg + place.matmul(delta).unwrap()).unwrap()
    }

    fn dot(a: &Tensor, b: &Tensor) -> Tensor {
        (a * b).unwrap().sum_all().unwrap()
    }

    /// Largest difference of two tensors' values.
    fn diff(a: &Tensor, b: &Tensor) -> f32 {
        let a = a.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let b = b.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max)
    }

    /// `got` and `want` (forward values) agree, and so do the gradients of `sum(out * y)` with
    /// respect to each of `vars`, to `tol`.
    fn agree(got: &Tensor, want: &Tensor, vars: &[&Var], rng: &mut ChaCha8Rng, tol: f32) {
        assert_eq!(got.dims(), want.dims());
        assert!(diff(got, want) <= tol, "forward off by {}", diff(got, want));
        let y = random(rng, got.dims());
        let g1 = dot(got, y.as_tensor()).backward().unwrap();
        let g2 = dot(want, y.as_tensor()).backward().unwrap();
        for (i, v) in vars.iter().enumerate() {
            let (a, b) = (
                g1.get(v.as_tensor()).unwrap(),
                g2.get(v.as_tensor()).unwrap(),
            );
            let scale = b
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap()
                .iter()
                .fold(1f32, |m, v| m.max(v.abs()));
            assert!(
                diff(a, b) <= tol * scale,
                "gradient {i} off by {}",
                diff(a, b)
            );
        }
    }

    #[test]
    fn window_conv_is_the_strided_3x3_conv_inside_each_window_and_so_is_its_gradient() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (stride, k_in) in [(1, 4), (2, 5), (2, 6)] {
            let op = WindowConv {
                m: 3,
                k_in,
                k_out: (k_in + 1) / stride + 1,
                stride,
            };
            let (cin, cout) = (2, 3);
            let x = random(&mut rng, &[op.m * k_in * k_in, cin]);
            let w = random(&mut rng, &[9 * cin, cout]);
            let got = op.apply(x.as_tensor(), w.as_tensor()).unwrap();
            // The definition: each (window, output cell, tap, channel) reads one input value.
            let ko = op.k_out * op.k_out;
            let mut at = Vec::new();
            for win in 0..op.m {
                for o in 0..ko {
                    let (i, j) = (o / op.k_out, o % op.k_out);
                    for t in 0..9 {
                        let (r, c) = (stride * i + t / 3, stride * j + t % 3);
                        if (2..k_in + 2).contains(&r) && (2..k_in + 2).contains(&c) {
                            let src = win * k_in * k_in + (r - 2) * k_in + (c - 2);
                            at.push(((win * ko + o) * 9 + t, src));
                        }
                    }
                }
            }
            let read = ones(op.m * ko * 9, op.m * k_in * k_in, &at);
            let cols = read
                .matmul(x.as_tensor())
                .unwrap()
                .reshape((op.m * ko, 9 * cin))
                .unwrap();
            let want = cols.matmul(w.as_tensor()).unwrap();
            agree(&got, &want, &[&x, &w], &mut rng, 1e-5);
        }
        // Shapes that do not fit the plan are refused.
        let op = WindowConv {
            m: 2,
            k_in: 3,
            k_out: 5,
            stride: 1,
        };
        let x = Tensor::zeros((17, 2), DType::F32, &Device::Cpu).unwrap();
        let w = Tensor::zeros((18, 3), DType::F32, &Device::Cpu).unwrap();
        assert!(op.apply(&x, &w).is_err());
    }

    #[test]
    fn window_moments_are_the_mean_and_variance_of_every_states_activations() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        // 16 channels take the unrolled path the nets use, 3 the general one.
        for (shared, c) in [(false, 3), (true, 3), (true, 16)] {
            let win = windows(shared);
            let z = random(&mut rng, &[H * W, c]);
            let delta = random(&mut rng, &[win.sources * K * K, c]);
            let got = WindowMoments(win.clone())
                .apply(z.as_tensor(), delta.as_tensor())
                .unwrap();
            let x = activations(&win, z.as_tensor(), delta.as_tensor());
            let mean = x.mean_keepdim(0).unwrap();
            let var = x
                .broadcast_sub(&mean)
                .unwrap()
                .sqr()
                .unwrap()
                .mean_keepdim(0)
                .unwrap();
            let want = Tensor::cat(&[mean, var], 0).unwrap();
            agree(&got, &want, &[&z, &delta], &mut rng, 1e-5);
        }
    }

    #[test]
    fn window_tail_is_each_states_change_of_relu_bn_inside_its_window() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        // 16 channels take the unrolled path the nets use, 3 the general one.
        for (shared, c) in [(false, 3), (true, 3), (true, 16)] {
            let win = windows(shared);
            let n = ORIGINS.len();
            let z = random(&mut rng, &[H * W, c]);
            let delta = random(&mut rng, &[win.sources * K * K, c]);
            let bn = random(&mut rng, &[3, c]);
            let got = WindowTail(win.clone())
                .apply(z.as_tensor(), delta.as_tensor(), bn.as_tensor())
                .unwrap();
            // The definition: the background and each state's delta at its window cells (zero
            // off the map), through relu(scale (x - mean) + shift), the background's subtracted.
            let cs = cells(&win);
            let zc = ones(
                n * K * K,
                H * W,
                &cs.iter()
                    .map(|&(s, q, p, _)| (s * K * K + q, p))
                    .collect::<Vec<_>>(),
            );
            let dc = ones(
                n * K * K,
                delta.dim(0).unwrap(),
                &cs.iter()
                    .map(|&(s, q, _, d)| (s * K * K + q, d))
                    .collect::<Vec<_>>(),
            );
            let on_map = zc.sum_keepdim(1).unwrap();
            let zc = zc.matmul(z.as_tensor()).unwrap();
            let dc = dc.matmul(delta.as_tensor()).unwrap();
            let row = |i| bn.as_tensor().narrow(0, i, 1).unwrap();
            let act = |x: &Tensor| {
                x.broadcast_sub(&row(0))
                    .unwrap()
                    .broadcast_mul(&row(1))
                    .unwrap()
                    .broadcast_add(&row(2))
                    .unwrap()
                    .relu()
                    .unwrap()
            };
            let want = (act(&(&zc + &dc).unwrap()) - act(&zc)).unwrap();
            let want = want.broadcast_mul(&on_map).unwrap();
            agree(&got, &want, &[&z, &delta, &bn], &mut rng, 1e-5);
            // Off the map the tail is zero: state 0's window starts at (-1, -1).
            let first = got.narrow(0, 0, 1).unwrap();
            assert_eq!(diff(&first, &first.zeros_like().unwrap()), 0.0);
        }
    }

    #[test]
    fn window_tail_conv_is_the_tail_then_the_conv_and_so_is_its_gradient() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // More states than one chunk holds, so the chunks' seams are crossed.
        let origins: Vec<(i64, i64)> = (0..1000).map(|s| (s % 5 - 1, s % 7 - 2)).collect();
        let source: Vec<u32> = (0..1000).map(|s| s % 3).collect();
        let tail = Arc::new(Windows::new((H, W), 4, &origins, Some((source, 3))).unwrap());
        for c in [3, 16] {
            let conv = WindowConv {
                m: 1000,
                k_in: 4,
                k_out: 3,
                stride: 2,
            };
            let fused = WindowTailConv {
                tail: tail.clone(),
                conv,
            };
            const { assert!(CHUNK_ROWS / 9 < 1000) };
            let z = random(&mut rng, &[H * W, c]);
            let delta = random(&mut rng, &[3 * 16, c]);
            let bn = random(&mut rng, &[3, c]);
            let w = random(&mut rng, &[9 * c, 5]);
            let map_bn = Tensor::cat(&[z.as_tensor(), bn.as_tensor()], 0).unwrap();
            let got = fused
                .apply(&map_bn, delta.as_tensor(), w.as_tensor())
                .unwrap();
            let tails = WindowTail(tail.clone())
                .apply(z.as_tensor(), delta.as_tensor(), bn.as_tensor())
                .unwrap();
            let want = conv.apply(&tails, w.as_tensor()).unwrap();
            agree(&got, &want, &[&z, &delta, &bn, &w], &mut rng, 1e-5);
        }
    }

    #[test]
    fn window_fc_is_fc1_of_each_window_placed_on_the_full_map() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let win = windows(false);
        let (n, c, f) = (ORIGINS.len(), 3, 4);
        let x = random(&mut rng, &[n * K * K, c]);
        let weight = random(&mut rng, &[H * W * c, f]);
        let got = WindowFc(win.clone())
            .apply(x.as_tensor(), weight.as_tensor())
            .unwrap();
        let at: Vec<_> = cells(&win)
            .iter()
            .map(|&(s, q, p, _)| (s * H * W + p, s * K * K + q))
            .collect();
        let placed = ones(n * H * W, n * K * K, &at)
            .matmul(x.as_tensor())
            .unwrap()
            .reshape((n, H * W * c))
            .unwrap();
        let want = placed.matmul(weight.as_tensor()).unwrap();
        agree(&got, &want, &[&x, &weight], &mut rng, 1e-5);
    }

    #[test]
    fn window_fc_flushes_subnormal_gradients_and_keeps_the_rest() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let win = windows(false);
        let (n, c, f) = (ORIGINS.len(), 3, 4);
        let x = random(&mut rng, &[n * K * K, c]);
        let weight = random(&mut rng, &[H * W * c, f]);
        let out = WindowFc(win.clone())
            .apply(x.as_tensor(), weight.as_tensor())
            .unwrap();
        // State 2's gradient is subnormal, the others' ordinary.
        let mut y: Vec<f32> = (0..n * f).map(|_| rng.random_range(-1f32..1.0)).collect();
        for v in &mut y[2 * f..3 * f] {
            *v *= 1e-39;
            assert!(v.is_subnormal() || *v == 0.0);
        }
        let y = Tensor::from_vec(y.clone(), (n, f), &Device::Cpu).unwrap();
        let grads = dot(&out, &y).backward().unwrap();
        let gx = grads.get(x.as_tensor()).unwrap().to_vec2::<f32>().unwrap();
        let kk = K * K;
        assert!(gx[2 * kk..3 * kk].iter().flatten().all(|&v| v == 0.0));
        // Every other state's gradient is the product with the weight at its place.
        let wt = weight.as_tensor().to_vec2::<f32>().unwrap();
        let yv = y.to_vec2::<f32>().unwrap();
        for &(s, q, p, _) in cells(&win).iter().filter(|cell| cell.0 != 2) {
            for ch in 0..c {
                let want: f32 = (0..f).map(|j| wt[p * c + ch][j] * yv[s][j]).sum();
                assert!(
                    (gx[s * kk + q][ch] - want).abs() <= 1e-5,
                    "state {s} cell {q}"
                );
            }
        }
    }

    #[test]
    fn window_plans_that_do_not_fit_are_refused() {
        assert!(Windows::new((H, W), K, &ORIGINS, Some((vec![0; 4], 1))).is_none());
        assert!(Windows::new((H, W), K, &ORIGINS, Some((SOURCE.to_vec(), 2))).is_none());
        let win = windows(true);
        let z = Tensor::zeros((H * W, 3), DType::F32, &Device::Cpu).unwrap();
        let wrong = Tensor::zeros((5 * K * K, 3), DType::F32, &Device::Cpu).unwrap();
        assert!(WindowMoments(win.clone()).apply(&z, &wrong).is_err());
        let bn = Tensor::zeros((3, 3), DType::F32, &Device::Cpu).unwrap();
        assert!(WindowTail(win.clone()).apply(&z, &wrong, &bn).is_err());
        // No channels: refused rather than divided by.
        let z0 = Tensor::zeros((H * W, 0), DType::F32, &Device::Cpu).unwrap();
        let d0 = Tensor::zeros((4 * K * K, 0), DType::F32, &Device::Cpu).unwrap();
        assert!(WindowMoments(win.clone()).apply(&z0, &d0).is_err());
        let fc = Arc::new(Windows::new((H, W), K, &ORIGINS, None).unwrap());
        let x0 = Tensor::zeros((ORIGINS.len() * K * K, 0), DType::F32, &Device::Cpu).unwrap();
        let w0 = Tensor::zeros((0, 4), DType::F32, &Device::Cpu).unwrap();
        assert!(WindowFc(fc).apply(&x0, &w0).is_err());
    }
}
