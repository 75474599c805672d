"""Shared fixtures: the repository's root (maps/, target/release/hiirl) and small MDPs."""

import pathlib

import numpy as np
import pytest

import hiirl

ROOT = pathlib.Path(__file__).resolve().parents[2]


def chain_next(n):
    """A corridor of n states: a0 stays, a1 left, a2 right, a3 and a4 stay."""
    s = np.arange(n)
    return np.stack(
        [s, np.maximum(s - 1, 0), np.minimum(s + 1, n - 1), s, s], axis=1
    ).astype(np.int64)


@pytest.fixture
def root():
    return ROOT


@pytest.fixture
def chain():
    """An 8-state corridor, start 0, goal 7."""
    return hiirl.Mdp(chain_next(8), 0, [7])
