"""MaxEnt (maximum causal entropy) IRL per iteration on the 32x32 grid: hiirl against
HumanCompatibleAI/imitation's tabular MCE IRL, one process, one thread each.

    python python/bench/mce_vs_imitation.py [--map maps/grid32.ron] [--iters 20] [--horizon 50]

hiirl's figure is the time of ``maxent_irl`` (tabular reward, soft value iteration, visitation,
one Adam step per iteration) divided by its iterations. imitation's is ``mce_irl``'s iteration
on the same MDP as a tabular gymnasium model (``imitation.algorithms.mce_irl``), when imitation
is importable; otherwise the script says it is missing and prints hiirl's figure alone.
"""

import argparse
import os
import pathlib
import platform
import time

# One thread each: set before numpy or torch load their pools.
for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "RAYON_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

import hiirl  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def hiirl_per_iter(world, demo, iters):
    hiirl.maxent_irl(world.mdp, [demo], net="tabular", iters=2)  # warm up
    t = time.perf_counter()
    hiirl.maxent_irl(world.mdp, [demo], net="tabular", iters=iters)
    return (time.perf_counter() - t) / iters


def imitation_per_iter(world, demo, iters, horizon, gamma=0.98):
    """imitation's MCE IRL on the same MDP; None when imitation is not installed."""
    try:
        import torch
        from imitation.algorithms import mce_irl
        from imitation.rewards import reward_nets
        from seals import base_envs
    except ImportError as e:
        print(f"imitation is missing ({e}): pip install imitation seals to compare")
        return None
    torch.set_num_threads(1)
    n, a = world.n_states, world.n_actions
    nxt = world.next

    class Table(base_envs.TabularModelPOMDP):
        def __init__(self):
            trans = np.zeros((n, a, n))
            trans[np.arange(n)[:, None], np.arange(a)[None, :], nxt] = 1.0
            for g in world.goals:
                trans[g] = 0
                trans[g, :, g] = 1.0
            obs = np.eye(n, dtype=np.float32)
            init = np.zeros(n)
            init[world.start] = 1.0
            super().__init__(
                transition_matrix=trans,
                observation_matrix=obs,
                reward_matrix=-np.ones(n),
                horizon=horizon,
                initial_state_dist=init,
            )

    env = Table()
    # The expert's occupancy: the demonstration's discounted visits.
    occ = np.zeros(n)
    for t, s in enumerate(demo):
        occ[s] += gamma**t
    net = reward_nets.BasicRewardNet(
        env.observation_space, env.action_space, use_action=False, use_next_state=False, use_done=False
    )
    trainer = mce_irl.MCEIRL(occ, env, net, discount=gamma, log_interval=None, rng=np.random.default_rng(0))
    t = time.perf_counter()
    # Stops at max_iter (the tolerances are far below what 2-20 iterations reach).
    trainer.train(max_iter=iters)
    return (time.perf_counter() - t) / iters


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", default=str(ROOT / "maps" / "grid32.ron"))
    p.add_argument("--iters", type=int, default=20)
    # imitation's MCE IRL is finite-horizon; hiirl's is discounted (gamma 0.98), whose visits
    # fade over about 1 / (1 - gamma) = 50 steps: the default horizon.
    p.add_argument("--horizon", type=int, default=50)
    args = p.parse_args()
    world = hiirl.load_world(args.map)
    demo = hiirl.shortest_path(world, world.start)
    print(f"{world.name}: {world.n_states} states, a demonstration of {len(demo) - 1} steps; CPU: {cpu_name()}")
    ours = hiirl_per_iter(world, demo, args.iters)
    print(f"hiirl     MCE IRL: {ours * 1e3:8.2f} ms an iteration")
    theirs = imitation_per_iter(world, demo, max(2, args.iters // 10), args.horizon)
    if theirs is not None:
        print(f"imitation MCE IRL: {theirs * 1e3:8.2f} ms an iteration (horizon {args.horizon})")
        print(f"ratio: {theirs / ours:.0f}x")


if __name__ == "__main__":
    main()
