"""The known-failures check of `.ci/run`: exact lists, both directions, bad input exits 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CHECK = REPO / "validation" / "check_verdicts.py"


def run(tmp_path: Path, failed: list[str], known: str) -> subprocess.CompletedProcess:
    result = tmp_path / "result.json"
    result.write_text(json.dumps({"verdict": "fail" if failed else "pass",
                                  "scenarios": [{"scenario": "walk", "failed": failed}]}))
    known_file = tmp_path / "known.toml"
    known_file.write_text(known)
    return subprocess.run([sys.executable, str(CHECK), str(result), "--known", str(known_file)],
                          capture_output=True, text=True)


KNOWN = '[walk]\nfailed = ["segment_joint_drift"]\n'


def test_exactly_the_known_failures_pass(tmp_path: Path):
    r = run(tmp_path, ["segment_joint_drift"], KNOWN)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "walk: as expected: fails as known (segment_joint_drift)" in r.stdout


def test_a_new_failure_fails(tmp_path: Path):
    r = run(tmp_path, ["segment_joint_drift", "slip"], KNOWN)
    assert r.returncode == 1
    assert "newly failing: slip" in r.stdout


def test_a_known_failure_that_passes_now_fails(tmp_path: Path):
    r = run(tmp_path, [], KNOWN)
    assert r.returncode == 1
    assert "listed as failing but passing now: segment_joint_drift" in r.stdout


def test_an_unlisted_scenario_must_pass(tmp_path: Path):
    r = run(tmp_path, ["plan (iteration_limit)"], "")
    assert r.returncode == 1
    assert "newly failing: plan (iteration_limit)" in r.stdout


def test_the_committed_file_parses():
    sys.path.insert(0, str(REPO / "validation"))
    import check_verdicts

    known = check_verdicts.load_known(REPO / "validation" / "known_failures.toml")
    # Walk passes since session 29 and cartwheel since session 31: CI requires them to,
    # so nothing may be listed for either.
    assert "walk" not in known
    assert "cartwheel" not in known


def test_bad_inputs_exit_2(tmp_path: Path):
    r = run(tmp_path, [], '[walk]\nfailed = "segment_joint_drift"\n')
    assert r.returncode == 2
    assert "walk.failed: must be a list of strings" in r.stderr
    r = run(tmp_path, [], "[walk\n")
    assert r.returncode == 2
    not_json = tmp_path / "x.json"
    not_json.write_text("{")
    r = subprocess.run([sys.executable, str(CHECK), str(not_json), "--known",
                        str(REPO / "validation" / "known_failures.toml")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "not a `multicontact validate --json` result" in r.stderr


def test_a_listed_scenario_missing_from_the_results_fails(tmp_path: Path):
    r = run(tmp_path, ["segment_joint_drift"], KNOWN + '[climb]\nfailed = ["plan (iteration_limit)"]\n')
    assert r.returncode == 1
    assert "climb: UNEXPECTED: listed in the known failures but not in the results" in r.stdout
