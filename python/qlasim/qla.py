"""qlasim.qla: the QLA register compiler, gate counts, gridworlds and learning runs (docs/qla.md)."""
from __future__ import annotations

import json
import os
from typing import Callable, Iterable, Optional, Tuple, Union

import numpy as np

from ._core import qla as _q

Gridworld = _q.Gridworld
compile_register = _q.compile_register
update_stats = _q.update_stats
agent_names = _q.agent_names

# One row per episode, the columns of learn.csv.
RECORD_DTYPE = np.dtype(
    [
        ("agent", "U16"),
        ("seed", np.uint64),
        ("episode", np.int32),
        ("steps", np.int32),
        ("return", np.float64),
        ("grover_iterations", np.uint64),
        ("gates_executed", np.uint64),
    ]
)

__all__ = ["Gridworld", "compile_register", "update_stats", "agent_names", "learn", "RECORD_DTYPE"]


def learn(
    map: Union[str, bytes, os.PathLike, Gridworld] = "paper13",
    agents: Union[str, Iterable[str]] = ("qla", "td"),
    episodes: int = 3000,
    seeds: int = 20,
    seed: int = 1,
    *,
    k: Optional[float] = None,
    alpha: Optional[float] = None,
    epsilon: Optional[float] = None,
    max_phase: Optional[float] = None,
    gamma: float = 0.99,
    actions: Optional[int] = None,
    measure: str = "probabilities",
    reading: str = "paper",
    max_steps: int = 10000,
    threads: int = 0,
    progress: Optional[Callable[[int, int], None]] = None,
) -> Tuple[np.ndarray, dict]:
    """Runs `qlasim learn`: every agent for `seeds` seeds (seed, seed+1, ...) of `episodes` episodes.

    Returns (records, summary): a structured array with one row per episode (RECORD_DTYPE: the
    columns of learn.csv, agent-major then seed then episode) and the dict of summary.json.
    Unset k/alpha/epsilon/max_phase take each agent's default; `reading` is qla's reading of the
    paper's rule (paper, freeze, fresh, skip-replay; docs/qla.md). `progress(done, total)` is called
    about ten times a second with finished episodes. The GIL is released while the workers run;
    Ctrl-C (or an exception in `progress`) stops the run at the next episode boundary and is raised.
    Results do not depend on `threads`.

    `map` is a built-in name, a map file, or a Gridworld, whose own cells and action count are
    learned on (summary["map"] is its name); `actions` (4 or 8, default 4) is for names and files,
    and for a Gridworld must be unset or equal to its num_actions.
    """
    if isinstance(agents, str):
        agents = [agents]
    cols, summary = _q._learn(
        map, list(agents), episodes, seeds, seed, k, alpha, epsilon, max_phase, gamma, actions,
        measure, reading, max_steps, threads, progress,
    )
    records = np.empty(len(cols["steps"]), dtype=RECORD_DTYPE)
    for name in RECORD_DTYPE.names:
        records[name] = cols[name]
    return records, json.loads(summary)
