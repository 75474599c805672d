#!/bin/sh
# The terrain32 runs of README.md, one process at a time (maxent does not attempt, so V1 skips it).
set -e
cd "$(dirname "$0")"
P="python3 hiirl_terrain.py terrain32.txt --seeds 5 --lr 0.05 --json results32.jsonl"
$P --label "as written, lr 0.05"
$P --methods hiirl,wos,wr --attempt-starts all --label "V1: attempts from every training start each round"
$P --methods hiirl,wos,wr --attempt-starts all --step-thr 2 --cost-thr 1 --label "V1+V2: every training start, cost_thr 1, step_thr 2"
