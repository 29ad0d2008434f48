"""`vida run --http` and `vida scheduler --http` on a campaign that cannot start (a record file
that does not exist): every run exits 2 naming the file, and none hangs. The status page's
listener starts on its own thread; a stop before it listened used to be lost, and the process
then waited for ever in the status server's destructor (11 of 20 runs).

Usage: http_error_path_test.py VIDA SOURCE_DIR

Deterministic: each run is waited for with a timeout (no sleep), and the test stops at the third
run that hangs.
"""
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

VIDA, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
RUNS, SCHEDULER_RUNS = 50, 10
PER_RUN_S = 10  # a run that fails at its records takes ~0.05 s


def main():
    with tempfile.TemporaryDirectory(prefix="vida-http-error-") as tmp:
        harness.setup(VIDA, SRC, tmp)
        cfg = harness.write("missing.yaml", f"""campaign: {{name: missing}}
model:{harness.MODEL}records:
  files: [no-such-record.AT2]
design:
  type: grid
  factors: {{gap: [0.04], cor: [0.5], sa: [1.0]}}
""")
        dbf = os.path.join(tmp, "missing.db")
        hung, wrong = [], []
        commands = [("run", [VIDA, "run", cfg, "--db", dbf, "--workers", "1"])] * RUNS + \
                   [("scheduler", [VIDA, "scheduler", cfg, "--db", dbf, "--quiet",
                                   "--bind", "tcp://127.0.0.1:%d" % harness.free_port()])] * SCHEDULER_RUNS
        for i, (what, cmd) in enumerate(commands):
            p = subprocess.Popen(cmd + ["--http", "127.0.0.1:%d" % harness.free_port()],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            try:
                _, err = p.communicate(timeout=PER_RUN_S)
            except subprocess.TimeoutExpired:
                p.kill()
                p.communicate(timeout=30)
                hung.append(f"{what} #{i + 1}")
                if len(hung) == 3:
                    break
                continue
            if p.returncode != 2 or "no-such-record.AT2: no such file" not in err:
                wrong.append(f"{what} #{i + 1}: exit {p.returncode}: {err.strip()[-300:]}")
        if os.path.exists(dbf):
            wrong.append(f"{dbf} was created by a run refused before the database")
        print(f"{len(commands)} runs with --http on a missing record: {len(hung)} hung "
              f"(> {PER_RUN_S} s), {len(wrong)} other failure(s)")
        for h in hung:
            print("  hung:", h)
        for w in wrong:
            print("  FAIL:", w)
        if hung or wrong:
            sys.exit(1)
        print("every run exited 2 naming the missing record")


main()
