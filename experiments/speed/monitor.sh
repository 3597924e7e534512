#!/usr/bin/env bash
# Beside a long measurement (sweeps.sh): once a minute, the share of the machine's CPU time
# that was user, system, stolen and idle; every 5 s, the CPU seconds so far of each running
# `sweep --seeds 32` (the last line of a run is its total within 5 s). Idle time while a
# sweep runs is its threads waiting: a cycle ends for the whole engine only when its slowest
# group's learners have all finished it.
#
#   bash experiments/speed/monitor.sh > runs/speed/monitor.log &
set -euo pipefail
tck=$(getconf CLK_TCK)
read -r -a prev < /proc/stat
tick=0
while sleep 5; do
  for p in $(pgrep -f " sweep --seeds 32" || true); do
    [ "$(cat "/proc/$p/comm" 2>/dev/null)" = time ] && continue
    read -r -a f < "/proc/$p/stat" 2>/dev/null || continue
    out=$(tr '\0' ' ' < "/proc/$p/cmdline" | sed -E 's/.*--out ([^ ]+).*/\1/')
    echo "$(date -u +%T) run $out user_s=$((f[13] / tck)) sys_s=$((f[14] / tck))"
  done
  tick=$((tick + 1))
  if [ $((tick % 12)) -eq 0 ]; then
    read -r -a cur < /proc/stat
    tot=0; for i in 1 2 3 4 5 6 7 8; do tot=$((tot + cur[i] - prev[i])); done
    pct() { echo $(( (cur[$1] - prev[$1]) * 100 / tot )); }
    echo "$(date -u +%T) cpu user=$(pct 1)% sys=$(pct 3)% steal=$(pct 8)% idle=$(pct 4)%"
    prev=("${cur[@]}")
  fi
done
