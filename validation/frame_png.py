#!/usr/bin/env python3
"""Draw one frame of a multicontact log as a PNG: surfaces (grey), stance targets
(green), the planned robot (blue) and the simulated robot (orange) at motion time T,
with their contact forces (1 m per robot weight).

    python3 validation/frame_png.py out/balance.mcap --time 0.25 -o docs/frame.png

Needs only numpy and the mcap package (validation/requirements.txt). Exit 2 on an
input that is not a multicontact log.
"""

from __future__ import annotations

import argparse
import math
import struct
import sys
import zlib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rerun_view import InputError, phase_at, read_log, robot_strips  # noqa: E402


def write_png(path: Path, img: np.ndarray) -> None:
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    path.write_bytes(png)


class Canvas:
    def __init__(self, lo, hi, width=900):
        self.lo, self.scale = lo, width / (hi[0] - lo[0])
        self.h = int((hi[1] - lo[1]) * self.scale)
        self.w = width
        self.img = np.full((self.h, self.w, 3), 255, dtype=np.uint8)

    def px(self, p):
        return ((p[0] - self.lo[0]) * self.scale, self.h - (p[1] - self.lo[1]) * self.scale)

    def line(self, a, b, rgb, width=3.0):
        (x0, y0), (x1, y1) = self.px(a), self.px(b)
        # Clip (along the line) to a generous box so long surfaces cost no more than
        # the canvas.
        lo, hi = 0.0, 1.0
        for p0, p1, size in ((x0, x1, self.w), (y0, y1, self.h)):
            if p1 != p0:
                ta, tb = sorted(((-size - p0) / (p1 - p0), (2 * size - p0) / (p1 - p0)))
                lo, hi = max(lo, ta), min(hi, tb)
        if lo > hi:
            return
        x0, y0, x1, y1 = x0 + (x1 - x0) * lo, y0 + (y1 - y0) * lo, x0 + (x1 - x0) * hi, y0 + (y1 - y0) * hi
        n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
        r = max(1, int(width / 2))
        for i in range(n + 1):
            x = int(round(x0 + (x1 - x0) * i / n))
            y = int(round(y0 + (y1 - y0) * i / n))
            self.img[max(0, y - r) : max(0, y + r + 1), max(0, x - r) : max(0, x + r + 1)] = rgb

    def disc(self, p, rgb, r=5):
        x, y = (int(round(v)) for v in self.px(p))
        self.img[max(0, y - r) : max(0, y + r + 1), max(0, x - r) : max(0, x + r + 1)] = rgb


def nearest(msgs, t_ns):
    return min(msgs, key=lambda m: abs(m[0] - t_ns))[1] if msgs else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="frame_png.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("log", type=Path, metavar="LOG.mcap")
    ap.add_argument("--time", type=float, default=0.0, help="motion time (s) of the frame")
    ap.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.png")
    args = ap.parse_args(argv)
    try:
        topics = read_log(args.log)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    robot = topics["/robot"][0][1]
    t_ns = int(args.time * 1e9)
    plan = nearest(topics.get("/plan/links", []), t_ns)
    sim = nearest(topics.get("/sim/links", []), t_ns)
    pts = []
    for poses in (plan, sim):
        if poses:
            pts += [p for strip in robot_strips(robot, poses["poses"]) for p in strip]
    xs, ys = [p[0] for p in pts] or [0.0], [p[1] for p in pts] or [0.0]
    cx = (min(xs) + max(xs)) / 2
    span = max(max(ys) - min(ys), max(xs) - min(xs), 1.0) * 1.2
    canvas = Canvas((cx - 0.6 * span, min(ys) - 0.15 * span), (cx + 0.6 * span, max(ys) + 0.1 * span))
    for s in robot["surfaces"]:
        canvas.line(s["from"], s["to"], (140, 140, 140), 5)
    for body, target in phase_at(robot, args.time)["stances"].items():
        canvas.disc(target[:2], (40, 170, 40), 6)
    weight = max(1.0, sum(l["mass"] for l in robot["links"]) * robot["gravity"])
    # The replay first and thicker, the plan on top of it.
    for poses, contacts, rgb, width in ((sim, "/sim/contacts", (255, 140, 30), 8), (plan, "/plan/contacts", (60, 110, 255), 4)):
        if not poses:
            continue
        for strip in robot_strips(robot, poses["poses"]):
            for a, b in zip(strip, strip[1:]):
                canvas.line(a, b, rgb, width)
        c = nearest(topics.get(contacts, []), t_ns)
        for p in (c or {}).get("points", []):
            x, y = p["position"]
            fx, fy = p["force"][0] / weight, p["force"][1] / weight
            canvas.line((x, y), (x + fx, y + fy), rgb, 2)
    write_png(args.output, canvas.img)
    print(f"{args.output}: frame at t = {args.time:.3f} s ({canvas.w}x{canvas.h})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
