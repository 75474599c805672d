//! `tabular`: one reward parameter per state, the classic MaxEnt IRL of Ziebart et al. 2008.
//!
//! The "net" is a single f64 variable `reward` of shape `[n_states]`; its IRLFF features are the
//! one-hot state indicators ([`Features::OneHot`]), so the trainer adds theta_f per state and
//! never builds an `n x n` matrix. The variable lives in a candle `VarMap` like the nets' weights,
//! so `save_weights`/`load_weights` (safetensors) and the trainer's Adam step work unchanged.
//!
//! Initial weights are zero whatever the seed: a tabular reward has no symmetry to break (each
//! state's gradient is its own visitation difference), and a random start would only add noise
//! to the states no demonstration reaches, which a tabular model can never correct.

use super::{Features, NetError, NetKind, NetOutput, Params, RewardNet};
use crate::world::Mdp;
use candle_core::{DType, Device, Tensor, Var};

/// The safetensors key of the per-state reward.
pub const VAR_NAME: &str = "reward";

/// One reward parameter per state.
pub struct Tabular {
    params: Params,
    reward: Var,
    n_states: usize,
}

impl Tabular {
    /// A zero reward for every state of `mdp` on `device` (a per-state reward reads nothing
    /// else of a world, so it learns on an MDP of one's own as on a map's).
    pub fn new(mdp: &Mdp, device: &Device) -> Result<Self, NetError> {
        let n = mdp.n_states;
        let params = Params::new(device);
        let reward = super::zero_f64_var(&params, VAR_NAME, n)?;
        Ok(Tabular {
            params,
            reward,
            n_states: n,
        })
    }
}

impl RewardNet for Tabular {
    /// The reward is the variable itself; `fc1` is an empty `[n, 0]` tensor (one-hot features).
    fn forward(&self) -> Result<NetOutput, NetError> {
        let reward = self.reward.as_tensor().clone();
        let fc1 = Tensor::zeros((self.n_states, 0), DType::F64, reward.device())?;
        Ok(NetOutput {
            reward,
            fc1,
            penalty: None,
        })
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn kind(&self) -> Option<NetKind> {
        Some(NetKind::Tabular)
    }

    /// One feature per state.
    fn fc1_width(&self) -> usize {
        self.n_states
    }

    fn features(&self) -> Features {
        Features::OneHot
    }
}
