#!/usr/bin/env python3
"""The benchmark of worlds' table (issue 29): python3 docs/tools/suite.py [--by-map] FOLDER|results.json ...

Reads every results.json given (a folder is searched for them, recursively) and prints, in
markdown, one row per world family (the map name up to its last '-N', so `open-1`..`open-10`
make one row `open`; --by-map keeps every map) and method, then one `all` row per method:
- runs, and the share whose *final* mean test cost is within 5% of the oracle's;
- the worst final ratio (the last point's mean test cost over the oracle's) and its run;
- the median demonstration steps to a *stable* oracle (the first point after which every point
  stays within 5%, teach::driver::steps_to_stable_oracle), over the runs that reached it, and
  how many did;
- the median requests.
Then every failing run (final ratio above 1.05) with, where results.json keeps each test start's
final cost (`test_start_costs`), its worst test start. Python 3 standard library only.
"""
import json
import statistics
import sys
from pathlib import Path

WITHIN = 1.05
METHODS = ["maxent", "hiirl", "wos", "wr"]


def judged(run):
    """The [demo steps, mean test cost] curve and the oracle's mean cost (steps on unit maps)."""
    cost = run.get("cost_curve") or run["curve"]
    oracle = run.get("oracle_cost") or run["oracle_steps"]
    return cost, oracle


def stable(curve, oracle):
    """Demonstration steps to the stable oracle, or None (as steps_to_stable_oracle)."""
    tail = 0
    for _, c in reversed(curve):
        if c <= WITHIN * oracle:
            tail += 1
        else:
            break
    return curve[len(curve) - tail][0] if tail else None


def family(name, by_map):
    """The family of a map name: `open-12` is `open`."""
    if by_map or "-" not in name:
        return name
    head, tail = name.rsplit("-", 1)
    return head if tail.isdigit() else name


def worst_start(run):
    """The test start furthest above its optimum, as `(r, c) 49 vs 17`, or None."""
    starts = run.get("test_start_costs") or []
    if not starts:
        return None
    s = max(starts, key=lambda s: s["cost"] / s["optimum"] if s["optimum"] > 0 else 0)
    return f"{s['start']} {s['cost']:g} vs {s['optimum']:g}"


def load(args):
    """Every run of the results.json files (or folders holding them) named, and the wall time."""
    runs, wall = [], 0.0
    for a in args:
        p = Path(a)
        files = sorted(p.rglob("results.json")) if p.is_dir() else [p]
        if not files:
            sys.exit(f"suite.py: no results.json in {p}")
        for f in files:
            doc = json.loads(f.read_text())
            runs.extend(doc["runs"])
            wall += doc.get("wall_seconds", 0.0)
    return runs, wall


def row(label, method, rs):
    """One table row for the runs `rs`."""
    fin = [(judged(r)[0][-1][1] / judged(r)[1], r) for r in rs]
    ok = sum(1 for f, _ in fin if f <= WITHIN)
    worst, wr = max(fin, key=lambda x: x[0])
    st = [s for s in (stable(*judged(r)) for r in rs) if s is not None]
    stab = f"{statistics.median(st):g} ({len(st)}/{len(rs)})" if st else f"never (0/{len(rs)})"
    req = statistics.median(r["requests"] for r in rs)
    return (f"| {label} | {method} | {len(rs)} | {100 * ok / len(rs):.0f}% ({ok}) "
            f"| {worst:.2f} ({wr['map']} s{wr['seed']}) | {stab} | {req:g} |")


def main(args):
    by_map = "--by-map" in args
    paths = [a for a in args if not a.startswith("--")]
    if not paths:
        sys.exit(__doc__)
    runs, wall = load(paths)
    if not runs:
        sys.exit("suite.py: the results hold no runs")
    groups = {}
    for r in runs:
        groups.setdefault((family(r["map"], by_map), r["method"]), []).append(r)
    order = lambda m: METHODS.index(m) if m in METHODS else len(METHODS)
    methods = sorted({m for _, m in groups}, key=order)
    nets = sorted({r["net"] for r in runs})
    protocols = sorted({r.get("protocol", "paper") for r in runs})
    print(f"{len(runs)} runs ({', '.join(nets)}; protocol {', '.join(protocols)}); "
          f"experiments' wall time {wall:.0f} s\n")
    print("| family | method | runs | final within 5% | worst final | steps to stable oracle | requests |")
    print("|---" * 7 + "|")
    for fam, m in sorted(groups, key=lambda k: (k[0], order(k[1]))):
        print(row(fam, m, groups[(fam, m)]))
    for m in methods:
        print(row("**all**", m, [r for r in runs if r["method"] == m]))
    failing = [r for r in runs if judged(r)[0][-1][1] / judged(r)[1] > WITHIN]
    if failing:
        print(f"\nFailing runs (final ratio above {WITHIN}):\n")
        for r in sorted(failing, key=lambda r: (r["map"], order(r["method"]), r["seed"])):
            ratio = judged(r)[0][-1][1] / judged(r)[1]
            where = worst_start(r)
            tail = f"; worst test start {where}" if where else ""
            print(f"- {r['map']} {r['method']} seed {r['seed']}: {ratio:.3f}{tail}")


if __name__ == "__main__":
    main(sys.argv[1:])
