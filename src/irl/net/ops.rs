//! The map-fcn's fused steps as candle custom ops with their own backward, one pass each way:
//! [`Im2col`], a 3x3 convolution's neighbourhoods as shifted row copies; [`BnRelu`], batch norm
//! and ReLU of a channels-first map; [`RowMix`], the weighted row gather
//! `out[i] = sum_c w[i, c] * src[idx[i, c]]` of the bilinear read-out; [`Relu`], whose
//! backward is one masked copy.
//!
//! Built from `index_select` and `broadcast_mul`, candle copies one element at a time, its
//! backward allocates and adds a zero gradient per operand (the constant weights included) and
//! sums over a non-trailing dimension in a strided loop; these ops give the one gradient needed.

use super::custom_op::{apply1, apply1_no_bwd, apply3, Kernel, Result, Slab};
#[cfg(test)]
use candle_core::DType;
use candle_core::{Shape, Tensor};
use std::sync::Arc;

/// The read-out plan: output row `i` mixes rows `idx[i * m + c]` of the source with weights
/// `w[i * m + c]`, `c < m`.
#[derive(Debug, Clone)]
pub struct RowMix {
    idx: Arc<Vec<u32>>,
    w: Arc<Vec<f32>>,
    /// Source rows mixed per output row.
    m: usize,
    /// Rows of the source (the gradient's shape).
    rows: usize,
}

impl RowMix {
    /// A plan of `idx.len() / m` output rows from a source of `rows` rows; `None` if the lengths
    /// disagree or an index is out of range.
    pub fn new(idx: Vec<u32>, w: Vec<f32>, m: usize, rows: usize) -> Option<Self> {
        let fits = m > 0
            && idx.len() == w.len()
            && idx.len().is_multiple_of(m)
            && idx.iter().all(|&i| (i as usize) < rows);
        fits.then(|| RowMix {
            idx: Arc::new(idx),
            w: Arc::new(w),
            m,
            rows,
        })
    }

    /// Output rows.
    pub fn len(&self) -> usize {
        self.idx.len() / self.m
    }

    /// Whether there are no output rows.
    pub fn is_empty(&self) -> bool {
        self.idx.is_empty()
    }

    /// Apply to `src` `[rows, k]` (f32): `[len, k]`, differentiable in `src`.
    pub fn apply(&self, src: &Tensor) -> candle_core::Result<Tensor> {
        apply1(Forward(self.clone()), src)
    }
}

/// Batch norm over the columns of a channels-first `[c, n]` map with scale `gamma` and shift
/// `beta` (`[c]`), then ReLU: `max(0, (x - mean) / sqrt(var + eps) * gamma + beta)` with the
/// biased batch variance, as [`super::layers::BatchNorm`] and `relu` compute it in ten candle
/// ops (whose backward allocates a zero gradient for each); here one pass each way.
#[derive(Debug, Clone, Copy)]
pub struct BnRelu {
    /// The variance floor.
    pub eps: f64,
}

/// Per channel of a `[c, n]` map: mean and `1 / sqrt(var + eps)`, summed in f64.
fn channel_stats(x: &[f32], n: usize, eps: f64) -> Vec<(f32, f32)> {
    x.chunks_exact(n.max(1))
        .map(|row| {
            let mean = row.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
            let var = row.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n as f64;
            (mean as f32, (1.0 / (var + eps).sqrt()) as f32)
        })
        .collect()
}

impl BnRelu {
    /// Apply to `x` `[c, n]`, `gamma` and `beta` `[c]` (f32), differentiable in all three.
    pub fn apply(&self, x: &Tensor, gamma: &Tensor, beta: &Tensor) -> candle_core::Result<Tensor> {
        apply3(*self, x, gamma, beta)
    }
}

impl Kernel<3> for BnRelu {
    const NAME: &'static str = "batch-norm-relu";

    fn forward(&self, [x, gamma, beta]: [Slab<'_>; 3]) -> Result<(Vec<f32>, Shape)> {
        let (c, n) = x.dims2()?;
        let (x, gamma, beta) = (x.v, gamma.v, beta.v);
        if gamma.len() != c || beta.len() != c {
            candle_core::bail!(
                "batch norm: {c} channels, {} scales, {} shifts",
                gamma.len(),
                beta.len()
            );
        }
        let stats = channel_stats(x, n, self.eps);
        let mut out = vec![0f32; c * n];
        for (ci, (dst, src)) in out
            .chunks_exact_mut(n.max(1))
            .zip(x.chunks_exact(n.max(1)))
            .enumerate()
        {
            let (mean, inv) = stats[ci];
            let scale = inv * gamma[ci];
            for (d, &v) in dst.iter_mut().zip(src) {
                *d = ((v - mean) * scale + beta[ci]).max(0.0);
            }
        }
        Ok((out, Shape::from((c, n))))
    }

    fn backward(
        &self,
        [x, gamma, beta]: [&Tensor; 3],
        grad_res: &Tensor,
    ) -> Result<[Option<Tensor>; 3]> {
        let (c, n) = x.dims2()?;
        let xs = x.flatten_all()?.to_vec1::<f32>()?;
        let g = grad_res.flatten_all()?.to_vec1::<f32>()?;
        let gamma_v = gamma.to_vec1::<f32>()?;
        let beta_v = beta.to_vec1::<f32>()?;
        let stats = channel_stats(&xs, n, self.eps);
        let mut dx = vec![0f32; c * n];
        let mut dgamma = vec![0f32; c];
        let mut dbeta = vec![0f32; c];
        let mut dz = vec![0f32; n];
        let mut xhat = vec![0f32; n];
        for ci in 0..c {
            let (mean, inv) = stats[ci];
            let (row, grow) = (&xs[ci * n..(ci + 1) * n], &g[ci * n..(ci + 1) * n]);
            let (mut sb, mut sg) = (0f64, 0f64);
            for p in 0..n {
                xhat[p] = (row[p] - mean) * inv;
                // ReLU passes the gradient where its input is >= 0, as candle's relu does.
                let z = xhat[p] * gamma_v[ci] + beta_v[ci];
                dz[p] = if z >= 0.0 { grow[p] } else { 0.0 };
                sb += dz[p] as f64;
                sg += (dz[p] * xhat[p]) as f64;
            }
            dbeta[ci] = sb as f32;
            dgamma[ci] = sg as f32;
            // dx = gamma * inv / n * (n * dz - sum dz - xhat * sum(dz * xhat)).
            let k = gamma_v[ci] * inv / n as f32;
            let (sb, sg) = (sb as f32, sg as f32);
            for p in 0..n {
                dx[ci * n + p] = k * (n as f32 * dz[p] - sb - xhat[p] * sg);
            }
        }
        let dev = x.device();
        Ok([
            Some(Tensor::from_vec(dx, (c, n), dev)?),
            Some(Tensor::from_vec(dgamma, c, dev)?),
            Some(Tensor::from_vec(dbeta, c, dev)?),
        ])
    }
}

/// `max(0, x)` elementwise; its gradient passes where `x >= 0`, as candle's `relu` does, in one
/// pass (candle's backward builds a zero tensor, a comparison, a cast and a product).
#[derive(Debug, Clone, Copy)]
pub struct Relu;

impl Relu {
    /// Apply to `x` (f32, any shape), differentiable in `x`.
    pub fn apply(x: &Tensor) -> candle_core::Result<Tensor> {
        apply1(Relu, x)
    }
}

impl Kernel<1> for Relu {
    const NAME: &'static str = "relu";

    fn forward(&self, [x]: [Slab<'_>; 1]) -> Result<(Vec<f32>, Shape)> {
        let out = x.v.iter().map(|&v| v.max(0.0)).collect();
        Ok((out, x.layout.shape().clone()))
    }

    fn backward(&self, [arg]: [&Tensor; 1], grad_res: &Tensor) -> Result<[Option<Tensor>; 1]> {
        let x = arg.flatten_all()?.to_vec1::<f32>()?;
        let g = grad_res.flatten_all()?.to_vec1::<f32>()?;
        let out: Vec<f32> = x
            .iter()
            .zip(&g)
            .map(|(&v, &d)| if v >= 0.0 { d } else { 0.0 })
            .collect();
        Ok([Some(Tensor::from_vec(out, arg.dims(), arg.device())?)])
    }
}

/// The gather, `[rows, k] -> [len, k]`.
struct Forward(RowMix);

impl Kernel<1> for Forward {
    const NAME: &'static str = "row-mix";

    fn forward(&self, [src]: [Slab<'_>; 1]) -> Result<(Vec<f32>, Shape)> {
        let (rows, k) = src.dims2()?;
        let plan = &self.0;
        if rows != plan.rows {
            candle_core::bail!("row mix: {rows} source rows, the plan has {}", plan.rows);
        }
        let src = src.v;
        let n = plan.len();
        let mut out = vec![0f32; n * k];
        for (i, dst) in out.chunks_exact_mut(k.max(1)).enumerate().take(n) {
            for c in 0..plan.m {
                let j = i * plan.m + c;
                let (r, w) = (plan.idx[j] as usize, plan.w[j]);
                for (d, s) in dst.iter_mut().zip(&src[r * k..(r + 1) * k]) {
                    *d += w * s;
                }
            }
        }
        Ok((out, Shape::from((n, k))))
    }

    fn backward(&self, _: [&Tensor; 1], grad_res: &Tensor) -> Result<[Option<Tensor>; 1]> {
        Ok([Some(apply1_no_bwd(Backward(self.0.clone()), grad_res)?)])
    }
}

/// The gather's transpose, `[len, k] -> [rows, k]`: a scatter-add.
struct Backward(RowMix);

impl Kernel<1> for Backward {
    const NAME: &'static str = "row-mix-backward";

    fn forward(&self, [grad]: [Slab<'_>; 1]) -> Result<(Vec<f32>, Shape)> {
        let (n, k) = grad.dims2()?;
        let plan = &self.0;
        if n != plan.len() {
            candle_core::bail!("row mix backward: {n} rows, the plan has {}", plan.len());
        }
        let grad = grad.v;
        let mut out = vec![0f32; plan.rows * k];
        for i in 0..n {
            let g = &grad[i * k..(i + 1) * k];
            for c in 0..plan.m {
                let j = i * plan.m + c;
                let (r, w) = (plan.idx[j] as usize, plan.w[j]);
                for (d, s) in out[r * k..(r + 1) * k].iter_mut().zip(g) {
                    *d += w * s;
                }
            }
        }
        Ok((out, Shape::from((plan.rows, k))))
    }
}

/// The 3x3 "same"-padded neighbourhoods of a channels-first `[c, h * w]` map: `[c * 9, h * w]`,
/// row `ci * 9 + o` the channel `ci` shifted by offset `o = 3 * (dy + 1) + (dx + 1)` (zero off
/// the map), the column order of a `[cout, c, 3, 3]` weight seen as `[cout, c * 9]`.
#[derive(Debug, Clone, Copy)]
pub struct Im2col {
    /// Map height.
    pub h: usize,
    /// Map width.
    pub w: usize,
}

impl Im2col {
    /// Apply to `x` `[c, h * w]` (f32), differentiable in `x`.
    pub fn apply(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        apply1(*self, x)
    }

    /// For every offset and map row, `(o, destination start, source start, length)` of the run
    /// of cells that reads inside the map, within one channel's `h * w` values.
    fn runs(&self) -> Vec<(usize, usize, usize, usize)> {
        let (h, w) = (self.h as isize, self.w as isize);
        let mut runs = Vec::with_capacity(9 * self.h);
        for (o, (dy, dx)) in (-1..=1isize)
            .flat_map(|dy| (-1..=1isize).map(move |dx| (dy, dx)))
            .enumerate()
        {
            // Columns c with 0 <= c + dx < w.
            let (c0, c1) = ((-dx).max(0), (w - dx).min(w));
            if c1 <= c0 {
                continue;
            }
            for r in 0..h {
                let rr = r + dy;
                if (0..h).contains(&rr) {
                    let dst = (r * w + c0) as usize;
                    let src = (rr * w + c0 + dx) as usize;
                    runs.push((o, dst, src, (c1 - c0) as usize));
                }
            }
        }
        runs
    }
}

impl Kernel<1> for Im2col {
    const NAME: &'static str = "im2col-3x3";

    fn forward(&self, [x]: [Slab<'_>; 1]) -> Result<(Vec<f32>, Shape)> {
        let (c, hw) = x.dims2()?;
        if hw != self.h * self.w {
            candle_core::bail!("im2col: {hw} cells, the map has {}", self.h * self.w);
        }
        let x = x.v;
        let mut out = vec![0f32; c * 9 * hw];
        let runs = self.runs();
        for ci in 0..c {
            let src = &x[ci * hw..(ci + 1) * hw];
            for &(o, d, s, len) in &runs {
                let row = (ci * 9 + o) * hw;
                out[row + d..row + d + len].copy_from_slice(&src[s..s + len]);
            }
        }
        Ok((out, Shape::from((c * 9, hw))))
    }

    fn backward(&self, _: [&Tensor; 1], grad_res: &Tensor) -> Result<[Option<Tensor>; 1]> {
        Ok([Some(apply1_no_bwd(Col2im(*self), grad_res)?)])
    }
}

/// [`Im2col`]'s transpose, `[c * 9, h * w] -> [c, h * w]`: each shifted row added back.
struct Col2im(Im2col);

impl Kernel<1> for Col2im {
    const NAME: &'static str = "col2im-3x3";

    fn forward(&self, [g]: [Slab<'_>; 1]) -> Result<(Vec<f32>, Shape)> {
        let (c9, hw) = g.dims2()?;
        if hw != self.0.h * self.0.w || !c9.is_multiple_of(9) {
            candle_core::bail!("col2im: shape [{c9}, {hw}] does not fit the map");
        }
        let c = c9 / 9;
        let g = g.v;
        let mut out = vec![0f32; c * hw];
        let runs = self.0.runs();
        for ci in 0..c {
            let dst = &mut out[ci * hw..(ci + 1) * hw];
            for &(o, d, s, len) in &runs {
                let row = (ci * 9 + o) * hw;
                for (x, y) in dst[s..s + len].iter_mut().zip(&g[row + d..row + d + len]) {
                    *x += *y;
                }
            }
        }
        Ok((out, Shape::from((c, hw))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(rng: &mut ChaCha8Rng, dims: (usize, usize)) -> Tensor {
        let v: Vec<f32> = (0..dims.0 * dims.1)
            .map(|_| rng.random_range(-1f32..1.0))
            .collect();
        Tensor::from_vec(v, dims, &Device::Cpu).unwrap()
    }

    fn dot(a: &Tensor, b: &Tensor) -> f64 {
        let a = a.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let b = b.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        a.iter().zip(&b).map(|(x, y)| *x as f64 * *y as f64).sum()
    }

    #[test]
    fn im2col_reads_each_neighbour_or_zero_and_its_gradient_is_the_adjoint() {
        let (c, h, w) = (2, 3, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let x = candle_core::Var::from_tensor(&random(&mut rng, (c, h * w))).unwrap();
        let op = Im2col { h, w };
        let cols = op.apply(x.as_tensor()).unwrap();
        assert_eq!(cols.dims(), &[c * 9, h * w]);
        let xs = x.as_tensor().to_vec2::<f32>().unwrap();
        let got = cols.to_vec2::<f32>().unwrap();
        for ci in 0..c {
            for o in 0..9 {
                let (dy, dx) = (o as isize / 3 - 1, o as isize % 3 - 1);
                for (p, &value) in got[ci * 9 + o].iter().enumerate() {
                    let (r, col) = ((p / w) as isize + dy, (p % w) as isize + dx);
                    let inside = (0..h as isize).contains(&r) && (0..w as isize).contains(&col);
                    let want = if inside {
                        xs[ci][(r * w as isize + col) as usize]
                    } else {
                        0.0
                    };
                    assert_eq!(value, want, "channel {ci} offset {o} cell {p}");
                }
            }
        }
        // d/dx sum(cols * y) is the adjoint applied to y: <im2col(x), y> = <x, grad>.
        let y = random(&mut rng, (c * 9, h * w));
        let grads = (&cols * &y).unwrap().sum_all().unwrap().backward().unwrap();
        let grad = grads.get(x.as_tensor()).unwrap();
        let (lhs, rhs) = (dot(&cols, &y), dot(x.as_tensor(), grad));
        assert!((lhs - rhs).abs() < 1e-4, "{lhs} vs {rhs}");
    }

    #[test]
    fn row_mix_is_the_weighted_sum_of_its_rows_and_its_gradient_the_adjoint() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let src = candle_core::Var::from_tensor(&random(&mut rng, (5, 3))).unwrap();
        // Two output rows of two corners each; row 4 is read twice, row 2 never.
        let mix = RowMix::new(vec![4, 0, 1, 4], vec![0.25, 0.75, 0.5, 0.5], 2, 5).unwrap();
        assert_eq!(mix.len(), 2);
        let out = mix.apply(src.as_tensor()).unwrap();
        let s = src.as_tensor().to_vec2::<f32>().unwrap();
        let got = out.to_vec2::<f32>().unwrap();
        for j in 0..3 {
            assert_eq!(got[0][j], 0.25 * s[4][j] + 0.75 * s[0][j]);
            assert_eq!(got[1][j], 0.5 * s[1][j] + 0.5 * s[4][j]);
        }
        let y = random(&mut rng, (2, 3));
        let grads = (&out * &y).unwrap().sum_all().unwrap().backward().unwrap();
        let grad = grads.get(src.as_tensor()).unwrap();
        let (lhs, rhs) = (dot(&out, &y), dot(src.as_tensor(), grad));
        assert!((lhs - rhs).abs() < 1e-5, "{lhs} vs {rhs}");
        assert_eq!(grad.to_vec2::<f32>().unwrap()[2], vec![0.0; 3]);
        // Plans that do not fit are refused, not run.
        assert!(RowMix::new(vec![5], vec![1.0], 1, 5).is_none());
        assert!(RowMix::new(vec![0, 1], vec![1.0], 1, 5).is_none());
        assert!(RowMix::new(vec![0, 1, 2], vec![1.0; 3], 2, 5).is_none());
        assert!(mix
            .apply(&Tensor::zeros((4, 3), DType::F32, &Device::Cpu).unwrap())
            .is_err());
    }
}
