teams { name: "a" controller: "lane-follower" }
teams { name: "b" controller: "mcts-pursuit" params { key: "iterations" value: "50" } }
teams { name: "c" controller: "outside" external: true }
tracks { track: "oval.track" }
tracks { track: "complex.track" name: "complex" laps: 2 }
base_seed: 9
workers: 1
batch: 4
timing { control_timeout_s: 2 }
rules { s0: 1 s1: 2 }
