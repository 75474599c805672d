//! `linear`: a reward linear in fixed per-state features (classic feature-based MaxEnt IRL,
//! Ziebart et al. 2008): `r(s) = theta . f(s)`.
//!
//! The features are what a map says of a state and nothing of where it is: a constant, one
//! indicator per terrain class, and the goal. The reward is then a property of the class,
//! carried across the whole map by construction, which the convolutional nets must learn
//! (and, from a few demonstrations, often do not). Its IRLFF features are the same `f(s)`.
//! On the parking lot: a constant, the goal bay and the share of paint and of obstacles
//! under the car's centre.

use super::features::feature_rows;
use super::{NetError, NetKind, NetOutput, Params, RewardNet};
use crate::world::World;
use candle_core::{Device, Tensor, Var};

/// The safetensors key of the weights.
pub const VAR_NAME: &str = "theta";

/// A reward linear in fixed features.
pub struct Linear {
    params: Params,
    theta: Var,
    features: Tensor,
    width: usize,
}

impl Linear {
    /// Zero weights over `world`'s features on `device` (no symmetry to break, as `tabular`).
    pub fn new(world: &World, device: &Device) -> Result<Self, NetError> {
        let (rows, k) = feature_rows(world);
        let n = world.mdp.n_states;
        let features = Tensor::from_vec(rows, (n, k), device)?;
        let params = Params::new(device);
        let theta = super::zero_f64_var(&params, VAR_NAME, k)?;
        Ok(Linear {
            params,
            theta,
            features,
            width: k,
        })
    }
}

impl RewardNet for Linear {
    fn forward(&self) -> Result<NetOutput, NetError> {
        let theta = self.theta.as_tensor().unsqueeze(1)?;
        let reward = self.features.matmul(&theta)?.squeeze(1)?;
        Ok(NetOutput {
            reward,
            fc1: self.features.clone(),
            penalty: None,
        })
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn kind(&self) -> Option<NetKind> {
        Some(NetKind::Linear)
    }

    fn fc1_width(&self) -> usize {
        self.width
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::irlff::{TrainConfig, Trainer};
    use crate::world::{map_file::load_world, paths, Geometry};

    /// States of one class get one reward, wherever they are; trained on the expert's route,
    /// the costly classes end below plain ground.
    #[test]
    fn the_reward_is_a_property_of_the_class_and_learns_that_mud_costs() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/terrain16.ron");
        let world = load_world(&path).unwrap();
        let mdp = &world.mdp;
        let cfg = TrainConfig::for_world_net(&world, NetKind::Linear);
        let mut t = Trainer::new(&world, cfg, 1).unwrap();
        let demo = paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
        t.train_round(&world.mdp, &[demo], &[], None, |_| {})
            .unwrap();
        let r = t.reward();
        let Geometry::Grid(g) = &world.layout else {
            panic!("a grid")
        };
        let mean = |pick: &dyn Fn(usize) -> bool| {
            let v: Vec<f64> = (0..mdp.n_states)
                .filter(|&s| pick(s))
                .map(|s| r[s])
                .collect();
            for x in &v {
                assert!((x - v[0]).abs() < 1e-9, "one class, one reward");
            }
            v[0]
        };
        let plain = mean(&|s| g.terrain[s].is_none() && !mdp.is_goal[s]);
        for k in 0..g.terrains.len() {
            let cls = mean(&|s| g.terrain[s] == Some(k as u8) && !mdp.is_goal[s]);
            if g.terrains[k].cost > 1.0 {
                assert!(cls < plain, "class {k}: {cls} against plain {plain}");
            }
        }
    }
}
