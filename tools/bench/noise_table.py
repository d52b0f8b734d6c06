#!/usr/bin/python3
"""The noise benchmark table (tools/bench/noise): median figures and same-run ratios from the
bench_noise JSON, then the CLI path timed in alternating pairs.
Usage: noise_table.py BENCH_JSON QLASIM_EXE CLI_PAIRS"""
import json, statistics, subprocess, sys, tempfile, time, os
data = json.load(open(sys.argv[1]))
runs = {}
for b in data["benchmarks"]:
    if b.get("run_type") != "iteration":
        continue
    # CPU time: on the shared machine the wall time carries the other developers' load
    runs.setdefault(b["run_name"].split("/repeats:")[0], []).append(
        b["cpu_time"] * {"ns": 1, "us": 1e3, "ms": 1e6}[b["time_unit"]])
med = {k: statistics.median(v) for k, v in runs.items()}
print("| figure | median CPU time | runs |")
print("|---|---|---|")
for k, v in med.items():
    print(f"| {k} | {v:.1f} ns | {len(runs[k])} |" if v < 1e5 else f"| {k} | {v / 1e6:.2f} ms | {len(runs[k])} |")
def ratio(a, b):
    # median of the per-repetition ratios (repetition i of a against repetition i of b)
    return statistics.median(x / y for x, y in zip(runs[a], runs[b]))
print()
for n in (2, 3):
    t = f"register/transfer/n:{n}/threads:1"
    print(f"n = {n}: noisy update (transfer) {med[t]:.0f} ns (target < 300 ns for n = 2); "
          f"gate path / transfer {ratio(f'register/gates/n:{n}/threads:1', t):.1f}; "
          f"transfer / noiseless compiled {ratio(t, f'register/noiseless/n:{n}/threads:1'):.1f}")
nq = [k for k in med if k.startswith("trajectory/noiseless")][0].split("/")[2]
for p in ("1e-3", "1e-1"):
    print(f"trajectory {nq}, depolarizing {p} after every gate / noiseless: "
          f"{ratio(f'trajectory/depolarizing-{p}/{nq}/threads:1', f'trajectory/noiseless/{nq}/threads:1'):.3f} (target <= 1.3)")
# The CLI path.
exe, reps = sys.argv[2], int(sys.argv[3])
tmp = tempfile.mkdtemp()
n = 20
lines = ["OPENQASM 2.0;", 'include "qelib1.inc";', f"qreg q[{n}];"]
for layer in range(2):
    lines += [f"h q[{q}];" for q in range(n)] + [f"rz({0.1 * (q + 1)}) q[{q}];" for q in range(n)]
    lines += [f"cx q[{q}],q[{q + 1}];" for q in range(layer % 2, n - 1, 2)]
qasm = os.path.join(tmp, "layers20.qasm"); open(qasm, "w").write("\n".join(lines) + "\n")
model = os.path.join(tmp, "dep.json")
open(model, "w").write('{"errors": [{"type": "qerror", "operations": ["*"], "channel": {"name": "depolarizing", "p": 0.001}}]}')
def t(args):
    t0 = time.perf_counter(); subprocess.run([exe, "run", qasm, "--shots", "1", "--seed", "1"] + args, check=True, stdout=subprocess.DEVNULL); return time.perf_counter() - t0
ratios = []
for _ in range(reps):
    a = t([]); b = t(["--noise", model, "--method", "statevector"])
    ratios.append(b / a)
print(f"CLI: qlasim run layers20.qasm --shots 1 --noise dep.json --method statevector / noiseless: median {statistics.median(ratios):.3f} over {reps} pairs")
