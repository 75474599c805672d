#!/usr/bin/env bash
# Run a command as if on a CPU with other cache sizes, so that gemm (candle's matrix products)
# blocks its sums differently, as it does on another CPU: gemm sizes its blocks from
# /sys/devices/system/cpu/cpu*/cache, and this script shows it a made-up copy of that tree in a
# private mount namespace. Needs root (unshare -m). Used to check that the tests' float
# tolerances hold on CPUs other than the one that pinned them (docs/performance.md).
#
# Usage: docs/tools/as_other_cpu.sh L1D_KB L2_KB L3_KB -- COMMAND...
#   e.g. docs/tools/as_other_cpu.sh 48 2048 36864 -- cargo test --release reward_net::
set -euo pipefail
if [ $# -lt 5 ] || [ "$4" != "--" ]; then
    echo "usage: $0 L1D_KB L2_KB L3_KB -- COMMAND..." >&2
    exit 2
fi
l1=$1 l2=$2 l3=$3
shift 4
exec unshare -m --propagation private bash -c '
set -euo pipefail
l1=$1 l2=$2 l3=$3; shift 3
fake=$(mktemp -d)
ncpu=$(nproc --all)
for ((c = 0; c < ncpu; c++)); do
    for i in 0 1 2; do
        d=$fake/cpu$c/cache/index$i
        mkdir -p "$d"
        case $i in
            0) level=1 size=$l1 ways=12 kind=Data shared=$c ;;
            1) level=2 size=$l2 ways=16 kind=Unified shared=$c ;;
            2) level=3 size=$l3 ways=12 kind=Unified shared=0-$((ncpu - 1)) ;;
        esac
        echo "$level" >"$d/level"
        echo "${size}K" >"$d/size"
        echo "$ways" >"$d/ways_of_associativity"
        echo 64 >"$d/coherency_line_size"
        echo "$kind" >"$d/type"
        echo "$shared" >"$d/shared_cpu_list"
    done
done
mount --bind "$fake" /sys/devices/system/cpu
exec "$@"
' as_other_cpu "$l1" "$l2" "$l3" "$@"
