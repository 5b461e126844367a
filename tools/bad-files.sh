#!/usr/bin/env bash
# Hands each hostile file of issue 17 to the program that reads it and
# measures the refusal: wall time and peak memory (/usr/bin/time), the error
# must name the field. Race configs and tracks go to `pitwall-server --config
# F --check` (what every server and agent does first: load the config, then the
# track), tournament specs to `pitwall-tournament --spec F --plan-only`. The
# largest files still accepted are measured too (not held to the limits: they
# are not refusals). Exits non-zero when a file is not refused as expected, or
# a refusal takes more than 1 s of wall time or 200 MB.
#   tools/bad-files.sh [BIN_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:-$ROOT/build/bin}"
MAX_S=1.0
MAX_MB=200
W="$(mktemp -d)"
trap 'rm -rf "$W"' EXIT
OVAL="$ROOT/tracks/oval.track"
KART='karts { id: 1 team: 1 controller: "lane-follower" }'
status=0

# repeat N TEXT: N lines of TEXT.
repeat() { for ((i = 0; i < $1; i++)); do echo "$2"; done; }

config() { printf 'track: "%s"\n%s\n%s\n' "$2" "$KART" "$3" > "$W/$1.race"; }
track() { { echo "name: \"$1\""; cat; } > "$W/$1.track"; config "$1" "$W/$1.track" ""; }
spec() {
  printf 'teams { name: "a" controller: "lane-follower" }\nteams { name: "b" controller: "lane-follower" }\n' > "$W/$1.tournament"
  printf 'tracks { track: "%s" }\n%s\n' "$OVAL" "$2" >> "$W/$1.tournament"
}

# run NAME EXPECT PROGRAM ARGS...: EXPECT is text the error must hold, or "ok".
run() {
  local name=$1 expect=$2
  shift 2
  local rc=0
  /usr/bin/time -f '%e %U %S %M' -o "$W/time" "$@" > "$W/out" 2>&1 || rc=$?
  read -r secs user sys kb < <(tail -n 1 "$W/time")
  local cpu
  cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')
  local mb=$((kb / 1024)) verdict=ok msg
  msg="$(grep -v '^Command exited' "$W/out" | tail -n 1 | sed -e 's/^\[[^]]*\] \[[^]]*\] \[[^]]*\] //' -e "s|$W/||g")"
  if [ "$expect" = ok ]; then
    verdict=accepted
    [ "$rc" -eq 0 ] || verdict="FAIL (refused)"
  elif [ "$rc" -eq 0 ]; then
    verdict="FAIL (accepted)"
  elif [[ "$msg" != *"$expect"* ]]; then
    verdict="FAIL (error does not name '$expect')"
  fi
  if [ "$expect" != ok ] && awk -v s="$secs" -v m="$mb" -v ms="$MAX_S" -v mm="$MAX_MB" 'BEGIN { exit !(s > ms || m > mm) }'; then
    verdict="FAIL (over ${MAX_S} s or ${MAX_MB} MB)"
  fi
  [[ "$verdict" = ok || "$verdict" = accepted ]] || status=1
  printf '| %s | %s | %s | %s | %s | %s |\n' "$name" "$secs" "$cpu" "$mb" "$verdict" "${msg:0:110}"
}
server() { run "$1" "$2" "$BIN/pitwall-server" --config "$W/$3.race" --check --log-level error; }
tournament() { run "$1" "$2" "$BIN/pitwall-tournament" --spec "$W/$3.tournament" --plan-only --out "$W/t-$3" --log-level warn; }

config mass "$OVAL" 'physics { mass: 1e308 }'
config planner "$OVAL" 'timing { planner_hz: 1e-300 }'
config laps "$OVAL" 'laps: 4294967295'
config points "$OVAL" 'rules { points: nan }'
config top "$OVAL" 'physics { top_speed: 1e308 }'
config friction "$OVAL" 'physics { wall_friction: -5 }'
config timeout "$OVAL" 'timing { control_timeout_s: inf }'
config zero /dev/zero ''
mkdir -p "$W/a-folder"
config folder "$W/a-folder" ''
track cp4e9 <<< 'segments { straight { length: 10 checkpoints: 4000000000 } }'
track cp1e8 <<< 'segments { straight { length: 10 checkpoints: 100000000 } }'
track spacing <<< "checkpoint_spacing: 1e-9
$(repeat 2 'segments { straight { length: 60 } } segments { arc { radius: 20 angle_deg: 180 } }')"
track sides10km <<< "$(repeat 4 'segments { straight { length: 10000 } } segments { arc { radius: 10 angle_deg: 90 } }')"
track long <<< "segments { straight { length: 2000 } }
$(repeat 4 'segments { arc { radius: 2000 angle_deg: 360 } }')"
track cpsum <<< "$(repeat 11 'segments { straight { length: 10 checkpoints: 1000 } }')"
# The notch through the bottom straight, its wall crossings on wall sample
# points (tests/unit/test_limits.cpp, kCrossingOnSamples).
track crossing <<< 'start_x: 10
segments { straight { length: 180 } } segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 180 } } segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 60 } } segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 240 } } segments { arc { radius: 10 angle_deg: -90 } }
segments { straight { length: 20 } } segments { arc { radius: 10 angle_deg: -90 } }
segments { straight { length: 240 } } segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 60 } } segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 180 } } segments { arc { radius: 10 angle_deg: 90 } }'
# Accepted extremes: a 12 km square (48 km, 96 k wall points a side), a
# 2000 m circle 100 m wide, the tightest 100 m wide circle (its inner wall a
# 1 cm circle of 629 points: one grid cell).
track square12km <<< "$(for side in 1 2 3 4; do repeat 6 'segments { straight { length: 2000 } }'; echo 'segments { arc { radius: 10 angle_deg: 90 } }'; done)"
track circle2km <<< 'width: 100 lane_offsets: [-10, 10] segments { arc { radius: 2000 angle_deg: 360 } }'
track tight <<< 'width: 100 lane_offsets: [-10, 10] segments { arc { radius: 50.01 angle_deg: 360 } }'
spec rpp 'races_per_pairing: 100000000'
spec nan_timeout 'race_timeout_s: nan'
spec ctl_timeout 'timing { control_timeout_s: inf }'
spec races "$(for t in c d e f; do echo "teams { name: \"$t\" controller: \"lane-follower\" }"; done) races_per_pairing: 10000"
spec dir_track "tracks { track: \"$W/a-folder\" name: \"folder\" }"
spec zero_track 'tracks { track: "/dev/zero" name: "zero" }'
spec most "$(for t in c d e f g h i j k l m n; do echo "teams { name: \"$t\" controller: \"lane-follower\" }"; done)
$(for i in 1 2 3 4 5 6 7 8 9 10 11 12 13; do echo "tracks { track: \"$OVAL\" name: \"oval$i\" }"; done) races_per_pairing: 78"

echo "| file | wall s | cpu s | peak MB | verdict | message |"
echo "|---|---|---|---|---|---|"
server 'physics { mass: 1e308 }' 'physics.mass' mass
server 'timing { planner_hz: 1e-300 }' 'timing.planner_hz' planner
server 'laps: 4294967295' 'laps:' laps
server 'rules { points: nan }' 'rules.points[0]: nan' points
server 'physics { top_speed: 1e308 }' 'physics.top_speed' top
server 'physics { wall_friction: -5 }' 'physics.wall_friction' friction
server 'timing { control_timeout_s: inf }' 'timing.control_timeout_s' timeout
server 'track: "/dev/zero"' 'track: /dev/zero: not a regular file' zero
server 'a folder as track' 'is a directory' folder
server 'straight { checkpoints: 4000000000 }' 'segments[0].straight.checkpoints' cp4e9
server 'straight { checkpoints: 100000000 }' 'segments[0].straight.checkpoints' cp1e8
server 'checkpoint_spacing: 1e-9' 'checkpoint_spacing' spacing
server "track with 10 km sides ($(wc -c < "$W/sides10km.track") bytes)" 'segments[0].straight.length' sides10km
server 'track 52 km long (each segment in range)' 'segments: the centre line is' long
server 'track of 11,000 checkpoints' 'checkpoints in all' cpsum
server 'crossings on wall sample points' 'crosses' crossing
server 'accepted: 12 km square, 48 km' ok square12km
server 'accepted: 2 km circle, 100 m wide' ok circle2km
server 'accepted: circle of radius 50.01, 100 m wide' ok tight
tournament 'races_per_pairing: 100000000' 'races_per_pairing' rpp
tournament 'race_timeout_s: nan' 'race_timeout_s: nan' nan_timeout
tournament 'timing { control_timeout_s: inf }' 'timing.control_timeout_s' ctl_timeout
tournament '6 teams x 10000 races (150,000 races)' 'races_per_pairing: 10000 races per pairing' races
tournament 'a folder as a track' 'is a directory' dir_track
tournament 'track "/dev/zero"' 'not a regular file' zero_track
tournament 'accepted: 14 teams x 14 tracks x 78 (99,372 races)' ok most
exit "$status"
