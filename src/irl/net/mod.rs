//! Reward networks (candle): a CNN maps the world's images to a reward and FC1 features per state.
//!
//! Three models share one interface, [`RewardNet`]:
//! - [`NetKind::StateCnn`], the paper's own: one image per state (walls, goal, the agent), three
//!   conv + batch-norm + ReLU layers (two for parking), then FC1 and FC2.
//! - [`NetKind::MapFcn`], the default for teaching: the same layers run fully convolutionally
//!   over the map once, FC1 and FC2 as 1x1 convolutions, the reward read at each state's place.
//! - [`NetKind::Tabular`], no net at all: one reward parameter per state (Ziebart et al. 2008),
//!   its IRLFF features the one-hot state indicators ([`Features::OneHot`]).
//!
//! Both read their input planes from [`features`]; the nets run on whichever candle `Device`
//! they are built for.

pub mod class_head;
mod custom_op;
pub mod features;
pub mod layers;
pub mod linear;
pub mod map_fcn;
pub mod ops;
pub mod state_cnn;
pub mod tabular;
pub mod window;
pub mod window_ops;

pub use layers::Params;

use crate::choice::{choices, Choice};
use crate::world::World;
use candle_core::{DType, Device, Tensor, Var};
use candle_nn::VarMap;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Errors of building, running or persisting a reward net.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    /// A tensor operation failed (shapes, allocation): candle's message, without its backtrace.
    #[error("reward net: {0}")]
    Candle(String),
    /// The net reads the map's picture, and the world has none (a table world).
    #[error("the `{0}` reward net reads the map's picture, and a table world has none: use `--net tabular` or `--net linear`")]
    NoLayout(&'static str),
    /// The weights file does not fit this net.
    #[error("weights file {path}: {msg}")]
    Weights {
        /// The file.
        path: String,
        /// What is wrong.
        msg: String,
    },
}

impl From<candle_core::Error> for NetError {
    fn from(e: candle_core::Error) -> Self {
        // candle errors carry a backtrace under RUST_BACKTRACE=1: keep the first line only.
        let text = e.to_string();
        NetError::Candle(text.lines().next().unwrap_or("unknown error").to_string())
    }
}

/// Which reward network architecture to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum NetKind {
    /// The paper's per-state CNN: one image per state.
    StateCnn,
    /// A fully convolutional net over the map, read at each state's place (default).
    #[default]
    MapFcn,
    /// One reward parameter per state (classic MaxEnt IRL); learns only where demonstrations and
    /// the policy's visits reach, so it needs teaching where the nets generalise.
    Tabular,
    /// A reward linear in the map's features of each state (a constant, its terrain class, the
    /// goal): feature-based MaxEnt IRL, a property of the class across the whole map.
    Linear,
    /// map-fcn with a class head: the reward linear in the map's features of each state (as
    /// `linear`'s) added to the convolution's, so a class's cost reaches every cell of it.
    ClassFcn,
}

choices!(NetKind {
    StateCnn => "state-cnn",
    MapFcn => "map-fcn",
    Tabular => "tabular",
    Linear => "linear",
    ClassFcn => "class-fcn",
});

impl NetKind {
    /// The CLI / file name of the kind (`state-cnn`, `map-fcn`, `tabular`).
    pub fn name(self) -> &'static str {
        self.choice_name()
    }

    /// Parse `state-cnn`, `map-fcn`, ...: the inverse of [`NetKind::name`] (`tests/house.rs`
    /// holds these names to clap's).
    pub fn parse(s: &str) -> Option<Self> {
        Self::from_name(s)
    }

    /// The Adam learning rate this kind trains with unless the map sets one: 0.01 for the nets
    /// (docs/learning.md, "Reward nets"); 0.05 for `tabular`, where docs/research/terrain measured 0.01
    /// learning too slowly (demonstration NLL 14.4 after a 60-step round against 3.4 at 0.05).
    pub fn default_lr(self) -> f64 {
        match self {
            NetKind::StateCnn | NetKind::MapFcn | NetKind::ClassFcn => 0.01,
            NetKind::Tabular => 0.05,
            NetKind::Linear => 0.05,
        }
    }
}

/// How a model gives its IRLFF features `phi(s)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Features {
    /// `NetOutput::fc1` holds them, `[n_states, fc1_width]`.
    Dense,
    /// `phi(s)` is the indicator of state `s` (`fc1_width = n_states`); `NetOutput::fc1` is an
    /// empty `[n_states, 0]` tensor, so `theta_f . phi(s) = theta_f[s]`, all O(n).
    OneHot,
}

/// Channels of each convolution layer unless told otherwise ([`NetShape::default`]); the fused
/// window ops unroll their channel loops for this count.
pub const DEFAULT_CHANNELS: usize = 16;

/// Layer widths of a reward net.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct NetShape {
    /// Channels of each convolution layer.
    pub channels: usize,
    /// Width of FC1, i.e. the size of the IRLFF features `g_fc1(s)`.
    pub fc1: usize,
}

impl Default for NetShape {
    fn default() -> Self {
        NetShape {
            channels: DEFAULT_CHANNELS,
            fc1: 32,
        }
    }
}

/// Output of one forward pass over all states.
pub struct NetOutput {
    /// Reward `g(theta_d, f)` per state, shape `[n_states]`.
    pub reward: Tensor,
    /// FC1 activations `g_fc1(theta_d, f)` per state, shape `[n_states, fc1]`.
    pub fc1: Tensor,
    /// A scalar the training loss adds (a regulariser of the model's own; none for most).
    pub penalty: Option<Tensor>,
}

/// A reward network bound to one world: its inputs are built once, `forward` evaluates every state.
pub trait RewardNet: Send {
    /// Reward and FC1 features of every state (batch statistics over the whole fixed input).
    fn forward(&self) -> Result<NetOutput, NetError>;
    /// The trainable variables and their initial values.
    fn params(&self) -> &Params;
    /// The trainable variables (and nothing else) live here.
    fn varmap(&self) -> &VarMap {
        self.params().varmap()
    }
    /// Which of hiirl's architectures this is; `None` (the default) for a model of the
    /// caller's ([`Trainer::new_with_net`](crate::irl::irlff::Trainer::new_with_net)).
    fn kind(&self) -> Option<NetKind> {
        None
    }
    /// Width of FC1.
    fn fc1_width(&self) -> usize;
    /// How the IRLFF features are given (dense FC1 activations for the nets).
    fn features(&self) -> Features {
        Features::Dense
    }
}

/// A zero f64 variable `name` of `len` values in `params`, and the handle the net keeps to it
/// (the one-variable models, `tabular` and `linear`, have nothing to initialise from a seed).
pub fn zero_f64_var(params: &Params, name: &str, len: usize) -> Result<Var, NetError> {
    let device = params.device().clone();
    params
        .varmap()
        .get(len, name, candle_nn::Init::Const(0.0), DType::F64, &device)?;
    params
        .varmap()
        .data()
        .lock()
        .expect("varmap lock poisoned")
        .get(name)
        .cloned()
        .ok_or_else(|| NetError::Candle(format!("the variable {name} is missing")))
}

/// Build the reward net of `kind` for `world` on the CPU, its weights drawn from `seed`.
pub fn build_net(
    kind: NetKind,
    world: &World,
    shape: NetShape,
    seed: u64,
) -> Result<Box<dyn RewardNet>, NetError> {
    build_net_on(kind, world, shape, seed, &Device::Cpu)
}

/// Build the reward net of `kind` for `world` on `device`, its weights drawn from `seed`
/// (see [`Params::init`]: the same seed gives the same weights on every device; `tabular`
/// starts at zero, see [`tabular`]). `shape` is ignored by `tabular`.
pub fn build_net_on(
    kind: NetKind,
    world: &World,
    shape: NetShape,
    seed: u64,
    device: &Device,
) -> Result<Box<dyn RewardNet>, NetError> {
    let pictured = matches!(
        kind,
        NetKind::MapFcn | NetKind::StateCnn | NetKind::ClassFcn
    );
    if pictured && matches!(world.layout, crate::world::Geometry::Table(_)) {
        return Err(NetError::NoLayout(kind.name()));
    }
    let net: Box<dyn RewardNet> = match kind {
        NetKind::MapFcn => Box::new(map_fcn::MapFcn::new(world, shape, device)?),
        NetKind::StateCnn => Box::new(state_cnn::StateCnn::new(world, shape, device)?),
        NetKind::Tabular => Box::new(tabular::Tabular::new(&world.mdp, device)?),
        NetKind::Linear => Box::new(linear::Linear::new(world, device)?),
        NetKind::ClassFcn => Box::new(map_fcn::MapFcn::with_class_head(world, shape, device)?),
    };
    net.params().init(seed)?;
    Ok(net)
}

/// The variables of `varmap`, sorted by name.
pub fn sorted_vars(varmap: &VarMap) -> Vec<(String, Var)> {
    let data = varmap.data().lock().expect("varmap lock poisoned");
    let mut vars: Vec<(String, Var)> = data.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
    vars.sort_by(|a, b| a.0.cmp(&b.0));
    vars
}

/// A copy of every variable's value, to roll back a step that went wrong.
pub fn snapshot(varmap: &VarMap) -> Result<Vec<(Var, Tensor)>, NetError> {
    sorted_vars(varmap)
        .into_iter()
        .map(|(_, v)| {
            let t = v.as_tensor().copy()?;
            Ok((v, t))
        })
        .collect()
}

/// Restore a [`snapshot`].
pub fn restore(snap: &[(Var, Tensor)]) -> Result<(), NetError> {
    for (var, t) in snap {
        var.set(t)?;
    }
    Ok(())
}

/// Save the weights as safetensors.
pub fn save_weights(net: &dyn RewardNet, path: &Path) -> Result<(), NetError> {
    net.varmap().save(path).map_err(|e| NetError::Weights {
        path: path.display().to_string(),
        msg: first_line(&e),
    })
}

/// Load weights saved by [`save_weights`] into a net of the same kind and shape.
pub fn load_weights(net: &mut dyn RewardNet, path: &Path) -> Result<(), NetError> {
    let mut varmap = net.varmap().clone();
    varmap.load(path).map_err(|e| NetError::Weights {
        path: path.display().to_string(),
        msg: first_line(&e),
    })
}

fn first_line(e: &candle_core::Error) -> String {
    e.to_string().lines().next().unwrap_or("").to_string()
}

/// Read a `[n]` or `[n, k]` f32 tensor into a flat `Vec<f64>`.
pub fn to_f64(t: &Tensor) -> Result<Vec<f64>, NetError> {
    Ok(t.flatten_all()?.to_dtype(DType::F64)?.to_vec1::<f64>()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_parses_back_from_its_name_and_nothing_else_does() {
        for &k in <NetKind as Choice>::ALL {
            assert_eq!(NetKind::parse(k.name()), Some(k));
        }
        for bad in ["", "Tabular", "tabular ", "map_fcn", "cnn"] {
            assert_eq!(NetKind::parse(bad), None, "{bad:?}");
        }
        assert_eq!(NetKind::Tabular.default_lr(), 0.05);
        assert_eq!(NetKind::MapFcn.default_lr(), 0.01);
        assert_eq!(NetKind::StateCnn.default_lr(), 0.01);
    }
}
