#!/usr/bin/env bash
# Control-loop latency (Results.control_latency: a state published by the
# server to that state's control received by the server, every control of
# the 4 agents) of the 2v2 lockstep race on the complex track: on loopback
# and across network namespaces (tools/netns.sh, multicast), open, signed
# and encrypted (tools/keys/pitwall-keys). As root.
#   tools/netns-latency.sh [BIN_DIR] [ROUNDS]
# Prints one line per condition and round: p50, p99 (us), server wall time (s).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:-$ROOT/build/bin}"
ROUNDS="${2:-3}"
PREFIX=pwkl
OUT="$(mktemp -d)"
trap '"$ROOT/tools/netns.sh" down "$PREFIX" > /dev/null; rm -rf "$OUT"' EXIT
"$ROOT/tools/netns.sh" up 4 "$PREFIX" > /dev/null
for protect in sign encrypt; do
  "$BIN/pitwall-keys" create "$OUT/ks-$protect" --karts 1-4 --protect "$protect" > /dev/null
done
config() {  # NAME KEYSTORE
  sed -e "s|\"../tracks/|\"$ROOT/tracks/|" -e "s|transport { domain: 11 }|transport { domain: 11${2:+ keystore: \"$2\"} }|" \
    "$ROOT/configs/race-2v2-complex.race" > "$OUT/$1.race"
  echo "$OUT/$1.race"
}
field() { grep -oE "\"$1\": *[0-9.]+" "$2" | head -1 | sed 's/.*: *//'; }
printf '%-28s %5s %10s %10s %8s\n' condition round p50_us p99_us wall_s
for round in $(seq 1 "$ROUNDS"); do
  for cond in loopback-open netns-open loopback-sign netns-sign loopback-encrypt netns-encrypt; do
    where="${cond%%-*}" protect="${cond#*-}"
    ks=""
    [ "$protect" = open ] || ks="$OUT/ks-$protect"
    c="$(config "$cond" "$ks")"
    netns=()
    [ "$where" = netns ] && netns=(--netns "$PREFIX")
    "$BIN/pitwall-race" --config "$c" --out "$OUT/$cond" --log-level warn "${netns[@]}" > "$OUT/$cond.log" 2>&1 \
      || { echo "$cond: race failed" >&2; tail -5 "$OUT/$cond.log" >&2; exit 1; }
    r="$OUT/$cond/results.json"
    printf '%-28s %5s %10.0f %10.0f %8.2f\n' "$cond" "$round" "$(field p50_us "$r")" "$(field p99_us "$r")" \
      "$(field wall_time "$r")"
  done
done
