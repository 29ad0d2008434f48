"""`vida check` refuses what `vida run` could not do, and `vida run` refuses it the same way
(docs/guide.md, section 4): a simulated-front grid beyond the jobs a campaign may make, and a
record too large for one RECORD message. Exit 2 naming the key or the file and the limit, no
database made, and never `internal error: std::bad_alloc`; a grid within the bound is counted
by `vida check` as the planner will make it. The last resort, an allocation that fails anyway,
says "out of memory while running `vida ...`" (exit 1).

Usage: check_bounds_test.py VIDA SOURCE_DIR

The runs are under an address-space limit: a regression fails here instead of exhausting the
machine's memory.
"""
import os
import resource
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

VIDA, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
failures = []


def check(what, ok, detail=""):
    print(("ok   " if ok else "FAIL ") + what + ("" if ok else f": {detail}"))
    if not ok:
        failures.append(what)


def vida(*args, memory_mb=2048):
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (memory_mb << 20, memory_mb << 20))
    return subprocess.run([VIDA, *args], capture_output=True, text=True, timeout=300, preexec_fn=limit)


def refused(what, r, *needles):
    check(f"{what}: exit 2", r.returncode == 2, f"exit {r.returncode}: {r.stderr.strip()[-600:]}")
    for n in needles:
        check(f"{what}: says '{n}'", n in r.stderr, r.stderr.strip()[-600:])
    check(f"{what}: no internal error", "internal error" not in r.stderr and "bad_alloc" not in r.stderr,
          r.stderr.strip()[-300:])


def config(name, records, stages=""):
    return harness.write(name + ".yaml", f"""campaign: {{name: {name}}}
model:{harness.MODEL}records:
{records}
design:
  type: ccd
  factors: {{gap: [0.04, 0.08], cor: [0.01, 0.99], sa: [0.6, 3.4]}}
{stages}""")


def main():
    with tempfile.TemporaryDirectory(prefix="vida-bounds-") as tmp:
        harness.setup(VIDA, SRC, tmp)
        twenty = "  synthetic: {count: 20, duration: 4, dt: 0.005}"

        # The simulated front of 101 x 101 x 101 designs under 20 records: 20,606,020 jobs.
        huge = config("huge-grid", twenty,
                      "stages:\n  pareto: {source: simulations, direct_grid: [101, 101, 101]}\n")
        line = open(huge).read().split("\n").index("  pareto: {source: simulations, direct_grid: [101, 101, 101]}") + 1
        refused("vida check of a 101^3 simulated front over 20 records", vida("check", huge),
                f"huge-grid.yaml:{line}: stages.pareto.direct_grid: 101 x 101 x 101 designs x 20 record(s) "
                "make 20606020 simulated-front jobs", "above the 10000000 one campaign may make")
        dbf = os.path.join(tmp, "huge.db")
        refused("vida run of the same", vida("run", huge, "--db", dbf, "--workers", "1"),
                "stages.pareto.direct_grid")
        check("vida run made no database", not os.path.exists(dbf))

        # Within the bound: `vida check` counts the front's jobs as the planner makes them.
        fine = config("fine-grid", twenty,
                      "stages:\n  pareto: {source: simulations, direct_grid: [41, 41, 5]}\n")
        r = vida("check", fine)
        check("vida check of a 41 x 41 x 5 front: valid, 168100 front jobs",
              r.returncode == 0 and "simulated front: 168100 jobs (41 x 41 x 5 design(s) x 20 record(s)); "
              "168400 jobs in all" in r.stdout, f"exit {r.returncode}: {r.stdout}{r.stderr}")

        # A record of 9,000,000 samples: its RECORD message (72 MB) exceeds one message's 64 MiB.
        big = os.path.join(tmp, "nine-million.txt")
        with open(big, "w") as f:
            f.write("0.01\n-0.01\n" * 4_500_000)
        long_record = config("long-record", f"  files: [{{path: {big}, format: text, dt: 0.001, units: g}}]")
        why = ("nine-million.txt (" + long_record + ": records): 9000000 samples make a RECORD message of "
               "72000125 bytes, above the limit of one message, 67108864 bytes (64 MiB)")
        refused("vida check of a 9,000,000-sample record", vida("check", long_record), why,
                "A record may have at most 8388592 samples")
        dbf = os.path.join(tmp, "long.db")
        refused("vida run of the same", vida("run", long_record, "--db", dbf, "--workers", "1"), why)
        refused("vida scheduler of the same",
                vida("scheduler", long_record, "--db", dbf, "--bind", f"tcp://127.0.0.1:{harness.free_port()}"), why)
        check("no database made", not os.path.exists(dbf))

        # The last resort: an allocation that fails anyway (here a 100 MiB address space for a
        # 9,000,000-sample record) is reported as such, exit 1, not as an internal error.
        r = vida("records", "inspect", big, "--format", "text", "--record-dt", "0.001", "--units", "g",
                 memory_mb=100)
        check("out of memory: exit 1 saying so", r.returncode == 1 and
              "vida: error: out of memory while running `vida records inspect`" in r.stderr,
              f"exit {r.returncode}: {r.stderr.strip()[-300:]}")
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")
    print("check_bounds: all checks passed")


main()
