#!/usr/bin/env bash
# The benchmark of worlds (issue 29): families x world seeds x methods x run seeds.
#
#   docs/tools/suite.sh [OPTIONS] [-- FLAGS FOR hiirl experiment]
#
# Generates one map per family and world seed (`hiirl generate FAMILY --seed N`) into OUT/maps,
# runs them all in one `hiirl experiment` into OUT/runs (results.json, summary.md, figures), and
# prints docs/tools/suite.py's table of it (also written to OUT/suite.md): per family x method
# and overall, the share of runs whose final test cost is within 5% of the oracle, the worst final
# ratio, and the median demonstration steps to a stable oracle.
#
# Options (defaults in brackets):
#   --families LIST  comma-separated [open,gated,rooms,maze,classes,tworoutes]
#   --worlds A-B     the world seeds A to B [1-10]; develop on 1-100, seeds above 100 are the
#                    held-out check
#   --seeds N        run seeds 1..N per world and method [3]
#   --methods LIST   comma-separated [maxent,hiirl]
#   --net NET        the reward net [the protocol's default: class-fcn, map-fcn under --protocol paper]
#   --size CxR       the worlds' size [16x16]
#   --jobs N         runs in parallel [the experiment's default: one per core]
#   --out DIR        the output folder, new or without runs [suite-out]
#   --bin PATH       the hiirl binary [release/hiirl under CARGO_TARGET_DIR, else this checkout's target/]
#   -- FLAGS         passed to `hiirl experiment` as they are (e.g. -- --protocol paper)
#
# Example: docs/tools/suite.sh --families open,gated --worlds 1-3 --out out/suite
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
families=open,gated,rooms,maze,classes,tworoutes
worlds=1-10
seeds=3
methods=maxent,hiirl
net=
size=16x16
jobs=
out=suite-out
bin=$(cd "$root" && realpath -m "${CARGO_TARGET_DIR:-target}/release/hiirl")
extra=()

die() {
    echo "suite.sh: $*" >&2
    exit 2
}

need() { # need FLAG VALUE: a flag's value must be there
    [[ $# -ge 2 && -n $2 && $2 != --* ]] || die "$1 needs a value (see the head of $0)"
}

while [[ $# -gt 0 ]]; do
    case $1 in
    --families) need "$@"; families=$2; shift 2 ;;
    --worlds) need "$@"; worlds=$2; shift 2 ;;
    --seeds) need "$@"; seeds=$2; shift 2 ;;
    --methods) need "$@"; methods=$2; shift 2 ;;
    --net) need "$@"; net=$2; shift 2 ;;
    --size) need "$@"; size=$2; shift 2 ;;
    --jobs) need "$@"; jobs=$2; shift 2 ;;
    --out) need "$@"; out=$2; shift 2 ;;
    --bin) need "$@"; bin=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -h | --help) sed -n '2,/^set -e/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option $1 (see --help)" ;;
    esac
done

[[ $worlds =~ ^([0-9]+)-([0-9]+)$ ]] || die "--worlds takes A-B (e.g. 1-100), not '$worlds'"
first=${BASH_REMATCH[1]} last=${BASH_REMATCH[2]}
((first <= last)) || die "--worlds $worlds: the first seed is after the last"
[[ $seeds =~ ^[1-9][0-9]*$ ]] || die "--seeds takes a count of run seeds, not '$seeds'"
[[ $out != *,* ]] || die "--out may not hold a comma (the maps are passed comma-separated)"
[[ -x $bin ]] || die "no hiirl binary at $bin: run cargo build --release, or give --bin"
[[ ! -e $out/runs/results.json ]] || die "$out already holds a suite's runs; give a new --out"

mkdir -p "$out/maps"
maps=()
IFS=, read -ra fams <<<"$families"
for fam in "${fams[@]}"; do
    for ((s = first; s <= last; s++)); do
        map=$out/maps/$fam-$s.ron
        "$bin" generate "$fam" --seed "$s" --size "$size" --out "$map" >/dev/null
        maps+=("$map")
    done
done
list=$(IFS=,; echo "${maps[*]}")

args=(experiment --maps "$list" --methods "$methods" --seeds "$seeds" --out "$out/runs")
[[ -z $net ]] || args+=(--net "$net")
[[ -z $jobs ]] || args+=(--jobs "$jobs")
echo "suite: ${#maps[@]} worlds (${families}, seeds $worlds, $size) x $methods x $seeds run seeds, net ${net:-default} ${extra[*]}" >&2
start=$(date +%s)
status=0
"$bin" "${args[@]}" "${extra[@]}" || status=$?
echo "suite: wall time $(($(date +%s) - start)) s" >&2
if [[ -e $out/runs/results.json ]]; then
    python3 "$root/docs/tools/suite.py" "$out/runs" | tee "$out/suite.md"
fi
exit "$status"
