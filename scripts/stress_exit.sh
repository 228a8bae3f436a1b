#!/usr/bin/env bash
# Runs `llnf-track eval` many times with a CPU hog beside it and counts the runs that die
# at exit (a signal: 134 abort, 139 segfault, ...). A worker thread alive while the process
# exits raced libEGL's exit-time destructor (issue: "double free or corruption" in 5 of ~580
# runs on a busy machine); this is the check that it no longer happens.
#
# usage: scripts/stress_exit.sh [RUNS=300] [BIN=target/release/llnf-track]
set -u
runs=${1:-300}
bin=${2:-target/release/llnf-track}
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$work"' EXIT
"$bin" synth --out "$work/corpus" --seed 1 2>/dev/null
[ -d ../shared/data/otb/Crossing ] && ln -s "$(cd ../shared/data/otb/Crossing && pwd)" "$work/corpus/Crossing"
# the load: one busy loop per core
for _ in $(seq "$(nproc)"); do (while :; do :; done) & done
aborts=0; failures=0
for i in $(seq "$runs"); do
  XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp} "$bin" eval "$work/corpus" --shard $(( i % 3 + 1 ))/3 \
    --results "$work/res$i" -q >/dev/null 2>"$work/err"
  rc=$?
  if [ $rc -ge 128 ]; then aborts=$((aborts + 1)); echo "run $i: exit $rc: $(tail -1 "$work/err")"
  elif [ $rc -ne 0 ]; then failures=$((failures + 1)); echo "run $i: exit $rc: $(tail -1 "$work/err")"; fi
  rm -rf "$work/res$i"
done
echo "$runs runs: $aborts died at exit (signal), $failures other failures"
[ $aborts -eq 0 ]
