//! The discounted visitation under a plan's policy ([`SoftPlanner::visitation`]), its in-edges
//! laid out in sweep order so its sweeps read memory in order.

use super::{larger_change, SoftPlan, SoftPlanner, Solver, ANDERSON_DEPTH};
use crate::irl::anderson::Anderson;
use crate::world::{Mdp, StateId};

impl SoftPlanner {
    /// Lay the in-edges out by place in the sweep order, for [`Self::visitation`]: its sweeps
    /// then read them in memory order (with the stay mask, grid32's reference visitation solve
    /// went from 47 to 32 us).
    pub(super) fn lay_out_in_edges(&mut self) {
        let k = self.n_actions as u32;
        let lay = &mut self.in_by_place;
        lay.ends.clear();
        lay.at.clear();
        lay.from.clear();
        lay.ends.push(0);
        for &s in &self.order {
            let s = s as usize;
            let (lo, hi) = (self.in_offsets[s] as usize, self.in_offsets[s + 1] as usize);
            for &(u, a) in &self.in_edges[lo..hi] {
                lay.at.push(u * k + a as u32);
                lay.from.push(u);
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
        let k = self.n_actions;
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
                    (policy[s * k..(s + 1) * k].iter().enumerate())
                        .filter(|&(a, _)| bits >> a & 1 == 1)
                        .fold(-0.0, |sum, (_, &p)| sum + p)
                };
                (s as u32, p0[s], 1.0 / (1.0 - gamma * stay))
            })
            .collect();
        let edges: Vec<(StateId, f64)> = (lay.from.iter().zip(&lay.at))
            .map(|(&u, &i)| (u, policy[i as usize]))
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
}

/// The in-edges of [`SoftPlanner::in_edges`] by place in the sweep order: those of the state at
/// place `i` are `ends[i]..ends[i + 1]`, each the index `source * n_actions + action` of its
/// probability in a policy.
#[derive(Debug, Clone, Default)]
pub(super) struct InByPlace {
    ends: Vec<u32>,
    at: Vec<u32>,
    /// The source state of each in-edge (kept, not divided out of `at`: the stride is the
    /// MDP's, not a constant, and a division per edge per solve showed in the timings).
    from: Vec<StateId>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::PlannerConfig;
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
                        .zip(plan.action_probs(s as StateId))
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
                    inflow += d[u as usize] * policy[u as usize * mdp.n_actions + a as usize];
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
}
