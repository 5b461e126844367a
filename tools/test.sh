#!/usr/bin/env bash
# Install what is missing, build everything and run every test through ctest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The trainer (tools/train/) and its tests need libtorch; OpenBLAS makes its
# updates several times faster than the reference BLAS (docs/performance.md).
# Racing needs neither.
EXTRA_PACKAGES="libtorch-dev libopenblas-dev ${EXTRA_PACKAGES:-}"
source "$ROOT/tools/setup.sh"
build
cd "$BUILD_DIR"
ctest --output-on-failure -j "${CTEST_JOBS:-2}" "$@"
