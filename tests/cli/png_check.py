"""Decode a PNG with the standard library and report whether the replay was drawn.

usage: png_check.py FILE   (exit 1 with a message when the picture looks blank)
"""
import struct
import sys
import zlib


def decode(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype in (2, 6), f"unsupported PNG {depth}/{ctype}"
            bpp = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * bpp
    prev = bytearray(stride)
    pixels = []
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        pixels.append(line)
        prev = line
    return w, h, bpp, pixels


def main():
    w, h, bpp, rows = decode(sys.argv[1])
    colours = {}
    for line in rows:
        for x in range(0, len(line), bpp):
            px = tuple(line[x:x + 3])
            colours[px] = colours.get(px, 0) + 1
    route = sum(n for c, n in colours.items() if abs(c[0] - 60) < 12 and abs(c[1] - 138) < 12 and abs(c[2] - 92) < 12)
    aircraft = sum(n for c, n in colours.items() if abs(c[0] - 184) < 10 and abs(c[1] - 196) < 10 and abs(c[2] - 188) < 10)
    background = colours.get((11, 26, 18), 0)
    print(f"{w}x{h}: {len(colours)} colours, route pixels {route}, aircraft pixels {aircraft}, background {background}")
    if len(colours) < 20 or route < 500 or aircraft < 20 or background < w * h // 4:
        print("blank or incomplete picture")
        sys.exit(1)


main()
