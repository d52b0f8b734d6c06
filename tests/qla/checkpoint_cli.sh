#!/bin/sh
# Process-level checkpoint test of `qlasim learn` (registered in tests/qla/CMakeLists.txt):
# a run stopped by SIGINT, SIGTERM or killed by SIGKILL at a random-ish moment, then resumed,
# writes exactly the files of the run left alone (learn.csv and the dumped circuits byte for byte;
# summary.json and summary.txt byte for byte once their timing fields are removed), and the exit
# codes and refusals of the command line are the documented ones.
# Usage: checkpoint_cli.sh QLASIM WORKDIR
set -u
Q=$1
W=$2
rm -rf "$W"
mkdir -p "$W"
fail() { echo "FAIL: $*"; exit 1; }
ARGS="learn --map paper20 --agent qla-parallel --agent qla --agent sarsa --episodes 3000 --seeds 2 --threads 2 --quiet"

# Timing fields differ between any two runs (even uninterrupted ones): drop them before comparing.
untimed() {
  sed -e '/"wall_seconds"/d' -e 's/[0-9.]* M steps\/s per thread//' -e 's/ *[0-9.]*$//' "$1"
}
same_outputs() {  # reference dir, candidate dir, label
  cmp "$1/out/learn.csv" "$2/out/learn.csv" || fail "$3: learn.csv differs"
  untimed "$1/out/summary.json" > "$W/a.tmp"; untimed "$2/out/summary.json" > "$W/b.tmp"
  cmp "$W/a.tmp" "$W/b.tmp" || fail "$3: summary.json differs"
  untimed "$1/out/summary.txt" > "$W/a.tmp"; untimed "$2/out/summary.txt" > "$W/b.tmp"
  cmp "$W/a.tmp" "$W/b.tmp" || fail "$3: summary.txt differs"
  diff -r "$1/dump" "$2/dump" > /dev/null || fail "$3: dumped circuits differ"
}

"$Q" $ARGS --out "$W/ref/out" --dump-circuits "$W/ref/dump" > /dev/null || fail "reference run"

# A pseudo-random delay of 0.1 .. 0.6 s from the shell's PID and the clock (GNU sleep takes fractions).
delay() {
  n=$(( ( $$ * 7919 + $(date +%N | sed 's/^0*//;s/^$/0/') / 1000 + $1 * 131 ) % 6 ))
  echo "0.$(( n + 1 ))"
}

# signalled SIGNAL SECONDS ARGS...: runs qlasim with $ARGS $opts ARGS in the background (output in
# $D/log, $D/err), sends SIGNAL SECONDS after its first checkpoint is saved and sets rc to its exit code.
signalled() {
  s=$1; t=$2; shift 2
  "$Q" $ARGS $opts "$@" > "$D/log" 2> "$D/err" &
  pid=$!
  # The moment is counted from the first saved checkpoint: a fixed delay from the start raced the
  # start-up of slow builds (AddressSanitizer), and a SIGKILL before any checkpoint leaves nothing
  # to resume from, which is right but tests nothing.
  i=0
  while [ ! -e "$D/ck/run.ckpt" ] && [ "$i" -lt 600 ] && kill -0 "$pid" 2> /dev/null; do
    sleep 0.1
    i=$((i + 1))
  done
  sleep "$t"
  kill -s "$s" "$pid" 2> /dev/null
  wait "$pid"
  rc=$?
}

# interrupted SIGNAL LABEL EXPECTED_RC: run with --checkpoint, signal it, resume until done.
interrupted() {
  sig=$1; label=$2; want=$3
  D="$W/$label"
  mkdir -p "$D"
  opts="--out $D/out --dump-circuits $D/dump --checkpoint-every 47"
  signalled "$sig" "$(delay 1)" --checkpoint "$D/ck"
  stops=0
  if [ "$rc" -eq 0 ]; then
    echo "note: $label: the run finished before the signal"
  else
    [ "$rc" -eq "$want" ] || fail "$label: exit code $rc, expected $want; stderr: $(cat "$D/err")"
    stops=1
    if [ "$sig" != KILL ]; then
      grep -q "checkpoint saved in" "$D/err" || fail "$label: no checkpoint message: $(cat "$D/err")"
    fi
    # A second interruption of the resumed run, then a resume to the end.
    signalled "$sig" "$(delay 2)" --resume "$D/ck"
    [ "$rc" -eq 0 ] || [ "$rc" -eq "$want" ] || fail "$label: resumed run: exit code $rc; stderr: $(cat "$D/err")"
    [ "$rc" -eq 0 ] || stops=2
    if [ "$rc" -ne 0 ]; then
      "$Q" $ARGS $opts --resume "$D/ck" > "$D/log" 2> "$D/err" || fail "$label: final resume: $(cat "$D/err")"
    fi
  fi
  same_outputs "$W/ref" "$D" "$label"
  echo "ok: $label ($stops interruptions)"
}

interrupted INT sigint 130
interrupted KILL sigkill 137
interrupted TERM sigterm 143

# Refusals: one clear message and a non-zero exit code each.
expect() {  # expected rc, grep pattern, args...
  rc_want=$1; pattern=$2; shift 2
  "$Q" "$@" > /dev/null 2> "$W/err"
  rc=$?
  [ "$rc" -eq "$rc_want" ] || fail "qlasim $*: exit code $rc, expected $rc_want; stderr: $(cat "$W/err")"
  grep -q -- "$pattern" "$W/err" || fail "qlasim $*: stderr lacks '$pattern': $(cat "$W/err")"
}
S="learn --agent td --episodes 4 --seeds 1 --quiet --out $W/cli/out"
expect 2 "--episodes" learn --agent td --episodes 0
expect 2 "--episodes" learn --agent td --episodes -3
expect 2 "--seeds" learn --agent td --seeds 0
expect 2 "--agent" learn --agent nosuch
expect 2 "--agent" learn --episodes 3
expect 1 "neither a built-in map" learn --agent td --map "$W/no-such-map.txt"
expect 2 "name different folders" $S --checkpoint "$W/cli/a" --resume "$W/cli/b"
expect 2 "needs --checkpoint" $S --checkpoint-every 5
expect 2 "--checkpoint-every" $S --checkpoint "$W/cli/c" --checkpoint-every 0
expect 1 "holds no checkpoint" $S --resume "$W/cli/none"
"$Q" $S --checkpoint "$W/cli/ck" > /dev/null || fail "small checkpointed run"
expect 1 "already holds a checkpoint" $S --checkpoint "$W/cli/ck"
expect 1 "episodes is 4 there, 5 in this run" learn --agent td --episodes 5 --seeds 1 --quiet --out "$W/cli/out" --resume "$W/cli/ck"
expect 1 "map is paper13 there, open13 in this run" $S --map open13 --resume "$W/cli/ck"
F="$W/cli/ck/td-seed-1.ckpt"
cp "$F" "$W/orig.ckpt"
printf 'x' | dd of="$F" bs=1 seek=$(( $(wc -c < "$F") - 3 )) conv=notrunc 2> /dev/null
cmp -s "$F" "$W/orig.ckpt" && printf 'y' | dd of="$F" bs=1 seek=$(( $(wc -c < "$F") - 3 )) conv=notrunc 2> /dev/null
cmp -s "$F" "$W/orig.ckpt" && fail "could not damage the checkpoint"
expect 1 "checksum mismatch" $S --resume "$W/cli/ck"
echo "ok: command-line refusals"
rm -rf "$W"
