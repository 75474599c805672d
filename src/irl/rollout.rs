//! Rolling out a learned policy: greedy or sampled, stopping at the goal or a step cap.

use super::soft_vi::SoftPlan;
use crate::world::{Mdp, StateId, Trajectory, N_ACTIONS};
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
        N_ACTIONS - 1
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
