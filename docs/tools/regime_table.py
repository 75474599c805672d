#!/usr/bin/env python3
"""The regime table of docs/results/regimes/README.md, from the experiments' results.json files.

Usage: python3 docs/tools/regime_table.py docs/results/regimes/*/
Per map x net x teacher x attempts (one row each): the first-demonstration cost ratio (MaxEnt's mean test
cost after one demonstration / the oracle's, median over seeds), and per method the demonstration
steps to the oracle (median [min, max] over the seeds that reached it, and how many did), the
requests (median) and the final mean test cost (median). Costs are steps on unit-cost maps.
HI-IRL's runs with `--subgoals suggested` (`suggested-start`, `suggested-changes`) fill their own
columns; folders with the same map, net, teacher and attempts make one row (the first run of each
method, stars and seed is kept).
"""
import json
import statistics
import sys
from pathlib import Path

# (method, subgoal source or None for the map's stars, column label)
METHODS = [("maxent", None, "MaxEnt"), ("hiirl", None, "HI-IRL"), ("wos", None, "wos"),
           ("wr", None, "wr"), ("hiirl", "suggested", "HI-IRL suggested"),
           ("hiirl", "suggested-start", "HI-IRL start's bottlenecks"),
           ("hiirl", "suggested-changes", "HI-IRL change points")]


def judged(run):
    cost = run.get("cost_curve") or run["curve"]
    oracle = run.get("oracle_cost") or run["oracle_steps"]
    return cost, oracle


def cell(runs):
    hit = [r["demo_steps_to_oracle"] for r in runs if r["demo_steps_to_oracle"] is not None]
    reach = f"{len(hit)}/{len(runs)}"
    if not hit:
        return f"never ({reach})"
    return f"{statistics.median(hit):g} [{min(hit)}, {max(hit)}] ({reach})"


def main(folders):
    rows = {}
    for folder in folders:
        doc = json.loads((Path(folder) / "results.json").read_text())
        command = doc.get("command", "")
        attempts = "all starts" if "--attempt-starts all" in command else "drawn"
        for r in doc["runs"]:
            key = (r["map"], r["net"], r.get("teacher", "expert"), attempts)
            runs = rows.setdefault(key, {})
            runs.setdefault((r["method"], r.get("subgoals"), r["seed"]), r)
    cols = [label for _, _, label in METHODS]
    print("| map | net | teacher | attempts | 1st-demo ratio | " +
          " | ".join(f"{label}: steps to oracle; requests; final cost" for label in cols) + " |")
    print("|---" * (5 + len(METHODS)) + "|")
    for (m, net, teacher, attempts), runs in rows.items():
        rs = list(runs.values())
        first = [judged(r)[0][0][1] / judged(r)[1] for r in rs if r["method"] == "maxent"]
        ratio = f"{statistics.median(first):.2f}" if first else "-"
        cells = []
        for key, source, _ in METHODS:
            mine = [r for r in rs if r["method"] == key and r.get("subgoals") == source]
            if not mine:
                cells.append("-")
                continue
            req = statistics.median(r["requests"] for r in mine)
            fin = statistics.median(judged(r)[0][-1][1] for r in mine)
            cells.append(f"{cell(mine)}; {req:g}; {fin:.1f}")
        print(f"| {m} | {net} | {teacher} | {attempts} | {ratio} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
