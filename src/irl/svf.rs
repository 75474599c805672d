//! The forward pass: discounted state-visitation frequencies of a stochastic policy.

use super::PlannerConfig;
use crate::world::Mdp;

/// Discounted visitation `sum_{t < horizon} gamma^t P(s_t = s)` from the (possibly signed) initial
/// mass `p0`, following `policy` (`[s * mdp.n_actions + a]`) through the next-state table.
///
/// The pass is linear in `p0`, which lets one call serve a whole set of demonstration windows
/// (see [`super::demos`]). With `cfg.absorbing_goals`, mass that reaches a goal stays there.
/// The pass stops early once what is left, at most `|D_t|_1 / (1 - gamma)`, is below
/// `cfg.svf_tol * |p0|_1`: signed windows cancel as the policy's mass reaches their ends,
/// so this usually ends long before `horizon`.
pub fn state_visitation(
    mdp: &Mdp,
    policy: &[f64],
    cfg: &PlannerConfig,
    p0: &[f64],
    horizon: usize,
) -> Vec<f64> {
    let n = mdp.n_states;
    assert_eq!(p0.len(), n, "one initial mass per state");
    assert_eq!(
        policy.len(),
        n * mdp.n_actions,
        "one probability per state and action"
    );
    let gamma = cfg.gamma;
    let mut total = p0.to_vec();
    let mut cur = p0.to_vec();
    let mut nxt = vec![0.0; n];
    let stop = cfg.svf_tol * p0.iter().map(|x| x.abs()).sum::<f64>() * (1.0 - gamma);
    for _ in 1..horizon {
        if cur.iter().map(|x| x.abs()).sum::<f64>() * gamma <= stop {
            break;
        }
        nxt.iter_mut().for_each(|x| *x = 0.0);
        for s in 0..n {
            let d = cur[s];
            if d == 0.0 {
                continue;
            }
            let d = gamma * d;
            if cfg.absorbing_goals && mdp.is_goal[s] {
                nxt[s] += d;
                continue;
            }
            let row = &mdp.next[s * mdp.n_actions..(s + 1) * mdp.n_actions];
            let pi = &policy[s * mdp.n_actions..(s + 1) * mdp.n_actions];
            for a in 0..mdp.n_actions {
                nxt[row[a] as usize] += d * pi[a];
            }
        }
        for (t, &x) in total.iter_mut().zip(&nxt) {
            *t += x;
        }
        std::mem::swap(&mut cur, &mut nxt);
    }
    total
}
