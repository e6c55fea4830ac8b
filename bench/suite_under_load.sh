#!/bin/bash
# Issue 17's closing check: `make test` N times in a row (default 10) with a busy loop on
# every core. Run it in a clone of its own (the tests must not see files change under
# them). Each run's exit code, time and pytest summary line go to $LOG/summary.txt, the
# whole output to $LOG/runK.log. Not part of `make bench`: it proves, it measures nothing.
#   bench/suite_under_load.sh [RUNS] [LOG folder, default /tmp/suite-under-load]
cd "$(dirname "$0")/.."
runs=${1:-10}
log=${2:-/tmp/suite-under-load}
mkdir -p "$log"
hogs=()
for _ in $(seq "$(nproc)"); do
  sh -c 'while :; do :; done' &
  hogs+=($!)
done
trap 'kill "${hogs[@]}" 2>/dev/null' EXIT
passed=0
for run in $(seq "$runs"); do
  start=$(date +%s)
  make test > "$log/run$run.log" 2>&1
  rc=$?
  [ $rc -eq 0 ] && passed=$((passed + 1))
  echo "run $run rc=$rc $(( $(date +%s) - start ))s $(grep -E 'passed|failed' "$log/run$run.log" | tail -1)" \
    | tee -a "$log/summary.txt"
  grep -E "^(FAILED|ERROR) " "$log/run$run.log" | tee -a "$log/summary.txt"
done
echo "$passed of $runs runs passed" | tee -a "$log/summary.txt"
[ "$passed" -eq "$runs" ]
