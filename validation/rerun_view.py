#!/usr/bin/env python3
"""Turn a multicontact MCAP log into a Rerun recording (.rrd).

Draws, on a `motion_time` timeline: the surfaces; the planned robot (blue) and the
simulated robot (orange) over each other; stance targets; contact points with planned
and simulated force arrows (1 m per robot weight) and the friction-cone edges; and time
series of joint torques, drift, slip and friction margins.

    python3 validation/rerun_view.py out/walk.mcap            # writes out/walk.rrd
    python3 validation/rerun_view.py out/walk.mcap -o view.rrd
    rerun out/walk.rrd                                        # open it

Exit codes: 0 written; 2 the input is not a multicontact MCAP log (or cannot be read).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import defaultdict
from pathlib import Path

MAGIC = b"\x89MCAP0\r\n"
PLAN_RGB = (60, 110, 255)
SIM_RGB = (255, 140, 30)


class InputError(Exception):
    """A bad input file: reported on one line, exit code 2."""


def _json_decoder_factory():
    from mcap.decoder import DecoderFactory

    class JsonDecoderFactory(DecoderFactory):
        def decoder_for(self, message_encoding, schema):
            if message_encoding == "json":
                return lambda data: json.loads(data)
            return None

    return JsonDecoderFactory()


def read_log(path: Path) -> dict[str, list[tuple[int, dict]]]:
    """Every message of the log by topic, as (log_time ns, decoded JSON)."""
    from mcap.reader import make_reader

    try:
        head = path.read_bytes()[:8]
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e}") from e
    if head != MAGIC:
        raise InputError(f"{path}: not an MCAP file (no MCAP magic at its start)")
    topics: dict[str, list[tuple[int, dict]]] = defaultdict(list)
    try:
        with path.open("rb") as f:
            reader = make_reader(f, decoder_factories=[_json_decoder_factory()])
            for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
                topics[channel.topic].append((message.log_time, decoded))
    except Exception as e:  # the mcap package raises several kinds on damaged files
        raise InputError(f"{path}: unreadable MCAP ({type(e).__name__}: {e})") from e
    if "/robot" not in topics:
        raise InputError(f"{path}: an MCAP file, but not a multicontact log (no /robot topic)")
    return topics


def shape_outline(shape: dict) -> list[tuple[float, float]] | None:
    """A link shape as a polyline in the link frame (capsule: its axis; box: a loop)."""
    if "capsule" in shape:
        c = shape["capsule"]
        return [tuple(c["from"]), tuple(c["to"])]
    if "box" in shape:
        b = shape["box"]
        (cx, cy), (w, h), a = b["center"], b["size"], b.get("angle", 0.0)
        s, co = math.sin(a), math.cos(a)
        pts = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2), (-w / 2, -h / 2)]
        return [(cx + co * x - s * y, cy + s * x + co * y) for x, y in pts]
    return None


def robot_strips(robot: dict, poses: list[list[float]]) -> list[list[tuple[float, float]]]:
    strips = []
    for link, pose in zip(robot["links"], poses):
        outline = shape_outline(link.get("shape") or {})
        if outline is None:
            continue
        x, y, th = pose
        s, c = math.sin(th), math.cos(th)
        strips.append([(x + c * px - s * py, y + s * px + c * py) for px, py in outline])
    return strips


def phase_at(robot: dict, t: float) -> dict:
    phases = robot["phases"]
    for ph in reversed(phases):
        if ph["start"] <= t:
            return ph
    return phases[0]


def convert(log: Path, out: Path) -> dict[str, int]:
    """Writes the recording; returns the rows logged per entity."""
    import numpy as np
    import rerun as rr

    topics = read_log(log)
    robot = topics["/robot"][0][1]
    weight = max(1.0, sum(l["mass"] for l in robot["links"]) * robot["gravity"])
    mu = robot["friction"]
    rows: dict[str, int] = {}

    rec = rr.RecordingStream("multicontact")
    rec.save(str(out))

    def columns(entity: str, times_ns: list[int], cols) -> None:
        if not times_ns:
            return
        rec.send_columns(
            entity,
            indexes=[rr.TimeColumn("motion_time", duration=np.asarray(times_ns, dtype=np.float64) * 1e-9)],
            columns=cols,
        )
        rows[entity] = rows.get(entity, 0) + len(times_ns)

    rec.log(
        "world/surfaces",
        rr.LineStrips2D([[s["from"], s["to"]] for s in robot["surfaces"]], colors=[(120, 120, 120)], radii=0.01),
        static=True,
    )
    for ph in robot["phases"]:
        rec.set_time("motion_time", duration=ph["start"])
        targets = list(ph["stances"].items())
        rec.log(
            "world/stance_targets",
            rr.Points2D([p[:2] for _, p in targets], labels=[b for b, _ in targets], radii=0.015,
                        colors=[(40, 180, 40)]),
        )

    # The robots, planned and simulated: one row of line strips per sample.
    for name, topic, rgb in (("plan", "/plan/links", PLAN_RGB), ("sim", "/sim/links", SIM_RGB)):
        msgs = topics.get(topic, [])
        strips, lengths = [], []
        for _, m in msgs:
            s = robot_strips(robot, m["poses"])
            strips.extend(s)
            lengths.append(len(s))
        if msgs:
            cols = rr.LineStrips2D.columns(strips=strips, colors=[rgb] * len(strips), radii=[0.012] * len(strips))
            columns(f"world/{name}/robot", [t for t, _ in msgs], cols.partition(lengths))

    # Contact points, force arrows and (planned) friction-cone edges.
    for name, topic, rgb in (("plan", "/plan/contacts", PLAN_RGB), ("sim", "/sim/contacts", SIM_RGB)):
        msgs = topics.get(topic, [])
        origins, vectors, lengths, cones, cone_lengths = [], [], [], [], []
        for t, m in msgs:
            pts = m["points"]
            origins.extend(p["position"] for p in pts)
            vectors.extend([p["force"][0] / weight, p["force"][1] / weight] for p in pts)
            lengths.append(len(pts))
            if name == "plan":
                ph = phase_at(robot, t * 1e-9)
                edges = []
                for p in pts:
                    th = ph["stances"].get(p["body"], [0, 0, 0])[2]
                    nx, ny = -math.sin(th), math.cos(th)
                    half = math.atan(mu)
                    for a in (-half, half):
                        ex, ey = nx * math.cos(a) - ny * math.sin(a), nx * math.sin(a) + ny * math.cos(a)
                        x, y = p["position"]
                        edges.append([(x, y), (x + 0.15 * ex, y + 0.15 * ey)])
                cones.extend(edges)
                cone_lengths.append(len(edges))
        if msgs:
            times = [t for t, _ in msgs]
            cols = rr.Arrows2D.columns(origins=origins, vectors=vectors, colors=[rgb] * len(origins))
            columns(f"world/{name}/forces", times, cols.partition(lengths))
            if name == "plan":
                cone_cols = rr.LineStrips2D.columns(strips=cones, colors=[(90, 200, 90)] * len(cones))
                columns("world/plan/friction_cones", times, cone_cols.partition(cone_lengths))

    # Time series.
    joints = [j["name"] for j in robot["joints"]]
    for name, topic in (("plan", "/plan/torques"), ("sim", "/sim/torques")):
        msgs = topics.get(topic, [])
        if not msgs:
            continue
        times = [t for t, _ in msgs]
        tau = np.asarray([m["tau"] for _, m in msgs], dtype=np.float64)
        for j, joint in enumerate(joints):
            columns(f"plots/torque/{joint}/{name}", times, rr.Scalars.columns(scalars=tau[:, j]))
    drift = topics.get("/validation/drift", [])
    if drift:
        times = [t for t, _ in drift]
        for key in ("base_position", "base_angle", "joint"):
            columns(f"plots/drift/{key}", times, rr.Scalars.columns(scalars=[m[key] for _, m in drift]))
    per_body: dict[tuple[str, str], tuple[list[int], list[float]]] = defaultdict(lambda: ([], []))
    for t, m in topics.get("/validation/contacts", []):
        for b in m["bodies"]:
            for key in ("slip", "separation", "simulated_margin", "planned_margin"):
                ts, vs = per_body[(b["body"], key)]
                ts.append(t)
                vs.append(b[key])
    for (body, key), (ts, vs) in sorted(per_body.items()):
        group = "margin" if key.endswith("margin") else key
        columns(f"plots/{group}/{body}/{key}", ts, rr.Scalars.columns(scalars=vs))
    iters = topics.get("/solver/iterations", [])
    for key in ("cost", "violation"):
        if iters:
            rec.send_columns(
                f"solver/{key}",
                indexes=[rr.TimeColumn("iteration", sequence=[m["iteration"] for _, m in iters])],
                columns=rr.Scalars.columns(scalars=[m[key] for _, m in iters]),
            )
            rows[f"solver/{key}"] = len(iters)
    rec.flush()
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="rerun_view.py",
        description=__doc__.split("\n\n")[0],
        epilog="Entities: world/surfaces, world/stance_targets, world/{plan,sim}/robot, "
        "world/{plan,sim}/forces, world/plan/friction_cones, plots/torque/JOINT/{plan,sim}, "
        "plots/drift/{base_position,base_angle,joint}, plots/{slip,separation,margin}/BODY/..., "
        "solver/{cost,violation} (on the 'iteration' timeline). Exit 2 on an input that is not "
        "a multicontact MCAP log.",
    )
    parser.add_argument("log", type=Path, metavar="LOG.mcap", help="a log written by plan, simulate or validate")
    parser.add_argument("-o", "--output", type=Path, metavar="OUT.rrd", help="recording to write (default: LOG with .rrd)")
    args = parser.parse_args(argv)
    out = args.output or args.log.with_suffix(".rrd")
    start = time.perf_counter()
    try:
        rows = convert(args.log, out)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{out}: {sum(rows.values())} rows in {len(rows)} entities ({time.perf_counter() - start:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
