#!/usr/bin/env bash
# The screens of docs/screens/, made as a person sees them: teach on terrain16 at a request,
# teach on the parking lot marking stars, and the editor on terrain16, at 80x24, 140x45 and
# 200x60, in the dark theme (a black terminal) and the light one (HIIRL_THEME=light on a white
# terminal); each a tmux capture with colours turned into a PNG by capture_png.py.
#
# Usage: bash docs/tools/screens.sh [OUT]   (default docs/screens; needs tmux and Pillow)
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${HIIRL_BIN:-${CARGO_TARGET_DIR:-target}/release/hiirl}
OUT=${1:-docs/screens}
TMP=$(mktemp -d)
trap 'tmux kill-session -t hiirl-screens 2>/dev/null || true; rm -rf "$TMP"' EXIT
mkdir -p "$OUT"

# wait_for PATTERN SECONDS: poll the pane until it shows PATTERN.
wait_for() {
    for ((i = 0; i < $2 * 10; i++)); do
        tmux capture-pane -p -t hiirl-screens | grep -qF -- "$1" && return 0
        sleep 0.1
    done
    echo "did not see '$1'" >&2
    tmux capture-pane -p -t hiirl-screens >&2
    return 1
}
# shot NAME THEME W H: capture the pane and make OUT/NAME_WxH_THEME.png.
shot() {
    sleep 0.5
    tmux capture-pane -p -e -t hiirl-screens >"$TMP/$1.ans"
    local light=
    [ "$2" = light ] && light=--light
    python3 docs/tools/capture_png.py "$TMP/$1.ans" "$OUT/$1_$3x$4_$2.png" --cols "$3" --rows "$4" $light
    tmux kill-session -t hiirl-screens
}
run() {
    local theme=$1 w=$2 h=$3
    shift 3
    tmux new-session -d -s hiirl-screens -x "$w" -y "$h" \
        "HIIRL_THEME=$theme $*; sleep 60"
}

for theme in dark light; do
    for size in 80x24 140x45 200x60; do
        w=${size%x*} h=${size#*x}
        run "$theme" "$w" "$h" "$BIN" teach --map maps/terrain16.ron --net tabular --save "$TMP/t.ron"
        wait_for "Draw a full demonstration" 15
        tmux send-keys -t hiirl-screens e
        wait_for "g marks them" 15
        tmux send-keys -t hiirl-screens g Enter
        wait_for "The agent needs help" 120
        shot teach_terrain16 "$theme" "$w" "$h"

        run "$theme" "$w" "$h" "$BIN" teach --map maps/parking.ron --save "$TMP/p.ron"
        wait_for "Drive the car" 15
        tmux send-keys -t hiirl-screens e
        wait_for "Mark subgoals" 15
        tmux send-keys -t hiirl-screens e
        wait_for "critical subgoals are marked" 15
        shot teach_parking "$theme" "$w" "$h"

        cp maps/terrain16.ron "$TMP/terrain16.ron"
        run "$theme" "$w" "$h" "$BIN" edit "$TMP/terrain16.ron"
        wait_for "The map loads" 15
        tmux send-keys -t hiirl-screens Down Down Down Right Right Right
        shot editor_terrain16 "$theme" "$w" "$h"
    done
done
ls -la "$OUT"
