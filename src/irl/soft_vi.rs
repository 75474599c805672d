//! Soft (maximum-causal-entropy) value iteration in log space, and the soft-optimal policy.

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

/// The arithmetic of soft value iteration's sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// f64 throughout with libm's `exp` and `ln`: bit for bit the values every saved session
    /// and `docs/results` figure was made with.
    #[default]
    Reference,
    /// The same Gauss-Seidel Newton sweeps with each state's successor exponentials computed
    /// together in f32 lanes (a polynomial the compiler vectorises; one libm `ln` per state),
    /// the values still f64, and f64 sweeps to finish a tolerance below 1e-6: faster per
    /// sweep, the same fixed point, but not bit for bit the reference's path, so opt-in.
    Fast,
}

impl Solver {
    /// Whether this is [`Solver::Reference`] (the default, which saves leave out).
    pub fn is_reference(&self) -> bool {
        *self == Solver::Reference
    }
}

/// Each state's distinct successors padded to [`N_ACTIONS`] lanes, for [`Solver::Fast`]: a
/// padding lane repeats the first successor with multiplicity 0.
#[derive(Debug, Clone)]
struct Lanes {
    succ: Vec<[StateId; N_ACTIONS]>,
    /// Multiplicity of each lane's successor.
    mult: Vec<[f32; N_ACTIONS]>,
    /// Multiplicity of the lane if its successor is the state itself, else 0.
    own: Vec<[f32; N_ACTIONS]>,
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
    v: Vec<f64>,
    /// Sweep order: states by decreasing value of the last plan, so that a state's best successor
    /// is usually updated before it (values flow downhill from high-value states).
    order: Vec<StateId>,
    warm: bool,
    /// The padded successor table, built when [`Solver::Fast`] is chosen.
    lanes: Option<Lanes>,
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
        let mut planner = SoftPlanner {
            cfg,
            in_offsets: in_count,
            in_edges,
            offsets,
            succ,
            mult,
            absorbing,
            v: vec![0.0; mdp.n_states],
            order: (0..mdp.n_states as StateId).collect(),
            warm: false,
            lanes: None,
        };
        planner.set_solver(cfg.solver);
        planner
    }

    /// Sweep with `solver` from now on (the reference unless told otherwise).
    pub fn set_solver(&mut self, solver: Solver) {
        self.cfg.solver = solver;
        self.lanes = match solver {
            Solver::Reference => None,
            Solver::Fast => Some(self.lanes()),
        };
    }

    /// The solver the sweeps use.
    pub fn solver(&self) -> Solver {
        self.cfg.solver
    }

    /// The distinct-successor table padded to lanes.
    fn lanes(&self) -> Lanes {
        let n = self.v.len();
        let mut lanes = Lanes {
            succ: vec![[0; N_ACTIONS]; n],
            mult: vec![[0.0; N_ACTIONS]; n],
            own: vec![[0.0; N_ACTIONS]; n],
        };
        for s in 0..n {
            let lo = self.offsets[s] as usize;
            let hi = self.offsets[s + 1] as usize;
            for (k, i) in (lo..hi).enumerate() {
                lanes.succ[s][k] = self.succ[i];
                lanes.mult[s][k] = self.mult[i] as f32;
                if self.succ[i] as usize == s {
                    lanes.own[s][k] = self.mult[i] as f32;
                }
            }
            for k in hi - lo..N_ACTIONS {
                lanes.succ[s][k] = self.succ[lo];
            }
        }
        lanes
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
        let n = mdp.n_states;
        let ln_a = (N_ACTIONS as f64).ln();
        if !self.warm || self.v.iter().any(|v| !v.is_finite()) {
            self.v.iter_mut().for_each(|v| *v = 0.0);
        }
        for ((v, &r), &absorbing) in self.v.iter_mut().zip(reward).zip(&self.absorbing) {
            if absorbing {
                *v = (r + ln_a) / (1.0 - gamma);
            }
        }
        let mut sweeps = 0;
        let mut converged = false;
        // The fast solver's lanes, while its f32 exponentials still resolve the changes.
        let lanes = self.lanes.take();
        let mut active = lanes.as_ref();
        // The least change of a sweep so far, and the sweeps since it last fell.
        let (mut best, mut stalled) = (f64::INFINITY, 0);
        while sweeps < self.cfg.max_sweeps {
            let forward = sweeps % 2 == 0;
            let mut delta: f64 = 0.0;
            for i in 0..n {
                let s = self.order[if forward { i } else { n - 1 - i }] as usize;
                if self.absorbing[s] {
                    continue;
                }
                let new = match active {
                    None => self.newton_backup(s, reward[s]),
                    Some(lanes) => self.newton_backup_lanes(lanes, s, reward[s]),
                };
                let d = (new - self.v[s]).abs();
                if d > delta {
                    delta = d;
                }
                self.v[s] = new;
            }
            sweeps += 1;
            if delta <= self.cfg.vi_tol || !delta.is_finite() {
                converged = delta.is_finite();
                break;
            }
            if delta < best {
                (best, stalled) = (delta, 0);
            } else {
                stalled += 1;
            }
            if delta <= LANES_RESOLVE || stalled >= LANES_STALL {
                // A tolerance finer than the f32 exponentials resolve: finish in f64.
                active = None;
            }
        }
        self.lanes = lanes;
        self.warm = converged;
        let v = &self.v;
        self.order
            .sort_unstable_by(|&a, &b| v[b as usize].total_cmp(&v[a as usize]));
        let policy = self.policy(mdp);
        SoftPlan {
            v: self.v.clone(),
            policy,
            sweeps,
            converged,
        }
    }

    /// Infinite-horizon discounted visitation `d = sum_t gamma^t P_t` from the signed initial mass
    /// `p0` under `plan`'s policy: the solution of `d = p0 + gamma P_pi^T d`.
    ///
    /// Solved by Gauss-Seidel sweeps in increasing order of value (the direction the policy
    /// moves mass), each state's own stay-probability solved exactly: a near-greedy policy is
    /// done in a sweep or two, where the step-by-step pass needs hundreds of steps. Stops when
    /// no entry moves by more than `svf_tol * |p0|_1`.
    pub fn visitation(&self, mdp: &Mdp, plan: &SoftPlan, p0: &[f64]) -> Vec<f64> {
        let n = mdp.n_states;
        assert_eq!(p0.len(), n, "one initial mass per state");
        let gamma = self.cfg.gamma;
        let policy = &plan.policy;
        // 1 / (1 - gamma pi(s -> s)) per state.
        let keep: Vec<f64> = (0..n)
            .map(|s| {
                let stay = if self.absorbing[s] {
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
        let tol = self.cfg.svf_tol * p0.iter().map(|x| x.abs()).sum::<f64>();
        let mut d = vec![0.0; n];
        for sweep in 0..self.cfg.max_sweeps {
            let ascending = sweep % 2 == 0;
            let mut delta: f64 = 0.0;
            for i in 0..n {
                let s = self.order[if ascending { n - 1 - i } else { i }] as usize;
                let lo = self.in_offsets[s] as usize;
                let hi = self.in_offsets[s + 1] as usize;
                let mut inflow = 0.0;
                for &(u, a) in &self.in_edges[lo..hi] {
                    inflow += d[u as usize] * policy[u as usize * N_ACTIONS + a as usize];
                }
                let new = (p0[s] + gamma * inflow) * keep[s];
                let change = (new - d[s]).abs();
                if change > delta {
                    delta = change;
                }
                d[s] = new;
            }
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

    /// [`Self::newton_backup`] with the exponentials in f32 lanes ([`Solver::Fast`]): the
    /// differences `gamma (V(s') - max)` are formed in f64, only their exponentials (each in
    /// (0, 1], the maximum's exactly 1) are f32, and the sums and the Newton step are f64.
    #[inline]
    fn newton_backup_lanes(&self, lanes: &Lanes, s: usize, r: f64) -> f64 {
        let gamma = self.cfg.gamma;
        let succ = &lanes.succ[s];
        let q: [f64; N_ACTIONS] = std::array::from_fn(|k| self.v[succ[k] as usize]);
        let m = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut d = [EXP_FLOOR; 8];
        for k in 0..N_ACTIONS {
            d[k] = ((gamma * (q[k] - m)) as f32).max(EXP_FLOOR);
        }
        let e = exp_lanes(d);
        let (mut sum, mut own) = (0.0f32, 0.0f32);
        for ((&x, &k), &o) in e.iter().zip(&lanes.mult[s]).zip(&lanes.own[s]) {
            sum += k * x;
            own += o * x;
        }
        let (sum, own) = (f64::from(sum), f64::from(own));
        let x = self.v[s];
        let f = x - r - (gamma * m + sum.ln());
        // The reference's step with one division: f / (1 - gamma own / sum).
        x - f * sum / (sum - gamma * own)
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

/// The smallest sweep change [`Solver::Fast`]'s f32 exponentials surely resolve (their rounding
/// moves a value by about 1e-7, more where staying is likely): below it, or once the changes
/// stop falling for [`LANES_STALL`] sweeps, the sweeps go on in f64, so any tolerance is met.
const LANES_RESOLVE: f64 = 1e-6;
/// Sweeps without a new least change after which [`Solver::Fast`] goes on in f64.
const LANES_STALL: usize = 8;

/// The lowest exponent [`exp_lanes`] takes: `exp(-87)` is still a normal f32.
const EXP_FLOOR: f32 = -87.0;

/// `exp(x)` for eight `x` in `[-87, 0]`, to about 2 f32 ulps, as `2^n * p(f)` with `n` the
/// nearest integer to `x / ln 2` and `p` the degree-6 Taylor polynomial of `exp` on
/// `|f| <= ln 2 / 2`: branch-free and without libm, so the loop compiles to SIMD.
#[inline]
fn exp_lanes(x: [f32; 8]) -> [f32; 8] {
    // Adding and subtracting 1.5 * 2^23 rounds to the nearest integer (|x / ln 2| < 2^22).
    const ROUND: f32 = 12_582_912.0;
    std::array::from_fn(|i| {
        let y = x[i] * std::f32::consts::LOG2_E;
        let n = (y + ROUND) - ROUND;
        let f = (y - n) * std::f32::consts::LN_2;
        let p = 1.0
            + f * (1.0
                + f * (0.5
                    + f * (1.0 / 6.0 + f * (1.0 / 24.0 + f * (1.0 / 120.0 + f * (1.0 / 720.0))))));
        // 2^n for n in [-126, 0] as an f32's exponent bits.
        p * f32::from_bits(((n as i32 + 127) as u32) << 23)
    })
}

/// One-shot soft value iteration from `V = 0` (see [`SoftPlanner`] for the warm-started form).
pub fn soft_value_iteration(mdp: &Mdp, reward: &[f64], cfg: &PlannerConfig) -> SoftPlan {
    SoftPlanner::new(mdp, *cfg).plan(mdp, reward)
}
