//! The class head of `class-fcn`: a reward linear in a state's map features (the
//! [`linear`](super::linear) net's, [`feature_rows`]), added to map-fcn's convolutional reward.
//!
//! map-fcn alone learns corridors round the demonstrations: on generated worlds its reward for
//! one terrain class spans -57..+84, and from an unseen start the agent crosses mud the
//! demonstrations avoided (docs/results/suite). The head carries "this class costs" to every
//! cell of the class, while the convolution keeps its reach for what is not a property of the
//! class. Its weights start at zero, so a fresh `class-fcn` computes map-fcn's reward; an L2
//! penalty on the convolution's reward ([`CONV_PENALTY`]) leaves it only what the class
//! cannot explain.

use super::features::feature_rows;
use super::layers::{Params, WeightInit};
use super::{NetError, NetOutput};
use crate::world::World;
use candle_core::{Device, Tensor};

/// The variable's name: it sorts between map-fcn's `block*` and `fc*` names, and a constant
/// init draws nothing, so map-fcn's weights from a seed are the same with or without the head.
pub const VAR_NAME: &str = "class.theta";

/// How much larger the head's features are than the linear net's: Adam moves each weight by
/// about the learning rate a step, so at map-fcn's 0.01 a scale of 5 moves the head's reward
/// as fast as `linear` learns at its 0.05.
pub const FEATURE_SCALE: f32 = 5.0;

/// The weight of the convolution's L2 penalty, `CONV_PENALTY * sum_s r_conv(s)^2` added to the
/// loss: without it the convolution explains the demonstrations by corridors before the head
/// learns the classes (MaxEnt within 5% of the oracle in 66% of 180 runs on generated worlds of
/// seeds 1-30, and 63% with the convolution's output scaled by 0.01); with a weight of 0.01, 0.1,
/// 1 or 10, 97.8-98.3% (docs/results/suite).
pub const CONV_PENALTY: f64 = 1.0;

/// The head: `reward += features . theta`; the features join FC1's for IRLFF.
pub struct ClassHead {
    theta: Tensor,
    features: Tensor,
    width: usize,
}

impl ClassHead {
    /// The head for `world`, its zero weights registered in `params`.
    pub fn new(world: &World, params: &mut Params, device: &Device) -> Result<Self, NetError> {
        let (rows, k) = feature_rows(world);
        let n = world.mdp.n_states;
        let rows: Vec<f32> = rows.iter().map(|&f| f as f32 * FEATURE_SCALE).collect();
        let features = Tensor::from_vec(rows, (n, k), device)?;
        let theta = params.var(VAR_NAME, &[k], WeightInit::Const(0.0))?;
        Ok(ClassHead {
            theta,
            features,
            width: k,
        })
    }

    /// The features' width (added to FC1's).
    pub fn width(&self) -> usize {
        self.width
    }

    /// The conv reward `[n]` and FC1 features `[n, k]` with the head's reward added, its
    /// features appended, and the convolution's penalty.
    pub fn apply(&self, reward: &Tensor, fc1: &Tensor) -> Result<NetOutput, NetError> {
        let head = self
            .features
            .matmul(&self.theta.unsqueeze(1)?)?
            .squeeze(1)?;
        let penalty = Some((reward.sqr()?.sum_all()? * CONV_PENALTY)?);
        let reward = (reward + head)?;
        let fc1 = Tensor::cat(&[fc1, &self.features], 1)?;
        Ok(NetOutput {
            reward,
            fc1,
            penalty,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::irlff::{TrainConfig, Trainer};
    use crate::irl::net::{build_net, to_f64, NetKind, NetShape};
    use crate::world::{map_file::load_world, paths, Geometry};

    fn terrain16() -> World {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/terrain16.ron");
        load_world(&path).unwrap()
    }

    /// From one seed, a fresh class-fcn computes map-fcn's reward (the head starts at zero and
    /// draws nothing), its features are FC1's and the head's, and its penalty is the
    /// convolution's squared reward.
    #[test]
    fn a_fresh_class_fcn_is_map_fcn_with_the_class_features_beside() {
        let w = terrain16();
        let plain = build_net(NetKind::MapFcn, &w, NetShape::default(), 3).unwrap();
        let class = build_net(NetKind::ClassFcn, &w, NetShape::default(), 3).unwrap();
        let (a, b) = (plain.forward().unwrap(), class.forward().unwrap());
        assert_eq!(to_f64(&a.reward).unwrap(), to_f64(&b.reward).unwrap());
        let Geometry::Grid(g) = &w.layout else {
            panic!("a grid")
        };
        let k = 2 + g.terrains.len();
        assert_eq!(class.fc1_width(), plain.fc1_width() + k);
        assert_eq!(b.fc1.dims(), &[w.mdp.n_states, plain.fc1_width() + k]);
        let squares: f64 = to_f64(&a.reward).unwrap().iter().map(|r| r * r).sum();
        let penalty = f64::from(b.penalty.unwrap().to_scalar::<f32>().unwrap());
        assert!((penalty - CONV_PENALTY * squares).abs() <= 1e-3 * squares.max(1.0));
        assert!(a.penalty.is_none(), "map-fcn has no penalty");
    }

    /// Trained on the expert's route round the mud, the head learns that every costly class is
    /// worth less than plain ground, which the route never says of the cells it did not pass.
    #[test]
    fn the_head_learns_the_classes_cost_across_the_map() {
        let w = terrain16();
        let mdp = &w.mdp;
        let cfg = TrainConfig::for_world_net(&w, NetKind::ClassFcn);
        let mut t = Trainer::new(&w, cfg, 1).unwrap();
        let demo = paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
        t.train_round(&w.mdp, &[demo], &[], None, |_| {}).unwrap();
        let vars = crate::irl::net::sorted_vars(t.net().varmap());
        let theta = vars.iter().find(|(n, _)| n == VAR_NAME).unwrap();
        let theta = to_f64(theta.1.as_tensor()).unwrap();
        let Geometry::Grid(g) = &w.layout else {
            panic!("a grid")
        };
        for (k, class) in g.terrains.iter().enumerate() {
            if class.cost > 1.0 {
                assert!(theta[2 + k] < 0.0, "{}: {}", class.name, theta[2 + k]);
            }
        }
    }
}
