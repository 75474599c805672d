#!/bin/sh
# The terrain16 runs of README.md, one process at a time.
set -e
cd "$(dirname "$0")"
P="python3 hiirl_terrain.py terrain16.txt --seeds 5 --json results16.jsonl"
$P --lr 0.01 --label "as written, lr 0.01 (hiirl's default)"
$P --lr 0.05 --label "as written, lr 0.05"
$P --lr 0.05 --attempt-starts all --label "V1: attempts from every training start each round"
$P --lr 0.05 --cost-thr 1 --step-thr 2 --label "V2: tighter thresholds (cost_thr 1, step_thr 2)"
$P --lr 0.05 --rounds 20 --label "V3: 20 rounds"
$P --lr 0.05 --lam 100 --lam-min 10 --label "V4: lambda 100 -> 10"
