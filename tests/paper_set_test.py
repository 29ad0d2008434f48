"""The paper set: configs/paper.yaml, its 12 records and the paper's
surrogate settings and its validation stage, run to the Pareto grid. No count predicted anywhere
in pareto_grid is negative; each output's validation Q² and leave-one-out points are stored.
The IDA and fragility stages are left out (they do not read the counts this checks).

Usage: paper_set_test.py VIDA SOURCE_DIR (the records from VIDA_SHARED_DIR, else ../shared;
without them: skipped, exit 77, or a failure in CI)
"""
import os
import sqlite3
import subprocess
import sys
import tempfile

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import shared_data  # noqa: E402

vida, src = sys.argv[1], sys.argv[2]
records = os.path.join(shared_data.shared_dir(src), "records")
shared_data.require(os.path.join(records, "paper-set.json"), "the paper set is not run")

with open(os.path.join(src, "configs", "paper.yaml")) as f:
    cfg = yaml.safe_load(f)
stages = cfg["stages"]
stages.pop("ida")
stages.pop("fragility")
assert stages["surrogate"]["trend"] == "quadratic" and stages["pareto"]["grid"] == 41, stages
points = stages["validation"]["points"]

failures = []


def check(what, ok, detail=""):
    print(("ok   " if ok else "FAIL ") + what + ("" if ok else f": {detail}"))
    if not ok:
        failures.append(what)


with tempfile.TemporaryDirectory(prefix="vida-paper-set-") as tmp:
    path = os.path.join(tmp, "paper.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    db = os.path.join(tmp, "paper.db")
    r = subprocess.run([vida, "run", path, "--db", db, "--records", records, "--workers", "2"],
                       capture_output=True, text=True, timeout=1200)
    check("vida run on the paper set", r.returncode == 0, f"{r.returncode}: {r.stderr[-3000:]}")
    if r.returncode == 0:
        con = sqlite3.connect(db)
        q = lambda sql: con.execute(sql).fetchall()
        n, lo = q("SELECT count(*), min(o2) FROM pareto_grid")[0]
        check("pareto_grid holds the 41³ lattice", n == 41 ** 3, str(n))
        check("no negative count anywhere in pareto_grid", lo is not None and lo >= 0, f"min o2 {lo}")
        neg = q("SELECT count(*) FROM pareto_front WHERE o2 < 0")[0][0]
        check("no negative count on any front", neg == 0, f"{neg} rows")
        rows = dict((o, (q2, cov)) for o, q2, cov in
                    q("SELECT output, q2, coverage FROM surrogate_validation"))
        check("validation Q² stored for O1 and n_imp",
              set(rows) == {"o1", "o2"} and all(v[0] is not None for v in rows.values()), str(rows))
        pts = q("SELECT output, count(*) FROM surrogate_validation_points GROUP BY output")
        check(f"{points} validation designs per output",
              sorted(pts) == [("o1", points), ("o2", points)], str(pts))
        loo = q("SELECT output, count(*), min(predicted) FROM surrogate_loo_points GROUP BY output")
        check("leave-one-out points for the 15 CCD points of each output",
              [(o, c) for o, c, _ in loo] == [("o1", 15), ("o2", 15)], str(loo))
        check("no negative leave-one-out count", all(m >= 0 for o, _, m in loo if o == "o2"), str(loo))
        for o, (q2, cov) in sorted(rows.items()):
            print(f"{o}: validation Q² {q2:.3f}, 95 % coverage {100 * cov:.0f} %")

if failures:
    sys.exit(f"{len(failures)} check(s) failed")
print("paper_set: all checks passed")
