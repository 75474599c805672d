"""The loop: replay equals the CLI's --json, and a Python teacher drives HI-IRL."""

import json
import os
import subprocess

import pytest

import hiirl


def without_time(summary):
    """A summary without its wall time (the one field two equal runs differ in)."""
    return {k: v for k, v in summary.items() if k != "seconds"}


def test_replay_equals_the_cli_json(root):
    # Where cargo put the release build: CARGO_TARGET_DIR (relative to the root) or target/.
    binary = root / os.environ.get("CARGO_TARGET_DIR", "target") / "release" / "hiirl"
    if not binary.exists():
        pytest.skip(f"{binary} is not built (cargo build --release builds it)")
    args = ["--map", "maps/grid12.ron", "--net", "tabular", "--seed", "2", "--protocol-rounds", "3"]
    out = subprocess.run(
        [str(binary), "replay", *args, "--json"],
        cwd=root, check=True, capture_output=True, text=True,
    ).stdout
    cli = json.loads(out)
    py = hiirl.replay(root / "maps" / "grid12.ron", net="tabular", seed=2, rounds=3)
    # Rounds trained, the initial training as round 0.
    assert py["rounds"] == 4 and py["net"] == "tabular"
    assert without_time(py) == without_time(cli)


def test_replay_of_a_table_map_defaults_to_tabular(root):
    s = hiirl.replay(root / "maps" / "chain.ron", method="maxent", rounds=2)
    assert s["net"] == "tabular" and s["method"] == "maxent" and s["rounds"] == 3


def test_replay_takes_the_flags_names(root):
    world = hiirl.load_world(root / "maps" / "chain.ron")
    s = hiirl.replay(world, protocol="per-start", subgoals="every:2", iters=5, rounds=1)
    # (The summary leaves out settings at the values results were made with before them.)
    assert (s["protocol"], s["subgoals"], s["method"]) == ("per-start", "every:2", "hiirl")


def test_a_python_teacher_answers(root):
    world = hiirl.load_world(root / "maps" / "grid12.ron")
    asked = []

    def teacher(need):
        asked.append(need["kind"])
        if need["kind"] == "subgoals":
            return world.subgoals.tolist()
        targets = None if need["subgoal"] is None else [need["subgoal"]]
        path = hiirl.shortest_path(world, need["start"], targets)
        assert path[0] == need["start"]
        return path

    s = hiirl.teach(world, teacher, net="tabular", seed=2, rounds=3)
    assert "full_demo" in asked and "subgoals" in asked
    assert s["rounds"] == 4 and len(s["curve"]) == 4
    # The same answers as the automated expert's: the same run.
    expert = hiirl.replay(world, net="tabular", seed=2, rounds=3)
    assert without_time(s) == without_time(expert)


def test_a_teacher_that_gives_up_or_raises(root):
    world = hiirl.load_world(root / "maps" / "grid12.ron")
    with pytest.raises(RuntimeError, match="gave no answer"):
        hiirl.teach(world, lambda need: None, net="tabular", rounds=1)

    def broken(need):
        raise KeyError("the person left")

    with pytest.raises(KeyError, match="the person left"):
        hiirl.teach(world, broken, net="tabular", rounds=1)
