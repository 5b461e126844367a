#!/usr/bin/env bash
# clang-tidy with the committed .clang-tidy over every project source in the
# build's compile_commands.json (generated protobuf code is in the build
# folder and left out). Prints the findings; exits non-zero on any.
#   tools/tidy.sh [BUILD_DIR] [FILE_REGEX]
#   JOBS  parallel clang-tidy processes (default: nproc)
# Left out as well: the sources that include libtorch, directly or through a
# project header (tools/train/poca/, tools/train/main.cpp, tests/unit/poca/).
# clang-tidy 14 cannot parse libtorch's headers (every such file reports
# clang-diagnostic-error before any check runs; clang-tidy 19 too); the list is found from the
# includes on each run and printed, so a new such file is left out and said.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
REGEX="${2:-$ROOT/(agents|common|server|tools|tests)/.*\.cpp$}"
JOBS="${JOBS:-$(nproc)}"
[ -f "$BUILD/compile_commands.json" ] || { echo "tidy: no $BUILD/compile_commands.json (configure first)" >&2; exit 2; }

# The project files that include libtorch: those with #include <torch/...>,
# then, until nothing is added, those that include one of them.
torch_files() {
  local dirs=(agents common server tools tests) found added f
  found="$(cd "$ROOT" && grep -rlE '^#include <torch/' --include='*.h' --include='*.cpp' "${dirs[@]}" | sort -u)"
  while :; do
    added=""
    for f in $(grep '\.h$' <<< "$found" || true); do
      added+="$(cd "$ROOT" && grep -rlF "#include \"$f\"" --include='*.h' --include='*.cpp' "${dirs[@]}" || true)"$'\n'
    done
    local next
    next="$(printf '%s\n%s\n' "$found" "$added" | grep -v '^$' | sort -u)"
    [ "$next" = "$found" ] && break
    found="$next"
  done
  echo "$found"
}

# The sources to check: those of compile_commands.json matching REGEX, less
# the libtorch ones; each passed to run-clang-tidy as an exact-path regex.
mapfile -t torch < <(torch_files | grep '\.cpp$' || true)
mapfile -t sources < <(python3 - "$BUILD/compile_commands.json" "$REGEX" "$ROOT" "${torch[@]}" << 'EOF'
import json, os, re, sys
db, regex, root, torch = sys.argv[1], re.compile(sys.argv[2]), sys.argv[3], set(sys.argv[4:])
files = sorted({os.path.normpath(os.path.join(e["directory"], e["file"])) for e in json.load(open(db))})
for f in files:
    if regex.search(f) and os.path.relpath(f, root) not in torch:
        print("^" + re.escape(f) + "$")
EOF
)
[ ${#torch[@]} -eq 0 ] || echo "tidy: left out (they include libtorch): ${torch[*]}"
[ ${#sources[@]} -gt 0 ] || { echo "tidy: no source matches $REGEX" >&2; exit 2; }
LOG="$(mktemp)"
trap 'rm -f "$LOG"' EXIT
status=0
run-clang-tidy -p "$BUILD" -quiet -j "$JOBS" "${sources[@]}" > "$LOG" 2>&1 || status=$?
# Keep the findings, drop the progress lines and the per-file command lines.
grep -E "(warning|error):" "$LOG" | sort -u || true
if [ "$status" -ne 0 ]; then
  echo "tidy: findings (or clang-tidy failed) in ${#sources[@]} files" >&2
  exit 1
fi
echo "tidy: clean (${#sources[@]} files)"
