"""The Rerun viewer against a real log made by the binary: the recording's entities and
their row counts match the log's messages; bad inputs exit 2."""

from __future__ import annotations

import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
VIEW = REPO / "validation" / "rerun_view.py"
BIN = Path(os.environ.get("MULTICONTACT_BIN", REPO / "target" / "release" / "multicontact"))

sys.path.insert(0, str(REPO / "validation"))
import rerun_view  # noqa: E402


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    if not BIN.exists():
        pytest.fail(f"{BIN} not built: run `cargo build --release` first (or set MULTICONTACT_BIN)")
    out = tmp_path_factory.mktemp("log")
    subprocess.run(
        [str(BIN), "validate", str(REPO / "tests/fixtures/balance.toml"), "-o", str(out),
         "--thresholds", str(REPO / "validation/thresholds.toml"), "--quiet"],
        check=True,
    )
    return out / "balance.mcap"


def run_view(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(VIEW), *args], capture_output=True, text=True)


def test_recording_matches_the_log(log: Path, tmp_path: Path):
    import rerun.chunk

    rrd = tmp_path / "view.rrd"
    done = run_view(str(log), "-o", str(rrd))
    assert done.returncode == 0, done.stderr
    rows = Counter()
    for chunk in rerun.chunk.RrdReader(rrd).stream():
        rows[str(chunk.entity_path)] += chunk.num_rows
    topics = rerun_view.read_log(log)
    count = {t: len(m) for t, m in topics.items()}
    robot = topics["/robot"][0][1]
    expected = {
        "/world/plan/robot": count["/plan/links"],
        "/world/sim/robot": count["/sim/links"],
        "/world/plan/forces": count["/plan/contacts"],
        "/world/sim/forces": count["/sim/contacts"],
        "/world/plan/friction_cones": count["/plan/contacts"],
        "/plots/drift/base_position": count["/validation/drift"],
        "/plots/drift/base_angle": count["/validation/drift"],
        "/plots/drift/joint": count["/validation/drift"],
        "/solver/cost": count["/solver/iterations"],
        "/world/surfaces": 1,
        "/world/stance_targets": len(robot["phases"]),
    }
    for joint in robot["joints"]:
        expected[f"/plots/torque/{joint['name']}/plan"] = count["/plan/torques"]
        expected[f"/plots/torque/{joint['name']}/sim"] = count["/sim/torques"]
    stance_steps = Counter(b["body"] for _, m in topics["/validation/contacts"] for b in m["bodies"])
    for body, n in stance_steps.items():
        for key in ("slip", "separation"):
            expected[f"/plots/{key}/{body}/{key}"] = n
        expected[f"/plots/margin/{body}/simulated_margin"] = n
        expected[f"/plots/margin/{body}/planned_margin"] = n
    for entity, n in expected.items():
        assert rows.get(entity) == n, f"{entity}: {rows.get(entity)} rows, log has {n} messages"
    assert count["/plan/links"] > 100 and count["/sim/links"] > 100


def test_help_explains_itself():
    done = run_view("--help")
    assert done.returncode == 0
    assert "Rerun recording" in done.stdout and "motion_time" not in done.stderr
    assert "world/" in done.stdout and "Exit 2" in done.stdout


def test_not_an_mcap_file_exits_2(tmp_path: Path):
    bad = tmp_path / "x.mcap"
    bad.write_text("definitely not a log")
    done = run_view(str(bad))
    assert done.returncode == 2
    assert "not an MCAP file" in done.stderr and "x.mcap" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_truncated_log_exits_2(log: Path, tmp_path: Path):
    cut = tmp_path / "cut.mcap"
    data = log.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    done = run_view(str(cut), "-o", str(tmp_path / "cut.rrd"))
    assert done.returncode == 2, done.stdout + done.stderr
    assert "cut.mcap" in done.stderr
