#!/usr/bin/env python3
"""Convert the reference parking raster into hiirl's RON map file (format version 1).

Reads the 256x256 character raster of Pan et al.'s car parking lot (one row per line:
'.' asphalt, 'y' yellow paint, '#' white line or wall, 'C' parked car) and writes
maps/parking.ron with the reference car, step, start, target and tolerance, plus the
subgoal, test and train poses chosen by a breadth-first analysis of the reference
dynamics (see the comments written above each list, and tests/parking.rs, which checks
every claim made there).

Usage: python3 docs/tools/convert_parking.py RASTER [OUT]
  RASTER is the reference raster (parking_256.txt of the reference material); OUT defaults to
  maps/parking.ron.
"""
import sys

SIZE = 256
LEGEND = set(".y#C")

SUBGOALS_COMMENT = """\
    // Critical subgoals, in the order the path from the start meets them. Each is a pose of the
    // automated expert's shortest path (lowest action first: it drives on before it turns), and
    // start -> subgoals -> goal is a shortest path (128 steps from the start) from every train and
    // test start below. There are 28 shortest paths from the start (7 columns to drive down in,
    // x 97..109 forward or x 98..110 in reverse, times 2 goal rows, y 150 or 152), so no single
    // pose beyond the top lane lies on more than half of them (the 14/14 split of the last row);
    // these poses mark the two decisions the paper describes instead:
    // 1. (109, 30, 1): heading down the column x 109..158. Getting there needs the car to stop on
    //    the top lane at x 94 and turn: turning 2 px later puts it in x 111..160, where it hits the
    //    white wall (pixel x 160, y 133) after 19 moves; only columns x 83..110 clear that wall, and
    //    only x >= 97 let the car turn into the bay row at the bottom without its rear covering a
    //    parked car (x <= 81). 2 of the 28 shortest paths pass here.
    // 2. (109, 136, 1): the stop near the bay. Turning ccw here lines the car up with the target's
    //    rows y 152..201; turning 2 px earlier or later gives rows 150 or 154, 4 px later misses
    //    the success region. 1 of the 28 shortest paths passes here.
    // 3. (94, 152, 0): lined up with the bay after adjusting the orientation; 33 forward moves
    //    reach the success region (160, 152), 34 the exact target. 14 of the 28 pass here.
"""

TEST_COMMENT = """\
    // Test tasks: reachable, collision-free heading-0 poses in the top-left region (the paper's
    // test tasks start "in the top left region"), disjoint from the train starts, each with a path
    // to the goal (shortest 104..138 steps); (12, 28) needs the turn at y 28, the highest row
    // from which turning cw clears the top wall (y 4..11).
"""

TRAIN_COMMENT = """\
    // Train starts: the map's start first, then reachable heading-0 poses in the same top-left
    // region (x 10..80 and y 26..46 are reachable there at even x and y), disjoint from the test
    // starts. All have y <= 46, so the expert's turn lands at y <= 30 and its path passes subgoal 1.
"""

SUBGOALS = [(109, 30, 1), (109, 136, 1), (94, 152, 0)]
TEST_STARTS = [(12, 28, 0), (20, 46, 0), (36, 34, 0), (52, 42, 0), (66, 30, 0), (70, 38, 0)]
TRAIN_STARTS = [(30, 30, 0), (16, 36, 0), (44, 40, 0), (58, 32, 0), (24, 44, 0)]


def poses(items):
    return "".join(f"        Pose(x: {x}, y: {y}, heading: {h}),\n" for x, y, h in items)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    src = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else "maps/parking.ron"
    with open(src) as f:
        rows = [line.rstrip("\r\n") for line in f if line.strip()]
    if len(rows) != SIZE or any(len(r) != SIZE for r in rows):
        sys.exit(f"{src}: expected {SIZE} rows of {SIZE} characters")
    for y, row in enumerate(rows):
        bad = set(row) - LEGEND
        if bad:
            sys.exit(f"{src}:{y + 1}: unknown raster characters {sorted(bad)}")
    assert not set(TEST_STARTS) & set(TRAIN_STARTS)
    text = (
        "// hiirl map (format version 1): the car parking lot of Pan et al. (AAMAS 2018), 256x256 raster.\n"
        "// raster legend: '.' asphalt, 'y' yellow centre-line paint (does not block), "
        "'#' white line or wall (blocks), 'C' parked car (blocks)\n"
        "// Generated from the reference raster by docs/tools/convert_parking.py.\n"
        "(\n"
        "    version: 1,\n"
        '    name: "parking",\n'
        '    description: "Drive the 80x50 px car from the top-left lane down the road and into '
        'the empty bay at the bottom right without touching the white lines or the parked cars.",\n'
        "    world: Parking(\n"
        "        car: (length: 80, width: 50),\n"
        "        step: 2,\n"
        "        start: (x: 30, y: 30, heading: 0),\n"
        "        target: (x: 162, y: 152, heading: 0),\n"
        "        tolerance: 10,\n"
        "        raster: [\n"
        + "".join(f'            "{row}",\n' for row in rows)
        + "        ],\n"
        "    ),\n"
        + SUBGOALS_COMMENT
        + "    subgoals: [\n"
        + poses(SUBGOALS)
        + "    ],\n"
        + TEST_COMMENT
        + "    test_starts: [\n"
        + poses(TEST_STARTS)
        + "    ],\n"
        + TRAIN_COMMENT
        + "    train_starts: [\n"
        + poses(TRAIN_STARTS)
        + "    ],\n"
        ")\n"
    )
    with open(out, "w") as f:
        f.write(text)


if __name__ == "__main__":
    main()
