name: "fuzz seed"
teams { name: "blue" controller: "lane-follower" karts: 1 }
teams { name: "red" controller: "lane-follower" karts: 1 params { key: "lane" value: "0" } }
tracks { track: "oval.track" laps: 1 time_limit_s: 30 }
races_per_pairing: 2
mode: MODE_LOCKSTEP
