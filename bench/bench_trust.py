#!/usr/bin/python3
"""The paper workflow with its trust checks: configs/paper.yaml (or another campaign file)
with a 30-point validation, one round of 8 refinement points and the fronts also simulated on the
11 x 11 x 6 grid, run embedded on this machine. Prints the wall time (target < 3 min on 2 cores),
the validation Q^2 and coverage of each output before and after the refinement round, how many
simulated-front designs the surrogate's front holds and the hypervolume it reaches, and the chosen
design with its volume interval. Not a test: figures, not verdicts.

Usage: bench_trust.py VIDA_BINARY SOURCE_DIR [CONFIG] [--records DIR]
"""
import os
import re
import sqlite3
import subprocess
import sys
import tempfile
import time


def with_checks(text):
    """The campaign file with validation, one refinement round and `source: both`."""
    text, n = re.subn(r"\n  pareto: \{([^}]*)\}", r"\n  validation: {points: 30, seed: 1}\n  pareto: {\1, source: both}", text)
    if n != 1:
        sys.exit("the campaign file has no one-line `pareto: {...}` stage")
    text, n = re.subn(r"\n  surrogate: \{([^}]*)\}", r"\n  surrogate: {\1, refine: {budget: 8, batch: 8, target_q2: 0.99}}", text)
    if n != 1:
        sys.exit("the campaign file has no one-line `surrogate: {...}` stage")
    return text


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    vida, src = sys.argv[1], sys.argv[2]
    rest = sys.argv[3:]
    records = None
    if "--records" in rest:
        i = rest.index("--records")
        records = rest[i + 1]
        rest = rest[:i] + rest[i + 2:]
    config = rest[0] if rest else os.path.join(src, "configs", "paper.yaml")
    tmp = tempfile.mkdtemp(prefix="vida-bench-trust-")
    path = os.path.join(tmp, os.path.basename(config))
    with open(config) as f:
        text = with_checks(f.read())
    root = records or os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(config)), "../../shared/records"))
    text = re.sub(r"root: [^\s#]+", "root: " + root, text)
    with open(path, "w") as f:
        f.write(text)
    db = os.path.join(tmp, "trust.db")
    t0 = time.time()
    r = subprocess.run([vida, "run", path, "--db", db], capture_output=True, text=True)
    wall = time.time() - t0
    if r.returncode != 0:
        sys.exit(f"vida run failed ({r.returncode}):\n{r.stderr[-3000:]}")
    con = sqlite3.connect(db)
    jobs = dict(con.execute("SELECT stage, count(*) FROM jobs GROUP BY stage"))
    print(f"{os.path.basename(config)}: {sum(jobs.values())} simulations ({jobs}) in {wall:.1f} s wall "
          f"(target < 180 s on 2 cores -> {'met' if wall < 180 else 'NOT MET'})")
    for line in r.stderr.splitlines():
        if "validation, " in line or "refinement" in line or "simulated front, global" in line:
            print("  " + line.split("vida stages: ", 1)[-1])
    for design, gap, cor, volume, lo, hi, coverage, chosen, overlaps in con.execute(
            "SELECT design, gap, cor, volume, volume_lo, volume_hi, coverage, chosen, overlaps FROM design_choice ORDER BY design"):
        vol = "no fitted cell" if volume is None else f"V {volume:.0f}" + (
            f" [{lo:.0f}, {hi:.0f}]" if lo is not None and hi is not None else "") + (
            f" over {coverage * 100:.0f} % of the surface" if coverage is not None else "")
        print(f"  design {design}: {gap * 1e3:.0f} mm, COR {cor:.2f}: {vol}" + (" (chosen" + (
            ", its interval overlaps another's)" if overlaps else ")") if chosen else ""))
    print(f"  database kept in {tmp}")


if __name__ == "__main__":
    main()
