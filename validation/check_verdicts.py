#!/usr/bin/env python3
"""Check `multicontact validate --json` results against the known failures.

    python3 validation/check_verdicts.py RESULT.json [RESULT.json...] \
        --known validation/known_failures.toml

For every scenario in the results, what `validate` reports as failed must be exactly
the scenario's `failed` list in the known-failures file (a scenario not listed there
must pass), and every listed scenario must be in the results. Prints one line per
scenario.

Exit codes: 0 every scenario as expected; 1 one is not (a new failure, or a listed one
that now passes); 2 bad input (unreadable or malformed files).
"""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
from pathlib import Path


class BadInput(Exception):
    pass


def load_known(path: Path) -> dict[str, list[str]]:
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise BadInput(f"{path}: {e}") from e
    known: dict[str, list[str]] = {}
    for name, table in data.items():
        if not isinstance(table, dict) or set(table) != {"failed"}:
            raise BadInput(f"{path}: {name}: needs exactly one key, `failed`")
        failed = table["failed"]
        if not isinstance(failed, list) or not all(isinstance(f, str) for f in failed):
            raise BadInput(f"{path}: {name}.failed: must be a list of strings")
        known[name] = failed
    return known


def load_results(path: Path) -> list[dict]:
    try:
        data = json.loads(path.read_text())
        scenarios = data["scenarios"]
        for s in scenarios:
            if not isinstance(s["scenario"], str) or not isinstance(s["failed"], list):
                raise TypeError("scenario or failed of the wrong type")
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise BadInput(f"{path}: not a `multicontact validate --json` result ({e})") from e
    return scenarios


def compare(results: list[dict], known: dict[str, list[str]]) -> list[tuple[str, bool, str]]:
    """(scenario, as expected, description) per scenario in `results`."""
    rows = []
    for s in results:
        name, failed = s["scenario"], s["failed"]
        expected = known.get(name, [])
        new = [f for f in failed if f not in expected]
        fixed = [f for f in expected if f not in failed]
        if not new and not fixed:
            what = "passes" if not failed else f"fails as known ({', '.join(failed)})"
            rows.append((name, True, what))
        else:
            parts = []
            if new:
                parts.append(f"newly failing: {', '.join(new)}")
            if fixed:
                parts.append(f"listed as failing but passing now: {', '.join(fixed)}")
            rows.append((name, False, "; ".join(parts)))
    # A listed scenario missing from the results (not run, or a run cut short) must not
    # pass silently.
    seen = {s["scenario"] for s in results}
    for name in known:
        if name not in seen:
            rows.append((name, False, "listed in the known failures but not in the results"))
    return rows


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", type=Path, help="validate --json files")
    ap.add_argument("--known", type=Path, required=True, help="known-failures TOML")
    args = ap.parse_args(argv)
    try:
        known = load_known(args.known)
        results = [s for r in args.results for s in load_results(r)]
    except BadInput as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    ok = True
    for name, good, what in compare(results, known):
        print(f"{name}: {'as expected' if good else 'UNEXPECTED'}: {what}")
        ok &= good
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
