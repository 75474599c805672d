#!/usr/bin/env python3
"""Count the rounds that made the agent worse without a reason (issue 22, item 7).

Usage: python3 docs/tools/collapse_rounds.py [--list] results.json|FOLDER ...
A round "without a new demonstration" is a curve point whose demonstration steps equal the
point before it. It is a collapse when its mean test cost (steps on unit-cost maps) is more than
20% above the point before and above 1.05x the oracle. Prints, per file and in total, the
rounds without a new demonstration and the collapses among them; --list names each collapse
(map, net, method, stars, seed, round, cost before -> after).
"""
import json
import sys
from pathlib import Path


def judged(run):
    cost = run.get("cost_curve") or run["curve"]
    oracle = run.get("oracle_cost") or run["oracle_steps"]
    return cost, oracle


def count(doc):
    quiet, collapses = 0, []
    for r in doc["runs"]:
        curve, oracle = judged(r)
        for i in range(1, len(curve)):
            (d0, c0), (d1, c1) = curve[i - 1], curve[i]
            if d1 != d0:
                continue
            quiet += 1
            if c1 > 1.2 * c0 and c1 > 1.05 * oracle:
                collapses.append((r["map"], r["net"], r["method"], r.get("subgoals", "map"),
                                  r["seed"], i, c0, c1))
    return quiet, collapses


def main(args):
    show = "--list" in args
    paths = [Path(a) for a in args if a != "--list"]
    files = [p / "results.json" if p.is_dir() else p for p in paths]
    total_q, total_c = 0, 0
    for f in files:
        q, c = count(json.loads(f.read_text()))
        total_q += q
        total_c += len(c)
        print(f"{f}: {len(c)} of {q} rounds without a new demonstration raised the cost >20%")
        if show:
            for m, net, meth, src, seed, i, c0, c1 in c:
                print(f"    {m} {net} {meth} stars {src} seed {seed} round {i}: {c0:.1f} -> {c1:.1f}")
    pct = 100.0 * total_c / total_q if total_q else 0.0
    print(f"total: {total_c} of {total_q} ({pct:.1f}%)")


if __name__ == "__main__":
    main(sys.argv[1:])
