//! Deep MaxEnt IRL and IRL from failure (Algorithm 2 of the paper) on a candle reward net.
//!
//! Each iteration: the net gives `g(s)` and FC1 features `phi(s)`; the reward is
//! `r = g + theta_f . phi`; soft value iteration gives the policy; one visitation pass per
//! set gives `D_pi`; the net takes an Adam step on `sum_s g(s) (D_pi(s) - D_D(s))`, whose
//! gradient with respect to `g` is the paper's `D_pi - D_D`; and with failures,
//! `theta_f = (phi^T D_pi^F - phi^T D_F) / lambda`, lambda annealed by `alpha_lambda` down to
//! `lambda_min`. A round (one IRLFF call) starts with `theta_f = 0`, lambda at its initial value and
//! a fresh optimiser, and warm-starts the net (and the value function) from the previous round.

mod checkpoint;
mod config;

pub use checkpoint::Checkpoint;
pub use config::{limits, TrainConfig};

use super::demos::{log_likelihood, DemoStats};
use super::net::{build_net, restore, snapshot, to_f64, Features, NetError, NetOutput, RewardNet};
use super::soft_vi::{SoftPlan, SoftPlanner, WarmStart};
use crate::world::{Mdp, Trajectory, World};
use candle_core::{DType, Tensor, Var};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Why training stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The net itself failed.
    #[error(transparent)]
    Net(#[from] NetError),
    /// A step produced NaN or infinity; its update was undone, the reward is the last good one.
    #[error(
        "training step {step} of the round produced a non-finite {what}; its update was undone"
    )]
    NonFinite {
        /// The failing step (1-based, within the round).
        step: usize,
        /// What went non-finite (reward or gradient).
        what: &'static str,
    },
    /// There is nothing to learn from.
    #[error("no demonstrations to learn from")]
    NoDemonstrations,
    /// A reward model of the caller's does not fit the MDP.
    #[error("{0}")]
    Shape(String),
    /// The automated expert has no path to learn from (a map it cannot plan on).
    #[error("{0}")]
    NoPath(String),
    /// Going back to a checkpoint failed (its warm start did not fit the planner).
    #[error("going back to the reward of the round before failed: {0}")]
    Rollback(String),
}

impl From<candle_core::Error> for TrainError {
    fn from(e: candle_core::Error) -> Self {
        TrainError::Net(e.into())
    }
}

/// Progress of one training iteration, for progress bars and the TUI.
#[derive(Debug, Clone, PartialEq)]
pub struct IterReport {
    /// Iteration within the round, 1-based.
    pub iter: usize,
    /// Iterations in the round.
    pub iters: usize,
    /// Mean discounted negative log-likelihood of D before this step.
    pub nll: f64,
    /// Lambda after this step.
    pub lambda: f64,
    /// Soft value iteration sweeps this step needed.
    pub sweeps: usize,
    /// Time spent in the net (forward, backward, optimiser step).
    pub net_time: Duration,
    /// Time spent in the tabular passes (soft value iteration and visitation).
    pub tabular_time: Duration,
}

/// What a trainer carries between rounds besides the net's weights (saved with a session).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// IRLFF's theta_f after the last round.
    pub theta_f: Vec<f64>,
    /// The planner's warm start.
    pub planner: WarmStart,
}

impl TrainerState {
    /// The saved theta_f's checks that need no net: every value finite, and (when the net's FC1
    /// width is known) one value per feature. Loading and `hiirl sessions` both ask this.
    pub fn check_theta_f(&self, fc1_width: Option<usize>) -> Result<(), String> {
        if let Some(w) = fc1_width.filter(|&w| w != self.theta_f.len()) {
            return Err(format!(
                "the saved theta_f has {} values, but the net's FC1 has {w}",
                self.theta_f.len()
            ));
        }
        match self.theta_f.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(format!(
                "the saved theta_f's value {i} is {} (NaN and infinities are refused)",
                self.theta_f[i]
            )),
            None => Ok(()),
        }
    }
}

/// A reward net with its planner and IRLFF state, trained round by round.
pub struct Trainer {
    net: Box<dyn RewardNet>,
    planner: SoftPlanner,
    cfg: TrainConfig,
    theta_f: Vec<f64>,
    reward: Vec<f64>,
}

impl Trainer {
    /// A fresh trainer for `world` with `cfg.net`'s reward net, its initial weights from `seed`.
    pub fn new(world: &World, cfg: TrainConfig, seed: u64) -> Result<Self, TrainError> {
        let net = build_net(cfg.net, world, cfg.shape, seed)?;
        Self::new_with_net(&world.mdp, cfg, net)
    }

    /// A fresh trainer on `mdp` with a reward model of the caller's (`cfg.net` is then only a
    /// label). The model's reward must have one value per state and its FC1 features
    /// `[n_states, fc1_width]`; anything else is refused here, before any training.
    ///
    /// ```
    /// use candle_core::{DType, Tensor};
    /// use hiirl::irl::irlff::{TrainConfig, Trainer};
    /// use hiirl::irl::net::{NetError, NetKind, NetOutput, Params, RewardNet};
    /// use hiirl::world::{paths::shortest_path, Mdp};
    ///
    /// /// A reward of one weight per state, as a researcher might write one.
    /// struct PerState {
    ///     params: Params,
    ///     w: candle_core::Var,
    /// }
    /// impl RewardNet for PerState {
    ///     fn forward(&self) -> Result<NetOutput, NetError> {
    ///         let reward = self.w.as_tensor().clone();
    ///         let fc1 = Tensor::zeros((reward.dim(0)?, 1), DType::F64, reward.device())?;
    ///         Ok(NetOutput { reward, fc1, penalty: None })
    ///     }
    ///     fn params(&self) -> &Params {
    ///         &self.params
    ///     }
    ///     fn fc1_width(&self) -> usize {
    ///         1
    ///     }
    /// }
    ///
    /// // A corridor of 6 states, the goal at its right end: next[state * 5 + action].
    /// let next = (0..6u32).flat_map(|s| [s, s.saturating_sub(1), (s + 1).min(5), s, s]).collect();
    /// let mdp = Mdp::new(next, 0, vec![5]);
    /// let params = Params::new(&candle_core::Device::Cpu);
    /// let w = hiirl::irl::net::zero_f64_var(&params, "w", mdp.n_states)?;
    /// let cfg = TrainConfig { iters: 30, lr: 0.1, ..TrainConfig::default() };
    /// let mut trainer = Trainer::new_with_net(&mdp, cfg, Box::new(PerState { params, w }))?;
    /// let demo = shortest_path(&mdp, 0, &mdp.goals).expect("the goal is reachable");
    /// trainer.train_round(&mdp, &[demo], &[], None, |_| {})?;
    /// assert!(trainer.reward()[5] > trainer.reward()[0]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new_with_net(
        mdp: &Mdp,
        cfg: TrainConfig,
        net: Box<dyn RewardNet>,
    ) -> Result<Self, TrainError> {
        // The first forward pass both checks the model's shapes and gives the first reward.
        let out = net.forward()?;
        check_output(net.as_ref(), &out, mdp.n_states)?;
        let planner = SoftPlanner::new(mdp, cfg.planner);
        let mut t = Trainer {
            theta_f: vec![0.0; net.fc1_width()],
            net,
            planner,
            cfg,
            reward: Vec::new(),
        };
        t.reward = t.reward_of(out)?.reward;
        Ok(t)
    }

    /// The configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// The reward net (for saving its weights).
    pub fn net(&self) -> &dyn RewardNet {
        self.net.as_ref()
    }

    /// The reward net, mutable (for loading weights).
    pub fn net_mut(&mut self) -> &mut dyn RewardNet {
        self.net.as_mut()
    }

    /// The current learned reward `g + theta_f . phi`, one value per state.
    pub fn reward(&self) -> &[f64] {
        &self.reward
    }

    /// The IRLFF weights theta_f of the last round.
    pub fn theta_f(&self) -> &[f64] {
        &self.theta_f
    }

    /// The state to save beside the weights.
    pub fn state(&self) -> TrainerState {
        TrainerState {
            theta_f: self.theta_f.clone(),
            planner: self.planner.warm_start(),
        }
    }

    /// Restore a saved state (after loading the weights) and recompute the reward.
    pub fn restore_state(&mut self, state: TrainerState) -> Result<(), String> {
        state.check_theta_f(Some(self.net.fc1_width()))?;
        self.planner.set_warm_start(state.planner)?;
        self.theta_f = state.theta_f;
        self.refresh().map_err(|e| e.to_string())
    }

    /// Recompute the reward from the net (after loading weights).
    pub fn refresh(&mut self) -> Result<(), TrainError> {
        self.reward = self.full_reward()?.reward;
        Ok(())
    }

    /// The plan the agent acts on for the current reward: the soft plan (warm-started), or the
    /// optimal policy of the reward under [`Act::Optimal`](super::optimal::Act).
    pub fn plan(&mut self, mdp: &Mdp) -> SoftPlan {
        // The soft plan always runs: its values are the next round's warm start.
        let soft = self.planner.plan(mdp, &self.reward);
        let mut plan = match self.cfg.act {
            super::optimal::Act::Soft => soft,
            super::optimal::Act::Optimal => {
                super::optimal::optimal_plan(mdp, &self.reward, &self.cfg.planner)
            }
        };
        plan.reward.clone_from(&self.reward);
        plan
    }

    /// The net's output and the reward `g + theta_f . phi` it gives with the current theta_f.
    fn full_reward(&self) -> Result<NetReward, TrainError> {
        self.reward_of(self.net.forward()?)
    }

    /// The reward `g + theta_f . phi` of the net's output `out` with the current theta_f.
    fn reward_of(&self, out: NetOutput) -> Result<NetReward, TrainError> {
        let g = to_f64(&out.reward)?;
        if self.net.features() == Features::OneHot {
            // phi(s) = e_s: theta_f . phi(s) is theta_f[s].
            let reward = g.iter().zip(&self.theta_f).map(|(g, t)| g + t).collect();
            return Ok(NetReward {
                reward,
                phi: Vec::new(),
                out,
            });
        }
        let phi = to_f64(&out.fc1)?;
        let k = self.net.fc1_width();
        let reward = g
            .iter()
            .enumerate()
            .map(|(s, &gs)| {
                gs + phi[s * k..(s + 1) * k]
                    .iter()
                    .zip(&self.theta_f)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
            })
            .collect();
        Ok(NetReward { reward, phi, out })
    }

    /// Undo the last step (weights and theta_f) after it produced a non-finite `what`.
    fn roll_back(
        &mut self,
        good: &[(Var, Tensor)],
        theta: &[f64],
        step: usize,
        what: &'static str,
    ) -> TrainError {
        if let Err(e) = restore(good) {
            return e.into();
        }
        self.theta_f = theta.to_vec();
        match self.full_reward() {
            Ok(eval) => self.reward = eval.reward,
            Err(e) => return e,
        }
        TrainError::NonFinite { step, what }
    }

    /// One IRLFF round (Algorithm 2) on demonstrations `demos` and failures `failures`.
    ///
    /// `cancel` stops the round early between iterations (the weights stay at the last step);
    /// `progress` hears about every iteration. Returns the number of iterations run.
    ///
    /// ```
    /// use hiirl::irl::{irlff::{TrainConfig, Trainer}, net::NetKind};
    /// use hiirl::world::paths::shortest_path;
    ///
    /// let world = hiirl::world::map_file::load_world("maps/grid12.ron".as_ref())?;
    /// let mdp = &world.mdp;
    /// let demo = shortest_path(mdp, mdp.start, &mdp.goals).expect("the goal is reachable");
    /// let mut cfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
    /// cfg.iters = 20;
    /// let mut trainer = Trainer::new(&world, cfg, 7)?;
    /// let iters = trainer.train_round(mdp, &[demo], &[], None, |r| assert!(r.nll.is_finite()))?;
    /// assert_eq!(iters, 20);
    /// // The learned reward is higher on the demonstrated path's end than where it started.
    /// let r = trainer.reward();
    /// assert!(r[mdp.goals[0] as usize] > r[mdp.start as usize]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn train_round(
        &mut self,
        mdp: &Mdp,
        demos: &[Trajectory],
        failures: &[Trajectory],
        cancel: Option<&AtomicBool>,
        mut progress: impl FnMut(&IterReport),
    ) -> Result<usize, TrainError> {
        if demos.is_empty() {
            return Err(TrainError::NoDemonstrations);
        }
        let mut round = self.start_round(mdp, demos, failures)?;
        let mut done = 0;
        for iter in 1..=self.cfg.iters {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                break;
            }
            let step = self.step(mdp, &mut round, iter)?;
            if !round.stats_f.is_empty() {
                round.lambda = anneal(round.lambda, &self.cfg);
            }
            done = iter;
            progress(&IterReport {
                iter,
                iters: self.cfg.iters,
                nll: step.nll,
                lambda: round.lambda,
                sweeps: step.sweeps,
                net_time: step.net_time,
                tabular_time: step.tabular_time,
            });
        }
        let eval = self.full_reward()?;
        if eval.reward.iter().any(|r| !r.is_finite()) {
            return Err(self.roll_back(&round.good, &round.good_theta, done, "reward"));
        }
        self.reward = eval.reward;
        Ok(done)
    }

    /// A round's fixed statistics and fresh optimiser; theta_f starts at zero.
    fn start_round<'a>(
        &mut self,
        mdp: &Mdp,
        demos: &'a [Trajectory],
        failures: &'a [Trajectory],
    ) -> Result<Round<'a>, TrainError> {
        let pcfg = self.cfg.planner;
        let opt = AdamW::new(
            self.net.varmap().all_vars(),
            ParamsAdamW {
                lr: self.cfg.lr,
                weight_decay: 0.0,
                ..Default::default()
            },
        )?;
        self.theta_f = vec![0.0; self.net.fc1_width()];
        Ok(Round {
            demos,
            stats_d: DemoStats::new(mdp, &pcfg, demos),
            stats_f: DemoStats::new(mdp, &pcfg, failures),
            opt,
            lambda: self.cfg.lambda,
            good: snapshot(self.net.varmap())?,
            good_theta: self.theta_f.clone(),
        })
    }

    /// Gradient step `iter` of `round`: plan on the current reward, one Adam step of the net on
    /// `D_pi - D_D`, and with failures the new theta_f (lambda is left to the caller). A step
    /// that goes non-finite is undone and reported.
    fn step(
        &mut self,
        mdp: &Mdp,
        round: &mut Round<'_>,
        iter: usize,
    ) -> Result<StepOutcome, TrainError> {
        let pcfg = self.cfg.planner;
        let t_net = Instant::now();
        let eval = self.full_reward()?;
        let mut net_time = t_net.elapsed();
        if eval.reward.iter().any(|r| !r.is_finite()) {
            // The previous step's weights gave this reward: it is the one undone.
            return Err(self.roll_back(&round.good, &round.good_theta, iter - 1, "reward"));
        }
        let t_tab = Instant::now();
        let plan = self.planner.plan(mdp, &eval.reward);
        let nll = -log_likelihood(mdp, &pcfg, &plan.policy, round.demos);
        let d_pi = self.planner.visitation(mdp, &plan, &round.stats_d.p0);
        let g = grad_tensor(&d_pi, &round.stats_d.counts, &eval.out.reward).ok_or(
            TrainError::NonFinite {
                step: iter,
                what: "gradient",
            },
        )?;
        let mut tabular_time = t_tab.elapsed();
        let t_net = Instant::now();
        let g = g?;
        let mut loss = (&eval.out.reward * &g)?.sum_all()?;
        if let Some(p) = &eval.out.penalty {
            loss = (loss + p)?;
        }
        let grads = loss.backward()?;
        round.good = snapshot(self.net.varmap())?;
        round.good_theta.clone_from(&self.theta_f);
        round.opt.step(&grads)?;
        net_time += t_net.elapsed();
        if !round.stats_f.is_empty() {
            let t_tab = Instant::now();
            let d_pi_f = self.planner.visitation(mdp, &plan, &round.stats_f.p0);
            self.theta_f = match self.net.features() {
                Features::Dense => theta_f_update(
                    &eval.phi,
                    self.net.fc1_width(),
                    &d_pi_f,
                    &round.stats_f.counts,
                    round.lambda,
                ),
                Features::OneHot => {
                    theta_f_update_one_hot(&d_pi_f, &round.stats_f.counts, round.lambda)
                }
            };
            if self.theta_f.iter().any(|t| !t.is_finite()) {
                return Err(self.roll_back(&round.good, &round.good_theta, iter, "theta_f"));
            }
            tabular_time += t_tab.elapsed();
        }
        Ok(StepOutcome {
            nll,
            sweeps: plan.sweeps,
            net_time,
            tabular_time,
        })
    }
}

/// Refuse a reward model whose output `out` does not fit `n_states` (one reward per state, FC1
/// features `[n_states, fc1_width]` when dense).
fn check_output(net: &dyn RewardNet, out: &NetOutput, n_states: usize) -> Result<(), TrainError> {
    let reward = out.reward.elem_count();
    let fc1 = out.fc1.dims().to_vec();
    let dense = net.features() == Features::Dense;
    if reward != n_states || (dense && fc1 != [n_states, net.fc1_width()]) {
        return Err(TrainError::Shape(format!(
            "the reward model gives {reward} rewards and FC1 features of shape {fc1:?}, \
             for an MDP of {n_states} states and an FC1 width of {}",
            net.fc1_width()
        )));
    }
    Ok(())
}

/// The net's output with the reward it implies.
struct NetReward {
    /// `g + theta_f . phi` per state.
    reward: Vec<f64>,
    /// FC1 features, flat `[n_states * k]`.
    phi: Vec<f64>,
    /// The tensors, for the backward pass.
    out: NetOutput,
}

/// What a round fixes at its start and carries from step to step.
struct Round<'a> {
    demos: &'a [Trajectory],
    stats_d: DemoStats,
    stats_f: DemoStats,
    opt: AdamW,
    lambda: f64,
    /// The weights and theta_f before the last optimiser step, to roll back to.
    good: Vec<(Var, Tensor)>,
    good_theta: Vec<f64>,
}

/// What one gradient step measured.
struct StepOutcome {
    nll: f64,
    sweeps: usize,
    net_time: Duration,
    tabular_time: Duration,
}

/// IRLFF's feature weights `theta_f = (phi^T D_pi^F - phi^T D_F) / lambda`.
///
/// `phi` is flat `[n_states * k]`; `d_pi_f` and `d_f` are the policy's and the failures'
/// discounted visitation from the failures' starts, one value per state.
pub fn theta_f_update(phi: &[f64], k: usize, d_pi_f: &[f64], d_f: &[f64], lambda: f64) -> Vec<f64> {
    (0..k)
        .map(|j| {
            let mut diff = 0.0;
            for (s, (p, f)) in d_pi_f.iter().zip(d_f).enumerate() {
                diff += phi[s * k + j] * (p - f);
            }
            diff / lambda
        })
        .collect()
}

/// [`theta_f_update`] for one-hot features (`phi = I`): `theta_f[s] = (D_pi^F(s) - D_F(s)) /
/// lambda`, in O(n) instead of building the identity.
pub fn theta_f_update_one_hot(d_pi_f: &[f64], d_f: &[f64], lambda: f64) -> Vec<f64> {
    d_pi_f
        .iter()
        .zip(d_f)
        .map(|(p, f)| (p - f) / lambda)
        .collect()
}

/// The loss weights `D_pi - D_D` as a tensor of the reward's dtype and device (f32 for the
/// nets, f64 for `tabular`), or `None` if one is not finite in that dtype.
fn grad_tensor(
    d_pi: &[f64],
    d_d: &[f64],
    reward: &Tensor,
) -> Option<Result<Tensor, candle_core::Error>> {
    let n = d_pi.len();
    if reward.dtype() == DType::F64 {
        let grad: Vec<f64> = d_pi.iter().zip(d_d).map(|(p, d)| p - d).collect();
        if grad.iter().any(|g| !g.is_finite()) {
            return None;
        }
        Some(Tensor::from_vec(grad, n, reward.device()))
    } else {
        let grad: Vec<f32> = d_pi.iter().zip(d_d).map(|(p, d)| (p - d) as f32).collect();
        if grad.iter().any(|g| !g.is_finite()) {
            return None;
        }
        Some(Tensor::from_vec(grad, n, reward.device()))
    }
}

/// Lambda after one more iteration: times `alpha_lambda`, never below `lambda_min`.
fn anneal(lambda: f64, cfg: &TrainConfig) -> f64 {
    if lambda > cfg.lambda_min {
        (lambda * cfg.alpha_lambda).max(cfg.lambda_min)
    } else {
        lambda
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn theta_f_is_the_feature_difference_over_lambda() {
        // Two states, two features: phi(0) = (1, 2), phi(1) = (3, -1).
        let phi = [1.0, 2.0, 3.0, -1.0];
        let d_pi_f = [0.5, 2.0];
        let d_f = [1.5, 1.0];
        // Feature j: sum_s phi(s)_j (d_pi_f(s) - d_f(s)) = phi(0)_j * -1 + phi(1)_j * 1.
        let theta = theta_f_update(&phi, 2, &d_pi_f, &d_f, 4.0);
        assert_eq!(theta, vec![(-1.0 + 3.0) / 4.0, (-2.0 - 1.0) / 4.0]);
        // Failures visited exactly as the policy does: nothing to push away from.
        assert_eq!(theta_f_update(&phi, 2, &d_f, &d_f, 4.0), vec![0.0, 0.0]);
    }

    #[test]
    fn lambda_anneals_to_its_floor_and_stays() {
        let cfg = TrainConfig {
            lambda: 1000.0,
            alpha_lambda: 0.5,
            lambda_min: 300.0,
            ..TrainConfig::default()
        };
        assert_eq!(anneal(1000.0, &cfg), 500.0);
        assert_eq!(anneal(500.0, &cfg), 300.0);
        assert_eq!(anneal(300.0, &cfg), 300.0);
    }
}
