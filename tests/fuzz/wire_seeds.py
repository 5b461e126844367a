#!/usr/bin/env python3
"""Writes the seed corpora of the wire fuzz targets (tests/fuzz/targets.h):
server_wire from hand-encoded Control, Announce and Plan messages of the
fuzz race's karts (1 and 7), agent_wire from the WorldState records of a
replay (the replay seed of corpus/replay/).
  tests/fuzz/wire_seeds.py REPLAY"""
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def varint(v):
    out = b""
    while True:
        b = v & 0x7F
        v >>= 7
        out += bytes([b | (0x80 if v else 0)])
        if not v:
            return out


def field(num, wire, payload):
    key = varint(num << 3 | wire)
    if wire == 0:
        return key + varint(payload)
    if wire == 1:
        return key + struct.pack("<d", payload)
    return key + varint(len(payload)) + payload


def control(kart, tick, throttle, steer):
    return field(1, 0, kart) + field(2, 0, tick) + field(3, 1, throttle) + field(4, 1, steer)


def announce(kart, team):
    return field(1, 0, kart) + field(2, 0, team) + field(3, 2, b"lane-follower") + field(4, 2, b"host")


def plan(kart, tick, effective):
    wp = field(1, 0, 2) + field(2, 0, 2) + field(3, 0, 1) + field(4, 1, 12.5) + field(5, 1, 3.0) + field(6, 1, 4.0)
    return field(1, 0, kart) + field(2, 0, tick) + field(3, 0, effective) + field(4, 2, wp) + field(6, 2, b"mcts")


def sample(topic, key, payload=b""):
    return struct.pack("<BIH", topic, key, len(payload)) + payload


def write(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def server_seeds():
    race = sample(1, 1, announce(1, 1)) + sample(1, 7, announce(7, 2))
    for tick in range(0, 40, 10):
        race += sample(0, 1, control(1, tick, 1.0, 0.0)) + sample(0, 7, control(7, tick, 0.5, -0.25))
        race += sample(3, 0)
    write("server_wire", "race", race)
    write("server_wire", "plans", sample(2, 1, plan(1, 0, 100)) + sample(3, 0) + sample(2, 7, plan(7, 100, 200)) +
          sample(3, 0) * 3)
    write("server_wire", "refused", sample(0, 3, control(3, 0, 0.0, 0.0)) + sample(0, 1, control(7, 0, 0.0, 0.0)) +
          sample(0, 1, control(1, 0, 2.0, float("nan"))) + sample(0, 1, b"\xff\xff") + sample(3, 0) +
          sample(0, 1, control(1, 2**63 - 1, 0.0, 0.0)))


def records(path):
    data = open(path, "rb").read()
    pos = 0
    while pos < len(data):
        size, shift = 0, 0
        while True:
            b = data[pos]
            pos += 1
            size |= (b & 0x7F) << shift
            shift += 7
            if not b & 0x80:
                break
        yield data[pos:pos + size]
        pos += size


def agent_seeds(replay):
    states = []
    for rec in records(replay):
        if rec and rec[0] == (2 << 3 | 2):  # ReplayRecord.state
            p, size, shift = 1, 0, 0
            while True:
                b = rec[p]
                p += 1
                size |= (b & 0x7F) << shift
                shift += 7
                if not b & 0x80:
                    break
            states.append(rec[p:p + size])
    pick = states[:3] + states[len(states) // 2:len(states) // 2 + 3]
    for i in range(0, len(pick), 3):
        write("agent_wire", "states-%d" % i, b"".join(struct.pack("<H", len(s)) + s for s in pick[i:i + 3]))


server_seeds()
if len(sys.argv) > 1:
    agent_seeds(sys.argv[1])
