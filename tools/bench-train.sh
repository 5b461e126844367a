#!/usr/bin/env bash
# What pitwall-train needs from the machine: one PPO minibatch update of the
# real networks (3 x 256 actor on 624 inputs + attention critic, 512 samples)
# timed with OpenBLAS or Debian's reference BLAS under libtorch, glibc's
# malloc thresholds tuned (the trainer's default) or stock, and 1 or 2
# libtorch threads. Figures go to docs/performance.md.
#   tools/bench-train.sh [BUILD_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:-$ROOT/build}/bin/pitwall-train"
REF_BLAS=/usr/lib/x86_64-linux-gnu/blas   # libblas3 (reference), if installed
N=40
run() {
  local label="$1"; shift
  printf '%-44s ' "$label"
  "$@" | sed 's/^update ([^)]*)[,:]* *//'
}
echo "== $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), libblas.so.3 -> $(readlink -f /etc/alternatives/libblas.so.3-x86_64-linux-gnu)"
run "OpenBLAS, malloc tuned, 1 thread"  "$BIN" --bench-update $N
run "OpenBLAS, malloc stock, 1 thread"  "$BIN" --bench-update $N --stock-malloc
run "OpenBLAS, malloc tuned, 2 threads" "$BIN" --bench-update $N --bench-threads 2
if [ -e "$REF_BLAS/libblas.so.3" ]; then
  run "reference BLAS, malloc tuned, 1 thread" env LD_LIBRARY_PATH="$REF_BLAS" "$BIN" --bench-update $N
  run "reference BLAS, malloc stock, 1 thread" env LD_LIBRARY_PATH="$REF_BLAS" "$BIN" --bench-update $N --stock-malloc
fi
