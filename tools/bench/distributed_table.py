#!/usr/bin/env python3
"""Tables of tools/bench/distributed (docs/distributed.md) from bench_distributed's JSON files, one
per configuration (ranks x threads), and the cost model's check and predictions."""
import json
import os
import re
import sys


def load(path):
    data = json.load(open(path))
    med = {}
    counters = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") != "median" or b.get("error_occurred"):
            continue
        name = re.sub(r"/iterations:.*", "", b["run_name"])
        med[name] = b["real_time"] / 1e3  # ms -> s
        b = dict(b, cpu_s=b["cpu_time"] / 1e3)
        counters[name] = b
    ranks = next((int(b["ranks"]) for b in counters.values() if "ranks" in b), 1)
    threads = int(re.search(r"-t(\d+)\.json$", path).group(1)) if re.search(r"-t(\d+)\.json$", path) else 0
    return {"ranks": ranks, "threads": threads, "median": med, "b": counters}


def ms(x):
    return "-" if x is None else f"{x * 1e3:.1f}"


def main(paths):
    runs = [load(p) for p in paths]
    sizes = sorted({int(k.split("/")[1]) for r in runs for k in r["median"]})
    label = [f"{r['ranks']} rank{'s' if r['ranks'] > 1 else ''} x {r['threads']} thread{'s' if r['threads'] > 1 else ''}"
             for r in runs]
    net = float(os.environ.get("QLASIM_BENCH_NETWORK_GBS", "12.5"))
    for n in sizes:
        print(f"\n### n = {n} (median ms of the slowest rank)\n")
        print("| figure | " + " | ".join(label) + " |")
        print("|---|" + "---|" * len(runs))
        rows = [("memcpy of a slice", f"Memcpy/{n}"),
                ("local sweep (H on qubit 0)", f"LocalSweep/{n}"),
                ("one exchange, through shared memory", f"Exchange/{n}/1"),
                ("one exchange, by messages", f"Exchange/{n}/0"), ("Grover iteration", f"Grover/{n}/1"),
                ("QFT, look-ahead", f"QFT/{n}/1"), ("QFT, no look-ahead", f"QFT/{n}/0"),
                ("random 200 gates, look-ahead", f"Random/{n}/1"), ("random 200 gates, no look-ahead", f"Random/{n}/0"),
                ("Grover, one process (Plan)", f"SingleGrover/{n}"), ("QFT, one process (Plan)", f"SingleQFT/{n}"),
                ("random, one process (Plan)", f"SingleRandom/{n}")]
        for title, key in rows:
            print(f"| {title} | " + " | ".join(ms(r["median"].get(key)) for r in runs) + " |")
        print("\n| exchanges | " + " | ".join(label) + " |")
        print("|---|" + "---|" * len(runs))
        for title, key in [("Grover iteration", f"Grover/{n}/1"), ("QFT, look-ahead", f"QFT/{n}/1"),
                           ("QFT, no look-ahead", f"QFT/{n}/0"), ("random, look-ahead", f"Random/{n}/1"),
                           ("random, no look-ahead", f"Random/{n}/0"),
                           ("dynamic, look-ahead past segments", f"Dynamic/{n}/1"),
                           ("dynamic, segment by segment", f"Dynamic/{n}/0")]:
            cells = []
            for r in runs:
                b = r["b"].get(key)
                cells.append("-" if b is None else str(int(b["exchanges"])))
            print(f"| {title} | " + " | ".join(cells) + " |")
        for r, lab in zip(runs, label):
            med = r["median"]
            mc, sw = med.get(f"Memcpy/{n}"), med.get(f"LocalSweep/{n}")
            for path, title in ((1, "through shared memory"), (0, "by messages")):
                ex = med.get(f"Exchange/{n}/{path}")
                if ex is None or sw is None:
                    continue
                b = r["b"][f"Exchange/{n}/{path}"]
                sent = b["MiB_sent_per_rank"] * 2**20
                slice_bytes = b["slice_MiB"] * 2**20
                print(f"\n{lab}, exchange {title}: {sent / 2**20:.0f} MiB per rank (half of the "
                      f"{slice_bytes / 2**20:.0f} MiB slice) in {ms(ex)} ms = {sent / ex / 1e9:.2f} GB/s; memcpy of the "
                      f"slice {2 * slice_bytes / mc / 1e9:.2f} GB/s (read + write); the exchange costs {ex / sw:.2f} "
                      f"local sweeps ({b['cpu_s'] / r['b'][f'LocalSweep/{n}']['cpu_s']:.2f} in rank 0's CPU time: "
                      f"{b['cpu_s'] * 1e3:.1f} vs {r['b'][f'LocalSweep/{n}']['cpu_s'] * 1e3:.1f} ms).")
        # Strong scaling and the 1-rank overhead.
        one = next((r for r in runs if r["ranks"] == 1 and r["threads"] == 1), None)
        two = next((r for r in runs if r["ranks"] == 2), None)
        if one:
            print()
            for c in ("Grover", "QFT", "Random"):
                d, s = one["median"].get(f"{c}/{n}/1"), one["median"].get(f"Single{c}/{n}")
                if d and s:
                    print(f"- {c}, 1 rank vs one process: {d / s:.3f}x the time")
        if one and two:
            for c in ("Grover", "QFT", "Random"):
                a, b2 = one["median"].get(f"{c}/{n}/1"), two["median"].get(f"{c}/{n}/1")
                if a and b2:
                    print(f"- {c}, strong scaling 1 -> 2 ranks (1 thread each): speed-up {a / b2:.2f}")
        # The cost model, checked against the 2-rank run: T = k * t_sweep + X * t_exchange.
        if one and two and two["median"].get(f"Exchange/{n}/1"):
            sw1 = one["median"][f"LocalSweep/{n}"]
            sw2 = two["median"][f"LocalSweep/{n}"]
            ex2 = two["median"][f"Exchange/{n}/1"]
            print("\nCost model T(R) = k t_sweep(R) + X t_exchange(R), k from the 1-rank time, X counted:")
            print("\n| circuit | k (sweeps) | X at 2 ranks | predicted ms | measured ms |")
            print("|---|---|---|---|---|")
            for c in ("Grover", "QFT", "Random"):
                t1 = one["median"].get(f"{c}/{n}/1")
                t2 = two["median"].get(f"{c}/{n}/1")
                if not t1 or not t2:
                    continue
                k = t1 / sw1
                x = int(two["b"][f"{c}/{n}/1"]["exchanges"])
                print(f"| {c} | {k:.1f} | {x} | {ms(k * sw2 + x * ex2)} | {ms(t2)} |")
            # Predictions for big registers on clusters.
            mem_bw = 2 * one["b"][f"Memcpy/{n}"]["slice_MiB"] * 2**20 / one["median"][f"Memcpy/{n}"]
            sweep_bw = one["b"][f"LocalSweep/{n}"]["slice_MiB"] * 2**20 / sw1
            kq = one["median"][f"QFT/{n}/1"] / sw1
            print(f"\nPredictions (one rank per node, node sweep bandwidth {sweep_bw / 1e9:.1f} GB/s and copy bandwidth "
                  f"{mem_bw / 1e9:.1f} GB/s as measured here with 1 thread, network {net:g} GB/s per node; "
                  f"QFT = {kq:.0f} sweeps + g exchanges):\n")
            print("| qubits | nodes | slice per node | one sweep s | one exchange s | QFT s |")
            print("|---|---|---|---|---|---|")
            for nq in (36, 38, 40):
                for nodes in (16, 64, 256):
                    g = nodes.bit_length() - 1
                    s = 16 * 2 ** (nq - g)
                    t_sweep = s / sweep_bw
                    t_ex = (s / 2) / (net * 1e9) + s / mem_bw
                    print(f"| {nq} | {nodes} | {s / 2**30:.0f} GiB | {t_sweep:.2f} | {t_ex:.2f} | {kq * t_sweep + g * t_ex:.1f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
