"""Wrong input raises ValueError or TypeError in a sentence, never a panic."""

import numpy as np
import pytest

import hiirl
from conftest import chain_next


def test_bad_shapes():
    with pytest.raises(ValueError, match=r"shape \(n_states, n_actions\).*got shape \(4, 0\)"):
        hiirl.Mdp(np.zeros((4, 0), int), 0, [1])
    with pytest.raises(ValueError, match=r"1 to 32 actions.*got shape \(4, 33\)"):
        hiirl.Mdp(np.zeros((4, 33), int), 0, [1])
    with pytest.raises(ValueError, match=r"shape \(n_states, n_actions\)"):
        hiirl.Mdp(np.zeros(5, int), 0, [1])
    with pytest.raises(TypeError, match="integers"):
        hiirl.Mdp(np.zeros((4, 5)), 0, [1])
    with pytest.raises(ValueError, match=r"next\[2, 1\]: state 9 is not a state"):
        nxt = chain_next(4)
        nxt[2, 1] = 9
        hiirl.Mdp(nxt, 0, [3])
    with pytest.raises(ValueError, match="goals.*not a state"):
        hiirl.Mdp(chain_next(4), 0, [4])
    with pytest.raises(ValueError, match="start: state -1"):
        hiirl.Mdp(chain_next(4), -1, [3])
    with pytest.raises(ValueError, match="at least one state"):
        hiirl.Mdp(chain_next(4), 0, [])
    with pytest.raises(ValueError, match=r"costs must have shape \(4,\)"):
        hiirl.Mdp(chain_next(4), 0, [3], costs=[1, 1])


def test_bad_pass_arguments(chain):
    with pytest.raises(ValueError, match=r"reward must have shape \(8,\), got \(3,\)"):
        hiirl.soft_value_iteration(chain, np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        hiirl.soft_value_iteration(chain, np.full(8, np.nan))
    with pytest.raises(ValueError, match="gamma"):
        hiirl.soft_value_iteration(chain, np.zeros(8), gamma=1.0)
    with pytest.raises(ValueError, match=r"policy must have shape \(8, 5\)"):
        hiirl.state_visitation(chain, np.zeros((8, 4)), 0)
    with pytest.raises(TypeError, match="hiirl.Mdp or hiirl.World"):
        hiirl.soft_value_iteration("not an mdp", np.zeros(8))


def test_bad_demos_and_nets(chain):
    with pytest.raises(ValueError, match="unknown net `bogus`: use one of"):
        hiirl.maxent_irl(chain, [[0, 1]], net="bogus")
    with pytest.raises(ValueError, match=r"demos\[0\]: no action leads from state 0 to state 5"):
        hiirl.maxent_irl(chain, [[0, 5]])
    with pytest.raises(ValueError, match="demos is empty"):
        hiirl.maxent_irl(chain, [])
    with pytest.raises(ValueError):
        # A conv net needs a map's layout: a table world has none.
        hiirl.maxent_irl(chain, [[0, 1]], net="map-fcn")


def test_bad_maps(tmp_path, root):
    bad = tmp_path / "bad.ron"
    bad.write_text("(\n    version: 1,\n    nme: \"x\",\n)\n")
    with pytest.raises(ValueError, match=r"bad\.ron:\d+:\d+: "):
        hiirl.load_world(bad)
    with pytest.raises(ValueError, match="missing.ron"):
        hiirl.load_world(tmp_path / "missing.ron")


def test_bad_run_settings(root):
    grid = root / "maps" / "grid12.ron"
    with pytest.raises(ValueError, match="unknown run setting `bogus`: use one of rounds, "):
        hiirl.replay(grid, bogus=1)
    with pytest.raises(ValueError, match="setting `protocol`: unknown `nope`: use one of"):
        hiirl.replay(grid, protocol="nope")
    with pytest.raises(TypeError, match="setting `iters` takes an integer"):
        hiirl.replay(grid, iters="many")
    with pytest.raises(ValueError, match="setting `lr`"):
        hiirl.replay(grid, lr=-1.0)
    with pytest.raises(ValueError, match="unknown method `nope`"):
        hiirl.replay(grid, method="nope")
    with pytest.raises(ValueError, match="rounds"):
        hiirl.replay(grid, rounds=0)
    with pytest.raises(TypeError, match="callable"):
        hiirl.teach(grid, 3)
