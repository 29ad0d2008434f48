#!/usr/bin/python3
"""A campaign database keeps one campaign, written by one process: a re-run whose
results would differ is refused (or starts afresh under --new-campaign, the old file kept), a
second writer is refused with the holder's pid, a database deleted or moved mid-run stops the
scheduler (exit 1), an interrupted run exits 3, and readers work on a read-only folder.
Loopback only.

Usage: identity_test.py VIDA_BINARY SOURCE_DIR
"""
import os
import re
import signal
import subprocess
import sys
import tempfile

import harness
from harness import bench_config, free_port, rows, scheduler, sha, wait, wait_for, worker, write

VIDA, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="vida-identity-test-")
harness.setup(VIDA, SRC, TMP)


def vida(*args, timeout=120):
    return subprocess.run([VIDA, *args], capture_output=True, text=True, timeout=timeout)


def sim(name, seed=5, law="mass_impulse", sa="[1.5, 2.5]", v_min="1.0e-4", extra=""):
    model = harness.MODEL.replace("v_min: 1.0e-4", "v_min: " + v_min)
    assert model != harness.MODEL or v_min == "1.0e-4", "the demo model's bumper line changed"
    return write(name + ".yaml", f"""campaign: {{name: {name}}}
model:{model}records:
  synthetic: {{count: 2, seed: {seed}, duration: 8, dt: 0.005}}
design:
  type: grid
  factors: {{gap: [0.04, 0.06], cor: [0.3, 0.7], sa: {sa}}}
integrator: {{type: exact, impact_law: {law}}}
execution: {{heartbeat_s: 0.2, liveness: 10, max_attempts: 3}}
{extra}""")


def results(dbf):
    return rows(dbf, "SELECT job_id, n_imp, e_imp_j FROM results ORDER BY job_id")


def test_changed_inputs_are_refused_and_a_grown_design_resumes():
    dbf = os.path.join(TMP, "paper.db")
    cfg = sim("paper")
    r = vida("run", cfg, "--db", dbf, "--workers", "2")
    assert r.returncode == 0, r.stderr
    first = results(dbf)
    assert len(first) == 16, len(first)
    before = sha(dbf)
    # Each input that changes a result, changed alone: refused, naming it, nothing written.
    for name, changed, expect in [
            ("law", dict(law="nodal_velocity"),
             "integrator.impact_law: mass_impulse in paper.db, nodal_velocity in paper.yaml"),
            ("seed", dict(seed=6), "records (by content): 1 only in paper.db (synthetic-5 "),
            ("v_min", dict(v_min="2.0e-4"), "model.bumper.v_min: 0.0001 in paper.db, 0.0002 in paper.yaml")]:
        r = vida("run", sim("paper", **changed), "--db", dbf, "--workers", "2")
        assert r.returncode == 2, (name, r.returncode, r.stderr)
        assert expect in r.stderr and "--new-campaign" in r.stderr, (name, r.stderr)
        assert sha(dbf) == before, f"a refused re-run ({name}) changed the database"
    # A larger grid, other execution settings and stages: the same campaign, grown.
    grown = sim("paper", sa="[1.5, 2.5, 3.5]", extra="stages: {surrogate: {trend: linear}}\n")
    grown_text = open(grown).read().replace("heartbeat_s: 0.2", "heartbeat_s: 0.3")
    write("paper.yaml", grown_text)
    r = vida("run", grown, "--db", dbf, "--workers", "2")
    assert r.returncode == 0, r.stderr
    assert "(8 new)" in r.stderr, r.stderr
    after = results(dbf)
    assert len(after) == 24 and set(first) <= set(after), len(after)
    assert rows(dbf, "SELECT count(*) FROM surrogate_models")[0][0] > 0


def test_new_campaign_keeps_the_old_database():
    dbf = os.path.join(TMP, "keep.db")
    r = vida("run", sim("keep"), "--db", dbf, "--workers", "2")
    assert r.returncode == 0, r.stderr
    first = results(dbf)
    r = vida("run", sim("keep", law="nodal_velocity"), "--db", dbf, "--workers", "2", "--new-campaign")
    assert r.returncode == 0, r.stderr
    kept = os.path.join(TMP, "keep.1.db")
    assert os.path.exists(kept), os.listdir(TMP)
    # Checkpointed before the move: a -wal that went with it (a reader held it open) is empty.
    assert not os.path.exists(kept + "-wal") or os.path.getsize(kept + "-wal") == 0
    assert results(kept) == first, "the kept database lost results"
    assert rows(kept, "PRAGMA integrity_check")[0][0] == "ok"
    assert '"nodal_velocity"' in rows(dbf, "SELECT integrator_json FROM campaign")[0][0]
    assert '"mass_impulse"' in rows(kept, "SELECT integrator_json FROM campaign")[0][0]
    new = results(dbf)
    assert len(new) == 16 and {j for j, *_ in new}.isdisjoint({j for j, *_ in first}), "job ids shared across laws"
    assert [n for _, n, _ in new] != [n for _, n, _ in first], "the other law gave the same impacts"
    # The lock goes to the fresh file, not with the archived one: a second writer is refused.
    logpath = os.path.join(TMP, "keep.log")
    with open(logpath, "w") as log:
        s = subprocess.Popen([VIDA, "scheduler", sim("keep"), "--db", dbf, "--new-campaign",
                              "--bind", f"tcp://127.0.0.1:{free_port()}"], stdout=log, stderr=subprocess.STDOUT)
        wait_for(listening(logpath), 30, "the scheduler of a new campaign to listen")
        assert os.path.exists(os.path.join(TMP, "keep.2.db")), os.listdir(TMP)
        r = vida("run", sim("keep"), "--db", dbf, "--workers", "2")
        assert r.returncode == 2 and f"keep.db is in use by vida scheduler pid {s.pid}" in r.stderr, \
            (r.returncode, r.stderr)
        s.send_signal(signal.SIGTERM)
        assert wait(s, 30, "the scheduler of a new campaign") == 3


def test_interrupted_run_exits_3_and_resumes():
    cfg = bench_config("halt", 200, 0.02)
    dbf = os.path.join(TMP, "halt.db")
    port = free_port()
    with open(os.path.join(TMP, "halt.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        w = worker(port, 1, log, "h0")
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 20, 60, "20 results")
        s.send_signal(signal.SIGTERM)
        assert wait(s, 30, "the interrupted scheduler") == 3
        done = rows(dbf, "SELECT count(*) FROM results")[0][0]
        assert 20 <= done < 200, done
        # Half a campaign, re-run with another impact law: refused, nothing mixed.
        changed = write("halt2.yaml", open(cfg).read() + "integrator: {impact_law: nodal_velocity}\n")
        r = vida("scheduler", "--allow-test-jobs", changed, "--db", dbf, "--bind", f"tcp://127.0.0.1:{free_port()}", "--quiet")
        assert r.returncode == 2 and "integrator.impact_law: mass_impulse in halt.db, nodal_velocity in halt2.yaml" \
            in r.stderr, r.stderr
        s = scheduler(cfg, dbf, port, log)
        assert wait(s, 60, "the resumed scheduler") == 0
        wait(w, 30, "worker")
    assert rows(dbf, "SELECT count(*), count(DISTINCT job_id) FROM results")[0] == (200, 200)


def listening(logpath):
    return lambda: "listening on" in open(logpath).read()


def test_second_writer_is_refused_with_the_holders_pid():
    cfg = bench_config("twice", 100, 0.05)
    dbf = os.path.join(TMP, "twice.db")
    logpath = os.path.join(TMP, "twice.log")
    with open(logpath, "w") as log:
        first = subprocess.Popen([VIDA, "scheduler", "--allow-test-jobs", cfg, "--db", dbf, "--bind", f"tcp://127.0.0.1:{free_port()}"],
                                 stdout=log, stderr=subprocess.STDOUT)
        wait_for(listening(logpath), 30, "the first scheduler to listen")
        for args in (["scheduler", "--allow-test-jobs", cfg, "--db", dbf, "--bind", f"tcp://127.0.0.1:{free_port()}"],
                     ["run", "--allow-test-jobs", cfg, "--db", dbf], ["surrogate", "--db", dbf]):
            r = vida(*args)
            assert r.returncode == 2, (args, r.returncode, r.stderr)
            assert re.search(rf"twice.db is in use by vida scheduler pid {first.pid} \(started 20\d\d-", r.stderr), \
                (args, r.stderr)
        # The lock is on the file, not its name: a symlink, a hard link, and twice.db itself
        # after its lock file was moved away are all refused (without the note: no pid).
        sym, hard, note = (os.path.join(TMP, n) for n in ("twice-sym.db", "twice-hard.db", "twice-moved.lock"))
        for p in (sym, hard, sym + ".lock", hard + ".lock", note):
            if os.path.lexists(p):
                os.remove(p)
        os.symlink(dbf, sym)
        os.link(dbf, hard)
        for db in (sym, hard):
            r = vida("run", "--allow-test-jobs", cfg, "--db", db)
            assert r.returncode == 2, (db, r.returncode, r.stderr)
            assert "is in use by another vida process" in r.stderr, (db, r.stderr)
        os.rename(dbf + ".lock", note)
        r = vida("run", "--allow-test-jobs", cfg, "--db", dbf)
        assert r.returncode == 2 and "twice.db is in use by another vida process" in r.stderr, (r.returncode, r.stderr)
        os.rename(note, dbf + ".lock")
        assert rows(dbf, "SELECT count(*) FROM workers")[0][0] == 0
        st = vida("status", "--db", dbf)  # readers need no lock
        assert st.returncode == 0 and "100 pending" in st.stdout, st.stdout + st.stderr
        # kill -9 leaves twice.db.lock behind; the kernel has dropped the lock itself.
        first.kill()
        first.wait(timeout=60)
        assert os.path.exists(dbf + ".lock")
        second = subprocess.Popen([VIDA, "scheduler", "--allow-test-jobs", cfg, "--db", dbf, "--bind", f"tcp://127.0.0.1:{free_port()}"],
                                  stdout=log, stderr=subprocess.STDOUT)
        wait_for(lambda: open(logpath).read().count("listening on") == 2, 30, "a scheduler after kill -9")
        second.send_signal(signal.SIGTERM)
        assert wait(second, 30, "the second scheduler") == 3


def stop_on(name, fault):
    cfg = bench_config(name, 2000, 0.005)
    dbf = os.path.join(TMP, name + ".db")
    port = free_port()
    logpath = os.path.join(TMP, name + ".log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        w = worker(port, 2, log, name)
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 50, 60, "50 results")
        fault(dbf)
        code = wait(s, 30, "the scheduler to stop")
        w.send_signal(signal.SIGTERM)
        wait(w, 30, "worker")
    text = open(logpath).read()
    assert code == 1, (code, text[-2000:])
    assert f"the database file {dbf} was moved or deleted while the campaign ran; results since" in text, text[-2000:]


def test_database_deleted_mid_run_stops_with_exit_1():
    stop_on("deleted", lambda dbf: os.remove(dbf))


def test_database_moved_mid_run_stops_with_exit_1():
    stop_on("moved", lambda dbf: os.rename(dbf, dbf + ".elsewhere"))


def test_status_and_report_on_a_read_only_folder():
    folder = os.path.join(TMP, "ro")
    os.makedirs(folder)
    dbf = os.path.join(folder, "ro.db")
    r = vida("run", sim("ro"), "--db", dbf, "--workers", "2")
    assert r.returncode == 0, r.stderr
    assert not os.path.exists(dbf + "-wal") and not os.path.exists(dbf + "-shm"), os.listdir(folder)
    out = os.path.join(TMP, "ro.json")
    # A read-only bind mount of the folder in a private mount namespace (root sees through chmod).
    script = (f"mount --bind -o ro '{folder}' '{folder}' && '{VIDA}' status --db '{dbf}' && "
              f"'{VIDA}' report --db '{dbf}' --no-waves --json -o '{out}'")
    r = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, timeout=120)
    assert "mount" not in r.stderr, "cannot make a read-only bind mount (needs root): " + r.stderr
    assert r.returncode == 0, r.stdout + r.stderr
    assert "16 done" in r.stdout and os.path.getsize(out) > 0, r.stdout
    assert sorted(os.listdir(folder)) == ["ro.db", "ro.db.lock"], os.listdir(folder)


def test_disk_full_at_start_is_a_runtime_failure():
    img, mnt = os.path.join(TMP, "full.img"), os.path.join(TMP, "full")
    os.makedirs(mnt)
    subprocess.run(["truncate", "-s", "4M", img], check=True, timeout=120)
    subprocess.run(["mkfs.ext4", "-q", "-F", img], check=True, capture_output=True, timeout=120)
    m = subprocess.run(["mount", "-o", "loop", img, mnt], capture_output=True, text=True, timeout=120)
    assert m.returncode == 0, "cannot loop-mount a file system (needs root and a loop device): " + m.stderr
    try:
        dbf = os.path.join(mnt, "full.db")
        with open(dbf + ".lock", "w") as f:  # as a run before this one left it: SQLite meets the full disk
            f.write("x")
        with open(os.path.join(mnt, "filler"), "wb") as f:
            try:
                while True:
                    f.write(b"\0" * 65536)
                    f.flush()
            except OSError:
                pass
        r = vida("run", sim("full"), "--db", dbf, "--workers", "1")
        assert r.returncode == 1, (r.returncode, r.stderr)  # the disk's fault, not the config's
        assert "full" in r.stderr, r.stderr
    finally:
        subprocess.run(["umount", mnt], capture_output=True, timeout=120)


TESTS = [test_changed_inputs_are_refused_and_a_grown_design_resumes, test_new_campaign_keeps_the_old_database,
         test_interrupted_run_exits_3_and_resumes, test_second_writer_is_refused_with_the_holders_pid,
         test_database_deleted_mid_run_stops_with_exit_1, test_database_moved_mid_run_stops_with_exit_1,
         test_status_and_report_on_a_read_only_folder, test_disk_full_at_start_is_a_runtime_failure]

if __name__ == "__main__":
    passed, failed = harness.run(TESTS, os.environ.get("VIDA_TEST"))
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)
