"""The passes against a few lines of numpy, and MaxEnt IRL recovering a chain's reward."""

import numpy as np
import pytest

import hiirl
from conftest import chain_next


def soft_vi_numpy(next_, reward, goals, gamma, sweeps=2000):
    """Soft value iteration written out: V = r + logsumexp(gamma V[next]), goals absorbing."""
    n = len(reward)
    goal = np.zeros(n, bool)
    goal[goals] = True
    v = np.zeros(n)
    for _ in range(sweeps):
        q = gamma * v[next_]
        m = q.max(axis=1)
        v = reward + m + np.log(np.exp(q - m[:, None]).sum(axis=1))
        v[goal] = (reward[goal] + np.log(next_.shape[1])) / (1 - gamma)
    q = gamma * v[next_]
    pi = np.exp(q - q.max(axis=1, keepdims=True))
    pi /= pi.sum(axis=1, keepdims=True)
    pi[goal] = 1 / next_.shape[1]
    return v, pi


def small_mdp():
    """A 6-state MDP with branches and a dead end, goal 5."""
    next_ = np.array(
        [
            [0, 1, 2, 0, 0],
            [1, 0, 3, 4, 1],
            [2, 0, 4, 2, 3],
            [3, 1, 3, 3, 5],
            [4, 2, 1, 5, 4],
            [5, 3, 4, 5, 5],
        ]
    )
    return next_, hiirl.Mdp(next_, 0, [5])


def test_soft_vi_matches_numpy():
    next_, mdp = small_mdp()
    reward = np.array([-1.0, -0.5, -2.0, -0.1, -3.0, 0.5])
    v, pi = hiirl.soft_value_iteration(mdp, reward, gamma=0.9, tol=1e-10)
    v_np, pi_np = soft_vi_numpy(next_, reward, [5], 0.9)
    assert v.shape == (6,) and pi.shape == (6, 5)
    np.testing.assert_allclose(v, v_np, rtol=0, atol=1e-7)
    np.testing.assert_allclose(pi, pi_np, rtol=0, atol=1e-7)
    np.testing.assert_allclose(pi.sum(axis=1), 1.0)


def test_soft_vi_with_three_actions_matches_numpy():
    # An MDP of its own number of actions: the small MDP's first three columns.
    next_, _ = small_mdp()
    next_ = np.ascontiguousarray(next_[:, :3])
    mdp = hiirl.Mdp(next_, 0, [5])
    assert mdp.n_actions == 3 and mdp.next.shape == (6, 3)
    reward = np.array([-1.0, -0.5, -2.0, -0.1, -3.0, 0.5])
    v, pi = hiirl.soft_value_iteration(mdp, reward, gamma=0.9, tol=1e-10)
    v_np, pi_np = soft_vi_numpy(next_, reward, [5], 0.9)
    assert pi.shape == (6, 3)
    np.testing.assert_allclose(v, v_np, rtol=0, atol=1e-7)
    np.testing.assert_allclose(pi, pi_np, rtol=0, atol=1e-7)


@pytest.mark.parametrize("k", [1, 32])
def test_one_to_thirty_two_actions(k):
    # A corridor: action 0 moves right, every other action stays.
    s = np.arange(4)
    next_ = np.repeat(s[:, None], k, axis=1)
    next_[:, 0] = np.minimum(s + 1, 3)
    mdp = hiirl.Mdp(next_, 0, [3])
    v, pi = hiirl.soft_value_iteration(mdp, np.zeros(4), gamma=0.9, tol=1e-10)
    v_np, pi_np = soft_vi_numpy(next_, np.zeros(4), [3], 0.9)
    assert mdp.n_actions == k and pi.shape == (4, k)
    np.testing.assert_allclose(v, v_np, rtol=0, atol=1e-7)
    np.testing.assert_allclose(pi, pi_np, rtol=0, atol=1e-7)


def test_soft_vi_on_grid32(root):
    world = hiirl.load_world(root / "maps" / "grid32.ron")
    # A reward only at the goal: values fall with the distance to it.
    reward = -np.ones(world.n_states)
    reward[world.goals] = 0.0
    v, pi = hiirl.soft_value_iteration(world.mdp, reward)
    assert int(np.argmax(v)) == int(world.goals[0])
    assert pi.shape == (world.n_states, 5)


def test_visitation_sums_and_matches_numpy():
    next_, mdp = small_mdp()
    gamma = 0.9
    _, pi = hiirl.soft_value_iteration(mdp, -np.ones(6), gamma=gamma)
    d = hiirl.state_visitation(mdp, pi, 0, gamma=gamma)
    # Goals absorb, so every step's mass stays: the sum is sum_t gamma^t = 1 / (1 - gamma).
    assert abs(d.sum() - 1 / (1 - gamma)) < 1e-4
    # The same by numpy: d_t+1[s'] = gamma sum_{s,a} d_t[s] pi[s, a] [next[s, a] = s'].
    cur = np.zeros(6)
    cur[0] = 1
    total = cur.copy()
    for _ in range(400):
        nxt = np.zeros(6)
        for s in range(6):
            if s == 5:
                nxt[s] += gamma * cur[s]
                continue
            for a in range(5):
                nxt[next_[s, a]] += gamma * cur[s] * pi[s, a]
        cur = nxt
        total += cur
    np.testing.assert_allclose(d, total, atol=1e-4)
    # An initial distribution is taken as well, linearly.
    p0 = np.full(6, 1 / 6)
    d2 = hiirl.state_visitation(mdp, pi, p0, gamma=gamma)
    assert abs(d2.sum() - 1 / (1 - gamma)) < 1e-4


def test_maxent_recovers_the_chain_reward():
    n = 8
    mdp = hiirl.Mdp(chain_next(n), 0, [n - 1])
    demos = [list(range(0, n)), list(range(3, n))]
    reward = hiirl.maxent_irl(mdp, demos, net="tabular", iters=80, seed=3)
    assert reward.shape == (n,)
    # The goal gets the highest reward, and the learned reward's soft policy walks right.
    assert int(np.argmax(reward)) == n - 1
    _, pi = hiirl.soft_value_iteration(mdp, reward)
    assert all(int(np.argmax(pi[s])) == 2 for s in range(n - 1))


def test_maxent_on_a_map_with_a_net(root):
    world = hiirl.load_world(root / "maps" / "grid12.ron")
    demo = hiirl.shortest_path(world, world.start)
    assert demo[0] == world.start and demo[-1] in set(world.goals.tolist())
    reward = hiirl.maxent_irl(world.mdp, [demo], net="linear", iters=10)
    assert reward.shape == (world.n_states,) and np.isfinite(reward).all()
