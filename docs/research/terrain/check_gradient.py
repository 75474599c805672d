#!/usr/bin/env python3
"""Checks the prototype's planner: Bellman residual of the soft values, and that D_D - D_pi
(full and partial windows) is the gradient of the discounted log-likelihood (finite differences)."""
import sys
import numpy as np
import hiirl_terrain as h

w = h.World(sys.argv[1] if len(sys.argv) > 1 else "terrain16.txt")
rng = np.random.default_rng(1)
r = rng.normal(0, 0.5, w.n)
full = w.expert(w.start, w.goals)
part = w.expert(w.train_starts[1], [w.subgoals[0]])


def loglik(r, trajs):
    p = h.Planner(w)
    pi = p.plan(r)
    tot = 0.0
    for states, actions in trajs:
        tot += sum(h.GAMMA**t * np.log(pi[s, a]) for t, (s, a) in enumerate(zip(states, actions)))
    return tot / len(trajs), p


for name, trajs in [("full", [full]), ("partial", [part]), ("both", [full, part])]:
    ll, p = loglik(r, trajs)
    v = p.v
    resid = np.abs(r + np.log(np.exp(h.GAMMA * v[w.pnext]).sum(1)) - v).max()
    dd, p0 = h.demo_stats(w, [s for s, _ in trajs])
    grad = dd - p.visitation(p0)
    worst = 0.0
    for s in rng.choice(w.n, 12, replace=False).tolist() + [trajs[0][0][0], trajs[0][0][3]]:
        e = np.zeros(w.n)
        e[s] = 1e-5
        fd = (loglik(r + e, trajs)[0] - loglik(r - e, trajs)[0]) / 2e-5
        worst = max(worst, abs(fd - grad[s]))
    print(f"{name}: Bellman residual {resid:.1e}, max |finite difference - (D_D - D_pi)| {worst:.1e}")
