//! IRLFF's hyper-parameters ([`TrainConfig`]): their defaults per world and net, and the
//! ranges a saved or given configuration must lie in ([`limits`]).

use crate::irl::net::{NetKind, NetShape};
use crate::irl::optimal::Act;
use crate::irl::PlannerConfig;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Hyper-parameters of reward learning (the paper gives none; defaults chosen by measurement,
/// see docs/learning.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Reward net architecture.
    pub net: NetKind,
    /// Layer widths.
    pub shape: NetShape,
    /// Adam learning rate for theta_d.
    pub lr: f64,
    /// Gradient steps per round (per IRLFF call).
    pub iters: usize,
    /// Initial lambda of IRLFF (theta_f = difference / lambda).
    pub lambda: f64,
    /// Lambda's annealing factor per iteration.
    pub alpha_lambda: f64,
    /// Lambda's floor.
    pub lambda_min: f64,
    /// Planner used inside training and for the learned policy.
    pub planner: PlannerConfig,
    /// How the agent acts on the learned reward (absent from saves when `soft`, so saves made
    /// before it existed read and write back byte-identical).
    #[serde(skip_serializing_if = "Act::is_soft")]
    pub act: Act,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            net: NetKind::MapFcn,
            shape: NetShape::default(),
            lr: 0.01,
            iters: 60,
            lambda: crate::world::limits::DEFAULT_LAMBDA,
            alpha_lambda: 0.95,
            lambda_min: 100.0,
            planner: PlannerConfig::default(),
            act: Act::Soft,
        }
    }
}

impl TrainConfig {
    /// The defaults, with the map file's `settings` applied (for the default net).
    pub fn for_world(world: &World) -> Self {
        TrainConfig::for_world_net(world, NetKind::default())
    }

    /// The defaults for `net` on `world`: the map file's `settings` where it sets them, else
    /// the net's own learning rate ([`NetKind::default_lr`]: 0.05 for `tabular`, 0.01 for the
    /// nets) and the shared defaults. Use this rather than setting `net` after [`Self::for_world`].
    pub fn for_world_net(world: &World, net: NetKind) -> Self {
        let s = world.settings;
        let d = TrainConfig::default();
        TrainConfig {
            net,
            lr: s.lr.unwrap_or(net.default_lr()),
            iters: s.iters.unwrap_or(d.iters),
            lambda: s.lambda.unwrap_or(d.lambda),
            alpha_lambda: s.alpha_lambda.unwrap_or(d.alpha_lambda),
            lambda_min: s.lambda_min.unwrap_or(d.lambda_min),
            planner: PlannerConfig {
                gamma: s.gamma.unwrap_or(d.planner.gamma),
                ..d.planner
            },
            ..d
        }
    }
}

/// Allowed ranges of the training settings beyond the map's own (those are in
/// [`crate::world::limits`], shared with the map loader): the net's width and the planner's
/// tolerances, which only a save can set. Messages follow `world::limits`' form.
pub mod limits {
    /// Convolution channels of the reward net: 1 to 256 (a save asking for 100 000 built a
    /// net of 4.8 GB before its weights were checked).
    pub const CHANNELS: std::ops::RangeInclusive<usize> = 1..=256;
    /// FC1 width (IRLFF's feature count): 1 to 1024.
    pub const FC1: std::ops::RangeInclusive<usize> = 1..=1024;
    /// Soft value iteration's sweep cap: 1 to 1 000 000.
    pub const MAX_SWEEPS: std::ops::RangeInclusive<usize> = 1..=1_000_000;

    /// `Ok` if `v` lies in `range`, else the sentence naming `what`, `v` and the range.
    pub fn count(
        what: &str,
        v: usize,
        range: std::ops::RangeInclusive<usize>,
    ) -> Result<(), String> {
        if range.contains(&v) {
            Ok(())
        } else {
            Err(format!(
                "{what} = {v} is out of range: it must be from {} to {}",
                range.start(),
                range.end()
            ))
        }
    }

    /// `Ok` if the tolerance `v` is greater than 0 and less than 1 (NaN refused).
    pub fn tolerance(what: &str, v: f64) -> Result<(), String> {
        if v > 0.0 && v < 1.0 {
            Ok(())
        } else {
            Err(format!(
                "{what} = {v} is out of range: it must be greater than 0 and less than 1"
            ))
        }
    }
}

impl TrainConfig {
    /// Check every setting (the map's through [`crate::world::limits`], the rest through
    /// [`limits`]); the sentence names the first one out of range.
    pub fn validate(&self) -> Result<(), String> {
        use crate::world::limits as map;
        map::check_lr(self.lr)?;
        map::check_iters(self.iters)?;
        map::check_lambda(self.lambda)?;
        map::check_alpha_lambda(self.alpha_lambda)?;
        map::check_lambda_min(self.lambda_min, self.lambda)?;
        map::check_gamma(self.planner.gamma)?;
        limits::count("net channels", self.shape.channels, limits::CHANNELS)?;
        limits::count("net fc1", self.shape.fc1, limits::FC1)?;
        limits::tolerance("planner vi_tol", self.planner.vi_tol)?;
        limits::tolerance("planner svf_tol", self.planner.svf_tol)?;
        limits::count(
            "planner max_sweeps",
            self.planner.max_sweeps,
            limits::MAX_SWEEPS,
        )?;
        Ok(())
    }
}
