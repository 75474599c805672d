//! Learning rewards from demonstrations: soft value iteration, visitation frequencies, MaxEnt IRL.
//!
//! The planning model is the discounted maximum-causal-entropy MDP: `V(s) = r(s) + log sum_a
//! exp(gamma V(next(s, a)))` with a stationary soft-optimal policy. A demonstration `s_0 a_0 ...
//! s_L` has log-likelihood `sum_{t<L} gamma^t log pi(a_t | s_t)`; its gradient with respect to the
//! reward is exactly `D_D - D_pi` (see [`demos`]), which is the paper's `f_D - f_pi` with discounted
//! counts, extended so that partial demonstrations (ending at a subgoal) stay exact.

mod anderson;
pub mod demos;
pub mod irlff;
pub mod linear;
pub mod net;
pub mod optimal;
pub mod rollout;
pub mod soft_vi;
pub mod svf;

pub use demos::DemoStats;
pub use soft_vi::{soft_value_iteration, SoftPlan, Solver};
pub use svf::state_visitation;

use serde::{Deserialize, Serialize};

/// How the planner turns a reward into a policy and visitation frequencies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerConfig {
    /// Discount factor in (0, 1).
    pub gamma: f64,
    /// Goal states are absorbing: every action stays, so the episode ends there for the planner too.
    pub absorbing_goals: bool,
    /// Soft value iteration stops when a sweep changes no value by more than this.
    pub vi_tol: f64,
    /// Upper bound on value-iteration sweeps (a safety net; warm starts need far fewer).
    pub max_sweeps: usize,
    /// The visitation pass stops once the remaining discounted mass is below this fraction.
    pub svf_tol: f64,
    /// The arithmetic of the value-iteration sweeps: [`Solver::Fast`] for new runs. Left out of
    /// saves while it is the reference, and read as the reference where a save leaves it out, so
    /// sessions saved before the fast solver existed read, resume and write exactly as before.
    #[serde(default, skip_serializing_if = "Solver::is_reference")]
    pub solver: Solver,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            gamma: 0.98,
            absorbing_goals: true,
            vi_tol: 1e-4,
            max_sweeps: 20_000,
            svf_tol: 1e-6,
            solver: Solver::Fast,
        }
    }
}

impl PlannerConfig {
    /// Number of forward visitation steps after which `gamma^t` falls below `svf_tol`.
    pub fn svf_horizon(&self) -> usize {
        ((self.svf_tol.ln() / self.gamma.ln()).ceil() as usize).max(1)
    }
}
