#!/usr/bin/env python3
"""The seed paper's Fig. 2 from Python: steps per episode of qla, qla-phase and td on paper13.

Each curve is the mean over seeds of the steps of every episode, with the 25-75 % band; the dashed
line is the shortest path. Every register update runs through the gate simulator.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/learning_curve.py --episodes 3000 --seeds 20
"""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from qlasim import qla  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--map", default="paper13")
parser.add_argument("--agents", nargs="+", default=["qla", "qla-phase", "td"])
parser.add_argument("--episodes", type=int, default=3000)
parser.add_argument("--seeds", type=int, default=20)
parser.add_argument("--out", default="learning_curve.png")
args = parser.parse_args()


def progress(done, total):
    print(f"\r{100 * done // total:3d}% of {total} episodes", end="", flush=True)


records, summary = qla.learn(args.map, args.agents, args.episodes, args.seeds, progress=progress)
print()
world = qla.Gridworld(args.map)

fig, ax = plt.subplots(figsize=(7, 4))
episodes = np.arange(1, args.episodes + 1)
for agent in args.agents:
    rows = records[records["agent"] == agent]
    steps = rows["steps"].reshape(args.seeds, args.episodes)  # seed-major, then episode
    ax.plot(episodes, steps.mean(axis=0), label=agent, lw=1)
    ax.fill_between(episodes, np.percentile(steps, 25, axis=0), np.percentile(steps, 75, axis=0), alpha=0.2)
    median = summary["agents"][agent]["episodes_to_converge"]["median"]
    print(f"{agent:10s} episodes to converge (median over seeds): {median}")
ax.axhline(world.shortest_path, color="k", ls="--", lw=0.8, label=f"shortest path ({world.shortest_path})")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("episode")
ax.set_ylabel("steps per episode")
ax.set_title(f"{args.map}: mean over {args.seeds} seeds, 25-75 % band")
ax.legend()
fig.tight_layout()
fig.savefig(args.out, dpi=120)
print("wrote", args.out)
