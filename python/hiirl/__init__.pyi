"""Type stubs for hiirl (the native module ``hiirl._hiirl`` and the pure-Python helpers)."""

from os import PathLike
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

N_ACTIONS: int
"""Number of actions of hiirl's grid and parking worlds (5: on a grid stay, up, down, left,
right); an ``Mdp`` of your own, or a table map, has its own ``n_actions``."""

ArrayLike = npt.ArrayLike
States = Union[Sequence[int], npt.NDArray[np.integer]]

class Mdp:
    """A deterministic tabular MDP: ``next[state, action]`` is the state the action leads to."""

    def __init__(
        self,
        next: ArrayLike,
        start: int,
        goals: States,
        costs: Optional[ArrayLike] = None,
    ) -> None:
        """Check and build an MDP: ``next`` integers of shape (n_states, n_actions), 1 to 32
        actions, every entry a state; ``start`` and ``goals`` states (at least one goal);
        ``costs`` the true cost of entering each state (default 1). ValueError / TypeError in a
        sentence otherwise."""
    @property
    def n_states(self) -> int:
        """Number of states."""
    @property
    def n_actions(self) -> int:
        """Number of actions (5)."""
    @property
    def next(self) -> npt.NDArray[np.int64]:
        """``next[state, action]``, shape (n_states, n_actions)."""
    @property
    def costs(self) -> npt.NDArray[np.float64]:
        """The true entry cost of each state, shape (n_states,)."""
    @property
    def start(self) -> int:
        """The start state."""
    @property
    def goals(self) -> npt.NDArray[np.int64]:
        """The goal states, sorted."""

class World:
    """A world: its MDP and the teaching task on it (stars, test and training starts)."""

    @staticmethod
    def from_mdp(
        mdp: Mdp,
        subgoals: Sequence[int] = ...,
        test_starts: Sequence[int] = ...,
        train_starts: Sequence[int] = ...,
        name: str = "mdp",
    ) -> World:
        """A table world from ``mdp`` and its task, checked as a map file is (ValueError)."""
    @property
    def name(self) -> str:
        """The map's short name."""
    @property
    def description(self) -> str:
        """The map's description."""
    @property
    def mdp(self) -> Mdp:
        """The world's MDP (remembers its world, so the reward nets can read the layout)."""
    @property
    def subgoals(self) -> npt.NDArray[np.int64]:
        """The critical subgoals (the map's stars)."""
    @property
    def test_starts(self) -> npt.NDArray[np.int64]:
        """The test tasks' starts."""
    @property
    def train_starts(self) -> npt.NDArray[np.int64]:
        """The training starts (the map's start first)."""
    @property
    def is_table(self) -> bool:
        """Whether this is a table world (no grid or parking lot)."""
    @property
    def n_states(self) -> int:
        """Number of states."""
    @property
    def n_actions(self) -> int:
        """Number of actions (5)."""
    @property
    def next(self) -> npt.NDArray[np.int64]:
        """``next[state, action]``, shape (n_states, n_actions)."""
    @property
    def costs(self) -> npt.NDArray[np.float64]:
        """The true entry cost of each state."""
    @property
    def start(self) -> int:
        """The start state."""
    @property
    def goals(self) -> npt.NDArray[np.int64]:
        """The goal states, sorted."""
    def state_label(self, s: int) -> str:
        """The state's name on the map: ``(row, col)`` on a grid, ``s7`` on a table."""

MdpLike = Union[Mdp, World]

def load_world(path: Union[str, PathLike[str]]) -> World:
    """Read a map file hiirl reads; ValueError ``path:line:col: sentence`` otherwise."""

def parse_world(text: str, label: str = "<text>") -> World:
    """Read a map from its text (``label`` names it in errors)."""

def soft_value_iteration(
    mdp: MdpLike,
    reward: ArrayLike,
    gamma: float = 0.98,
    tol: float = 1e-4,
    absorbing_goals: bool = True,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Soft value iteration: ``V(s) = r(s) + log sum_a exp(gamma V(next[s, a]))``, goals
    absorbing (``V(g) = (r(g) + log n_actions) / (1 - gamma)``); returns ``(values, policy)`` with
    ``policy[s, a]`` proportional to ``exp(gamma V(next[s, a]))``. GIL released."""

def state_visitation(
    mdp: MdpLike,
    policy: ArrayLike,
    start: Union[int, ArrayLike],
    gamma: float = 0.98,
    absorbing_goals: bool = True,
) -> npt.NDArray[np.float64]:
    """Discounted visitation ``sum_t gamma^t P(s_t = s)`` of ``policy`` (shape (n, n_actions)) from
    a start state or an initial distribution, until ``gamma^t`` < 1e-6. GIL released."""

def maxent_irl(
    mdp: MdpLike,
    demos: Sequence[States],
    net: str = "tabular",
    iters: Optional[int] = None,
    lr: Optional[float] = None,
    seed: int = 1,
    gamma: Optional[float] = None,
) -> npt.NDArray[np.float64]:
    """MaxEnt IRL: a reward (one per state) explaining ``demos`` (lists of states), by
    ``iters`` Adam steps (default 60; ``lr`` the net's default). ``net``: tabular, linear,
    map-fcn, class-fcn or state-cnn (the nets need a map's world). GIL released."""

def shortest_path(
    mdp: MdpLike, start: int, targets: Optional[States] = None
) -> Optional[list[int]]:
    """The least-cost path (the automated expert's) to any of ``targets`` (default: goals)."""

def replay(
    map_or_world: Union[str, PathLike[str], World, Mdp],
    method: str = "hiirl",
    net: Optional[str] = None,
    seed: int = 1,
    teacher: str = "expert",
    **settings: Any,
) -> dict[str, Any]:
    """Run a method (hiirl, maxent, wos, wr) to the end with an automated teacher (expert,
    noisy:EPS, boltzmann:BETA): the summary ``hiirl replay --json`` prints for the same
    flags. ``settings`` are replay's run flags with ``_`` for ``-`` (rounds, iters, lr,
    lambda, protocol, subgoals, ask, act, solver, ...). GIL released."""

Need = dict[str, Any]

def teach(
    world: Union[str, PathLike[str], World, Mdp],
    teacher: Callable[[Need], Optional[States]],
    method: str = "hiirl",
    net: Optional[str] = None,
    seed: int = 1,
    **settings: Any,
) -> dict[str, Any]:
    """Run a method to the end with ``teacher(need)`` answering each request. ``need`` has
    ``kind`` (``full_demo``, ``partial_demo``, ``subgoals``), ``start``, ``subgoal`` (None:
    any goal), ``text``, and for a partial one ``attempt`` and ``round``; answer with a list
    of states (a path from ``start``, or the subgoals), or None to give up (RuntimeError).
    Returns the summary ``replay`` gives."""

def minigrid_map_text(
    env: Any,
    lava_cost: float = 20.0,
    name: str = "minigrid",
    test_starts: Optional[Sequence[tuple[int, int]]] = None,
    subgoals: Sequence[tuple[int, int]] = (),
) -> str:
    """The hiirl map text of a MiniGrid environment's grid (walls, goal, lava as a class)."""

def from_minigrid(
    env: Any,
    lava_cost: float = 20.0,
    name: str = "minigrid",
    test_starts: Optional[Sequence[tuple[int, int]]] = None,
    subgoals: Sequence[tuple[int, int]] = (),
) -> World:
    """A World from a Gymnasium MiniGrid env; ImportError when minigrid is not installed."""
