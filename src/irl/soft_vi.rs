//! Soft (maximum-causal-entropy) value iteration in log space, and the soft-optimal policy.

use super::anderson::Anderson;
use super::PlannerConfig;
use crate::world::{Mdp, StateId, N_ACTIONS};
use serde::{Deserialize, Serialize};

/// The result of soft value iteration for one reward.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftPlan {
    /// Soft state values `V(s)`.
    pub v: Vec<f64>,
    /// Stochastic policy, `policy[s * N_ACTIONS + a] = pi(a | s)`.
    pub policy: Vec<f64>,
    /// Sweeps the value iteration took.
    pub sweeps: usize,
    /// Whether it met `vi_tol` before `max_sweeps`.
    pub converged: bool,
}

impl SoftPlan {
    /// `pi(a | s)` for the five actions of `s`.
    pub fn action_probs(&self, s: StateId) -> &[f64] {
        let i = s as usize * N_ACTIONS;
        &self.policy[i..i + N_ACTIONS]
    }

    /// The most probable action at `s` (lowest index on ties), for greedy rollouts.
    pub fn greedy_action(&self, s: StateId) -> usize {
        let p = self.action_probs(s);
        let mut best = 0;
        for a in 1..N_ACTIONS {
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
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
    /// Per state, a bit for each action that stays put (the visitation solve's own term).
    stays: Vec<u8>,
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
                    .fold(0u8, |bits, (a, _)| bits | 1 << a)
            })
            .collect();
        let mut planner = SoftPlanner {
            cfg,
            in_offsets: in_count,
            in_edges,
            stays,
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
        let ln_a = (N_ACTIONS as f64).ln();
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

    /// [`Solver::Fast`]: soft modified policy iteration.
    ///
    /// A reference sweep ([`Self::linearising_sweep`]) also records each state's equation
    /// under the soft policy of the values it read, `V(s) = r(s) + H(pi_s) + gamma sum pi V(s')`
    /// (soft policy evaluation, which is the soft Bellman equation's Newton linearisation);
    /// linear Gauss-Seidel sweeps, laid out in sweep order and Anderson-accelerated, then solve
    /// those until one changes no value by more than a tenth of the reference sweep's change
    /// (each a fraction of a plain sweep's cost: five multiply-adds instead of five `exp`, one
    /// `ln` and a division). On parking the slow modes that make the reference take ~110
    /// sweeps are the linear ones: a warm solve keeps 7-12 sweeps with exponentials and some
    /// 40-70 linear ones (plain linear sweeps needed ~115; Anderson on the nonlinear sweeps
    /// alone, measured first, only halved the sweeps and was erratic).
    ///
    /// The linear sweeps only choose where the next reference sweep starts; the run ends at
    /// the first reference sweep that changes no value by more than `vi_tol`, so the values
    /// satisfy the same soft Bellman equation to the same tolerance as the reference's, whose
    /// fixed point is unique (the soft backup is a `gamma`-contraction). Each policy's
    /// evaluation converges too: its Gauss-Seidel sweeps contract by at most `gamma`.
    fn solve_mpi(&mut self, reward: &[f64]) -> (usize, bool) {
        let tol = self.cfg.vi_tol;
        let mut lin = std::mem::take(&mut self.linear);
        self.lay_out(&mut lin);
        let mut anderson = Anderson::new(ANDERSON_DEPTH);
        let (mut sweeps, mut backups) = (0, 0);
        let mut converged = false;
        while sweeps < self.cfg.max_sweeps {
            let delta = self.linearising_sweep(&mut lin, reward, backups % 2 == 0);
            sweeps += 1;
            backups += 1;
            if delta <= tol || !delta.is_finite() {
                converged = delta.is_finite();
                break;
            }
            // Solve the linear equations in sweep order, where they lie contiguous.
            let mut w = std::mem::take(&mut lin.w);
            for (w, &s) in w.iter_mut().zip(&self.order) {
                *w = self.v[s as usize];
            }
            let inner_tol = (MPI_INNER * delta).max(0.5 * tol);
            anderson.reset();
            sweeps += anderson.solve(
                &mut w,
                inner_tol,
                self.cfg.max_sweeps - sweeps,
                |w, first| lin.sweep(w, !first),
            );
            for (&w, &s) in w.iter().zip(&self.order) {
                self.v[s as usize] = w;
            }
            lin.w = w;
        }
        self.linear = lin;
        self.backup_sweeps = backups;
        (sweeps, converged)
    }

    /// Lay out `lin` for the current sweep order: each state's non-self successors by their
    /// place in the order (absorbing states have none and a constant equal to their value).
    fn lay_out(&self, lin: &mut Linear) {
        let n = self.v.len();
        lin.pos.resize(n, 0);
        for (i, &s) in self.order.iter().enumerate() {
            lin.pos[s as usize] = i as u32;
        }
        lin.off.clear();
        lin.col.clear();
        lin.off.push(0);
        for &s in &self.order {
            let s = s as usize;
            if !self.absorbing[s] {
                let lo = self.offsets[s] as usize;
                let hi = self.offsets[s + 1] as usize;
                for &t in &self.succ[lo..hi] {
                    if t as usize != s {
                        lin.col.push(lin.pos[t as usize]);
                    }
                }
            }
            lin.off.push(lin.col.len() as u32);
        }
        lin.coef.resize(lin.col.len(), 0.0);
        lin.cst.resize(n, 0.0);
        lin.w.resize(n, 0.0);
    }

    /// [`Self::newton_backup`] over every state in sweep order (or its reverse), recording
    /// each state's linearised equation in `lin` (solved for `V(s)`, the own successor's term
    /// moved to the left); returns the largest change.
    fn linearising_sweep(&mut self, lin: &mut Linear, reward: &[f64], forward: bool) -> f64 {
        let n = self.v.len();
        let gamma = self.cfg.gamma;
        let mut delta: f64 = 0.0;
        let mut terms = [0.0; N_ACTIONS];
        for k in 0..n {
            let i = if forward { k } else { n - 1 - k };
            let s = self.order[i] as usize;
            if self.absorbing[s] {
                lin.cst[i] = self.v[s];
                continue;
            }
            let lo = self.offsets[s] as usize;
            let hi = self.offsets[s + 1] as usize;
            let x = self.v[s];
            let mut m = f64::NEG_INFINITY;
            for &t in &self.succ[lo..hi] {
                let q = self.v[t as usize];
                if q > m {
                    m = q;
                }
            }
            // As newton_backup, keeping each successor's term and sum term * (V(s') - max).
            let (mut sum, mut own, mut spread) = (0.0, 0.0, 0.0);
            let mut seen_max = false;
            for (j, term_out) in (lo..hi).zip(terms.iter_mut()) {
                let t = self.succ[j] as usize;
                let d = self.v[t] - m;
                let term = if d == 0.0 && !seen_max {
                    seen_max = true;
                    self.mult[j]
                } else {
                    self.mult[j] * (gamma * d).exp()
                };
                *term_out = term;
                sum += term;
                spread += term * d;
                if t == s {
                    own = term;
                }
            }
            let ln_sum = sum.ln();
            let f = x - reward[s] - (gamma * m + ln_sum);
            let stay = 1.0 - gamma * own / sum;
            let new = x - f / stay;
            // pi(s') = term / sum; the entropy of pi over the actions is
            // ln sum - gamma sum pi(s') (V(s') - max).
            let scale = gamma / (sum * stay);
            let mut out = lin.off[i] as usize;
            for (&t, &term) in self.succ[lo..hi].iter().zip(&terms) {
                if t as usize != s {
                    lin.coef[out] = term * scale;
                    out += 1;
                }
            }
            lin.cst[i] = (reward[s] + ln_sum - gamma * spread / sum) / stay;
            let d = (new - x).abs();
            delta = larger_change(delta, d);
            self.v[s] = new;
        }
        delta
    }

    /// Lay the in-edges out by place in the sweep order, for [`Self::visitation`]: its sweeps
    /// then read them in memory order (with the stay mask, grid32's reference visitation solve
    /// went from 47 to 32 us).
    fn lay_out_in_edges(&mut self) {
        let lay = &mut self.in_by_place;
        lay.ends.clear();
        lay.at.clear();
        lay.ends.push(0);
        for &s in &self.order {
            let s = s as usize;
            let (lo, hi) = (self.in_offsets[s] as usize, self.in_offsets[s + 1] as usize);
            for &(u, a) in &self.in_edges[lo..hi] {
                lay.at.push(u * N_ACTIONS as u32 + a as u32);
            }
            lay.ends.push(lay.at.len() as u32);
        }
    }

    /// Infinite-horizon discounted visitation `d = sum_t gamma^t P_t` from the signed initial mass
    /// `p0` under `plan`'s policy: the solution of `d = p0 + gamma P_pi^T d`.
    ///
    /// Solved by Gauss-Seidel sweeps in increasing order of value (the direction the policy
    /// moves mass), each state's own stay-probability solved exactly: a near-greedy policy is
    /// done in a sweep or two, where the step-by-step pass needs hundreds of steps. Stops when
    /// no entry moves by more than `svf_tol * |p0|_1`. [`Solver::Fast`] extrapolates from the
    /// last pairs of sweeps (Anderson acceleration) and stops by the same rule.
    pub fn visitation(&self, mdp: &Mdp, plan: &SoftPlan, p0: &[f64]) -> Vec<f64> {
        let n = mdp.n_states;
        assert_eq!(p0.len(), n, "one initial mass per state");
        assert_eq!(self.v.len(), n, "the planner was made for this MDP");
        let gamma = self.cfg.gamma;
        let policy = &plan.policy;
        // By place in the sweep order (the in-edges laid out so by the last plan), so that a
        // sweep reads memory in order: per place, the state's initial mass and
        // 1 / (1 - gamma pi(s -> s)), per in-edge its probability. The arithmetic is the plain
        // sweep's, term for term; the stay probability is summed as `Iterator::sum` would.
        let lay = &self.in_by_place;
        let places: Vec<(u32, f64, f64)> = (self.order.iter())
            .map(|&s| {
                let s = s as usize;
                let stay = if self.absorbing[s] {
                    1.0
                } else {
                    let bits = self.stays[s];
                    (policy[s * N_ACTIONS..(s + 1) * N_ACTIONS]
                        .iter()
                        .enumerate())
                    .filter(|&(a, _)| bits >> a & 1 == 1)
                    .fold(-0.0, |sum, (_, &p)| sum + p)
                };
                (s as u32, p0[s], 1.0 / (1.0 - gamma * stay))
            })
            .collect();
        let edges: Vec<(StateId, f64)> = (lay.at.iter())
            .map(|&k| (k / N_ACTIONS as u32, policy[k as usize]))
            .collect();
        let ends = &lay.ends;
        let tol = self.cfg.svf_tol * p0.iter().map(|x| x.abs()).sum::<f64>();
        let mut d = vec![0.0; n];
        let visit = |d: &mut [f64], i: usize| {
            let (s, p0, keep) = places[i];
            let mut inflow = 0.0;
            for &(u, pi) in &edges[ends[i] as usize..ends[i + 1] as usize] {
                inflow += d[u as usize] * pi;
            }
            let new = (p0 + gamma * inflow) * keep;
            let change = (new - d[s as usize]).abs();
            d[s as usize] = new;
            change
        };
        let sweep = |d: &mut [f64], ascending: bool| {
            let mut delta: f64 = 0.0;
            if ascending {
                for i in (0..n).rev() {
                    delta = larger_change(delta, visit(d, i));
                }
            } else {
                for i in 0..n {
                    delta = larger_change(delta, visit(d, i));
                }
            }
            delta
        };
        if self.cfg.solver == Solver::Fast {
            Anderson::new(ANDERSON_DEPTH).solve(&mut d, tol, self.cfg.max_sweeps, sweep);
            return d;
        }
        for k in 0..self.cfg.max_sweeps {
            let delta = sweep(&mut d, k % 2 == 0);
            if delta <= tol || !delta.is_finite() {
                break;
            }
        }
        d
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
        let lo = self.offsets[s] as usize;
        let hi = self.offsets[s + 1] as usize;
        let succ = &self.succ[lo..hi];
        let mult = &self.mult[lo..hi];
        let x = self.v[s];
        let mut m = f64::NEG_INFINITY;
        for &t in succ {
            let q = self.v[t as usize];
            if q > m {
                m = q;
            }
        }
        // The maximum's own term is exp(0) = 1: skip its exponential.
        let mut sum = 0.0;
        let mut own = 0.0;
        let mut seen_max = false;
        for (&t, &k) in succ.iter().zip(mult) {
            let d = self.v[t as usize] - m;
            let term = if d == 0.0 && !seen_max {
                seen_max = true;
                k
            } else {
                k * (gamma * d).exp()
            };
            sum += term;
            if t as usize == s {
                own = term;
            }
        }
        let f = x - r - (gamma * m + sum.ln());
        x - f / (1.0 - gamma * own / sum)
    }

    /// The soft-optimal policy `pi(a | s) = exp(gamma V(s'_a) - (V(s) - r(s)))` for the current values.
    fn policy(&self, mdp: &Mdp) -> Vec<f64> {
        let gamma = self.cfg.gamma;
        let mut policy = vec![0.0; mdp.n_states * N_ACTIONS];
        for s in 0..mdp.n_states {
            let out = &mut policy[s * N_ACTIONS..(s + 1) * N_ACTIONS];
            if self.absorbing[s] {
                out.iter_mut().for_each(|p| *p = 1.0 / N_ACTIONS as f64);
                continue;
            }
            let succ = mdp.successors(s as StateId);
            let m = succ
                .iter()
                .map(|&t| self.v[t as usize])
                .fold(f64::NEG_INFINITY, f64::max);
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

/// How far [`Solver::Fast`]'s linear sweeps solve each policy's evaluation: until a sweep
/// changes no value by more than this fraction of the last reference sweep's change (0.03 and
/// 0.3 took as long or longer on parking; an exact solve leaves as many reference sweeps).
const MPI_INNER: f64 = 0.1;

/// Past differences [`Solver::Fast`]'s visitation solve extrapolates from (3 to 10 needed 35
/// to 27 sweeps on parking, against 120-160 plain).
const ANDERSON_DEPTH: usize = 6;

/// The in-edges of [`SoftPlanner::in_edges`] by place in the sweep order: those of the state at
/// place `i` are `ends[i]..ends[i + 1]`, each the index `source * N_ACTIONS + action` of its
/// probability in a policy.
#[derive(Debug, Clone, Default)]
struct InByPlace {
    ends: Vec<u32>,
    at: Vec<u32>,
}

/// [`Solver::Fast`]'s linearised soft Bellman equations in sweep order: the state at place
/// `i` of the order has `V = cst[i] + sum_j coef[j] w[col[j]]` over `j` in `off[i]..off[i + 1]`,
/// `w` the values by place (contiguous, so the linear sweeps read memory in order).
#[derive(Debug, Clone, Default)]
struct Linear {
    off: Vec<u32>,
    col: Vec<u32>,
    coef: Vec<f64>,
    cst: Vec<f64>,
    /// Place of each state in the order.
    pos: Vec<u32>,
    /// The values by place, during the linear sweeps.
    w: Vec<f64>,
}

impl Linear {
    /// One Gauss-Seidel pass over the places (or in reverse); returns the largest change.
    fn sweep(&self, w: &mut [f64], forward: bool) -> f64 {
        let n = w.len();
        let mut delta: f64 = 0.0;
        for k in 0..n {
            let i = if forward { k } else { n - 1 - k };
            let (lo, hi) = (self.off[i] as usize, self.off[i + 1] as usize);
            let mut new = self.cst[i];
            for (&c, &j) in self.coef[lo..hi].iter().zip(&self.col[lo..hi]) {
                new += c * w[j as usize];
            }
            let d = (new - w[i]).abs();
            delta = larger_change(delta, d);
            w[i] = new;
        }
        delta
    }
}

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
    use crate::world::map_file::load_world;
    use rand::{Rng, SeedableRng};

    /// The visitation sweep as it was before it was laid out in sweep order: states looked up
    /// through the order, their in-edges through the offsets, probabilities in the policy.
    fn plain_visitation(planner: &SoftPlanner, mdp: &Mdp, plan: &SoftPlan, p0: &[f64]) -> Vec<f64> {
        let n = mdp.n_states;
        let gamma = planner.cfg.gamma;
        let policy = &plan.policy;
        let keep: Vec<f64> = (0..n)
            .map(|s| {
                let stay = if planner.absorbing[s] {
                    1.0
                } else {
                    mdp.successors(s as StateId)
                        .iter()
                        .zip(&policy[s * N_ACTIONS..(s + 1) * N_ACTIONS])
                        .filter(|(&t, _)| t as usize == s)
                        .map(|(_, &p)| p)
                        .sum()
                };
                1.0 / (1.0 - gamma * stay)
            })
            .collect();
        let tol = planner.cfg.svf_tol * p0.iter().map(|x| x.abs()).sum::<f64>();
        let mut d = vec![0.0; n];
        let sweep = |d: &mut [f64], ascending: bool| {
            let mut delta: f64 = 0.0;
            for i in 0..n {
                let s = planner.order[if ascending { n - 1 - i } else { i }] as usize;
                let lo = planner.in_offsets[s] as usize;
                let hi = planner.in_offsets[s + 1] as usize;
                let mut inflow = 0.0;
                for &(u, a) in &planner.in_edges[lo..hi] {
                    inflow += d[u as usize] * policy[u as usize * N_ACTIONS + a as usize];
                }
                let new = (p0[s] + gamma * inflow) * keep[s];
                delta = larger_change(delta, (new - d[s]).abs());
                d[s] = new;
            }
            delta
        };
        if planner.cfg.solver == Solver::Fast {
            Anderson::new(ANDERSON_DEPTH).solve(&mut d, tol, planner.cfg.max_sweeps, sweep);
            return d;
        }
        for k in 0..planner.cfg.max_sweeps {
            let delta = sweep(&mut d, k % 2 == 0);
            if delta <= tol || !delta.is_finite() {
                break;
            }
        }
        d
    }

    /// Laying the visitation solve out in memory order changed its speed, not its bits: both
    /// solvers, every bundled map, a signed initial mass, after a cold plan, after a warm plan
    /// of another reward (a new sweep order), and in a planner restored from a warm start.
    #[test]
    fn the_laid_out_visitation_solve_equals_the_plain_one_bit_for_bit() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps");
        for name in [
            "grid12",
            "grid16",
            "grid32",
            "terrain16",
            "terrain32",
            "parking",
        ] {
            let world = load_world(&dir.join(format!("{name}.ron"))).unwrap();
            let mdp = &world.mdp;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
            let mut reward = || -> Vec<f64> {
                (0..mdp.n_states)
                    .map(|_| rng.random_range(-1.0..0.0))
                    .collect()
            };
            let (first, second) = (reward(), reward());
            let p0: Vec<f64> = (0..mdp.n_states)
                .map(|s| ((s * 7919) % 13) as f64 / 6.0 - 0.5)
                .collect();
            for solver in [Solver::Reference, Solver::Fast] {
                let cfg = PlannerConfig {
                    solver,
                    ..PlannerConfig::default()
                };
                let check = |planner: &SoftPlanner, plan: &SoftPlan, when: &str| {
                    let got = planner.visitation(mdp, plan, &p0);
                    let want = plain_visitation(planner, mdp, plan, &p0);
                    let same = got
                        .iter()
                        .zip(&want)
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(
                        same,
                        "{name}, {solver:?}, {when}: the visitation's bits moved"
                    );
                };
                let mut planner = SoftPlanner::new(mdp, cfg);
                let plan = planner.plan(mdp, &first);
                check(&planner, &plan, "cold");
                let plan = planner.plan(mdp, &second);
                check(&planner, &plan, "warm");
                let mut restored = SoftPlanner::new(mdp, cfg);
                restored.set_warm_start(planner.warm_start()).unwrap();
                check(&restored, &plan, "restored");
            }
        }
    }

    #[test]
    fn a_nan_change_is_the_largest_so_the_sweep_is_not_converged() {
        assert_eq!(larger_change(1.0, 0.5), 1.0);
        assert_eq!(larger_change(0.5, 1.0), 1.0);
        assert!(larger_change(1.0, f64::NAN).is_nan());
        // Once NaN, it stays: a later finite change does not hide it.
        assert!(larger_change(f64::NAN, 2.0).is_nan());
    }
}
