//! Rolling out a learned policy: greedy or sampled, stopping at the goal or a step cap.

use super::soft_vi::SoftPlan;
use crate::world::{Mdp, StateId, Trajectory};
use rand::Rng;

/// Follow the most probable action from `from` until a goal or `cap` steps.
pub fn rollout_greedy(mdp: &Mdp, plan: &SoftPlan, from: StateId, cap: usize) -> Trajectory {
    rollout_with(mdp, from, cap, |s| plan.greedy_action(s))
}

/// Sample actions from the policy from `from` until a goal or `cap` steps.
pub fn rollout_sampled(
    mdp: &Mdp,
    plan: &SoftPlan,
    from: StateId,
    cap: usize,
    rng: &mut impl Rng,
) -> Trajectory {
    rollout_with(mdp, from, cap, |s| {
        let p = plan.action_probs(s);
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for (a, &pa) in p.iter().enumerate() {
            acc += pa;
            if u < acc {
                return a;
            }
        }
        p.len() - 1
    })
}

/// Roll out `choose` from `from` until a goal or `cap` steps.
pub fn rollout_with(
    mdp: &Mdp,
    from: StateId,
    cap: usize,
    choose: impl FnMut(StateId) -> usize,
) -> Trajectory {
    rollout_until(mdp, from, cap, |s| mdp.is_goal(s), choose)
}

/// Roll out `choose` from `from` until `done` (e.g. a subgoal is reached) or `cap` steps.
pub fn rollout_until(
    mdp: &Mdp,
    from: StateId,
    cap: usize,
    done: impl Fn(StateId) -> bool,
    mut choose: impl FnMut(StateId) -> usize,
) -> Trajectory {
    let mut traj = Trajectory::at(from);
    while traj.len() < cap && !done(traj.last()) {
        let a = choose(traj.last());
        traj.push(mdp, a);
    }
    traj
}

/// For each state, how many greedy routes under `plan` that never reach a goal pass through it
/// (each route counted once per state, to where it first comes back on itself); 0 for a state
/// from which the route reaches a goal. The states a stuck agent ends up going round have the
/// highest counts.
pub fn stuck_counts(mdp: &Mdp, plan: &SoftPlan) -> Vec<usize> {
    // 0: not known, 1: reaches a goal, 2: never does.
    let mut fate = vec![0u8; mdp.n_states];
    let mut on_walk = vec![usize::MAX; mdp.n_states];
    let mut walk = Vec::new();
    for s0 in 0..mdp.n_states {
        let mut s = s0;
        while fate[s] == 0 && !mdp.is_goal[s] && on_walk[s] != s0 {
            on_walk[s] = s0;
            walk.push(s);
            s = mdp.successors(s as StateId)[plan.greedy_action(s as StateId)] as usize;
        }
        let end = if mdp.is_goal[s] || fate[s] == 1 { 1 } else { 2 };
        walk.drain(..).for_each(|x| fate[x] = end);
    }
    let mut counts = vec![0usize; mdp.n_states];
    let mut seen = vec![usize::MAX; mdp.n_states];
    for s0 in (0..mdp.n_states).filter(|&s| fate[s] == 2) {
        let mut s = s0;
        while seen[s] != s0 {
            seen[s] = s0;
            counts[s] += 1;
            s = mdp.successors(s as StateId)[plan.greedy_action(s as StateId)] as usize;
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::map_file::load_world;

    /// A plan whose every state steps into a loop of two states: every state is stuck, and
    /// the two states of the loop are on every route.
    #[test]
    fn routes_round_a_loop_count_on_every_state_they_pass() {
        let world = load_world("maps/grid12.ron".as_ref()).unwrap();
        let mdp = &world.mdp;
        let a = mdp.start as usize;
        // From the start, the first move that leaves it; back from there.
        let (act, b) = (1..mdp.n_actions)
            .map(|x| (x, mdp.successors(a as StateId)[x] as usize))
            .find(|&(_, t)| t != a && !mdp.is_goal[t])
            .unwrap();
        let back = (1..mdp.n_actions)
            .find(|&x| mdp.successors(b as StateId)[x] as usize == a)
            .unwrap();
        let n = mdp.n_states;
        let plan = SoftPlan::deterministic(mdp, |s| match s as usize {
            s if s == a => act,
            s if s == b => back,
            _ => 0,
        });
        let counts = stuck_counts(mdp, &plan);
        assert_eq!((counts[a], counts[b]), (2, 2));
        let goals = mdp.goals.len();
        let staying = n - goals - 2;
        assert_eq!(counts.iter().filter(|&&c| c == 1).count(), staying);
        assert!(mdp.goals.iter().all(|&g| counts[g as usize] == 0));
    }
}
