#!/usr/bin/env python3
"""The regime table of docs/results/regimes/README.md, from the experiments' results.json files.

Usage: python3 docs/tools/regime_table.py docs/results/regimes/*/
Per map x net x teacher (one folder each): the first-demonstration cost ratio (MaxEnt's mean test
cost after one demonstration / the oracle's, median over seeds), and per method the demonstration
steps to the oracle (median [min, max] over the seeds that reached it, and how many did), the
requests (median) and the final mean test cost (median). Costs are steps on unit-cost maps.
"""
import json
import statistics
import sys
from pathlib import Path

METHODS = [("maxent", "MaxEnt"), ("hiirl", "HI-IRL"), ("wos", "wos"), ("wr", "wr")]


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
    print("| map | net | teacher | attempts | 1st-demo ratio | " +
          " | ".join(f"{label}: steps to oracle; requests; final cost" for _, label in METHODS) + " |")
    print("|---" * (5 + len(METHODS)) + "|")
    for folder in folders:
        doc = json.loads((Path(folder) / "results.json").read_text())
        runs = doc["runs"]
        command = doc.get("command", "")
        attempts = "all starts" if "--attempt-starts all" in command else "drawn"
        for m in dict.fromkeys(r["map"] for r in runs):
            rs = [r for r in runs if r["map"] == m]
            first = [judged(r)[0][0][1] / judged(r)[1] for r in rs if r["method"] == "maxent"]
            ratio = f"{statistics.median(first):.2f}" if first else "-"
            cols = []
            for key, _ in METHODS:
                mine = [r for r in rs if r["method"] == key]
                if not mine:
                    cols.append("-")
                    continue
                req = statistics.median(r["requests"] for r in mine)
                fin = statistics.median(judged(r)[0][-1][1] for r in mine)
                cols.append(f"{cell(mine)}; {req:g}; {fin:.1f}")
            teacher = rs[0].get("teacher", "expert")
            print(f"| {m} | {rs[0]['net']} | {teacher} | {attempts} | {ratio} | " + " | ".join(cols) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
