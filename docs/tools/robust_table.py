#!/usr/bin/env python3
"""Whole-curve comparison of methods (issue 22): python3 docs/tools/robust_table.py [--by-map] FOLDER|results.json ...

One row per map family (the map name up to its last '-', so generated worlds `open-1`..`open-10`
make one row `open`; --by-map keeps every map), net, star source, protocol and method: the median
over runs of the final cost ratio (the last point's mean test cost over the oracle's), of the cost
ratio at demonstration budgets of 2x, 3x and 5x the first demonstration's length (the last point
within the budget), of the demonstration steps to the stable oracle (the first point after which
every point stays within 5%; median over the runs that reached it, and how many did) and of the
requests. Computed from the curves, so results made before these metrics existed read too.
"""
import json
import statistics
import sys
from pathlib import Path


def judged(run):
    cost = run.get("cost_curve") or run["curve"]
    oracle = run.get("oracle_cost") or run["oracle_steps"]
    return cost, oracle


def stable(curve, oracle):
    tail = 0
    for _, c in reversed(curve):
        if c <= 1.05 * oracle:
            tail += 1
        else:
            break
    return curve[len(curve) - tail][0] if tail else None


def at_budget(curve, oracle, k):
    budget = k * curve[0][0]
    within = [c for d, c in curve if d <= budget]
    return within[-1] / oracle


def family(name, by_map):
    if by_map or "-" not in name:
        return name
    head, tail = name.rsplit("-", 1)
    return head if tail.isdigit() else name


def main(args):
    by_map = "--by-map" in args
    paths = [Path(a) for a in args if not a.startswith("--")]
    rows = {}
    for p in paths:
        f = p / "results.json" if p.is_dir() else p
        doc = json.loads(f.read_text())
        for r in doc["runs"]:
            key = (family(r["map"], by_map), r["net"], r.get("subgoals", "map"),
                   r.get("protocol", "paper"), r["method"])
            rows.setdefault(key, []).append(r)
    print("| map | net | stars | protocol | method | runs | final ratio | at 2x | at 3x | at 5x "
          "| steps to stable oracle | requests |")
    print("|---" * 12 + "|")
    med = statistics.median
    for key in sorted(rows, key=lambda k: (k[0], k[1], k[2], k[3], ["maxent", "hiirl", "wos", "wr"].index(k[4]))):
        rs = rows[key]
        fin, b2, b3, b5, st = [], [], [], [], []
        for r in rs:
            curve, oracle = judged(r)
            fin.append(curve[-1][1] / oracle)
            b2.append(at_budget(curve, oracle, 2))
            b3.append(at_budget(curve, oracle, 3))
            b5.append(at_budget(curve, oracle, 5))
            s = stable(curve, oracle)
            if s is not None:
                st.append(s)
        stab = f"{med(st):g} ({len(st)}/{len(rs)})" if st else f"never (0/{len(rs)})"
        req = med(r["requests"] for r in rs)
        print(f"| {' | '.join(key)} | {len(rs)} | {med(fin):.2f} | {med(b2):.2f} | {med(b3):.2f} "
              f"| {med(b5):.2f} | {stab} | {req:g} |")


if __name__ == "__main__":
    main(sys.argv[1:])
