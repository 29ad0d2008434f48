"""`vida export -o` never harms a database (docs/guide.md, "Exporting tables"): the campaign
database itself, under any spelling of its path, a hard link or a symlink to it, any other SQLite
file (database, WAL, journal) and a folder are refused with exit 2 naming the path and why, and
the database stays byte for byte what it was; a symlink at -o is replaced by the export, its
target untouched; an ordinary file is replaced whole; no temporary file is left behind.

Usage: export_output_test.py VIDA SOURCE_DIR
"""
import os
import sqlite3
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


def vida(*args, cwd=None):
    return subprocess.run([VIDA, *args], capture_output=True, text=True, timeout=120, cwd=cwd)


def main():
    with tempfile.TemporaryDirectory(prefix="vida-export-") as tmp:
        harness.setup(VIDA, SRC, tmp)
        cfg = harness.bench_config("exp", 20, 0)
        dbf = os.path.join(tmp, "exp.db")
        r = vida("run", cfg, "--db", dbf, "--workers", "1", harness.TEST_JOBS)
        assert r.returncode == 0, r.stderr
        before = harness.sha(dbf)
        os.mkdir(os.path.join(tmp, "sub"))
        os.link(dbf, os.path.join(tmp, "hard.db"))
        os.symlink(dbf, os.path.join(tmp, "link-to-db.csv"))
        other = os.path.join(tmp, "other.db")
        with sqlite3.connect(other) as c:
            c.execute("CREATE TABLE t (x)")
        # A live WAL: a connection in WAL mode that has written and is still open.
        live = sqlite3.connect(os.path.join(tmp, "live.db"))
        live.execute("PRAGMA journal_mode=wal")
        live.execute("CREATE TABLE t (x)")
        live.commit()
        wal = open(os.path.join(tmp, "live.db-wal"), "rb").read()
        refused = {
            "the database by its own path": (dbf, "is the campaign database"),
            "the database by another spelling": (os.path.join(tmp, "sub", "..", "exp.db"),
                                                 "is the campaign database"),
            "the database by a relative path": ("exp.db", "is the campaign database"),
            "a hard link to the database": (os.path.join(tmp, "hard.db"), "is the campaign database"),
            "a symlink to the database": (os.path.join(tmp, "link-to-db.csv"), "is the campaign database"),
            "another SQLite database": (other, "is a SQLite database"),
            "a SQLite write-ahead log": (os.path.join(tmp, "live.db-wal"), "is a SQLite write-ahead log"),
            "a folder": (os.path.join(tmp, "sub"), "is a folder"),
            "/dev/null": ("/dev/null", "is not a regular file"),
            "a file in a folder that does not exist": (os.path.join(tmp, "nowhere", "x.csv"), "does not exist"),
        }
        for what, (out, why) in refused.items():
            r = vida("export", "--db", dbf, "--what", "results", "-o", out, cwd=tmp)
            check(f"-o {what}: exit 2 naming the path and why",
                  r.returncode == 2 and out in r.stderr and why in r.stderr,
                  f"exit {r.returncode}: {r.stderr.strip()}")
            check(f"-o {what}: the database is unchanged", harness.sha(dbf) == before)
        # /dev/stdout when standard output is a regular file: the symlink in /dev, replaced by
        # a file, would break /dev/stdout for every program on the machine.
        for out, why in (("/dev/stdout", "is in /dev"), ("/dev/fd/1", "is in /proc")):
            with open(os.path.join(tmp, "stdout.txt"), "w") as f:
                p = subprocess.run([VIDA, "export", "--db", dbf, "--what", "results", "-o", out],
                                   stdout=f, stderr=subprocess.PIPE, text=True, timeout=120)
            check(f"-o {out} (standard output a file): exit 2 naming the path and why",
                  p.returncode == 2 and out in p.stderr and why in p.stderr, f"exit {p.returncode}: {p.stderr}")
            if out == "/dev/stdout" and not os.path.islink(out):  # put the machine's back
                os.remove(out)
                os.symlink("/proc/self/fd/1", out)
                check("/dev/stdout is still a symlink", False, "it was replaced by a file (restored)")
        check("the live WAL is unchanged", wal and open(os.path.join(tmp, "live.db-wal"), "rb").read() == wal)
        live.close()
        st = vida("status", "--db", dbf)
        check("vida status still reads the database", st.returncode == 0, st.stderr.strip())

        # A symlink at -o: replaced by the export; its target keeps its content.
        target = os.path.join(tmp, "target.txt")
        open(target, "w").write("keep me\n")
        link = os.path.join(tmp, "out-link.csv")
        os.symlink(target, link)
        r = vida("export", "--db", dbf, "--what", "results", "-o", link)
        check("-o a symlink to a text file: exit 0", r.returncode == 0, r.stderr.strip())
        check("the symlink's target is untouched", open(target).read() == "keep me\n")
        expect = vida("export", "--db", dbf, "--what", "results").stdout
        check("the symlink was replaced by a regular file holding the export",
              not os.path.islink(link) and open(link).read() == expect, open(link).read()[:200])

        # A dangling symlink: replaced too, nothing created where it pointed.
        dangling = os.path.join(tmp, "dangling.csv")
        os.symlink(os.path.join(tmp, "sub", "created-through-link.csv"), dangling)
        r = vida("export", "--db", dbf, "--what", "results", "-o", dangling)
        check("-o a dangling symlink: exit 0, the link replaced, nothing made at its target",
              r.returncode == 0 and not os.path.islink(dangling)
              and not os.path.exists(os.path.join(tmp, "sub", "created-through-link.csv")), r.stderr.strip())

        # An ordinary file: replaced whole (a longer old content leaves no tail).
        plain = os.path.join(tmp, "plain.csv")
        open(plain, "w").write("x" * 1_000_000)
        r = vida("export", "--db", dbf, "--what", "results", "-o", plain)
        check("-o an existing CSV: replaced by the export, whole", r.returncode == 0 and open(plain).read() == expect,
              r.stderr.strip())
        r = vida("export", "--db", dbf, "--what", "results", "--format", "json", "-o", os.path.join(tmp, "new.json"))
        check("-o a new file: written", r.returncode == 0 and os.path.getsize(os.path.join(tmp, "new.json")) > 0)
        left = [n for n in os.listdir(tmp) + os.listdir(os.path.join(tmp, "sub")) if ".vida-" in n]
        check("no temporary file is left behind", not left, str(left))
        check("the database is still unchanged", harness.sha(dbf) == before)
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")
    print("export_output: all checks passed")


main()
