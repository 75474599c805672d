#!/usr/bin/env bash
# Real-terminal smoke test of `hiirl teach` (and `hiirl edit`, section 10; the effort ledger `hiirl effort` reads back, section 13): run it under tmux, send keys, read the pane back and
# check what a person would see; also that the terminal is restored (no alternate screen, no
# mouse capture, no row of the TUI left behind) after `q`, Ctrl-C and in watch mode. Exits
# non-zero on the first failure.
#
# Usage: bash tests/tui_smoke.sh   (HIIRL_BIN overrides the binary, default release/hiirl under
# CARGO_TARGET_DIR or target/: the release build the tests already made)
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET=${CARGO_TARGET_DIR:-target}
BIN=${HIIRL_BIN:-$TARGET/release/hiirl}

if ! command -v tmux >/dev/null 2>&1; then
    echo "tmux is missing; installing it"
    if [ "$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi
    $SUDO apt-get update -qq >/dev/null && $SUDO apt-get install -y -qq tmux >/dev/null
fi
# Build what is tested (a no-op when up to date); HIIRL_BIN=... skips building the binary.
if [ -z "${HIIRL_BIN:-}" ]; then
    cargo build --release --quiet --bin hiirl --example tui_panic
else
    cargo build --release --quiet --example tui_panic
fi

S="hiirl-smoke-$$"
# Sessions save here, not into the repository's saves/.
SAVES=$(mktemp -d)
SESSIONS=()
cleanup() { for s in "${SESSIONS[@]}"; do tmux kill-session -t "$s" 2>/dev/null || true; done; }
trap 'cleanup; rm -rf "$SAVES"' EXIT

pane() { tmux capture-pane -p -t "$1"; }
fail() {
    echo "FAIL: $2"
    echo "----- pane -----"
    pane "$1" || true
    exit 1
}
# wait_for SESSION PATTERN [SECONDS]: poll the pane until it shows PATTERN (a fixed string).
wait_for() {
    local s=$1 pat=$2 t=${3:-15} i
    for ((i = 0; i < t * 10; i++)); do
        if pane "$s" | grep -qF -- "$pat"; then return 0; fi
        sleep 0.1
    done
    fail "$s" "did not see '$pat' within ${t}s"
}
# wait_for_re SESSION REGEX [SECONDS]: as wait_for, for an extended regular expression.
wait_for_re() {
    local s=$1 pat=$2 t=${3:-15} i
    for ((i = 0; i < t * 10; i++)); do
        if pane "$s" | grep -qE -- "$pat"; then return 0; fi
        sleep 0.1
    done
    fail "$s" "did not see /$pat/ within ${t}s"
}
# start SESSION ARGS...: run `hiirl teach ARGS` in a 110x40 tmux pane; the shell reports the exit code.
start() {
    local s=$1
    shift
    SESSIONS+=("$s")
    tmux new-session -d -s "$s" -x 110 -y 40 "$BIN teach $*; echo HIIRL-EXIT=\$?; sleep 120"
}
# restored SESSION: the program left the alternate screen and turned mouse reporting off.
restored() {
    local alt mouse
    alt=$(tmux display -p -t "$1" '#{alternate_on}')
    mouse=$(tmux display -p -t "$1" '#{mouse_any_flag}#{mouse_button_flag}#{mouse_standard_flag}')
    [ "$alt" = 0 ] || fail "$1" "still on the alternate screen after exit"
    [ "$mouse" = 000 ] || fail "$1" "mouse capture still on after exit ($mouse)"
}

# 1. An interactive session on grid12.
A="$S-a"
start "$A" --map maps/grid12.ron --save "$SAVES/a.ron"
wait_for "$A" "Demonstrate"
wait_for "$A" "Draw a full demonstration from S to the goal G."
[ "$(tmux display -p -t "$A" '#{alternate_on}')" = 1 ] || fail "$A" "not on the alternate screen"
tmux send-keys -t "$A" Right
wait_for "$A" "1 step drawn."
tmux send-keys -t "$A" Up Up Up Up
wait_for "$A" "Refused: (0, 3) is a wall."
tmux send-keys -t "$A" BSpace
wait_for "$A" "Undone; 2 steps drawn."
tmux send-keys -t "$A" '?'
wait_for "$A" "Keys (? closes)"
tmux send-keys -t "$A" Escape
sleep 0.3
pane "$A" | grep -qF "Keys (? closes)" && fail "$A" "help did not close"
tmux send-keys -t "$A" e
wait_for "$A" "Mark subgoals"
tmux send-keys -t "$A" e
wait_for "$A" "critical subgoals are marked"
tmux send-keys -t "$A" Enter
wait_for_re "$A" "3 subgoals given|Round [0-9]+ trained"
wait_for "$A" "The agent's tries:" 120
wait_for "$A" "reached in" 120
tmux send-keys -t "$A" Tab p
# The status line says it until the next round's message replaces it (rounds go on by
# themselves here, and on a loaded machine the next one can come first): the arrows stay.
wait_for_re "$A" "Policy overlay: on|[↓←↑→]   [↓←↑→]"
pane "$A" | grep -qE "↓|←|↑" || fail "$A" "no policy arrows on the grid"
tmux send-keys -t "$A" h
wait_for "$A" "grid12 · heat"
# Too small, then big again: a message, then the picture.
tmux resize-window -t "$A" -x 50 -y 15
wait_for "$A" "Terminal too small"
tmux resize-window -t "$A" -x 110 -y 40
wait_for "$A" "hiirl teach"
tmux send-keys -t "$A" q
wait_for "$A" "Save the session before quitting?"
tmux send-keys -t "$A" n
wait_for "$A" "HIIRL-EXIT=0" 30
restored "$A"

# 2. Ctrl-C quits at once and restores the terminal.
B="$S-b"
start "$B" --map maps/grid16.ron --save "$SAVES/b.ron"
wait_for "$B" "Demonstrate"
tmux send-keys -t "$B" C-c
wait_for "$B" "HIIRL-EXIT=0" 30
restored "$B"

# 3. Watch mode: the expert teaches by itself.
C="$S-c"
start "$C" --map maps/grid12.ron --auto --save "$SAVES/c.ron"
wait_for "$C" "watch mode"
wait_for "$C" "The automated expert gave" 30
wait_for "$C" "Round 0 trained" 120
# A round that asks for nothing offers to finish; f ends on the summary screen.
wait_for "$C" "asked for nothing" 300
tmux send-keys -t "$C" f
wait_for "$C" "Session summary" 120
wait_for "$C" "Requests answered"
tmux send-keys -t "$C" q y
wait_for "$C" "saved to $SAVES/c.ron" 30
wait_for "$C" "HIIRL-EXIT=0" 30
restored "$C"
# The saved session lists, and loads back into the TUI at the round it reached.
listing=$("$BIN" sessions --dir "$SAVES")
grep -qF "c.ron" <<<"$listing" || fail "$C" "hiirl sessions does not list the save: $listing"
R="$S-r"
start "$R" --load "$SAVES/c.ron" --auto
# The header shows the round it reached (it finished after round 0, the first training) and
# the demonstration it had, where a fresh session would show 0 demonstration steps; a finished
# session opens on its summary.
wait_for_re "$R" "HI-IRL · round ([0-9]|10)/10 · demo steps 24" 30
wait_for "$R" "Session summary" 30
tmux send-keys -t "$R" C-c
wait_for "$R" "HIIRL-EXIT=0" 30
restored "$R"

# 4. The parking lot draws, drives and refuses a collision.
D="$S-d"
start "$D" --map maps/parking.ron --save "$SAVES/d.ron"
wait_for "$D" "Drive the car"
tmux send-keys -t "$D" Up
wait_for "$D" "1 step drawn."
for _ in $(seq 20); do tmux send-keys -t "$D" Down; done
wait_for "$D" "Refused: back would hit"
tmux send-keys -t "$D" C-c
wait_for "$D" "HIIRL-EXIT=0" 30
restored "$D"

# 5. `hiirl replay --watch` is watch mode too.
E="$S-e"
SESSIONS+=("$E")
tmux new-session -d -s "$E" -x 110 -y 40 "$BIN replay --watch --map maps/grid12.ron; echo HIIRL-EXIT=\$?; sleep 120"
wait_for "$E" "watch mode"
tmux send-keys -t "$E" q n
wait_for "$E" "HIIRL-EXIT=0" 30
restored "$E"

# 6. A panic on the UI thread: the hook restores the terminal, then the message is printed.
PANIC_BIN=$TARGET/release/examples/tui_panic
F="$S-f"
SESSIONS+=("$F")
tmux new-session -d -s "$F" -x 110 -y 40 "$PANIC_BIN; echo HIIRL-EXIT=\$?; sleep 120"
wait_for "$F" "about to panic"
[ "$(tmux display -p -t "$F" '#{alternate_on}')" = 1 ] || fail "$F" "not on the alternate screen"
wait_for "$F" "HIIRL-EXIT=101" 30
wait_for "$F" "deliberate panic on the UI thread"
restored "$F"

# 7. A bad map: a clear error, exit code 2, no TUI.
out=$("$BIN" teach --map maps/does-not-exist.ron 2>&1) && { echo "FAIL: a missing map was accepted"; exit 1; }
echo "$out" | grep -q "does-not-exist" || { echo "FAIL: the error does not name the map: $out"; exit 1; }

# ---- 8. teach --load of a save made between rounds (by replay) trains the next round. ----
REPLAYED="$SAVES/probe.ron"
"$BIN" replay --map maps/grid12.ron --rounds 2 --save "$REPLAYED" >/dev/null 2>&1 \
    || { echo "FAIL: replay could not make $REPLAYED"; exit 1; }
P="$S-p"
start "$P" --load "$REPLAYED"
# A fresh session would wait for a demonstration; this one trains on from round 2 at once (its
# "Resumed" message is replaced within moments: rounds that add nothing keep the reward and take
# no iterations).
wait_for_re "$P" "Round ([2-9]|10) (trained|kept the reward)" 120
tmux send-keys -t "$P" C-c
wait_for "$P" "HIIRL-EXIT=0" 30
restored "$P"
# ---- end of 8. ----

# ---- 9. Signals (issue 9, item 3) -------------------------------------------------------------
# SIGTERM, SIGHUP and SIGINT sent to `teach` during a training round act as Ctrl-C: the session is
# autosaved, the terminal restored (main screen, mouse off, tty cooked: icanon, echo, isig), and the
# exit code is 128 + the signal. The pane runs a plain bash so its tty can be inspected afterwards.
for sig in TERM HUP INT; do
    G="$S-sig-$sig"
    SESSIONS+=("$G")
    save="$SAVES/sig-$sig.ron"
    tmux new-session -d -s "$G" -x 110 -y 40 "bash --norc --noprofile"
    tmux send-keys -t "$G" "$BIN teach --map maps/grid12.ron --save $save; echo HIIRL-EXIT=\$?" Enter
    wait_for "$G" "Demonstrate"
    tmux send-keys -t "$G" e
    wait_for "$G" "Mark subgoals"
    tmux send-keys -t "$G" e Enter
    wait_for_re "$G" "3 subgoals given|Round [0-9]+ trained"
    pid=$(pgrep -P "$(tmux display -p -t "$G" '#{pane_pid}')" | head -n1)
    [ -n "$pid" ] || fail "$G" "no hiirl process under the pane"
    kill -"$sig" "$pid"
    wait_for "$G" "saved to $save" 60
    wait_for "$G" "HIIRL-EXIT=$((128 + $(kill -l "$sig")))" 30
    restored "$G"
    # The tty is cooked again: each flag printed on its own line, without a leading '-'.
    tmux send-keys -t "$G" "stty -a | tr ' ;' '\n\n' | grep -xE -- '-?(icanon|echo|isig)'; echo TTY-\$((6 * 7))-OK" Enter
    wait_for "$G" "TTY-42-OK"
    for flag in icanon echo isig; do
        pane "$G" | grep -qx -- "$flag" || fail "$G" "tty lacks $flag after SIG$sig"
    done
    [ -s "$save" ] || fail "$G" "no save at $save after SIG$sig"
    # The save loads (replayed 0 rounds into another file, so it stays as it was).
    "$BIN" replay --load "$save" --rounds 0 --json --save "$SAVES/reloaded-$sig" >/dev/null ||
        fail "$G" "the save after SIG$sig does not load"
    tmux kill-session -t "$G"
done
# A real hang-up (the pane closes during a training round): the session is saved and the process
# ends. hangup NAME DELAY SHELL_IGNORES_HUP [STDIN_REDIRECTED]: close the pane DELAY seconds into
# the round. When the pane's shell ignores SIGHUP (as under nohup) the kernel sends hiirl none:
# the closed terminal must count as one. With stdin redirected the TUI reads the controlling
# terminal, whose hang-up must end it too (crossterm's poll once spun on it for ever). The delays vary where the hang-up meets the input thread (a hang-up between
# its poll(2) and crossterm's read once left the process spinning, and the CI waited in vain).
hangup() {
    local name=$1 delay=$2 ignore=$3 G="$S-sig-hangup-$1" save="$SAVES/sig-hangup-$1.ron"
    local err="$SAVES/hangup-$1.err" cmd pid
    SESSIONS+=("$G")
    cmd="$BIN teach --map maps/grid12.ron --save $save 2>$err"
    [ "${4:-0}" = 1 ] && cmd="$cmd </dev/null"
    [ "$ignore" = 1 ] && cmd="trap '' HUP; $cmd"
    tmux new-session -d -s "$G" -x 110 -y 40 "$cmd"
    wait_for "$G" "Demonstrate"
    tmux send-keys -t "$G" e
    wait_for "$G" "Mark subgoals"
    tmux send-keys -t "$G" e Enter
    wait_for_re "$G" "3 subgoals given|Round [0-9]+ trained"
    pid=$(pgrep -P "$(tmux display -p -t "$G" '#{pane_pid}')" | head -n1 || tmux display -p -t "$G" '#{pane_pid}')
    [ -n "$pid" ] || { echo "FAIL: no hiirl process for the hang-up case $name"; exit 1; }
    sleep "$delay"
    tmux kill-session -t "$G"
    for ((i = 0; i < 300; i++)); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$pid" 2>/dev/null && { echo "FAIL: hiirl still runs 30 s after its terminal hung up ($name)"; exit 1; }
    grep -qF "saved to $save" "$err" || { echo "FAIL: no save after the hang-up ($name): $(cat "$err")"; exit 1; }
    "$BIN" replay --load "$save" --rounds 0 --json --save "$SAVES/reloaded-hangup-$name" >/dev/null ||
        { echo "FAIL: the save after the hang-up ($name) does not load"; exit 1; }
}
hangup at-once 0 0
hangup mid-round 0.3 0
hangup nohup 0.1 1
hangup stdin-redirected 0.3 0 1
# ---- end of 9 ---------------------------------------------------------------------------------

# ---- 10. The map editor (issue 12): a new map, painted, saved with Ctrl-S, quit, loaded by info. --
# The first save is refused (no test start yet) and leaves no file; the second writes one that
# `hiirl info` loads with the state count the painting gives (8x6 cells, one wall: 47 states).
M="$S-edit"
SESSIONS+=("$M")
NEWMAP="$SAVES/drawn.ron"
tmux new-session -d -s "$M" -x 120 -y 40 "$BIN edit $NEWMAP --size 8x6; echo HIIRL-EXIT=\$?; sleep 120"
wait_for "$M" "hiirl edit"
wait_for "$M" "The map would not load:"
[ "$(tmux display -p -t "$M" '#{alternate_on}')" = 1 ] || fail "$M" "not on the alternate screen"
tmux send-keys -t "$M" C-s
wait_for "$M" "Not saved: \`test_starts\` is empty"
[ -e "$NEWMAP" ] && fail "$M" "a map that does not load was written"
tmux send-keys -t "$M" l l Space
wait_for "$M" "Painted 1 cell: wall #."
tmux send-keys -t "$M" j j T
wait_for "$M" "The map loads: 47 states."
tmux send-keys -t "$M" '?'
wait_for "$M" "Editor keys (? closes)"
tmux send-keys -t "$M" Escape
tmux send-keys -t "$M" C-s
wait_for "$M" "Saved $NEWMAP (47 states)."
tmux send-keys -t "$M" q
wait_for "$M" "HIIRL-EXIT=0" 30
restored "$M"
info=$("$BIN" info "$NEWMAP") || fail "$M" "hiirl info does not load the saved map"
grep -qE "^states: +47$" <<<"$info" || fail "$M" "the saved map has other states than painted: $info"
grep -qE "^test starts: +\(2, 2\)$" <<<"$info" || fail "$M" "the test start was not saved: $info"
# SIGTERM with unsaved changes: the terminal is restored, exit code 143, the map file is not
# written, and the changes are kept beside it in MAP.unsaved.
N="$S-edit-term"
SESSIONS+=("$N")
TERMMAP="$SAVES/term.ron"
tmux new-session -d -s "$N" -x 120 -y 40 "$BIN edit $TERMMAP --size 6x4; echo HIIRL-EXIT=\$?; sleep 120"
wait_for "$N" "hiirl edit"
tmux send-keys -t "$N" l Space
wait_for "$N" "Painted 1 cell: wall #."
pid=$(pgrep -P "$(tmux display -p -t "$N" '#{pane_pid}')" | head -n1)
[ -n "$pid" ] || fail "$N" "no hiirl process under the pane"
kill -TERM "$pid"
wait_for "$N" "unsaved changes kept in $TERMMAP.unsaved" 30
wait_for "$N" "HIIRL-EXIT=143" 30
restored "$N"
[ -e "$TERMMAP" ] && fail "$N" "SIGTERM wrote the map file"
grep -qF '"S#....", // 0' "$TERMMAP.unsaved" || fail "$N" "the recovery file lacks the painted wall"
# ---- end of 10. -------------------------------------------------------------------------------

# ---- 11. At 80x24, 140x45 and 200x60 a request's status message is on screen whole. ----------
# teach on terrain16 (tabular): the expert's demonstration, the suggested star, then the first
# request (a struggle, or where the reward is ambiguous); the message (it wraps over rows) must
# hold its whole last sentence, and the key bar
# its last keys.
for size in 80x24 140x45 200x60; do
    W="$S-size-$size"
    SESSIONS+=("$W")
    tmux new-session -d -s "$W" -x "${size%x*}" -y "${size#*x}" \
        "$BIN teach --map maps/terrain16.ron --net tabular --save $SAVES/size-$size.ron; echo HIIRL-EXIT=\$?; sleep 120"
    wait_for "$W" "Draw a full demonstration"
    tmux send-keys -t "$W" e
    wait_for "$W" "g marks i"
    tmux send-keys -t "$W" g Enter
    wait_for "$W" "The agent needs help" 120
    sleep 0.5
    joined=$(pane "$W" | tr -s ' \n' ' ')
    # The first request: a struggle to the star, or (the default --ask ambiguous) the piece
    # where the plausible routes part.
    grep -qE "Draw (a cheaper path|the path) from [^.]+ to (star 1 \(10, 7\)|\([0-9]+, [0-9]+\))\." <<<"$joined" \
        || fail "$W" "$size: the request's message is cut"
    pane "$W" | tail -n 1 | grep -qF "? help" || fail "$W" "$size: the key bar lost ? help"
    tmux send-keys -t "$W" C-c
    wait_for "$W" "HIIRL-EXIT=0" 30
    restored "$W"
done
# ---- end of 11. -------------------------------------------------------------------------------

# ---- 12. Quitting after the pane grew leaves no row of the TUI on the shell's screen. ---------
# tmux 3.3a, leaving an alternate screen whose pane grew since it was entered, put rows of it
# (those wider than the old width) on the main screen; the TUI clears it before it leaves.
Q="$S-grown"
start "$Q" --map maps/grid12.ron --save "$SAVES/grown.ron"
wait_for "$Q" "Draw a full demonstration from S to the goal G."
tmux resize-window -t "$Q" -x 150 -y 50
sleep 0.5
wait_for "$Q" "Draw a full demonstration from S to the goal G."
tmux send-keys -t "$Q" q
wait_for "$Q" "Save the session before quitting?"
tmux send-keys -t "$Q" n
wait_for "$Q" "HIIRL-EXIT=0" 30
restored "$Q"
pane "$Q" | grep -qE '[█│┌└]|hiirl teach' && fail "$Q" "rows of the TUI were left on the screen"
# ---- end of 12. -------------------------------------------------------------------------------

# ---- 13. The person's effort (issue 30): a session taught by keys, a mouse stroke, stars, `e` and
# `m`, saved; `hiirl effort --json` holds exactly what was sent. terrain16 with the tabular net and
# seed 2: round 0 asks for a piece, and after a few more (the expert answers them) the agent asks
# for nothing while its test cost is above the oracle's, so `m` is offered.
T="$S-effort"
SESSIONS+=("$T")
EFFSAVE="$SAVES/effort.ron"
tmux new-session -d -s "$T" -x 110 -y 40 \
    "$BIN teach --map maps/terrain16.ron --net tabular --seed 2 --save $EFFSAVE; echo HIIRL-EXIT=\$?; sleep 120"
# smoke_py MODE PANE_FILE [ARGS]: the world view's geometry read from the pane. `cell R C`: the SGR
# mouse column;row of grid cell (R, C); `stroke`: a mouse stroke along the least-cost path of the
# request shown (its "Subtask: A → B"), dragged one cell back and on again once (one undo): prints
# its steps, its presses and drags, and the escape sequence.
smoke_py() {
    python3 - maps/terrain16.ron "$@" <<'PY'
import heapq, re, sys
map_path, mode, pane_path = sys.argv[1:4]
text = open(map_path).read()
cells = re.findall(r'^\s*"([^"]+)",\s*// \d+', text, re.M)
cost = {c: float(v) for c, v in re.findall(r"char: '(.)',[^)]*cost: ([0-9.]+)", text)}
rows, cols = len(cells), len(cells[0])
pane = open(pane_path).read().split("\n")
y0 = next(i for i, l in enumerate(pane) if l.startswith("┌ "))
y1 = next(i for i in range(y0 + 1, len(pane)) if pane[i].startswith("└"))
scale = (y1 - y0 - 1) // rows
def xy(r, c):
    return f"{2 + 2 * scale * c + scale};{y0 + 2 + scale * r + scale // 2}"
if mode == "cell":
    print(xy(int(sys.argv[4]), int(sys.argv[5])))
    sys.exit()
sub = next(l for l in pane if "Subtask: " in l).split("Subtask: ")[1].split("│")[0]
src, dst = sub.split(" → ")
fr = tuple(map(int, re.findall(r"\((\d+), (\d+)\)", src)[-1]))
m = re.findall(r"\((\d+), (\d+)\)", dst)
goal = next((r, c) for r in range(rows) for c in range(cols) if cells[r][c] == "G")
to = tuple(map(int, m[-1])) if m else goal
best, prev, q = {fr: (0.0, 0)}, {}, [(0.0, 0, fr)]
while q:
    d, n, (r, c) = heapq.heappop(q)
    if (d, n) > best[(r, c)]:
        continue
    for nr, nc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
        if 0 <= nr < rows and 0 <= nc < cols and cells[nr][nc] != "#":
            k = (d + cost.get(cells[nr][nc], 1.0), n + 1)
            if k < best.get((nr, nc), (1e18, 0)):
                best[(nr, nc)], prev[(nr, nc)] = k, (r, c)
                heapq.heappush(q, (*k, (nr, nc)))
path = [to]
while path[-1] != fr:
    path.append(prev[path[-1]])
path.reverse()
assert len(path) >= 3, path
ev = [f"\x1b[<0;{xy(*path[0])}M"]
for i, p in enumerate(path[1:], 1):
    ev.append(f"\x1b[<32;{xy(*p)}M")
    if i == 2:
        ev += [f"\x1b[<32;{xy(*path[1])}M", f"\x1b[<32;{xy(*p)}M"]
ev.append(f"\x1b[<0;{xy(*path[-1])}m")
print(len(path) - 1, len(ev) - 1, "".join(ev))
PY
}
# round_shown SESSION: the last round the status line reported (-1: none yet).
round_shown() {
    local r
    r=$(pane "$1" | tr -s ' \n' ' ' | grep -oE 'Round [0-9]+ (trained|kept)' | tail -n 1 | grep -oE '[0-9]+' || true)
    echo "${r:--1}"
}
# wait_round_after SESSION R [SECONDS]: poll until the status line reports a round after R.
wait_round_after() {
    local s=$1 r=$2 t=${3:-60} i
    for ((i = 0; i < t * 10; i++)); do
        [ "$(round_shown "$s")" -gt "$r" ] && return 0
        sleep 0.1
    done
    fail "$s" "no round after round $r within ${t}s"
}
wait_for "$T" "Draw a demonstration from S to the goal G"
# The whole task by keys, arrows and WASD: S (0, 0) right 1, down 9 (the left bridge), right 6,
# one step too far and Backspace (an undo), down 2 (the wall's gap), right 8, down 2, left 15,
# down 2: 45 steps, all plain.
FULL_KEYS=(Right s s s s s s s s s d d d d d d Right BSpace Down Down Right Right Right Right d d d d
    Down Down Left Left Left Left Left Left Left Left a a a a a a a s s)
tmux send-keys -t "$T" "${FULL_KEYS[@]}"
wait_for "$T" "45 steps; there: press Enter to give it."
tmux send-keys -t "$T" Enter
wait_for "$T" "g marks it"
# The stars: the agent's suggestion (g), then a click on it removes it and another marks it again.
tmux send-keys -t "$T" g
wait_for "$T" "1 suggested subgoal marked"
pane "$T" >"$SAVES/pane.txt"
star=$(smoke_py cell "$SAVES/pane.txt" 10 7) || fail "$T" "no world view on the pane"
tmux send-keys -t "$T" -l "$(printf '\e[<0;%sM\e[<0;%sm' "$star" "$star")"
wait_for "$T" "Star removed at (10, 7)."
tmux send-keys -t "$T" -l "$(printf '\e[<0;%sM\e[<0;%sm' "$star" "$star")"
wait_for "$T" "Star at (10, 7) (1 marked)."
tmux send-keys -t "$T" Enter
# Round 0 asks for a piece: drawn by one mouse stroke (with one cell dragged back), then Enter.
wait_for "$T" "Subtask: " 120
pane "$T" >"$SAVES/pane.txt"
stroke_out=$(smoke_py stroke "$SAVES/pane.txt") || fail "$T" "no request's path to stroke"
read -r stroke_steps stroke_mouse stroke <<<"$stroke_out"
tmux send-keys -t "$T" -l "$stroke"
wait_for "$T" "$stroke_steps steps; there: press Enter to give it."
r=$(round_shown "$T")
tmux send-keys -t "$T" Enter
wait_round_after "$T" "$r" 120
# The expert (e) answers what the agent asks next, until it asks for nothing above the oracle.
expert_answers=0
while ! pane "$T" | tr -s ' \n' ' ' | grep -qF "m teaches it from a start you pick"; do
    pane "$T" | grep -qF "The agent needs help" ||
        fail "$T" "neither a request nor m offered after round $(round_shown "$T")"
    [ "$expert_answers" -lt 10 ] || fail "$T" "m was not offered in 10 rounds"
    r=$(round_shown "$T")
    tmux send-keys -t "$T" e
    expert_answers=$((expert_answers + 1))
    wait_round_after "$T" "$r" 120
done
# m: pick the start (Enter takes the map's start), and the expert draws it (e).
tmux send-keys -t "$T" m
wait_for "$T" "Pick the start (arrows or click; not a test start), then Enter"
tmux send-keys -t "$T" Enter
wait_for "$T" "Draw from (0, 0) to the goal, then Enter"
tmux send-keys -t "$T" e
wait_for_re "$T" "Round [0-9]+ (trained|kept)" 120
demo_steps=$(pane "$T" | grep -oE 'demo steps [0-9]+' | head -n 1 | grep -oE '[0-9]+')
tmux send-keys -t "$T" q
wait_for "$T" "Save the session before quitting?"
tmux send-keys -t "$T" y
wait_for "$T" "saved to $EFFSAVE" 30
wait_for "$T" "HIIRL-EXIT=0" 30
restored "$T"
"$BIN" effort --json "$EFFSAVE" >"$SAVES/effort.json" || fail "$T" "hiirl effort --json failed"
python3 - "$SAVES/effort.json" "$((${#FULL_KEYS[@]} + 1))" "$stroke_steps" "$stroke_mouse" \
    "$expert_answers" "$demo_steps" <<'PY' || fail "$T" "the ledger is not what was sent: $(cat "$SAVES/effort.json")"
import json, sys
doc = json.load(open(sys.argv[1]))
full_keys, stroke_steps, stroke_mouse, experts, demo_steps = map(int, sys.argv[2:])
(save,) = doc
demos, stars, rounds = (save["effort"][k] for k in ("demos", "stars", "rounds"))
def check(what, got, want):
    if got != want:
        sys.exit(f"{what}: {got!r}, sent {want!r}")
check("demonstrations", [d["demo"] for d in demos], list(range(1, 3 + experts + 1)))
check("authors", [d["author"] for d in demos], ["keys", "mouse"] + ["expert"] * (experts + 1))
check("purposes", [d["purpose"] if isinstance(d["purpose"], str) else "piece" for d in demos],
      ["full"] + ["piece"] * (experts + 1) + ["volunteered"])
# Each expert answer and the volunteered one were one key (e); the person's took Enter too.
want = [(45, 1, full_keys, 0), (stroke_steps, 1, 1, stroke_mouse)]
want += [(d["steps"], 0, 1, 0) for d in demos[2:]]
check("steps, undos, keys, mouse", [(d["steps"], d["undos"], d["keys"], d["mouse"]) for d in demos], want)
check("clears", [d["clears"] for d in demos], [0] * len(demos))
check("all the steps", sum(d["steps"] for d in demos), demo_steps)
check("volunteered steps", demos[-1]["steps"], 45)
check("star actions", [(s["kind"], s.get("state")) for s in stars],
      [("suggested", None), ("unmark", stars[1].get("state")), ("mark", stars[1].get("state")), ("confirm", None)])
if stars[1].get("state") is None:
    sys.exit("the unmarked star has no state")
if len(rounds) < len(demos) - 1:
    sys.exit(f"{len(rounds)} rounds for {len(demos)} demonstrations")
if not all(r["waited"] > 0 for r in rounds):
    sys.exit(f"a wait of 0: {rounds}")
t = save["totals"]
check("totals", (t["person_demos"], t["expert_demos"], t["undos"]), (2, experts + 1, 2))
PY
# ---- end of 13. -------------------------------------------------------------------------------

echo "tui smoke test: ok"
