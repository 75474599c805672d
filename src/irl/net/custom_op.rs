//! The scaffolding every fused op (`super::ops`, `super::window_ops`) shares, written once: a
//! [`Kernel`] says what its op computes on contiguous f32 slices forward and on tensors backward;
//! [`Fused`] turns it into candle's `CustomOp1`, `CustomOp2` or `CustomOp3`, and `apply1`,
//! `apply2`, `apply3` run it on contiguous copies of the arguments.

use candle_core::{CpuStorage, CustomOp1, CustomOp2, CustomOp3, Layout, Shape, Storage, Tensor};

/// candle's result, which every kernel returns.
pub(super) type Result<T> = candle_core::Result<T>;

/// One argument of a forward: its values (the contiguous f32 CPU storage's slice) and layout.
#[derive(Clone, Copy)]
pub(super) struct Slab<'a> {
    /// The values, in the layout's order.
    pub v: &'a [f32],
    /// The argument's layout (its shape).
    pub layout: &'a Layout,
}

impl Slab<'_> {
    /// The argument's two dimensions.
    pub fn dims2(&self) -> Result<(usize, usize)> {
        self.layout.shape().dims2()
    }
}

/// An op of `N` f32 arguments: its forward on their values, its backward on the tensors.
pub(super) trait Kernel<const N: usize> {
    /// The op's name in candle's errors and graphs.
    const NAME: &'static str;

    /// The result's values and shape.
    fn forward(&self, args: [Slab<'_>; N]) -> Result<(Vec<f32>, Shape)>;

    /// Each argument's gradient for the (contiguous) gradient `grad` of the result; by default,
    /// none: the op is only run without backward (a backward's own transpose).
    fn backward(&self, args: [&Tensor; N], grad: &Tensor) -> Result<[Option<Tensor>; N]> {
        let _ = (args, grad);
        Err(candle_core::Error::BackwardNotSupported { op: Self::NAME })
    }
}

/// A [`Kernel`] as candle's custom op of its arity.
pub(super) struct Fused<K>(pub K);

/// The slice of a contiguous f32 CPU storage.
fn f32_slice<'a>(storage: &'a CpuStorage, layout: &Layout) -> Result<&'a [f32]> {
    let CpuStorage::F32(v) = storage else {
        candle_core::bail!("custom ops: f32 tensors only")
    };
    match layout.contiguous_offsets() {
        Some((a, b)) => Ok(&v[a..b]),
        None => candle_core::bail!("custom ops: tensors must be contiguous"),
    }
}

/// An argument of `cpu_fwd` as a [`Slab`].
fn slab<'a>(storage: &'a CpuStorage, layout: &'a Layout) -> Result<Slab<'a>> {
    Ok(Slab {
        v: f32_slice(storage, layout)?,
        layout,
    })
}

/// A forward's values as candle's storage.
fn stored((v, shape): (Vec<f32>, Shape)) -> Result<(CpuStorage, Shape)> {
    Ok((CpuStorage::F32(v), shape))
}

impl<K: Kernel<1>> CustomOp1 for Fused<K> {
    fn name(&self) -> &'static str {
        K::NAME
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout) -> Result<(CpuStorage, Shape)> {
        stored(self.0.forward([slab(s1, l1)?])?)
    }

    fn bwd(&self, arg: &Tensor, _res: &Tensor, grad: &Tensor) -> Result<Option<Tensor>> {
        let [g] = self.0.backward([arg], &grad.contiguous()?)?;
        Ok(g)
    }
}

impl<K: Kernel<2>> CustomOp2 for Fused<K> {
    fn name(&self) -> &'static str {
        K::NAME
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        stored(self.0.forward([slab(s1, l1)?, slab(s2, l2)?])?)
    }

    fn bwd(
        &self,
        a1: &Tensor,
        a2: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let [g1, g2] = self.0.backward([a1, a2], &grad.contiguous()?)?;
        Ok((g1, g2))
    }
}

impl<K: Kernel<3>> CustomOp3 for Fused<K> {
    fn name(&self) -> &'static str {
        K::NAME
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        stored(
            self.0
                .forward([slab(s1, l1)?, slab(s2, l2)?, slab(s3, l3)?])?,
        )
    }

    fn bwd(
        &self,
        a1: &Tensor,
        a2: &Tensor,
        a3: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let [g1, g2, g3] = self.0.backward([a1, a2, a3], &grad.contiguous()?)?;
        Ok((g1, g2, g3))
    }
}

/// Run `kernel` on a contiguous `x`, differentiable through its backward.
pub(super) fn apply1<K>(kernel: K, x: &Tensor) -> Result<Tensor>
where
    K: Kernel<1> + Send + Sync + 'static,
{
    x.contiguous()?.apply_op1(Fused(kernel))
}

/// Run `kernel` on a contiguous `x` with no backward (a backward's own step).
pub(super) fn apply1_no_bwd<K: Kernel<1>>(kernel: K, x: &Tensor) -> Result<Tensor> {
    x.contiguous()?.apply_op1_no_bwd(&Fused(kernel))
}

/// Run `kernel` on contiguous `a` and `b`, differentiable through its backward.
pub(super) fn apply2<K>(kernel: K, a: &Tensor, b: &Tensor) -> Result<Tensor>
where
    K: Kernel<2> + Send + Sync + 'static,
{
    a.contiguous()?.apply_op2(&b.contiguous()?, Fused(kernel))
}

/// Run `kernel` on contiguous `a`, `b` and `c`, differentiable through its backward.
pub(super) fn apply3<K>(kernel: K, a: &Tensor, b: &Tensor, c: &Tensor) -> Result<Tensor>
where
    K: Kernel<3> + Send + Sync + 'static,
{
    a.contiguous()?
        .apply_op3(&b.contiguous()?, &c.contiguous()?, Fused(kernel))
}

/// A tensor's storage held for reading (the backward passes read their arguments in place).
pub(super) struct View<'a>(candle_core::StorageRef<'a>, pub &'a Layout);

impl<'a> View<'a> {
    /// Hold `t`'s storage.
    pub fn of(t: &'a Tensor) -> Self {
        let (s, l) = t.storage_and_layout();
        View(s, l)
    }

    /// The values (a contiguous f32 CPU tensor's).
    pub fn f32(&self) -> Result<&[f32]> {
        match &*self.0 {
            Storage::Cpu(c) => f32_slice(c, self.1),
            _ => candle_core::bail!("hiirl's custom ops: CPU tensors only"),
        }
    }
}

/// `v` as a tensor of `shape` on `like`'s device.
pub(super) fn tensor(v: Vec<f32>, shape: &[usize], like: &Tensor) -> Result<Tensor> {
    Tensor::from_vec(v, shape, like.device())
}
