#!/usr/bin/env python3
"""Compare two experiments run by run: python3 docs/tools/compare_runs.py OLD/results.json NEW/results.json.

Counts the runs (map, method, net, seed) whose curves, cost curves and requests are identical, and
those whose demonstration steps to the oracle agree, and lists the runs where they differ.
"""
import json,sys,collections
old=json.load(open(sys.argv[1]));new=json.load(open(sys.argv[2]))
key=lambda r:(r['map'],r['method'],r['net'],r['seed'])
O={key(r):r for r in old['runs']};N={key(r):r for r in new['runs']}
same_curve=same_oracle=0;diffs=[]
for k in O:
    o,n=O[k],N.get(k)
    if n is None: diffs.append((k,'missing'));continue
    if o['curve']==n['curve'] and o['cost_curve']==n['cost_curve'] and o['requests']==n['requests']: same_curve+=1
    if o['demo_steps_to_oracle']==n['demo_steps_to_oracle']: same_oracle+=1
    else: diffs.append((k,o['demo_steps_to_oracle'],n['demo_steps_to_oracle'],o['requests'],n['requests']))
print(f"{len(O)} runs: identical curve+requests {same_curve}, same demo-steps-to-oracle {same_oracle}; wall {old['wall_seconds']:.0f} -> {new['wall_seconds']:.0f} s")
for d in diffs: print('  ',d)
