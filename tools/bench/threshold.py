#!/usr/bin/env python3
"""Break-even sizes of a 2-thread team from a bench_threads JSON (medians of the repetitions)."""
import json
import sys


def main(path):
    with open(path) as f:
        data = json.load(f)
    med = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name", "median") != "median":
            continue
        kernel, n, t = b["run_name"].split("/")[:3]
        med[(kernel, int(n[2:]), int(t.split(":")[1]))] = b["real_time"]
    kernels = sorted({k for k, _, _ in med})
    print("| kernel | " + " | ".join("2^%d" % n for n in sorted({n for _, n, _ in med})) + " | break-even |")
    print("|---|" + "---|" * (len({n for _, n, _ in med}) + 1))
    for k in kernels:
        sizes = sorted(n for kk, n, t in med if kk == k and t == 1 and (k, n, 2) in med)
        ratios = [med[(k, n, 1)] / med[(k, n, 2)] for n in sizes]
        even = None
        for i in range(len(sizes)):
            if all(r > 1.0 for r in ratios[i:]):
                even = sizes[i]
                break
        cells = " | ".join("%.2f" % r for r in ratios)
        print("| %s | %s | %s |" % (k, cells, "2^%d amplitudes" % even if even is not None else "never"))
    print("\n(cells: serial time / 2-thread time, medians; > 1 means the team pays for itself)")


if __name__ == "__main__":
    main(sys.argv[1])
