#!/usr/bin/env bash
# Runs a tournament on the Slurm cluster of $SLURM_CONF (or the system's):
#   tools/slurm/submit.sh SPEC OUT_DIR [more pitwall-tournament options]
# pitwall-tournament writes OUT_DIR/schedule.json, submits one array job
# (task i: pitwall-tournament --out OUT_DIR --run-task i), polls squeue until
# it ends and aggregates OUT_DIR/report.{md,csv,json} and the charts.
# OUT_DIR and the build must be on a filesystem every node sees.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 SPEC OUT_DIR [pitwall-tournament options]" >&2; exit 2; }
HERE=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${PITWALL_BIN:-$HERE/build/bin}
spec=$1 out=$2
shift 2
exec "$BIN/pitwall-tournament" --spec "$spec" --out "$out" --backend slurm "$@"
