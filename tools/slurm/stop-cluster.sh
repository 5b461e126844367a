#!/usr/bin/env bash
# Stops the cluster of tools/slurm/start-cluster.sh by its pid files
# (slurmd, slurmctld, munged), waiting for each to exit.
set -uo pipefail
D=${PITWALL_SLURM_DIR:-/tmp/pitwall-slurm}
stop() {
  local pidfile=$1 pid
  [ -f "$pidfile" ] || return 0
  pid=$(cat "$pidfile")
  if kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid"
    for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$pid" 2>/dev/null && kill -KILL "$pid"
  fi
  rm -f "$pidfile"
}
stop "$D/slurmd.pid"
stop "$D/slurmctld.pid"
stop "$D/munge/munged.pid"
echo "stop-cluster: stopped (state kept in $D)" >&2
