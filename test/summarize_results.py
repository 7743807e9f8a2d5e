#!/usr/bin/env python3
"""Sums the JUnit XML files that catkin's run_tests leaves behind, one line per suite, and a
closing 'N passed, N failed, N skipped' line. Exit 1 on any failure or error, or on zero tests."""

from __future__ import annotations

import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def suite_counts(path: Path) -> tuple[int, int, int]:
    """(tests, failed, skipped) of one result file; an unreadable file counts as one failure."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError:
        return 1, 1, 0
    suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
    tests = failed = skipped = 0
    for s in suites:
        tests += int(s.get("tests", 0))
        failed += int(s.get("failures", 0)) + int(s.get("errors", 0))
        skipped += int(s.get("skipped", s.get("disabled", 0)) or 0)
    return tests, failed, skipped


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("results", type=Path, help="catkin test_results folder")
    parser.add_argument("--seconds", type=int, default=None, help="wall time to report")
    args = parser.parse_args()
    files = sorted(args.results.rglob("*.xml")) if args.results.exists() else []
    total = failed = skipped = 0
    for f in files:
        t, fl, sk = suite_counts(f)
        total, failed, skipped = total + t, failed + fl, skipped + sk
        mark = "FAIL" if fl else "ok  "
        print(f"  {mark} {f.relative_to(args.results)}: {t} tests, {fl} failed, {sk} skipped")
    passed = total - failed - skipped
    took = f" in {args.seconds} s" if args.seconds is not None else ""
    print(f"make test: {len(files)} result files{took}")
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    if total == 0:
        print("no tests ran", file=sys.stderr)
        return 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
