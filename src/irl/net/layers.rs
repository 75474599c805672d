//! The building blocks of the reward nets: candle's convolution and linear layers, a batch norm
//! over fixed statistics, and the registry that creates their variables and initial values.

use super::NetError;
use candle_core::{DType, Device, Module, Tensor};
use candle_nn::{Conv2d, Conv2dConfig, Init, Linear, VarMap};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// How a variable starts (chosen by the layer that owns it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WeightInit {
    /// Kaiming-normal: `N(0, 2 / fan_in)`.
    KaimingNormal {
        /// Inputs feeding one output.
        fan_in: usize,
    },
    /// Every value the same.
    Const(f32),
}

/// A net's trainable variables on one device, with the initial value each layer chose.
///
/// Layers register variables as they are built; [`Params::init`] then draws the values in
/// sorted-name order, not in construction order, so the draws (and the weights of every saved
/// session and `docs/results` figure) stay what they were when the init was keyed by name.
pub struct Params {
    varmap: VarMap,
    inits: BTreeMap<String, WeightInit>,
    device: Device,
}

impl Params {
    /// An empty set of variables on `device`.
    pub fn new(device: &Device) -> Self {
        Params {
            varmap: VarMap::new(),
            inits: BTreeMap::new(),
            device: device.clone(),
        }
    }

    /// The device the variables (and the net's inputs) live on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The variables, by name (the names are the safetensors keys of saved sessions).
    pub fn varmap(&self) -> &VarMap {
        &self.varmap
    }

    /// Create a variable `name` of `shape` that [`Params::init`] will start at `init`.
    pub fn var(
        &mut self,
        name: &str,
        shape: &[usize],
        init: WeightInit,
    ) -> Result<Tensor, NetError> {
        self.inits.insert(name.to_string(), init);
        Ok(self
            .varmap
            .get(shape, name, Init::Const(0.0), DType::F32, &self.device)?)
    }

    /// Set every variable from a ChaCha8 stream seeded with `seed` (candle's CPU RNG cannot be
    /// seeded), visiting names in sorted order so the draw does not depend on hash order.
    pub fn init(&self, seed: u64) -> Result<(), NetError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let vars = self.varmap.data().lock().expect("varmap lock poisoned");
        for (name, init) in &self.inits {
            let var = &vars[name];
            let dims = var.dims().to_vec();
            let n: usize = dims.iter().product();
            let values: Vec<f32> = match *init {
                WeightInit::KaimingNormal { fan_in } => {
                    let std = (2.0 / fan_in.max(1) as f64).sqrt();
                    (0..n).map(|_| (std * normal(&mut rng)) as f32).collect()
                }
                WeightInit::Const(c) => vec![c; n],
            };
            var.set(&Tensor::from_vec(values, dims, var.device())?)?;
        }
        Ok(())
    }
}

/// A standard normal draw (Box-Muller), so initial weights depend only on the seed.
fn normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A `k x k` convolution from `cin` to `cout` channels with bias ("same" padding for odd `k`):
/// variables `{name}.w` `[cout, cin / groups, k, k]` (Kaiming-normal) and `{name}.b` (zero).
pub fn conv(
    params: &mut Params,
    name: &str,
    (cin, cout): (usize, usize),
    k: usize,
    stride: usize,
    groups: usize,
) -> Result<Conv2d, NetError> {
    let fan_in = cin / groups * k * k;
    let w = params.var(
        &format!("{name}.w"),
        &[cout, cin / groups, k, k],
        WeightInit::KaimingNormal { fan_in },
    )?;
    let b = params.var(&format!("{name}.b"), &[cout], WeightInit::Const(0.0))?;
    let config = Conv2dConfig {
        padding: k / 2,
        stride,
        dilation: 1,
        groups,
        cudnn_fwd_algo: None,
    };
    Ok(Conv2d::new(w, Some(b), config))
}

/// A dense layer `y = x W^T + b` from `cin` to `cout` features: `{name}.w` `[cout, cin]`
/// (Kaiming-normal) and `{name}.b` (zero).
/// `layer` computing in `dtype`: its weights cast, so gradients still reach them.
pub fn linear_to_dtype(layer: &Linear, dtype: DType) -> candle_core::Result<Linear> {
    let bias = layer.bias().map(|b| b.to_dtype(dtype)).transpose()?;
    Ok(Linear::new(layer.weight().to_dtype(dtype)?, bias))
}

/// A dense layer `y = x W^T + b` from `cin` to `cout` features: `{name}.w` `[cout, cin]`
/// (Kaiming-normal) and `{name}.b` (zero).
pub fn dense(params: &mut Params, name: &str, cin: usize, cout: usize) -> Result<Linear, NetError> {
    let w = params.var(
        &format!("{name}.w"),
        &[cout, cin],
        WeightInit::KaimingNormal { fan_in: cin },
    )?;
    let b = params.var(&format!("{name}.b"), &[cout], WeightInit::Const(0.0))?;
    Ok(Linear::new(w, Some(b)))
}

/// Batch normalisation over batch and space with learned scale and shift.
///
/// The nets always see the same complete input (the whole map, or every state's image), so the
/// batch statistics are a fixed function of the weights: no running averages are needed, and
/// training and evaluation compute the very same reward. (candle_nn's `BatchNorm` keeps running
/// statistics, which would make the reward depend on how often it was evaluated.)
pub struct BatchNorm {
    gamma: Tensor,
    beta: Tensor,
}

impl BatchNorm {
    /// Batch norm for `c` channels: `{name}.gamma` (one) and `{name}.beta` (zero).
    pub fn new(params: &mut Params, name: &str, c: usize) -> Result<Self, NetError> {
        Ok(BatchNorm {
            gamma: params.var(&format!("{name}.gamma"), &[c], WeightInit::Const(1.0))?,
            beta: params.var(&format!("{name}.beta"), &[c], WeightInit::Const(0.0))?,
        })
    }

    /// The learned per-channel scale `[c]`.
    pub fn gamma(&self) -> &Tensor {
        &self.gamma
    }

    /// The learned per-channel shift `[c]`.
    pub fn beta(&self) -> &Tensor {
        &self.beta
    }

    /// The per-channel scale `gamma / sqrt(var + eps)` and shift `beta`, both `[1, c, 1, 1]`,
    /// for batch variance `var` (`[1, c, 1, 1]`): `bn(x) = (x - mean) * scale + shift`, as in
    /// [`BatchNorm::forward`], for callers that compute the statistics themselves.
    pub fn scale_shift(&self, var: &Tensor, c: usize) -> candle_core::Result<(Tensor, Tensor)> {
        let scale = (var + BN_EPS)?
            .sqrt()?
            .recip()?
            .broadcast_mul(&self.gamma.reshape((1, c, 1, 1))?)?;
        Ok((scale, self.beta.reshape((1, c, 1, 1))?))
    }
}

/// Batch norm's variance floor.
pub const BN_EPS: f64 = 1e-5;

impl Module for BatchNorm {
    /// Normalise `x` of shape `[batch, c, h, w]` per channel.
    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let c = x.dims4()?.1;
        let mean = x.mean_keepdim(0)?.mean_keepdim(2)?.mean_keepdim(3)?;
        let centred = x.broadcast_sub(&mean)?;
        let var = centred
            .sqr()?
            .mean_keepdim(0)?
            .mean_keepdim(2)?
            .mean_keepdim(3)?;
        let scale = (var + BN_EPS)?
            .sqrt()?
            .recip()?
            .broadcast_mul(&self.gamma.reshape((1, c, 1, 1))?)?;
        centred
            .broadcast_mul(&scale)?
            .broadcast_add(&self.beta.reshape((1, c, 1, 1))?)
    }
}

/// conv -> batch norm -> ReLU, the paper's block.
pub struct ConvBlock {
    conv: Conv2d,
    bn: BatchNorm,
}

impl ConvBlock {
    /// A `k x k` block from `cin` to `cout` channels with the given stride: `{name}.conv.*`,
    /// `{name}.bn.*`.
    pub fn new(
        params: &mut Params,
        name: &str,
        (cin, cout): (usize, usize),
        k: usize,
        stride: usize,
    ) -> Result<Self, NetError> {
        Ok(ConvBlock {
            conv: conv(params, &format!("{name}.conv"), (cin, cout), k, stride, 1)?,
            bn: BatchNorm::new(params, &format!("{name}.bn"), cout)?,
        })
    }
}

impl ConvBlock {
    /// The block's convolution.
    pub fn conv(&self) -> &Conv2d {
        &self.conv
    }

    /// The block's batch norm.
    pub fn bn(&self) -> &BatchNorm {
        &self.bn
    }

    /// The same block computing in `dtype`: its weights cast, so gradients still reach them.
    pub fn to_dtype(&self, dtype: DType) -> candle_core::Result<Self> {
        let bias = self.conv.bias().map(|b| b.to_dtype(dtype)).transpose()?;
        Ok(ConvBlock {
            conv: Conv2d::new(
                self.conv.weight().to_dtype(dtype)?,
                bias,
                *self.conv.config(),
            ),
            bn: BatchNorm {
                gamma: self.bn.gamma.to_dtype(dtype)?,
                beta: self.bn.beta.to_dtype(dtype)?,
            },
        })
    }
}

impl Module for ConvBlock {
    /// Apply to `[batch, cin, h, w]`.
    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        x.apply(&self.conv)?.apply(&self.bn)?.relu()
    }
}
