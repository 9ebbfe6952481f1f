#!/bin/bash
# Runs a command N times in a row, each under a 60 s timeout; with LOAD=1 a
# second job keeps both cores busy meanwhile. Fails on the first run that
# fails or times out (a hang), naming it.
#   no-hang.sh N LOAD command...
set -u
runs=$1 load=$2
shift 2
burners=()
if [ "$load" = 1 ]; then
  for _ in 1 2; do
    ( while :; do :; done ) &
    burners+=($!)
  done
fi
stop() { for p in "${burners[@]}"; do kill "$p" 2>/dev/null; done; }
trap stop EXIT
for ((i = 1; i <= runs; i++)); do
  start=$(date +%s%N)
  timeout --kill-after=10 60 "$@" > /tmp/apv-no-hang.$$.log 2>&1
  rc=$?
  if [ $rc -ne 0 ]; then
    [ $rc -eq 124 ] && echo "run $i of $runs hung (no exit within 60 s)" || echo "run $i of $runs failed (exit $rc)"
    tail -20 /tmp/apv-no-hang.$$.log
    rm -f /tmp/apv-no-hang.$$.log
    exit 1
  fi
  echo "run $i: $(( ($(date +%s%N) - start) / 1000000 )) ms"
done
rm -f /tmp/apv-no-hang.$$.log
echo "$runs runs, none hung"
