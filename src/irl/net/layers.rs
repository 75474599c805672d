//! The building blocks of the reward nets: convolution, batch normalisation, dense layers.

use super::NetError;
use candle_core::{DType, Device, Tensor};
use candle_nn::{Init, VarMap};

/// Create (or fetch) a variable of `shape` named `name`; values are set later by `init_weights`.
fn var(varmap: &VarMap, name: &str, shape: &[usize]) -> Result<Tensor, NetError> {
    Ok(varmap.get(shape, name, Init::Const(0.0), DType::F32, &Device::Cpu)?)
}

/// A 2-D convolution with bias: weights `[out, in / groups, k, k]`.
pub struct Conv {
    w: Tensor,
    b: Tensor,
    padding: usize,
    stride: usize,
    groups: usize,
}

impl Conv {
    /// A `k x k` convolution from `cin` to `cout` channels ("same" padding for odd `k`).
    pub fn new(
        varmap: &VarMap,
        name: &str,
        cin: usize,
        cout: usize,
        k: usize,
        stride: usize,
        groups: usize,
    ) -> Result<Self, NetError> {
        Ok(Conv {
            w: var(varmap, &format!("{name}.w"), &[cout, cin / groups, k, k])?,
            b: var(varmap, &format!("{name}.b"), &[cout])?,
            padding: k / 2,
            stride,
            groups,
        })
    }

    /// Apply to `x` of shape `[batch, cin, h, w]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, NetError> {
        let y = x.conv2d(&self.w, self.padding, self.stride, 1, self.groups)?;
        Ok(y.broadcast_add(&self.b.reshape((1, (), 1, 1))?)?)
    }
}

/// Batch normalisation over batch and space with learned scale and shift.
///
/// The nets always see the same complete input (the whole map, or every state's image), so the
/// batch statistics are a fixed function of the weights: no running averages are needed, and
/// training and evaluation compute the very same reward.
pub struct BatchNorm {
    gamma: Tensor,
    beta: Tensor,
}

impl BatchNorm {
    /// Batch norm for `c` channels.
    pub fn new(varmap: &VarMap, name: &str, c: usize) -> Result<Self, NetError> {
        Ok(BatchNorm {
            gamma: var(varmap, &format!("{name}.gamma"), &[c])?,
            beta: var(varmap, &format!("{name}.beta"), &[c])?,
        })
    }

    /// Normalise `x` of shape `[batch, c, h, w]` per channel.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, NetError> {
        let c = x.dims4()?.1;
        let mean = x.mean_keepdim(0)?.mean_keepdim(2)?.mean_keepdim(3)?;
        let centred = x.broadcast_sub(&mean)?;
        let var = centred
            .sqr()?
            .mean_keepdim(0)?
            .mean_keepdim(2)?
            .mean_keepdim(3)?;
        let scale = (var + 1e-5)?
            .sqrt()?
            .recip()?
            .broadcast_mul(&self.gamma.reshape((1, c, 1, 1))?)?;
        Ok(centred
            .broadcast_mul(&scale)?
            .broadcast_add(&self.beta.reshape((1, c, 1, 1))?)?)
    }
}

/// A dense layer `y = x W^T + b`, weights `[out, in]`.
pub struct Dense {
    w: Tensor,
    b: Tensor,
}

impl Dense {
    /// A dense layer from `cin` to `cout` features.
    pub fn new(varmap: &VarMap, name: &str, cin: usize, cout: usize) -> Result<Self, NetError> {
        Ok(Dense {
            w: var(varmap, &format!("{name}.w"), &[cout, cin])?,
            b: var(varmap, &format!("{name}.b"), &[cout])?,
        })
    }

    /// Apply to `x` of shape `[batch, cin]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, NetError> {
        Ok(x.matmul(&self.w.t()?)?.broadcast_add(&self.b)?)
    }
}

/// conv -> batch norm -> ReLU, the paper's block.
pub struct ConvBlock {
    conv: Conv,
    bn: BatchNorm,
}

impl ConvBlock {
    /// A `k x k` block from `cin` to `cout` channels with the given stride.
    pub fn new(
        varmap: &VarMap,
        name: &str,
        cin: usize,
        cout: usize,
        k: usize,
        stride: usize,
    ) -> Result<Self, NetError> {
        Ok(ConvBlock {
            conv: Conv::new(varmap, &format!("{name}.conv"), cin, cout, k, stride, 1)?,
            bn: BatchNorm::new(varmap, &format!("{name}.bn"), cout)?,
        })
    }

    /// Apply to `[batch, cin, h, w]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, NetError> {
        Ok(self.bn.forward(&self.conv.forward(x)?)?.relu()?)
    }
}
