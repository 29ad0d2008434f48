#!/usr/bin/env python3
"""Lists the tests of the last ctest run that skipped, each with its reason: the line a test
prints when it skips (`SKIP: ...`, gtest's message after `Skipped`, pytest's `SKIPPED [n] ...`).
ctest shows that a test skipped but not why (scripts/test.sh runs this after it).

Usage: skipped_tests.py BUILD_DIR
"""
import os
import re
import sys

log = os.path.join(sys.argv[1], "Testing", "Temporary", "LastTest.log")
if not os.path.exists(log):
    sys.exit(0)
name, out, reasons = None, [], {}
for line in open(log, errors="replace"):
    line = line.rstrip("\n")
    m = re.match(r"^\d+/\d+ Testing: (.*)$", line)
    if m:
        name, out = m.group(1), []
        continue
    if name is None:
        continue
    out.append(line)
    if line == "<end of output>":
        why = []
        for i, l in enumerate(out):
            if l.startswith("SKIP: ") or l.startswith("SKIP the ") or l.startswith("SKIPPED ["):
                why.append(l.split(": ", 1)[-1] if l.startswith("SKIP") and not l.startswith("SKIPPED") else l)
            elif re.search(r":\d+: Skipped$", l) and i + 1 < len(out):
                why.append(out[i + 1])
        if why:
            reasons[name] = why
        name = None
if reasons:
    print(f"{len(reasons)} test(s) skipped some or all of their checks:")
    for n, why in reasons.items():
        print(f"  {n}: {why[0]}" + (f" (and {len(why) - 1} more)" if len(why) > 1 else ""))
