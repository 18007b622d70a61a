#!/usr/bin/env bash
# Stops the daemons start.sh DIR started, by their pid files (nothing else).
dir=${1:?usage: stop.sh DIR}
for d in slurmd slurmctld munged; do
  f="$dir/$d.pid"
  [ -s "$f" ] || continue
  pid=$(cat "$f")
  kill "$pid" 2>/dev/null || continue
  for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -9 "$pid" 2>/dev/null || true
done
exit 0
