//! A trainer's whole learned state at one moment (the net's weights, theta_f, the planner's warm
//! start and the reward), to go back to when a round made the agent worse.

use super::{TrainError, Trainer, TrainerState};
use crate::irl::net::{restore, snapshot};
use candle_core::{Tensor, Var};

/// What [`Trainer::checkpoint`] copied, for [`Trainer::rollback`].
pub struct Checkpoint {
    vars: Vec<(Var, Tensor)>,
    state: TrainerState,
    reward: Vec<f64>,
}

impl Trainer {
    /// A copy of everything a round changes.
    pub fn checkpoint(&self) -> Result<Checkpoint, TrainError> {
        Ok(Checkpoint {
            vars: snapshot(self.net.varmap())?,
            state: self.state(),
            reward: self.reward.clone(),
        })
    }

    /// Go back to `cp`: the weights, theta_f, warm start and reward it holds.
    pub fn rollback(&mut self, cp: &Checkpoint) -> Result<(), TrainError> {
        restore(&cp.vars)?;
        self.planner
            .set_warm_start(cp.state.planner.clone())
            .map_err(TrainError::Rollback)?;
        self.theta_f.clone_from(&cp.state.theta_f);
        self.reward.clone_from(&cp.reward);
        Ok(())
    }
}
