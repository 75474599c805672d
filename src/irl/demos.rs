//! What demonstrations contribute to MaxEnt IRL: discounted counts, initial mass and likelihood.
//!
//! A demonstration (or a failed attempt) is a window `s_0 a_0 ... s_L`. Its discounted
//! log-likelihood under the soft policy is `l = sum_{t<L} gamma^t log pi(a_t | s_t)`, and since
//! `log pi(a|s) = r(s) + gamma V(s') - V(s)` and `dV(s)/dr = rho_s` (the discounted visitation
//! from `s`), the sum telescopes to the exact gradient
//!
//! `dl/dr = sum_{t<L} gamma^t e_{s_t}  -  (rho_{s_0} - gamma^L rho_{s_L})`.
//!
//! The first term is the demonstration's counts `D_D`; the second is one forward visitation pass
//! from the signed initial mass `e_{s_0} - gamma^L e_{s_L}`, i.e. the policy's expected counts
//! over the same window, `D_pi`. A full demonstration ending at an absorbing goal gives the
//! classic infinite-horizon form; a partial one ending at a subgoal leaves what happens after the
//! subgoal to the policy, so it neither claims the subgoal is terminal nor loses exactness.

use super::PlannerConfig;
use crate::world::{Mdp, StateId, Trajectory};

/// Counts and initial mass of a set of windows, averaged over the windows.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoStats {
    /// `D_D`: mean discounted state counts over `t < L`.
    pub counts: Vec<f64>,
    /// Mean signed initial mass `e_{s_0} - gamma^L e_{s_L}` for the forward pass.
    pub p0: Vec<f64>,
    /// Number of windows averaged.
    pub n: usize,
}

impl DemoStats {
    /// Statistics of `trajs` for the planner `cfg` (windows end at their first absorbing goal).
    pub fn new<'a>(
        mdp: &Mdp,
        cfg: &PlannerConfig,
        trajs: impl IntoIterator<Item = &'a Trajectory>,
    ) -> Self {
        let mut counts = vec![0.0; mdp.n_states];
        let mut p0 = vec![0.0; mdp.n_states];
        let mut n = 0usize;
        for traj in trajs {
            let states = window(mdp, cfg, traj);
            let mut w = 1.0;
            for &s in &states[..states.len() - 1] {
                counts[s as usize] += w;
                w *= cfg.gamma;
            }
            p0[states[0] as usize] += 1.0;
            p0[states[states.len() - 1] as usize] -= w;
            n += 1;
        }
        if n > 0 {
            let k = 1.0 / n as f64;
            counts.iter_mut().for_each(|c| *c *= k);
            p0.iter_mut().for_each(|c| *c *= k);
        }
        DemoStats { counts, p0, n }
    }

    /// Whether there are no windows (then both vectors are zero).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// The states of `traj` up to and including its first absorbing goal.
fn window<'t>(mdp: &Mdp, cfg: &PlannerConfig, traj: &'t Trajectory) -> &'t [StateId] {
    let end = if cfg.absorbing_goals {
        traj.states
            .iter()
            .position(|&s| mdp.is_goal(s))
            .map_or(traj.states.len(), |i| i + 1)
    } else {
        traj.states.len()
    };
    &traj.states[..end]
}

/// Mean discounted log-likelihood `sum_{t<L} gamma^t log pi(a_t | s_t)` of `trajs` under `policy`.
pub fn log_likelihood<'a>(
    mdp: &Mdp,
    cfg: &PlannerConfig,
    policy: &[f64],
    trajs: impl IntoIterator<Item = &'a Trajectory>,
) -> f64 {
    let mut total = 0.0;
    let mut n = 0usize;
    for traj in trajs {
        let len = window(mdp, cfg, traj).len() - 1;
        let mut w = 1.0;
        for t in 0..len {
            let s = traj.states[t] as usize;
            let a = traj.actions[t] as usize;
            total += w * policy[s * mdp.n_actions + a].ln();
            w *= cfg.gamma;
        }
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        total / n as f64
    }
}
