#!/usr/bin/env python3
"""Tables from the JSON lines of hiirl_terrain.py: per label and method, the first-demo ratio, demo
steps to the oracle as the median of all seeds (a seed that never reached it counts as infinite, so
the median is '-' when fewer than half reached it) and over the seeds that reached it, the requests
and the final cost."""
import json
import sys
from collections import OrderedDict

import numpy as np

for path in sys.argv[1:]:
    groups = OrderedDict()
    for line in open(path):
        r = json.loads(line)
        groups.setdefault((r["map"], r["label"]), OrderedDict()).setdefault(r["method"], []).append(r)
    for (m, label), methods in groups.items():
        tag = f" {path.split('_')[-1].split('.')[0]}" if "draft" in path else ""
        print(f"\n**{m}{tag}, {label}** (oracle {next(iter(methods.values()))[0]['oracle']:.2f})\n")
        print("| method | first-demo ratio | demo steps to oracle, median of all seeds | reached: median [min, max] (n) | requests | final cost |")
        print("|---|---|---|---|---|---|")
        for meth, rs in methods.items():
            st = [r["steps_to_oracle"] for r in rs]
            allv = sorted(np.inf if s is None else s for s in st)
            med = float(np.median(allv))
            got = sorted(s for s in st if s is not None)
            reached = f"{np.median(got):g} [{got[0]}, {got[-1]}] ({len(got)}/{len(st)})" if got else f"- (0/{len(st)})"
            rq = [r["requests"] for r in rs]
            fin = [r["final"] for r in rs]
            fr = [r["first_ratio"] for r in rs]
            print(f"| {meth} | {np.median(fr):.2f} | {'-' if not np.isfinite(med) else f'{med:g}'} | {reached} | "
                  f"{np.median(rq):g} [{min(rq)}, {max(rq)}] | {np.median(fin):.1f} [{min(fin):.1f}, {max(fin):.1f}] |")
