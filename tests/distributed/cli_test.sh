#!/bin/sh
# Process-level test of qlasim under mpirun (registered in tests/distributed/CMakeLists.txt):
#  - `mpirun -np 2|4 qlasim run --json` equals `qlasim run --json` (probabilities and amplitudes
#    within 1e-12, counts identical for the same seed), static and dynamic circuits (these
#    branched on the distributed state, with --shot-by-shot passed on), and an OpenQASM 3
#    program with run-time classical control (shot by shot on the distributed state), a branch
#    memory budget (--branch-memory-mib, for the whole state as in one process), and noisy
#    trajectories (run --noise: counts, and trajectory-averaged probabilities);
#  - `mpirun -np 2 qlasim info` names the rank count and the shared-memory exchanges;
#  - a rank count that is not a power of two is refused (exit 1, naming the count);
#  - a rank killed with SIGKILL mid-run: mpirun exits non-zero within seconds, no hang;
#  - `mpirun -np 2|3 qlasim learn` writes the files one process writes (timing fields aside), and a
#    run checkpointed on 2 ranks resumes on 3 to the same files.
# Usage: cli_test.sh QLASIM MPIEXEC DATA_DIR WORKDIR
set -u
Q=$1
MPI=$2
DATA=$3
W=$4
rm -rf "$W"
mkdir -p "$W"
fail() { echo "FAIL: $*"; exit 1; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
mpi() { np=$1; shift; "$MPI" -np "$np" --oversubscribe "$@"; }

# same_json A B: equal keys, numbers within 1e-12, everything else equal.
same_json() {
  python3 - "$1" "$2" <<'PY' || fail "$3: outputs differ"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
def same(x, y, path):
    if isinstance(x, (int, float)) and isinstance(y, (int, float)) and not isinstance(x, bool):
        if abs(x - y) > 1e-12: sys.exit(f"{path}: {x} vs {y}")
    elif isinstance(x, list) and isinstance(y, list):
        if len(x) != len(y): sys.exit(f"{path}: lengths {len(x)} vs {len(y)}")
        for i, (u, v) in enumerate(zip(x, y)): same(u, v, f"{path}[{i}]")
    elif isinstance(x, dict) and isinstance(y, dict):
        if x.keys() != y.keys(): sys.exit(f"{path}: keys {sorted(x)} vs {sorted(y)}")
        for k in x: same(x[k], y[k], f"{path}.{k}")
    elif x != y: sys.exit(f"{path}: {x!r} vs {y!r}")
same(a, b, "$")
PY
}

# info: the rank count and the exchange path (every rank of this test is on this node).
mpi 2 "$Q" info > "$W/info" 2>&1 || fail "np 2: info: $(cat "$W/info")"
grep -q "^mpi ranks: 2 " "$W/info" || fail "np 2: info has no rank count: $(cat "$W/info")"
grep -q "^exchanges: through shared memory" "$W/info" || fail "np 2: info: no shared-memory exchanges: $(cat "$W/info")"
echo "ok: info on 2 ranks"

for args in "every_gate14.qasm --json --statevector" "every_gate14.qasm --json --shots 3000 --seed 5" \
            "dynamic10.qasm --json --shots 400 --seed 2" "feedforward9.qasm --json --shots 600 --seed 4" \
            "feedforward9.qasm --json --shots 30 --seed 4 --shot-by-shot" "runtime7.qasm --json --shots 300 --seed 6"; do
  set -- $args
  f=$1; shift
  "$Q" run "$DATA/$f" "$@" > "$W/one.json" 2> /dev/null || fail "one process: run $args"
  for np in 2 4; do
    QLASIM_MPI_STATS=1 mpi "$np" "$Q" run "$DATA/$f" "$@" > "$W/np$np.json" 2> "$W/err" ||
      fail "np $np: run $args: $(cat "$W/err")"
    same_json "$W/one.json" "$W/np$np.json" "np $np: run $args"
    # Every circuit, dynamic ones included, runs on the split state (with exchanges), not as a
    # whole state on every rank (np / 2 is log2 of 2 and 4).
    grep -Eq "$np ranks, $((np / 2)) global qubits, [1-9][0-9]* exchanges \([1-9][0-9]* through shared memory\)" "$W/err" ||
      fail "np $np: run $args: not on the distributed state: $(cat "$W/err")"
  done
  echo "ok: run $args on 2 and 4 ranks"
done

# --branch-memory-mib is for the whole state, as in one process: 3 MiB hold three 16-qubit states
# (1 MiB each), so one process and the split state make the same branches, then go shot by shot
# (at most 3 live states, shots run one by one, the same counts; each rank counts its slices in 3 MiB / R).
python3 - "$W/budget.qasm" <<'PY'
import sys
n = 16
lines = ['OPENQASM 2.0;', 'include "qelib1.inc";', f'qreg q[{n}];', 'creg c[4];']
lines += [f'ry({0.3 + 0.1 * q}) q[{q}];' for q in range(n)] + [f'cx q[{q}],q[{q + 1}];' for q in range(n - 1)]
for k in range(4):
    lines += [f'measure q[{n - 1 - k}] -> c[{k}];', f'if(c=={k + 1}) x q[{k}];', f'h q[{n - 1 - k}];']
lines += [f'measure q[{q}] -> c[{q % 4}];' for q in range(4)]
open(sys.argv[1], 'w').write('\n'.join(lines) + '\n')
PY
B="--json --shots 40 --seed 3 --branch-memory-mib 3"
"$Q" run "$W/budget.qasm" $B > "$W/one.json" 2> /dev/null || fail "one process: run budget"
grep -q '"max_live_states":3,' "$W/one.json" && grep -Eq '"shot_by_shot":[1-9]' "$W/one.json" ||
  fail "one process: run budget: not 3 states, then shot by shot: $(cat "$W/one.json")"
for np in 2 4; do
  mpi "$np" "$Q" run "$W/budget.qasm" $B > "$W/np$np.json" 2> "$W/err" || fail "np $np: run budget: $(cat "$W/err")"
  same_json "$W/one.json" "$W/np$np.json" "np $np: run budget"
done
echo "ok: run with --branch-memory-mib 3 on 2 and 4 ranks"

# Without --seed rank 0 draws the seed for all: every rank must hold the same generator. (Each rank
# drew its own: dynamic circuits and run-time programs then hung in mismatched collectives, and
# sampling gave impossible outcomes.) The circuit has 4 qubits (2 local on 4 ranks), so sampling
# reads every rank; only 0001 and 1001 are possible.
printf 'OPENQASM 2.0;\ninclude "qelib1.inc";\nqreg q[4];\ncreg c[4];\nh q[3];\nx q[0];\nmeasure q -> c;\n' > "$W/two.qasm"
for np in 2 4; do
  timeout 60 "$MPI" -np "$np" --oversubscribe "$Q" run "$W/two.qasm" --shots 2000 --json > "$W/out.json" 2> "$W/err" ||
    fail "np $np: run without --seed: $(cat "$W/err")"
  python3 - "$W/out.json" <<'PY' || fail "np $np: run without --seed: impossible outcomes"
import json, sys
c = json.load(open(sys.argv[1]))["counts"]
assert set(c) <= {"0001", "1001"} and sum(c.values()) == 2000 and min(c.get("0001", 0), c.get("1001", 0)) > 800, c
PY
  for f in dynamic10.qasm feedforward9.qasm runtime7.qasm; do
    timeout 60 "$MPI" -np "$np" --oversubscribe "$Q" run "$DATA/$f" --shots 200 --json > "$W/out.json" 2> "$W/err" ||
      fail "np $np: run $f without --seed (exit $?): $(cat "$W/err")"
    python3 -c 'import json, sys; assert sum(json.load(open(sys.argv[1]))["counts"].values()) == 200' "$W/out.json" ||
      fail "np $np: run $f without --seed: counts do not add up to 200"
  done
done
echo "ok: runs without --seed on 2 and 4 ranks (one generator)"

# Standard input reaches rank 0 only: it reads the program and shares it.
"$Q" run "$DATA/feedforward9.qasm" --json --shots 300 --seed 3 > "$W/one.json" 2> /dev/null || fail "one process: run feedforward9"
mpi 2 "$Q" run - --json --shots 300 --seed 3 < "$DATA/feedforward9.qasm" > "$W/np2.json" 2> "$W/err" ||
  fail "np 2: run - (standard input): $(cat "$W/err")"
same_json "$W/one.json" "$W/np2.json" "np 2: run - (standard input)"
mpi 2 "$Q" run "$W/no-such-file.qasm" > /dev/null 2> "$W/err" && fail "np 2: a missing file was accepted"
grep -q "cannot open '$W/no-such-file.qasm'" "$W/err" || fail "np 2: missing file: message: $(cat "$W/err")"
echo "ok: run - on 2 ranks reads standard input on rank 0; a missing file is refused by rank 0's message"

# run --noise: the trajectories run on the split state (exchanges counted), with the one-process
# counts for the same seed (a dynamic circuit through depolarizing, amplitude damping, thermal
# relaxation and readout errors) and its trajectory-averaged probabilities (a static one).
python3 - "$W/noisy.qasm" "$W/noisy_static.qasm" "$W/noise.json" <<'PY'
import json, sys
n = 9
head = ['OPENQASM 2.0;', 'include "qelib1.inc";', f'qreg q[{n}];', f'creg c[{n}];']
body = []
for layer in range(3):
    body += [f'{"h" if (q + layer) % 3 else "sx"} q[{q}];' for q in range(n)]
    body += [f'cx q[{q}],q[{q + 1}];' for q in range(layer % 2, n - 1, 2)] + [f'rz({0.2 + layer}) q[{n - 1}];']
mid = [f'measure q[{n - 1}] -> c[0];', 'if(c==1) x q[0];', f'reset q[{n - 2}];', f'h q[{n - 2}];']
open(sys.argv[1], 'w').write('\n'.join(head + body + mid + body + [f'measure q[{q}] -> c[{q}];' for q in range(n)]) + '\n')
open(sys.argv[2], 'w').write('\n'.join(head + body) + '\n')
json.dump({"errors": [
    {"type": "qerror", "operations": ["h", "sx", "x"], "channel": {"name": "depolarizing", "p": 0.03}},
    {"type": "qerror", "operations": ["cx"], "channel": {"name": "depolarizing", "p": 0.05, "num_qubits": 2}},
    {"type": "qerror", "operations": ["*"], "channel": {"name": "amplitude_damping", "gamma": 0.04}},
    {"type": "qerror", "operations": ["rz"], "channel": {"name": "thermal_relaxation", "t1": 100, "t2": 80, "time": 20}},
    {"type": "roerror", "operations": ["measure"], "probabilities": [[0.95, 0.05], [0.1, 0.9]]}]}, open(sys.argv[3], 'w'))
PY
for args in "noisy.qasm --json --shots 100 --seed 7" "noisy.qasm --shots 100 --seed 8" \
            "noisy_static.qasm --json --method statevector --trajectories 40 --seed 9"; do
  set -- $args
  f=$1; shift
  "$Q" run "$W/$f" --noise "$W/noise.json" "$@" > "$W/one.out" 2> /dev/null || fail "one process: run --noise $args"
  QLASIM_MPI_STATS=1 mpi 2 "$Q" run "$W/$f" --noise "$W/noise.json" "$@" > "$W/np2.out" 2> "$W/err" ||
    fail "np 2: run --noise $args: $(cat "$W/err")"
  case "$args" in
    *--json*) same_json "$W/one.out" "$W/np2.out" "np 2: run --noise $args" ;;
    *) cmp -s "$W/one.out" "$W/np2.out" || fail "np 2: run --noise $args: the outputs differ" ;;
  esac
  grep -Eq "2 ranks, 1 global qubits, [1-9][0-9]* exchanges" "$W/err" ||
    fail "np 2: run --noise $args: not on the distributed state: $(cat "$W/err")"
  echo "ok: run --noise $args on 2 ranks"
done

# A register too big to list whole (over 20 qubits): the ranks merge their listings of the most
# probable states (the state is never gathered), with X on global qubits (a relabel) on the way.
python3 - "$W/wide.qasm" <<'PY'
import sys
n = 22
lines = ['OPENQASM 2.0;', 'include "qelib1.inc";', f'qreg q[{n}];']
lines += [f'ry({0.1 + 0.13 * q}) q[{q}];' for q in range(n)]
lines += [f'cx q[{q}],q[{q + 1}];' for q in range(0, n - 1, 3)]
lines += [f'x q[{n - 1}];', f'x q[{n - 2}];', f'rz(0.3) q[{n - 1}];', f'cx q[{n - 1}],q[0];']
open(sys.argv[1], 'w').write('\n'.join(lines) + '\n')
PY
for args in "--json --statevector --top 25 --threshold 1e-4" "--top 12 --statevector"; do
  "$Q" run "$W/wide.qasm" $args > "$W/one.out" 2> /dev/null || fail "one process: run wide $args"
  for np in 4; do
    mpi "$np" "$Q" run "$W/wide.qasm" $args > "$W/np$np.out" 2> "$W/err" || fail "np $np: run wide $args: $(cat "$W/err")"
    case "$args" in
      --json*) same_json "$W/one.out" "$W/np$np.out" "np $np: run wide $args" ;;
      *) cmp -s "$W/one.out" "$W/np$np.out" || fail "np $np: run wide $args: the listings differ" ;;
    esac
  done
  echo "ok: run wide (22 qubits) $args on 4 ranks"
done

mpi 3 "$Q" run "$DATA/every_gate14.qasm" > /dev/null 2> "$W/err"
rc=$?
[ "$rc" -ne 0 ] || fail "3 ranks were accepted"
grep -q "3 ranks; the state vector splits over a power of two" "$W/err" || fail "3 ranks: message: $(cat "$W/err")"
echo "ok: 3 ranks refused"

# A rank killed in the middle of a long run (a 22-qubit circuit repeated many times).
python3 - "$W/long.qasm" <<'PY'
import sys
n = 22
lines = ['OPENQASM 2.0;', 'include "qelib1.inc";', f'qreg q[{n}];']
for rep in range(400):
    lines += [f'h q[{q}];' for q in range(n)] + [f'cx q[{q}],q[{(q + 1) % n}];' for q in range(n)]
open(sys.argv[1], 'w').write('\n'.join(lines) + '\n')
PY
"$MPI" -np 2 --oversubscribe "$Q" run "$W/long.qasm" --top 1 > /dev/null 2> "$W/err" &
mpirun_pid=$!
victim=""
for i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20; do
  sleep 0.25
  victim=$(pgrep -P "$mpirun_pid" | tail -n 1)  # a rank (qlasim re-executes itself, so not by name)
  [ -n "$victim" ] && break
done
[ -n "$victim" ] || fail "no rank process found under mpirun $mpirun_pid"
sleep 1
kill -KILL "$victim"
start=$(date +%s)
wait "$mpirun_pid"
rc=$?
took=$(( $(date +%s) - start ))
[ "$rc" -ne 0 ] || fail "mpirun exited 0 after a rank was killed"
[ "$took" -le 10 ] || fail "mpirun took $took s to end after a rank was killed"
echo "ok: a killed rank ends the run (mpirun exit $rc after ${took}s)"

# learn over 1, 2 and 3 ranks.
untimed() { sed -e '/"wall_seconds"/d' -e 's/[0-9.]* M steps\/s per thread//' -e 's/ *[0-9.]*$//' "$1"; }
same_learn() {
  cmp "$1/learn.csv" "$2/learn.csv" || fail "$3: learn.csv differs"
  untimed "$1/summary.json" > "$W/a.tmp"; untimed "$2/summary.json" > "$W/b.tmp"
  cmp "$W/a.tmp" "$W/b.tmp" || fail "$3: summary.json differs"
  untimed "$1/summary.txt" > "$W/a.tmp"; untimed "$2/summary.txt" > "$W/b.tmp"
  cmp "$W/a.tmp" "$W/b.tmp" || fail "$3: summary.txt differs"
}
L="learn --map paper20 --agent qla-parallel --agent sarsa --episodes 1500 --seeds 3 --threads 1 --quiet"
"$Q" $L --out "$W/l1" > /dev/null || fail "learn, one process"
for np in 2 3; do
  mpi "$np" "$Q" $L --out "$W/l$np" > "$W/log" 2> "$W/err" || fail "learn on $np ranks: $(cat "$W/err")"
  same_learn "$W/l1" "$W/l$np" "learn on $np ranks"
done
echo "ok: learn on 1, 2, 3 ranks writes the same files"

# Checkpointed on 2 ranks, stopped by SIGTERM, resumed on 3. The runs are long enough (about 2 s per
# rank) for the signal to land in the middle: with the 1500 episodes above they often ended first.
LC="learn --map paper20 --agent qla-parallel --agent sarsa --episodes 6000 --seeds 2 --threads 1 --quiet"
"$Q" $LC --out "$W/lc1" > /dev/null || fail "learn (checkpoint case), one process"
# mpirun passes a SIGTERM on to the ranks after odls_base_sigkill_timeout (1 s) and kills them
# 1 s after that (docs/distributed.md), so the ranks have about a second to save.
"$MPI" -np 2 --oversubscribe "$Q" $LC --out "$W/lr" --checkpoint "$W/ck" --checkpoint-every 25 > /dev/null 2> "$W/err" &
pid=$!
# Signal once both ranks are in their first run and have saved its first checkpoint (rank 0 owns
# qla-parallel seed 1, rank 1 seed 2). Waiting for run.ckpt, which rank 0 writes before any run,
# raced rank 1's start-up on a loaded machine: a SIGTERM before its handler ended it silently.
i=0
while { [ ! -e "$W/ck/qla-parallel-seed-1.ckpt" ] || [ ! -e "$W/ck/qla-parallel-seed-2.ckpt" ]; } &&
  [ "$i" -lt 600 ] && kill -0 "$pid" 2> /dev/null; do
  sleep 0.1
  i=$((i + 1))
done
kill -TERM "$pid" 2> /dev/null
wait "$pid"
rc=$?
if grep -q "checkpoint saved in" "$W/err"; then
  [ "$rc" -ne 0 ] || fail "learn on 2 ranks: stopped by SIGTERM, yet mpirun exited 0"
  mpi 3 "$Q" $LC --out "$W/lr" --resume "$W/ck" --checkpoint-every 25 > /dev/null 2> "$W/err" ||
    fail "resume on 3 ranks: $(cat "$W/err")"
  how="stopped (mpirun exit $rc) and resumed on 3 ranks"
elif [ -e "$W/lr/summary.json" ]; then
  # The signal came after the files were written (mpirun may then exit 1 from its shutdown).
  how="NOT stopped: the run finished before SIGTERM"
  echo "note: $how"
else
  fail "learn on 2 ranks, SIGTERM (exit $rc): neither stopped with a checkpoint nor finished: $(cat "$W/err")"
fi
same_learn "$W/lc1" "$W/lr" "learn checkpointed on 2 ranks ($how)"
echo "ok: learn checkpointed on 2 ranks: $how; the files equal one process's"
