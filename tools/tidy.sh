#!/usr/bin/env bash
# clang-tidy with the committed .clang-tidy over every project source in the
# build's compile_commands.json (generated protobuf code is in the build
# folder and left out). Prints the findings; exits non-zero on any.
#   tools/tidy.sh [BUILD_DIR] [FILE_REGEX]
#   JOBS  parallel clang-tidy processes (default: nproc)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
REGEX="${2:-$ROOT/(agents|common|server|tools|tests)/.*\.cpp$}"
JOBS="${JOBS:-$(nproc)}"
[ -f "$BUILD/compile_commands.json" ] || { echo "tidy: no $BUILD/compile_commands.json (configure first)" >&2; exit 2; }
LOG="$(mktemp)"
trap 'rm -f "$LOG"' EXIT
status=0
run-clang-tidy -p "$BUILD" -quiet -j "$JOBS" "$REGEX" > "$LOG" 2>&1 || status=$?
# Keep the findings, drop the progress lines and the per-file command lines.
grep -E "(warning|error):" "$LOG" | sort -u || true
if [ "$status" -ne 0 ]; then
  echo "tidy: findings (or clang-tidy failed); full log above" >&2
  exit 1
fi
echo "tidy: clean"
