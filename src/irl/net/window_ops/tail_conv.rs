//! [`WindowTailConv`]: [`super::WindowTail`] and the next layer's [`WindowConv`] together, a
//! few states at a time, so the tails are never held whole.

use super::super::custom_op::{apply3, tensor, Kernel, Result, Slab, View};
use super::conv::WindowConv;
use super::plan::Windows;
use super::tail::{bn_rows, tail_backward, tail_forward, BnRows, TailGrads};
use candle_core::{Layout, Shape, Tensor};
use std::sync::Arc;

/// [`WindowTail`](super::WindowTail) followed by [`WindowConv`] (the next layer's conv of the tails), a few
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
        apply3(self.clone(), map_bn, delta, weight)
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

impl Kernel<3> for WindowTailConv {
    const NAME: &'static str = "window-tail-conv";

    fn forward(&self, [map_bn, dz, wt]: [Slab<'_>; 3]) -> Result<(Vec<f32>, Shape)> {
        let (c, cout) = self.dims(map_bn.layout, dz.layout, wt.layout)?;
        let (z, bn) = self.split(map_bn.v, c)?;
        let dz = dz.v;
        let weight = Tensor::from_slice(wt.v, (9 * c, cout), &candle_core::Device::Cpu)?;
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
        Ok((out, Shape::from((conv.m * ko, cout))))
    }

    fn backward(
        &self,
        [map_bn, delta, weight]: [&Tensor; 3],
        grad: &Tensor,
    ) -> Result<[Option<Tensor>; 3]> {
        let (vm, vd, vg) = (View::of(map_bn), View::of(delta), View::of(grad));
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
        Ok([
            Some(tensor(gmap, map_bn.dims(), map_bn)?),
            Some(tensor(acc.gdz, delta.dims(), delta)?),
            Some(tensor(gw, weight.dims(), weight)?),
        ])
    }
}
