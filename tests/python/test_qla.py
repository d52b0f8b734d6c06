"""qlasim.qla against `qlasim compile`, `qlasim stats --json` and `qlasim learn`."""
import csv

import numpy as np
import pytest

import qlasim
from qlasim import qla


@pytest.mark.parametrize("args", [(4, 3, 1, None, "native"), (8, 5, 2, "pi/3", "cx-u"), (4, 1, 1, None, "clifford-t")])
def test_compile_register_equals_the_cli(cli, args):
    actions, mark, iters, phase, basis = args
    c = qla.compile_register(actions, mark, iters, phase=phase, basis=basis)
    cmd = ["compile", "--actions", actions, "--mark", mark, "--iterations", iters, "--basis", basis, "--format", "qasm3"]
    if phase:
        cmd += ["--phase", phase]
    text = cli(*cmd, json_out=False).stdout
    assert c.to_qasm3() == text
    assert isinstance(c, qlasim.Circuit)


def test_update_stats_equals_the_cli(cli):
    assert qla.update_stats(8, 5, 1) == cli("stats", "--actions", 8, "--mark", 5, "--json")
    assert qla.update_stats(4, 2, 3, phase=1.25, basis="cx-u") == cli(
        "stats", "--actions", 4, "--mark", 2, "--iterations", 3, "--phase", 1.25, "--basis", "cx-u", "--json")


def test_gridworld():
    w = qla.Gridworld("paper13")
    assert (w.rows, w.cols, w.start, w.goal, w.shortest_path) == (13, 13, (1, 1), (11, 11), 28)
    assert w.walls.shape == (13, 13) and w.walls.dtype == bool and w.walls[0, 0]
    d = w.distances_to_goal()
    assert d[w.goal] == 0 and d[w.start] == 28
    assert qla.Gridworld.parse(w.to_text()).shortest_path == 28


def without_wall_times(summary):
    for a in summary["agents"].values():
        a.pop("wall_seconds")
    return summary


def test_learn_equals_the_cli(cli, tmp_path):
    args = dict(map="open13", agents=["qla-phase", "td"], episodes=40, seeds=2, seed=5)
    calls = []
    records, summary = qla.learn(**args, progress=lambda done, total: calls.append((done, total)))
    out = tmp_path / "learn"
    want = cli("learn", "--map", "open13", "--agent", "qla-phase", "--agent", "td", "--episodes", 40, "--seeds", 2,
               "--seed", 5, "--out", out, "--json", "--quiet")
    assert without_wall_times(summary) == without_wall_times(want)
    with open(out / "learn.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(records) == len(rows) == 2 * 2 * 40
    assert records.dtype == qla.RECORD_DTYPE
    for name in qla.RECORD_DTYPE.names:
        col = np.array([r[name] for r in rows]).astype(records.dtype[name])
        assert np.array_equal(records[name], col), name
    assert calls and calls[-1] == (160, 160)
    assert all(t == 160 and 0 <= d <= 160 for d, t in calls)


def test_learn_does_not_depend_on_threads():
    a, _ = qla.learn("open13", "qla-phase", episodes=30, seeds=3, threads=1)
    b, _ = qla.learn("open13", "qla-phase", episodes=30, seeds=3, threads=2)
    assert np.array_equal(a, b)


def test_progress_exception_stops_the_run():
    def boom(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        qla.learn("paper13", "qla", episodes=3000, seeds=4, progress=boom)


def test_learn_bad_input():
    with pytest.raises(ValueError, match="episodes is 0"):
        qla.learn("open13", "td", episodes=0, seeds=1)
    with pytest.raises(ValueError, match="unknown agent|agent"):
        qla.learn("open13", "nope", episodes=1, seeds=1)


def test_learn_takes_the_gridworld_itself(tmp_path):
    # A parsed map (no file, no built-in name) is learned on as it is.
    w = qla.Gridworld.parse("S..\n.#.\n..G\n")
    records, summary = qla.learn(w, "td", episodes=5, seeds=1)
    assert summary["map"] == "<map>" and summary["optimal_steps"] == w.shortest_path == 4
    # Labelled with a built-in name, it is still this map, equal to the same text read from a file.
    w2 = qla.Gridworld.parse("S..\n...\n..G\n", source="paper13")
    f = tmp_path / "three.map"
    f.write_text(w2.to_text())
    a, sa = qla.learn(w2, "td", episodes=3, seeds=1)
    b, sb = qla.learn(f, "td", episodes=3, seeds=1)
    assert sa["map"] == "paper13" and sa["optimal_steps"] == sb["optimal_steps"] == 4
    assert (a == b).all()
    # Its action count is used: Gridworld(actions=8) learns as learn(actions=8).
    w8 = qla.Gridworld("paper13", actions=8)
    a8, _ = qla.learn(w8, "td", episodes=20, seeds=1)
    assert (a8 == qla.learn("paper13", "td", episodes=20, seeds=1, actions=8)[0]).all()
    assert not (a8["steps"] == qla.learn("paper13", "td", episodes=20, seeds=1, actions=4)[0]["steps"]).all()
    assert (qla.learn(w8, "td", episodes=20, seeds=1, actions=8)[0] == a8).all()
    with pytest.raises(ValueError, match="learn: actions is 4 but the Gridworld has 8 actions"):
        qla.learn(w8, "td", episodes=1, seeds=1, actions=4)
    # A built-in Gridworld learns as its name.
    x, sx = qla.learn(qla.Gridworld("open13"), "td", episodes=5, seeds=2)
    y, sy = qla.learn("open13", "td", episodes=5, seeds=2)
    assert (x == y).all() and sx["map"] == sy["map"] == "open13"
