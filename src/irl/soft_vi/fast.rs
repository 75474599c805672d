//! [`super::Solver::Fast`]'s soft modified policy iteration: reference sweeps that also record the
//! linearised soft Bellman equations, and the Anderson-accelerated linear sweeps that solve them.

use super::{larger_change, SoftPlanner, ANDERSON_DEPTH};
use crate::irl::anderson::Anderson;
use crate::world::limits::MAX_ACTIONS;

impl SoftPlanner {
    /// `Solver::Fast`: soft modified policy iteration.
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
    pub(super) fn solve_mpi(&mut self, reward: &[f64]) -> (usize, bool) {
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
                for &t in self.successors(s).0 {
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
        // One term per distinct successor, at most one per action: on the stack, no allocation
        // in the sweep.
        let mut terms = [0.0; MAX_ACTIONS];
        for k in 0..n {
            let i = if forward { k } else { n - 1 - k };
            let s = self.order[i] as usize;
            if self.absorbing[s] {
                lin.cst[i] = self.v[s];
                continue;
            }
            let x = self.v[s];
            let m = self.successor_max(s);
            // As newton_backup, keeping each successor's term and sum term * (V(s') - max).
            let mut spread = 0.0;
            let (sum, own) = self.soft_terms(s, m, |j, d, term| {
                terms[j] = term;
                spread += term * d;
            });
            let ln_sum = sum.ln();
            let f = x - reward[s] - (gamma * m + ln_sum);
            let stay = 1.0 - gamma * own / sum;
            let new = x - f / stay;
            // pi(s') = term / sum; the entropy of pi over the actions is
            // ln sum - gamma sum pi(s') (V(s') - max).
            let scale = gamma / (sum * stay);
            let mut out = lin.off[i] as usize;
            for (&t, &term) in self.successors(s).0.iter().zip(&terms) {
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
}

/// How far `Solver::Fast`'s linear sweeps solve each policy's evaluation: until a sweep
/// changes no value by more than this fraction of the last reference sweep's change (0.03 and
/// 0.3 took as long or longer on parking; an exact solve leaves as many reference sweeps).
const MPI_INNER: f64 = 0.1;

/// `Solver::Fast`'s linearised soft Bellman equations in sweep order: the state at place
/// `i` of the order has `V = cst[i] + sum_j coef[j] w[col[j]]` over `j` in `off[i]..off[i + 1]`,
/// `w` the values by place (contiguous, so the linear sweeps read memory in order).
#[derive(Debug, Clone, Default)]
pub(super) struct Linear {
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
