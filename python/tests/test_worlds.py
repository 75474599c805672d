"""Worlds: map files, MDPs from numpy, table worlds and MiniGrid grids."""

import sys
import types

import numpy as np
import pytest

import hiirl
from conftest import chain_next


def test_load_world_exposes_arrays(root):
    world = hiirl.load_world(str(root / "maps" / "grid12.ron"))
    assert world.name == "grid12" and not world.is_table
    assert world.n_actions == 5 and world.next.shape == (world.n_states, 5)
    assert world.next.dtype == np.int64 and world.costs.shape == (world.n_states,)
    assert len(world.subgoals) == 3 and len(world.test_starts) == 5
    assert world.train_starts[0] == world.start
    mdp = world.mdp
    assert (mdp.next == world.next).all() and mdp.start == world.start
    assert world.state_label(world.start) == "(3, 2)"


def test_mdp_from_numpy():
    mdp = hiirl.Mdp(chain_next(5).astype(np.int32), 0, [4], costs=[1, 2, 3, 4, 5])
    assert (mdp.n_states, mdp.n_actions, mdp.start) == (5, 5, 0)
    assert mdp.goals.tolist() == [4] and mdp.costs.tolist() == [1, 2, 3, 4, 5]
    assert (mdp.next == chain_next(5)).all()


def test_table_world_from_mdp():
    mdp = hiirl.Mdp(chain_next(6), 0, [5])
    world = hiirl.World.from_mdp(mdp, test_starts=[2], name="corridor")
    assert world.is_table and world.name == "corridor"
    assert world.test_starts.tolist() == [2] and world.state_label(2) == "s2"


class FakeCell:
    def __init__(self, type_):
        self.type = type_


class FakeGrid:
    """MiniGrid's Grid as from_minigrid reads it: width, height, get(x, y)."""

    def __init__(self, rows):
        self.rows = rows
        self.height, self.width = len(rows), len(rows[0])

    def get(self, x, y):
        kind = {"#": "wall", "G": "goal", "L": "lava", "D": "door"}.get(self.rows[y][x])
        return None if kind is None else FakeCell(kind)


class FakeEnv:
    def __init__(self, rows, agent):
        self.grid, self.agent_pos = FakeGrid(rows), agent

    @property
    def unwrapped(self):
        return self


ROWS = ["#####", "#..L#", "#.#.#", "#..G#", "#####"]


def test_minigrid_grid_becomes_a_world():
    text = hiirl.minigrid_map_text(FakeEnv(ROWS, (1, 1)), lava_cost=30.0)
    world = hiirl.parse_world(text, "fake")
    # The 8 cells that are not walls are the states; one of them is lava.
    costs = world.costs
    assert world.n_states == 8 and costs.tolist().count(30.0) == 1
    assert sorted(set(costs.tolist())) == [1.0, 30.0]
    assert world.state_label(world.start) == "(1, 1)"
    assert world.state_label(int(world.goals[0])) == "(3, 3)"


def test_from_minigrid_needs_minigrid(monkeypatch):
    monkeypatch.setitem(sys.modules, "minigrid", None)
    with pytest.raises(ImportError, match="needs the `minigrid` package"):
        hiirl.from_minigrid(FakeEnv(ROWS, (1, 1)))


def test_from_minigrid_with_a_fake_module(monkeypatch):
    monkeypatch.setitem(sys.modules, "minigrid", types.ModuleType("minigrid"))
    world = hiirl.from_minigrid(FakeEnv(ROWS, (1, 1)))
    assert world.name == "minigrid"


def test_from_minigrid_real():
    pytest.importorskip("minigrid")
    import gymnasium as gym

    env = gym.make("MiniGrid-LavaGapS5-v0")
    env.reset(seed=0)
    world = hiirl.from_minigrid(env)
    assert world.n_states > 0 and len(world.goals) == 1
