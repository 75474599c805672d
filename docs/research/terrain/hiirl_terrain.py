#!/usr/bin/env python3
"""Prototype of hiirl's HI-IRL protocol on terrain worlds with a tabular (one-hot) reward.

Mirrors the Rust code as implemented (not the paper where they differ):
  src/irl/soft_vi.rs   discounted soft VI, gamma 0.98, absorbing goal V = (r + ln 5) / (1 - gamma)
  src/irl/demos.rs     D_D = discounted counts over t < L, signed initial mass e_s0 - gamma^L e_sL
  src/irl/irlff.rs     Adam (fresh per round, weights warm), loss grad D_pi - D_D on g,
                       theta_f = (D_pi^F - D_F) / lambda (one-hot phi), lambda 1000 -> 100 x 0.95,
                       theta_f reset to 0 each round, reward = g + theta_f
  src/teach/protocol.rs Algorithm 1: maxent / hiirl / wos / wr, attempts from training starts
  src/teach/eval.rs    greedy rollouts (lowest action on ties) from the test starts, a cap
Terrain extensions from issue 11: entering a cell costs its class cost (a stay re-enters its cell),
the expert follows Dijkstra (lowest action first on ties), evaluation is the true cost (cap 3x the
largest optimal test cost), and a subtask attempt also struggles when its cost exceeds the optimal
cost + cost_thr. The step budget of a subtask is the expert path's step count + step_thr.

Soft VI is solved exactly by warm-started soft policy iteration (sparse LU); that reaches the same
fixed point as hiirl's Gauss-Seidel sweeps (which stop at vi_tol 1e-4).
"""
import argparse
import heapq
import json
import math
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl

MOVES = [(0, 0), (-1, 0), (1, 0), (0, -1), (0, 1)]  # stay, up, down, left, right (grid.rs)
NA = 5
GAMMA = 0.98
VERBOSE = False


# ----------------------------------------------------------------------------- world
class World:
    """A terrain grid: states are non-wall cells; next-state table; entry costs; starts."""

    def __init__(self, path):
        self.name = path.split("/")[-1].rsplit(".", 1)[0]
        rows, meta = [], {}
        for line in open(path):
            line = line.rstrip("\n")
            if not line or line.startswith("//"):
                continue
            if ":" in line:
                k, v = line.split(":", 1)
                meta[k.strip()] = v.strip()
            else:
                rows.append(line)
        legend = json.loads(meta["costs"])  # {"char": cost}
        self.rows = rows
        self.h, self.w = len(rows), len(rows[0])
        self.cell_of, self.id_of = [], {}
        cost, start, goals = [], None, []
        for r, row in enumerate(rows):
            assert len(row) == self.w, f"row {r} has width {len(row)}"
            for c, ch in enumerate(row):
                if ch == "#":
                    continue
                s = len(self.cell_of)
                self.id_of[(r, c)] = s
                self.cell_of.append((r, c))
                if ch == "S":
                    start = s
                    cost.append(1.0)
                elif ch == "G":
                    goals.append(s)
                    cost.append(1.0)
                else:
                    cost.append(float(legend[ch]))
        self.n = len(self.cell_of)
        self.cost = np.array(cost)
        self.start, self.goals = start, goals
        self.is_goal = np.zeros(self.n, bool)
        self.is_goal[goals] = True
        nxt = np.zeros((self.n, NA), int)
        for s, (r, c) in enumerate(self.cell_of):
            for a, (dr, dc) in enumerate(MOVES):
                nxt[s, a] = self.id_of.get((r + dr, c + dc), s)
        self.next = nxt
        cells = lambda k: [self.id_of[tuple(x)] for x in json.loads(meta[k])]
        self.subgoals = cells("subgoals")
        self.test_starts = cells("test_starts")
        self.train_starts = cells("train_starts")
        assert self.train_starts[0] == start, "the first training start is the map's start"
        assert not set(self.test_starts) & set(self.train_starts), "test and training starts overlap"
        # Planner table: absorbing goals stay under every action.
        self.pnext = nxt.copy()
        self.pnext[self.is_goal] = np.arange(self.n)[self.is_goal][:, None]
        self._dist_cache = {}
        self.test_opt = np.array([self.dist_to(goals)[s] for s in self.test_starts])
        self.eval_cap = 3.0 * self.test_opt.max()
        self.oracle = self.test_opt.mean()

    def dist_to(self, targets):
        """Min entry cost to reach any of `targets` from every state (reverse Dijkstra)."""
        key = tuple(sorted(targets))
        if key in self._dist_cache:
            return self._dist_cache[key]
        dist = np.full(self.n, np.inf)
        pq = []
        for t in targets:
            dist[t] = 0.0
            pq.append((0.0, t))
        heapq.heapify(pq)
        preds = self._preds()
        while pq:
            d, t = heapq.heappop(pq)
            if d > dist[t]:
                continue
            for u in preds[t]:
                nd = d + self.cost[t]
                if nd < dist[u] - 1e-12:
                    dist[u] = nd
                    heapq.heappush(pq, (nd, u))
        self._dist_cache[key] = dist
        return dist

    def _preds(self):
        if not hasattr(self, "_pred"):
            self._pred = [[] for _ in range(self.n)]
            for s in range(self.n):
                for a in range(1, NA):
                    t = self.next[s, a]
                    if t != s and s not in self._pred[t]:
                        self._pred[t].append(s)
        return self._pred

    def expert(self, frm, targets):
        """The expert's min-cost path (lowest action first on ties): (states, actions)."""
        dist = self.dist_to(targets)
        states, actions = [frm], []
        s = frm
        while s not in targets:
            for a in range(1, NA):
                t = self.next[s, a]
                if t != s and abs(self.cost[t] + dist[t] - dist[s]) < 1e-9:
                    break
            else:
                raise RuntimeError("no downhill move")
            states.append(t)
            actions.append(a)
            s = t
        return states, actions

    def path_cost(self, states):
        return float(self.cost[states[1:]].sum())


# ----------------------------------------------------------------------------- planner
class Planner:
    """Soft VI (exact, by warm-started soft policy iteration) and discounted visitation."""

    def __init__(self, world):
        self.w = world
        self.pi = np.full((world.n, NA), 1.0 / NA)
        self.rows = np.repeat(np.arange(world.n), NA)
        self.cols = world.pnext.reshape(-1)

    def _matrix(self, pi):
        n = self.w.n
        P = sp.csr_matrix((pi.reshape(-1), (self.rows, self.cols)), shape=(n, n))
        return (sp.identity(n, format="csc") - GAMMA * P).tocsc()

    def plan(self, r):
        pi = self.pi
        for _ in range(100):
            ent = -(pi * np.log(np.maximum(pi, 1e-300))).sum(1)
            lu = spl.splu(self._matrix(pi))
            v = lu.solve(r + ent)
            q = GAMMA * v[self.w.pnext]
            m = q.max(1, keepdims=True)
            e = np.exp(q - m)
            new_pi = e / e.sum(1, keepdims=True)
            resid = np.abs(r + m[:, 0] + np.log(e.sum(1)) - v).max()
            pi = new_pi
            if resid < 1e-9:
                break
        self.pi = pi
        self.v = v
        self.q = q
        self.lu = spl.splu(self._matrix(pi))
        return pi

    def visitation(self, p0):
        """d = p0 + gamma P_pi^T d."""
        return self.lu.solve(p0, trans="T")

    def greedy(self, s):
        return int(np.argmax(self.pi[s]))  # lowest index on ties, as greedy_action


def demo_stats(world, trajs):
    """Mean discounted counts D_D and signed initial mass of windows (demos.rs)."""
    counts, p0 = np.zeros(world.n), np.zeros(world.n)
    for states in trajs:
        end = next((i + 1 for i, s in enumerate(states) if world.is_goal[s]), len(states))
        st = states[:end]
        w = 1.0
        for s in st[:-1]:
            counts[s] += w
            w *= GAMMA
        p0[st[0]] += 1.0
        p0[st[-1]] -= w
    k = max(len(trajs), 1)
    return counts / k, p0 / k


class Trainer:
    """Tabular reward g (one parameter per state) + IRLFF theta_f (one-hot features)."""

    def __init__(self, world, cfg):
        self.w, self.cfg = world, cfg
        self.g = np.zeros(world.n)
        self.theta = np.zeros(world.n)
        self.planner = Planner(world)

    def reward(self):
        return self.g + self.theta

    def train_round(self, demos, failures):
        c = self.cfg
        dd, p0 = demo_stats(self.w, demos)
        df, pf = demo_stats(self.w, failures) if failures else (None, None)
        m = np.zeros(self.w.n)
        v2 = np.zeros(self.w.n)
        b1, b2, eps = 0.9, 0.999, 1e-8
        self.theta = np.zeros(self.w.n)
        lam = c.lam
        for it in range(1, c.iters + 1):
            self.planner.plan(self.reward())
            grad = self.planner.visitation(p0) - dd
            m = b1 * m + (1 - b1) * grad
            v2 = b2 * v2 + (1 - b2) * grad * grad
            mh = m / (1 - b1**it)
            vh = v2 / (1 - b2**it)
            self.g = self.g - c.lr * mh / (np.sqrt(vh) + eps)
            if failures:
                self.theta = (self.planner.visitation(pf) - df) / lam
                if lam > c.lam_min:
                    lam = max(lam * c.alpha, c.lam_min)
        return self.planner.plan(self.reward())


# ----------------------------------------------------------------------------- protocol
def rollout(world, planner, frm, done, max_steps, max_cost):
    states, cost = [frm], 0.0
    s = frm
    while not done(s) and len(states) - 1 < max_steps and cost <= max_cost:
        s = int(world.next[s, planner.greedy(s)])
        cost += world.cost[s]
        states.append(s)
    return states, cost


def evaluate(world, planner):
    """Mean true cost of greedy rollouts from the test starts (the cap where the goal is missed)."""
    cap = world.eval_cap
    costs = []
    for s in world.test_starts:
        st, c = rollout(world, planner, s, lambda x: world.is_goal[x], int(cap), cap)
        costs.append(float(c) if world.is_goal[st[-1]] and c <= cap else float(cap))
    return float(np.mean(costs)), costs


def run(world, method, seed, cfg):
    rng = np.random.default_rng(seed)
    tr = Trainer(world, cfg)
    demos, failures, requests = [], [], 0
    draw = lambda: world.train_starts[rng.integers(len(world.train_starts))]
    demos.append(world.expert(world.start, world.goals)[0])
    subgoals = []
    if method == "hiirl":
        subgoals = list(cfg.subgoals if cfg.subgoals is not None else world.subgoals)
    elif method == "wr":
        inner = demos[0][1:-1]
        k = min(len(world.subgoals), len(inner))
        picks = sorted(rng.choice(len(inner), k, replace=False))
        subgoals = [inner[i] for i in picks]
    curve = []
    for rnd in range(cfg.rounds + 1):
        tr.train_round(demos, failures if method != "maxent" else [])
        mean, per = evaluate(world, tr.planner)
        if VERBOSE:
            print(f"  round {rnd}: demo steps {sum(len(d) - 1 for d in demos)}, test costs {per}", file=sys.stderr)
        steps = sum(len(d) - 1 for d in demos)
        curve.append((steps, mean))
        if rnd == cfg.rounds:
            break
        if method == "maxent":
            demos.append(world.expert(draw(), world.goals)[0])
            continue
        if cfg.attempt_starts == "all":
            starts = list(world.train_starts)
        else:
            starts = [draw() for _ in range(cfg.attempts)]
        new = []
        for start in starts:
            chain = [g for g in subgoals if g != start] + [None]
            frm = start
            for tgt in chain:
                targets = [tgt] if tgt is not None else world.goals
                opt = world.dist_to(targets)[frm]
                if not np.isfinite(opt):
                    continue
                ex_states, _ = world.expert(frm, targets)
                budget = len(ex_states) - 1 + cfg.step_thr
                run_states, c = rollout(world, tr.planner, frm, lambda x: x in targets,
                                        budget, opt + cfg.cost_thr)
                ok = run_states[-1] in targets and c <= opt + cfg.cost_thr
                if VERBOSE:
                    print(f"    round {rnd + 1} attempt {world.cell_of[frm]} -> "
                          f"{world.cell_of[tgt] if tgt is not None else 'goal'}: cost {c:g} "
                          f"(opt {opt:g}, {len(run_states) - 1} steps, budget {budget}) {'ok' if ok else 'STRUGGLE'}",
                          file=sys.stderr)
                if not ok:
                    failures.append(run_states)
                    new.append(ex_states)
                    requests += 1
                    if method == "wos":
                        break
                if tgt is None:
                    break
                frm = tgt
        demos.extend(new)
    thr = 1.05 * world.oracle
    to_oracle = next((s for s, m in curve if m <= thr + 1e-9), None)
    return dict(map=world.name, method=method, seed=seed, oracle=world.oracle,
                first_ratio=curve[0][1] / world.oracle, curve=curve,
                steps_to_oracle=to_oracle, requests=requests, final=curve[-1][1])


class Cfg:
    def __init__(self, **kw):
        self.lr, self.iters = 0.01, 60
        self.lam, self.alpha, self.lam_min = 1000.0, 0.95, 100.0
        self.step_thr, self.cost_thr = 4, 3.0
        self.rounds, self.attempts, self.attempt_starts = 10, 1, "draw"
        self.subgoals = None
        self.__dict__.update(kw)


def fmt_steps(vals):
    got = sorted(v for v in vals if v is not None)
    if not got:
        return f"none of {len(vals)}"
    med = float(np.median(got))
    return f"{med:g} [{got[0]}, {got[-1]}] ({len(got)}/{len(vals)})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("maps", nargs="+")
    ap.add_argument("--methods", default="maxent,hiirl,wos,wr")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--lr", type=float, default=0.01)
    ap.add_argument("--iters", type=int, default=60)
    ap.add_argument("--lam", type=float, default=1000.0)
    ap.add_argument("--lam-min", type=float, default=100.0)
    ap.add_argument("--alpha", type=float, default=0.95)
    ap.add_argument("--step-thr", type=int, default=4)
    ap.add_argument("--cost-thr", type=float, default=3.0)
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--attempts", type=int, default=1)
    ap.add_argument("--attempt-starts", choices=["draw", "all"], default="draw",
                    help="draw: `attempts` random training starts per round (hiirl); all: every training start")
    ap.add_argument("--subgoals", default=None, help='JSON list of [row, col] replacing the map\'s')
    ap.add_argument("--label", default="")
    ap.add_argument("--json", default=None, help="append every run as a JSON line here")
    ap.add_argument("--curves", action="store_true")
    ap.add_argument("--verbose", action="store_true", help="print every attempt and test cost")
    a = ap.parse_args()
    global VERBOSE
    VERBOSE = a.verbose
    for path in a.maps:
        world = World(path)
        sg = None
        if a.subgoals:
            sg = [world.id_of[tuple(x)] for x in json.loads(a.subgoals)]
        cfg = Cfg(lr=a.lr, iters=a.iters, lam=a.lam, lam_min=a.lam_min, alpha=a.alpha,
                  step_thr=a.step_thr, cost_thr=a.cost_thr, rounds=a.rounds,
                  attempts=a.attempts, attempt_starts=a.attempt_starts, subgoals=sg)
        print(f"## {world.name} {a.label}: {world.n} states, oracle mean test cost {world.oracle:.2f}, "
              f"cap {world.eval_cap:g}; lr {a.lr} iters {a.iters} lambda {a.lam}->{a.lam_min} "
              f"x{a.alpha} step_thr {a.step_thr} cost_thr {a.cost_thr} rounds {a.rounds} "
              f"attempts {a.attempt_starts}:{a.attempts}")
        print("| method | first-demo ratio (median [min,max]) | demo steps to oracle | requests | final cost | s |")
        print("|---|---|---|---|---|---|")
        for method in a.methods.split(","):
            res = []
            t0 = time.time()
            for seed in range(a.seeds):
                r = run(world, method, seed, cfg)
                res.append(r)
                if a.json:
                    with open(a.json, "a") as f:
                        f.write(json.dumps(dict(r, label=a.label, cfg=vars(cfg) | {"subgoals": a.subgoals})) + "\n")
                if a.curves:
                    print(f"  {method} seed {seed}: " + " ".join(f"{s}:{m:.1f}" for s, m in r["curve"]),
                          file=sys.stderr)
            fr = [r["first_ratio"] for r in res]
            fin = [r["final"] for r in res]
            rq = [r["requests"] for r in res]
            print(f"| {method} | {np.median(fr):.2f} [{min(fr):.2f}, {max(fr):.2f}] | "
                  f"{fmt_steps([r['steps_to_oracle'] for r in res])} | {np.median(rq):g} [{min(rq)}, {max(rq)}] | "
                  f"{np.median(fin):.1f} [{min(fin):.1f}, {max(fin):.1f}] | {time.time() - t0:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
