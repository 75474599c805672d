//! Linear MaxEnt IRL (Ziebart et al. 2008): `r = F theta`, gradient `F^T (D_pi - D_D)`.
//!
//! The textbook reference that the deep reward nets replace: same planner, same demonstration
//! statistics, a reward linear in fixed state features.

use super::demos::{log_likelihood, DemoStats};
use super::soft_vi::{SoftPlan, SoftPlanner};
use super::PlannerConfig;
use crate::world::{Mdp, Trajectory};
use nalgebra::{DMatrix, DVector};

/// Optimiser settings for linear MaxEnt IRL (Adam on the negative log-likelihood).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearOptions {
    /// Adam step size.
    pub lr: f64,
    /// Gradient steps.
    pub iters: usize,
    /// L2 penalty on theta (keeps one-hot rewards bounded where nothing is observed).
    pub l2: f64,
}

impl Default for LinearOptions {
    fn default() -> Self {
        LinearOptions {
            lr: 0.1,
            iters: 200,
            l2: 1e-3,
        }
    }
}

/// A learned linear reward and how training went.
#[derive(Debug, Clone)]
pub struct LinearFit {
    /// Reward weights, one per feature.
    pub theta: DVector<f64>,
    /// The reward per state, `F theta`.
    pub reward: Vec<f64>,
    /// The soft plan for the final reward.
    pub plan: SoftPlan,
    /// Mean discounted log-likelihood of the demonstrations after each step.
    pub log_likelihood: Vec<f64>,
}

/// Gradient of the mean demonstration log-likelihood with respect to the per-state reward,
/// `D_D - D_pi`, for the policy of `plan` (which `planner` made).
pub fn reward_gradient(
    planner: &SoftPlanner,
    mdp: &Mdp,
    plan: &SoftPlan,
    stats: &DemoStats,
) -> Vec<f64> {
    let d_pi = planner.visitation(mdp, plan, &stats.p0);
    stats.counts.iter().zip(&d_pi).map(|(d, p)| d - p).collect()
}

/// Fit `theta` by maximum likelihood of `demos` with features `features` (`n_states x k`).
pub fn fit_linear(
    mdp: &Mdp,
    cfg: &PlannerConfig,
    features: &DMatrix<f64>,
    demos: &[Trajectory],
    opts: &LinearOptions,
) -> LinearFit {
    assert_eq!(features.nrows(), mdp.n_states, "one feature row per state");
    let k = features.ncols();
    let stats = DemoStats::new(mdp, cfg, demos);
    let mut planner = SoftPlanner::new(mdp, *cfg);
    let mut theta = DVector::<f64>::zeros(k);
    let (mut m, mut v) = (DVector::<f64>::zeros(k), DVector::<f64>::zeros(k));
    let (b1, b2, eps) = (0.9, 0.999, 1e-8);
    let mut history = Vec::with_capacity(opts.iters);
    for it in 1..=opts.iters {
        let reward = (features * &theta).as_slice().to_vec();
        let plan = planner.plan(mdp, &reward);
        history.push(log_likelihood(mdp, cfg, &plan.policy, demos));
        let g_r = DVector::from_vec(reward_gradient(&planner, mdp, &plan, &stats));
        // Ascent direction on the log-likelihood, minus the L2 penalty.
        let g = features.tr_mul(&g_r) - &theta * opts.l2;
        m = &m * b1 + &g * (1.0 - b1);
        v = &v * b2 + g.component_mul(&g) * (1.0 - b2);
        let mh = &m / (1.0 - b1.powi(it as i32));
        let vh = &v / (1.0 - b2.powi(it as i32));
        theta += mh.zip_map(&vh, |a, b| opts.lr * a / (b.sqrt() + eps));
    }
    let reward = (features * &theta).as_slice().to_vec();
    let plan = planner.plan(mdp, &reward);
    history.push(log_likelihood(mdp, cfg, &plan.policy, demos));
    LinearFit {
        theta,
        reward,
        plan,
        log_likelihood: history,
    }
}

/// One-hot state features (`n_states x n_states` identity): the tabular reward.
pub fn one_hot_features(n_states: usize) -> DMatrix<f64> {
    DMatrix::identity(n_states, n_states)
}
