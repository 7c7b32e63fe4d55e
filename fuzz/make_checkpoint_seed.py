#!/usr/bin/env python3
"""Shrink a real checkpoint into a small fuzzing seed: the network becomes 1 encoder unit and 1
hidden unit (so the parameter sections hold 43 floats instead of 333k), everything else (the
configuration, the scenario, the simulator sections) stays as the trainer wrote it.
    fuzz/make_checkpoint_seed.py RUN/ckpt_last.bin OUT.bin"""
import json
import struct
import sys
import zlib

src, dst = sys.argv[1], sys.argv[2]
data = open(src, "rb").read()
assert data[:8] == b"ALCKPT\r\n"
version, _crc, length = struct.unpack_from("<IIQ", data, 8)
pos, sections = 24, []
while pos < len(data):
    tag, n = struct.unpack_from("<IQ", data, pos)
    sections.append([tag, data[pos + 12:pos + 12 + n]])
    pos += 12 + n
tags = {struct.unpack("<I", t.encode())[0]: t for t in ("CONF", "PARM", "LIVE", "ADAM", "ENVS")}
conf = json.loads(next(b for t, b in sections if tags[t] == "CONF"))
s = conf["shape"]
s["enc"], s["hidden"] = 1, 1
count = (s["enc"] * s["nb"] + s["enc"] + s["hidden"] * (s["own"] + s["enc"]) + s["hidden"] +
         s["hidden"] * s["hidden"] + s["hidden"] + s["actions"] * s["hidden"] + s["hidden"] + s["actions"] + 1)
floats = struct.pack(f"<{count}f", *[0.01 * (k % 7) for k in range(count)])
payload = b""
for tag, body in sections:
    name = tags[tag]
    if name == "CONF":
        body = json.dumps(conf, separators=(",", ":")).encode()
    elif name in ("PARM", "LIVE"):
        body = floats
    elif name == "ADAM":
        body = body[:8] + floats + floats
    payload += struct.pack("<IQ", tag, len(body)) + body
out = b"ALCKPT\r\n" + struct.pack("<IIQ", version, zlib.crc32(payload), len(payload)) + payload
open(dst, "wb").write(out)
