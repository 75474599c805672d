"""hiirl: Human-Interactive Inverse RL (Pan et al., AAMAS 2018) on a native Rust core.

Worlds (``load_world``, ``parse_world``, ``Mdp``, ``World.from_mdp``, ``from_minigrid``), the
passes with numpy in and out and the GIL released (``soft_value_iteration``,
``state_visitation``, ``maxent_irl``, ``shortest_path``), and the teaching loop (``replay``
with an automated teacher, ``teach`` with a Python callable answering). See docs/python.md.
"""

import json

from ._hiirl import (
    N_ACTIONS,
    Mdp,
    World,
    load_world,
    maxent_irl,
    parse_world,
    replay,
    shortest_path,
    soft_value_iteration,
    state_visitation,
    teach,
)

__all__ = [
    "N_ACTIONS",
    "Mdp",
    "World",
    "from_minigrid",
    "load_world",
    "maxent_irl",
    "parse_world",
    "replay",
    "shortest_path",
    "soft_value_iteration",
    "state_visitation",
    "teach",
]


def minigrid_map_text(env, lava_cost=20.0, name="minigrid", test_starts=None, subgoals=()):
    """The hiirl map text (a ``Grid`` map) of a MiniGrid environment's current grid.

    Walls are walls, the goal is the goal, lava is the terrain class ``lava`` entered at
    ``lava_cost``; everything else (floor, open or closed doors, keys, balls, boxes) is plain
    floor: the world is the agent's position only, its five actions stay, up, down, left and
    right (MiniGrid's facing direction and object interactions are left out). The env is reset
    first if it has no grid yet. ``test_starts`` and ``subgoals`` are ``(row, col)`` cells
    (row is MiniGrid's y); by default the test starts are up to three floor cells spread over
    the grid (neither the start nor the goal), and there are no stars.
    """
    base = getattr(env, "unwrapped", env)
    if getattr(base, "grid", None) is None:
        base.reset(seed=0)
    grid = base.grid
    ax, ay = (int(v) for v in base.agent_pos)
    rows = []
    has_goal = False
    for y in range(grid.height):
        row = []
        for x in range(grid.width):
            cell = grid.get(x, y)
            kind = None if cell is None else cell.type
            if (x, y) == (ax, ay):
                ch = "S"
            elif kind == "wall":
                ch = "#"
            elif kind == "goal":
                ch = "G"
                has_goal = True
            elif kind == "lava":
                ch = "l"
            else:
                ch = "."
            row.append(ch)
        rows.append("".join(row))
    if not has_goal:
        raise ValueError("this MiniGrid grid has no goal square: hiirl's worlds need one")
    if test_starts is None:
        free = [(y, x) for y, r in enumerate(rows) for x, ch in enumerate(r) if ch == "."]
        test_starts = [free[i * len(free) // 3] for i in range(3)] if len(free) >= 3 else free
    if not test_starts:
        raise ValueError("this MiniGrid grid has no floor cell for a test start: give test_starts")

    def cells_of(places):
        return ", ".join(f"Cell({int(r)}, {int(c)})" for r, c in places)

    cells = "\n".join(f"            {json.dumps(r)}," for r in rows)
    return f"""(
    version: 1,
    name: {json.dumps(name)},
    description: "converted from a MiniGrid environment",
    world: Grid(
        cells: [
{cells}
        ],
        terrain: [(char: 'l', name: "lava", cost: {float(lava_cost)!r})],
    ),
    subgoals: [{cells_of(subgoals)}],
    test_starts: [{cells_of(test_starts)}],
    train_starts: [Cell({ay}, {ax})],
)
"""


def from_minigrid(env, lava_cost=20.0, name="minigrid", test_starts=None, subgoals=()):
    """A hiirl ``World`` from a Gymnasium MiniGrid environment (see ``minigrid_map_text``).

    Raises ImportError when the ``minigrid`` package is not installed.
    """
    try:
        import minigrid  # noqa: F401
    except ImportError as e:
        raise ImportError(
            "hiirl.from_minigrid needs the `minigrid` package (pip install minigrid)"
        ) from e
    text = minigrid_map_text(env, lava_cost, name, test_starts, subgoals)
    return parse_world(text, f"<minigrid {name}>")
