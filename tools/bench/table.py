#!/usr/bin/env python3
"""Prints the benchmark table from bench_simulator's JSON (standard library only).

Usage: tools/bench/table.py BENCH.json [--markdown]

For every figure, n and thread count it reports time, sweeps = time / probe time and % of
bandwidth = probe time / time. The probe is the in-place sweep over 16 * 2^n bytes: big-register
figures time one right before each of their own iterations (counter probe_s), so every repetition
has its own ratio; the table shows the repetition with the median ratio (figures without probe_s,
such as mcz, use the median of the "probe" entry of the same n and threads). Other rows show the
median repetition. A one-qubit gate costs one sweep at best (100%); gates that touch only part of
the vector can beat it (fewer than 1 sweep, more than 100%).
"""
import json
import sys

UNIT = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def median_rep(reps):
    """The repetition with the median key (the lower middle one for an even count)."""
    reps = sorted(reps, key=lambda r: r[0])
    return reps[(len(reps) - 1) // 2]


def parse(path):
    with open(path) as f:
        data = json.load(f)
    reps = {}
    order = []
    for b in data.get("benchmarks", []):
        if b.get("run_type", "iteration") != "iteration" or b.get("error_occurred"):
            continue
        name = b.get("run_name", b["name"])
        parts = name.split("/")
        fig = parts[0]
        fields = dict(p.split(":", 1) for p in parts[1:] if ":" in p)
        key = (fig, int(fields.get("n", 0)), int(fields.get("threads", 1)))
        t = b["real_time"] * UNIT[b.get("time_unit", "ns")]
        if key not in reps:
            order.append(key)
            reps[key] = []
        reps[key].append((t, b))
    chosen = {}
    for key, rs in reps.items():
        if all("probe_s" in b for _, b in rs):
            # (sweeps, time, entry) per repetition, then the median sweeps
            ratio, t, b = median_rep([(t / b["probe_s"], t, b) for t, b in rs])
            chosen[key] = (t, b, ratio)
        else:
            t, b = median_rep(rs)
            chosen[key] = (t, b, None)
    return data.get("context", {}), order, chosen


def fmt_time(t):
    if t >= 1.0:
        return "%.2f s" % t
    if t >= 1e-3:
        return "%.2f ms" % (t * 1e3)
    if t >= 1e-6:
        return "%.2f us" % (t * 1e6)
    return "%.1f ns" % (t * 1e9)


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(argv) >= 2 else 2
    markdown = "--markdown" in argv[2:]
    context, order, chosen = parse(argv[1])
    rows = []
    for key in order:
        fig, n, threads = key
        t, b, ratio = chosen[key]
        probe = chosen.get(("probe", n, threads))
        if fig == "probe":
            gbs = 2 * 16 * (2 ** n) / t / 1e9
            rows.append((fig, n, threads, fmt_time(t), "1.00", "100%", "%.1f GB/s" % gbs))
        elif ratio is not None or (probe and not fig.startswith(("tiny", "qla", "learn", "plan build"))):
            sweeps = ratio if ratio is not None else t / probe[0]
            extra = []
            if "passes" in b:
                extra.append("%d passes" % b["passes"])
            if "gates" in b:
                extra.append("%d gates" % b["gates"])
            if "in_cache_gates" in b:
                g = b["in_cache_gates"]
                extra.append("arithmetic only, one call = %d gate%s%s" % (g, "s" if g > 1 else "",
                             ": %.2f sweeps per gate" % (sweeps / g) if g > 1 else ""))
            if "layers" in b:
                extra.append("%d layers, %.2f sweeps per layer" % (b["layers"], sweeps / b["layers"]))
            if sweeps < 0.01:  # constant-time gates: a fraction of a sweep, bandwidth meaningless
                rows.append((fig, n, threads, fmt_time(t), "%.1e" % sweeps, "-", ", ".join(extra)))
            else:
                rows.append((fig, n, threads, fmt_time(t), "%.2f" % sweeps, "%.0f%%" % (100.0 / sweeps),
                             ", ".join(extra)))
        else:
            extra = "%d gates" % b["gates"] if "gates" in b else ""
            if "items_per_second" in b:
                extra = "%.1f M registers/s" % (b["items_per_second"] / 1e6)
                t = 1.0 / b["items_per_second"]
            if "env_steps_per_s" in b:
                extra = "%.1f M env steps/s (%.1f M per thread)" % (b["env_steps_per_s"] / 1e6,
                                                                    b.get("per_thread", 0.0) / 1e6)
            rows.append((fig, n, threads, fmt_time(t), "", "", extra))
    head = ("figure", "n", "threads", "time", "sweeps", "% bandwidth", "notes")
    if markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in rows:
            print("| " + " | ".join(str(x) for x in r) + " |")
    else:
        widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
        line = lambda r: "  ".join(str(x).ljust(widths[i]) for i, x in enumerate(r))
        print(line(head))
        for r in rows:
            print(line(r))
    host = context.get("host_name", "?")
    print("\n%s, %s CPUs at %s MHz, load %s, simd %s, %s" % (
        host, context.get("num_cpus", "?"), context.get("mhz_per_cpu", "?"),
        " ".join("%.2f" % x for x in context.get("load_avg", [])), context.get("simd", "?"), context.get("date", "")))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
