//! Soft (maximum-causal-entropy) value iteration in log space, and the soft-optimal policy.

mod fast;
mod visitation;

use super::PlannerConfig;
use crate::world::{Mdp, StateId};
use fast::Linear;
use serde::{Deserialize, Serialize};
use visitation::InByPlace;

/// The result of soft value iteration for one reward.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftPlan {
    /// Soft state values `V(s)`.
    pub v: Vec<f64>,
    /// Stochastic policy, `policy[s * n_actions + a] = pi(a | s)`.
    pub policy: Vec<f64>,
    /// Sweeps the value iteration took.
    pub sweeps: usize,
    /// Whether it met `vi_tol` before `max_sweeps`.
    pub converged: bool,
    /// The reward it was planned for, one per state, in the plan the trainer gives the agent to
    /// act on ([`Trainer::plan`](crate::irl::irlff::Trainer::plan)); empty from the planners
    /// alone, whose callers have the reward (kept off the training step's hot path).
    pub reward: Vec<f64>,
}

impl SoftPlan {
    /// The plan that takes `choose(s)` with probability one at each state of `mdp` (values 0,
    /// no reward): a policy written by hand, to test what acts on a plan.
    pub fn deterministic(mdp: &Mdp, choose: impl Fn(StateId) -> usize) -> Self {
        let (n_states, n_actions) = (mdp.n_states, mdp.n_actions);
        let mut policy = vec![0.0; n_states * n_actions];
        for s in 0..n_states {
            policy[s * n_actions + choose(s as StateId)] = 1.0;
        }
        SoftPlan {
            v: vec![0.0; n_states],
            policy,
            sweeps: 0,
            converged: true,
            reward: Vec::new(),
        }
    }

    /// The plan that follows a least-cost route to a goal from every state (the lowest such
    /// action), except that it stays put at each of `stay`: an agent wrong exactly there.
    #[cfg(test)]
    pub(crate) fn expert_but(mdp: &crate::world::Mdp, stay: &[StateId]) -> Self {
        use crate::world::paths;
        let preds = paths::Predecessors::new(mdp);
        let to_go = paths::costs_to(mdp, &preds, &mdp.goals);
        SoftPlan::deterministic(mdp, |s| {
            let down = |&a: &usize| {
                let t = mdp.successors(s)[a];
                t != s && to_go[t as usize] + mdp.cost[t as usize] <= to_go[s as usize] + 1e-9
            };
            match stay.contains(&s) {
                true => 0,
                false => (0..mdp.n_actions).find(down).unwrap_or(0),
            }
        })
    }

    /// The number of actions the policy has at each state.
    pub fn n_actions(&self) -> usize {
        self.policy.len() / self.v.len().max(1)
    }

    /// `pi(a | s)` for the actions of `s`.
    pub fn action_probs(&self, s: StateId) -> &[f64] {
        let k = self.n_actions();
        let i = s as usize * k;
        &self.policy[i..i + k]
    }

    /// The most probable action at `s` (lowest index on ties), for greedy rollouts.
    pub fn greedy_action(&self, s: StateId) -> usize {
        let p = self.action_probs(s);
        let mut best = 0;
        for a in 1..p.len() {
            if p[a] > p[best] {
                best = a;
            }
        }
        best
    }
}

/// The part of a [`SoftPlanner`] that carries over between calls: saved with a session so a
/// resumed run plans exactly as an uninterrupted one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WarmStart {
    /// The last values.
    pub v: Vec<f64>,
    /// The sweep order derived from them.
    pub order: Vec<StateId>,
    /// Whether the last call converged (otherwise the next starts from zero).
    pub warm: bool,
}

/// The arithmetic of soft value iteration's sweeps. New runs use [`Solver::Fast`]
/// ([`PlannerConfig::default`](super::PlannerConfig)); a save that names no solver was made
/// before it existed and resumes with [`Solver::Reference`], the serde default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// f64 throughout with libm's `exp` and `ln`, one exponential sweep after another: bit for
    /// bit the values of every session saved before the fast solver became the default.
    #[default]
    Reference,
    /// Soft modified policy iteration: each reference sweep also records the soft Bellman
    /// equation linearised at the values it read (the current soft policy's evaluation), and
    /// cheap linear Gauss-Seidel sweeps without exponentials then solve that to a tenth of the
    /// sweep's change before the next reference sweep. It stops, like the reference, at the
    /// first reference sweep that changes no value by more than `vi_tol`, so it has the same
    /// fixed point and tolerance; the visitation solve is Anderson-accelerated. The default for
    /// new runs: 4.4x the reference's warm solve on parking (docs/performance.md).
    Fast,
}

crate::choice::choices!(Solver { Reference => "reference", Fast => "fast" });

impl Solver {
    /// Whether this is [`Solver::Reference`] (which saves leave out, as those made before the
    /// fast solver existed did).
    pub fn is_reference(&self) -> bool {
        *self == Solver::Reference
    }
}

/// Soft value iteration bound to one MDP: keeps the distinct successors of each state and the
/// last values, so that repeated calls with a slowly changing reward start warm.
#[derive(Debug, Clone)]
pub struct SoftPlanner {
    cfg: PlannerConfig,
    /// Distinct successors of each state, `succ[offsets[s]..offsets[s + 1]]`, with multiplicities.
    offsets: Vec<u32>,
    succ: Vec<StateId>,
    mult: Vec<f64>,
    absorbing: Vec<bool>,
    /// In-edges of each state from other states, `(source, action)`, for the visitation solve
    /// (absorbing states have no out-edges here: all their mass stays).
    in_offsets: Vec<u32>,
    in_edges: Vec<(StateId, u8)>,
    /// Per state, a bit for each action that stays put (the visitation solve's own term; an
    /// MDP has at most [`MAX_ACTIONS`](crate::world::limits::MAX_ACTIONS)).
    stays: Vec<u32>,
    /// The MDP's number of actions, the stride of a policy's rows.
    n_actions: usize,
    /// The in-edges laid out in sweep order, remade whenever the order changes.
    in_by_place: InByPlace,
    v: Vec<f64>,
    /// Sweep order: states by decreasing value of the last plan, so that a state's best successor
    /// is usually updated before it (values flow downhill from high-value states).
    order: Vec<StateId>,
    warm: bool,
    /// [`Solver::Fast`]'s linearised equations, one coefficient per entry of `succ`.
    linear: Linear,
    /// Reference (exponential) sweeps of the last plan; the rest of its sweeps were linear.
    backup_sweeps: usize,
}

impl SoftPlanner {
    /// Prepare a planner for `mdp` (cost: one pass over the next-state table).
    pub fn new(mdp: &Mdp, cfg: PlannerConfig) -> Self {
        assert!(
            mdp.n_actions <= crate::world::limits::MAX_ACTIONS,
            "an MDP has at most MAX_ACTIONS actions"
        );
        let mut offsets = Vec::with_capacity(mdp.n_states + 1);
        let mut succ = Vec::with_capacity(mdp.next.len());
        let mut mult = Vec::with_capacity(mdp.next.len());
        offsets.push(0u32);
        for s in 0..mdp.n_states as StateId {
            let first = succ.len();
            for &t in mdp.successors(s) {
                match succ[first..].iter().position(|&u| u == t) {
                    Some(k) => mult[first + k] += 1.0,
                    None => {
                        succ.push(t);
                        mult.push(1.0);
                    }
                }
            }
            offsets.push(succ.len() as u32);
        }
        let absorbing = if cfg.absorbing_goals {
            mdp.is_goal.clone()
        } else {
            vec![false; mdp.n_states]
        };
        let mut in_count = vec![0u32; mdp.n_states + 1];
        for (s, _) in absorbing.iter().enumerate().filter(|(_, &a)| !a) {
            for &t in mdp.successors(s as StateId) {
                if t as usize != s {
                    in_count[t as usize + 1] += 1;
                }
            }
        }
        for i in 1..in_count.len() {
            in_count[i] += in_count[i - 1];
        }
        let mut fill = in_count.clone();
        let mut in_edges = vec![(0, 0); in_count[mdp.n_states] as usize];
        for (s, _) in absorbing.iter().enumerate().filter(|(_, &a)| !a) {
            for (a, &t) in mdp.successors(s as StateId).iter().enumerate() {
                if t as usize != s {
                    in_edges[fill[t as usize] as usize] = (s as StateId, a as u8);
                    fill[t as usize] += 1;
                }
            }
        }
        let stays = (0..mdp.n_states as StateId)
            .map(|s| {
                (mdp.successors(s).iter().enumerate())
                    .filter(|&(_, &t)| t == s)
                    .fold(0u32, |bits, (a, _)| bits | 1 << a)
            })
            .collect();
        let mut planner = SoftPlanner {
            cfg,
            in_offsets: in_count,
            in_edges,
            stays,
            n_actions: mdp.n_actions,
            offsets,
            succ,
            mult,
            absorbing,
            v: vec![0.0; mdp.n_states],
            order: (0..mdp.n_states as StateId).collect(),
            warm: false,
            linear: Linear::default(),
            backup_sweeps: 0,
            in_by_place: InByPlace::default(),
        };
        planner.lay_out_in_edges();
        planner.set_solver(cfg.solver);
        planner
    }

    /// Sweep with `solver` from now on (the reference unless told otherwise).
    pub fn set_solver(&mut self, solver: Solver) {
        self.cfg.solver = solver;
        self.linear = Linear::default();
    }

    /// The solver the sweeps use.
    pub fn solver(&self) -> Solver {
        self.cfg.solver
    }

    /// Sweeps of the last [`Self::plan`] that evaluated exponentials (the reference's
    /// backups): all of them for [`Solver::Reference`], the rest were [`Solver::Fast`]'s
    /// linear sweeps.
    pub fn backup_sweeps(&self) -> usize {
        self.backup_sweeps
    }

    /// The planner's configuration.
    pub fn config(&self) -> &PlannerConfig {
        &self.cfg
    }

    /// The warm-start state, to save.
    pub fn warm_start(&self) -> WarmStart {
        WarmStart {
            v: self.v.clone(),
            order: self.order.clone(),
            warm: self.warm,
        }
    }

    /// Restore a saved warm-start state; refused if it does not fit this MDP.
    pub fn set_warm_start(&mut self, w: WarmStart) -> Result<(), String> {
        let n = self.v.len();
        if w.v.len() != n || w.order.len() != n {
            return Err(format!(
                "the saved planner state has {} values and {} order entries, but the map has {n} states",
                w.v.len(),
                w.order.len()
            ));
        }
        let mut seen = vec![false; n];
        for &s in &w.order {
            match seen.get_mut(s as usize) {
                Some(x) if !*x => *x = true,
                _ => {
                    return Err(format!(
                        "the saved sweep order is not a permutation of the {n} states"
                    ))
                }
            }
        }
        if w.v.iter().any(|v| !v.is_finite()) {
            return Err("the saved planner values are not all finite".into());
        }
        self.v = w.v;
        self.order = w.order;
        self.lay_out_in_edges();
        self.warm = w.warm;
        Ok(())
    }

    /// Forget the warm start (the next call starts from `V = 0`).
    pub fn reset(&mut self) {
        self.v.iter_mut().for_each(|v| *v = 0.0);
        self.warm = false;
    }

    /// Soft values and policy for `reward` (one entry per state), warm-started from the last call.
    pub fn plan(&mut self, mdp: &Mdp, reward: &[f64]) -> SoftPlan {
        assert_eq!(reward.len(), mdp.n_states, "one reward per state");
        let gamma = self.cfg.gamma;
        let ln_a = (mdp.n_actions as f64).ln();
        if !self.warm || self.v.iter().any(|v| !v.is_finite()) {
            self.v.iter_mut().for_each(|v| *v = 0.0);
        }
        for ((v, &r), &absorbing) in self.v.iter_mut().zip(reward).zip(&self.absorbing) {
            if absorbing {
                *v = (r + ln_a) / (1.0 - gamma);
            }
        }
        let (sweeps, converged) = match self.cfg.solver {
            Solver::Reference => self.solve_reference(reward),
            Solver::Fast => self.solve_mpi(reward),
        };
        self.warm = converged;
        let v = &self.v;
        self.order
            .sort_unstable_by(|&a, &b| v[b as usize].total_cmp(&v[a as usize]));
        self.lay_out_in_edges();
        let policy = self.policy(mdp);
        SoftPlan {
            v: self.v.clone(),
            policy,
            sweeps,
            converged,
            reward: Vec::new(),
        }
    }

    /// The reference: Gauss-Seidel Newton sweeps ([`Self::newton_backup`]) in value order,
    /// alternately forward and backward, until one changes no value by more than `vi_tol`.
    fn solve_reference(&mut self, reward: &[f64]) -> (usize, bool) {
        let n = self.v.len();
        let mut sweeps = 0;
        let mut converged = false;
        while sweeps < self.cfg.max_sweeps {
            let forward = sweeps % 2 == 0;
            let mut delta: f64 = 0.0;
            for i in 0..n {
                let s = self.order[if forward { i } else { n - 1 - i }] as usize;
                if self.absorbing[s] {
                    continue;
                }
                let new = self.newton_backup(s, reward[s]);
                let d = (new - self.v[s]).abs();
                delta = larger_change(delta, d);
                self.v[s] = new;
            }
            sweeps += 1;
            if delta <= self.cfg.vi_tol || !delta.is_finite() {
                converged = delta.is_finite();
                break;
            }
        }
        self.backup_sweeps = sweeps;
        (sweeps, converged)
    }

    /// A Newton step on state `s`'s own soft Bellman equation `x = r + log sum_a exp(gamma V(s'_a))`,
    /// with the other successors' values held fixed.
    ///
    /// Every state can stay put, so `x` appears on both sides; a plain backup then closes only a
    /// `1 - gamma pi(stay)` fraction of the gap per sweep, which crawls wherever staying is
    /// likely (reward peaks, dead ends). The left side minus the right is concave and increasing
    /// in `x`, so Newton's step lands at or below the root and then climbs to it quadratically;
    /// with the maximum subtracted inside the log-sum-exp nothing overflows.
    #[inline]
    fn newton_backup(&self, s: usize, r: f64) -> f64 {
        let gamma = self.cfg.gamma;
        let x = self.v[s];
        let m = self.successor_max(s);
        let (sum, own) = self.soft_terms(s, m, |_, _, _| {});
        let f = x - r - (gamma * m + sum.ln());
        x - f / (1.0 - gamma * own / sum)
    }

    /// The distinct successors of `s` and their multiplicities.
    #[inline(always)]
    fn successors(&self, s: usize) -> (&[StateId], &[f64]) {
        let (lo, hi) = (self.offsets[s] as usize, self.offsets[s + 1] as usize);
        (&self.succ[lo..hi], &self.mult[lo..hi])
    }

    /// The largest value among the successors of `s` (the first of equals; a NaN is passed
    /// over), the shift that keeps the log-sum-exp from overflowing.
    #[inline(always)]
    fn successor_max(&self, s: usize) -> f64 {
        let mut m = f64::NEG_INFINITY;
        for &t in self.successors(s).0 {
            let q = self.v[t as usize];
            if q > m {
                m = q;
            }
        }
        m
    }

    /// The log-sum-exp's terms of `s` shifted by its successors' maximum `m`: per distinct
    /// successor `k`, `mult * exp(gamma (V(s') - m))`, handed to `each(k, V(s') - m, term)`;
    /// returns their sum and the term of `s` itself. The first maximum's term is exp(0) = 1
    /// times its multiplicity: its exponential is skipped.
    #[inline(always)]
    fn soft_terms(&self, s: usize, m: f64, mut each: impl FnMut(usize, f64, f64)) -> (f64, f64) {
        let gamma = self.cfg.gamma;
        let (succ, mult) = self.successors(s);
        let mut sum = 0.0;
        let mut own = 0.0;
        let mut seen_max = false;
        for (k, (&t, &mk)) in succ.iter().zip(mult).enumerate() {
            let d = self.v[t as usize] - m;
            let term = if d == 0.0 && !seen_max {
                seen_max = true;
                mk
            } else {
                mk * (gamma * d).exp()
            };
            sum += term;
            if t as usize == s {
                own = term;
            }
            each(k, d, term);
        }
        (sum, own)
    }

    /// The soft-optimal policy `pi(a | s) = exp(gamma V(s'_a) - (V(s) - r(s)))` for the current values.
    fn policy(&self, mdp: &Mdp) -> Vec<f64> {
        let gamma = self.cfg.gamma;
        let k = mdp.n_actions;
        let mut policy = vec![0.0; mdp.n_states * k];
        for s in 0..mdp.n_states {
            let out = &mut policy[s * k..(s + 1) * k];
            if self.absorbing[s] {
                out.iter_mut().for_each(|p| *p = 1.0 / k as f64);
                continue;
            }
            let succ = mdp.successors(s as StateId);
            // The same values as over all successors: repeats do not move a maximum.
            let m = self.successor_max(s);
            let mut sum = 0.0;
            for (p, &t) in out.iter_mut().zip(succ) {
                *p = (gamma * (self.v[t as usize] - m)).exp();
                sum += *p;
            }
            out.iter_mut().for_each(|p| *p /= sum);
        }
        policy
    }

    /// The effective next state for the planner: absorbing goals stay put under every action.
    #[inline]
    pub fn is_absorbing(&self, s: StateId) -> bool {
        self.absorbing[s as usize]
    }
}

/// Past differences [`Solver::Fast`]'s visitation solve extrapolates from (3 to 10 needed 35
/// to 27 sweeps on parking, against 120-160 plain).
const ANDERSON_DEPTH: usize = 6;

/// One-shot soft value iteration from `V = 0` (see [`SoftPlanner`] for the warm-started form).
pub fn soft_value_iteration(mdp: &Mdp, reward: &[f64], cfg: &PlannerConfig) -> SoftPlan {
    SoftPlanner::new(mdp, *cfg).plan(mdp, reward)
}

/// The larger of a sweep's change so far and one more, a NaN counting as the largest: a sweep
/// that produced a NaN must never look converged (`d > delta` alone ignores it).
fn larger_change(delta: f64, d: f64) -> f64 {
    if d.is_nan() || d > delta {
        d
    } else {
        delta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_change_is_the_largest_so_the_sweep_is_not_converged() {
        assert_eq!(larger_change(1.0, 0.5), 1.0);
        assert_eq!(larger_change(0.5, 1.0), 1.0);
        assert!(larger_change(1.0, f64::NAN).is_nan());
        // Once NaN, it stays: a later finite change does not hide it.
        assert!(larger_change(f64::NAN, 2.0).is_nan());
    }
}
