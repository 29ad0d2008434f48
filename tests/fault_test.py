#!/usr/bin/python3
"""Fault injection: killed workers and schedulers, a frozen worker, workers on other "hosts"
(network namespaces joined by veth links, made here and removed after), a link cut
mid-campaign, a slow worker, a poison job (vida_test_worker --die-on), duplicate and late
results, a full and a read-only disk. Every case checks that the database ends with exactly one
result row per job, no job lost and PRAGMA integrity_check ok, and the suite prints a table of
what happened.

Needs root for the namespaces and the loop-mounted file system (CI runs as root).
Usage: fault_test.py VIDA_BINARY SOURCE_DIR [CASE-SUBSTRING]
"""
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import harness
from harness import bench_config, free_port, rows, scheduler, wait, wait_for, worker

VIDA, SRC = sys.argv[1], sys.argv[2]
ONLY = sys.argv[3] if len(sys.argv) > 3 else os.environ.get("VIDA_TEST", "")
TMP = tempfile.mkdtemp(prefix="vida-fault-test-")
harness.setup(VIDA, SRC, TMP)
RNG = random.Random(20261213)
TABLE = []  # (case, trials, jobs, lost, duplicated, recovered, note)


def tally(case, dbf, trials, expect_failed=0, note="", recovered=None):
    """Checks the invariants and records a table row (recovered: jobs done after more than one
    attempt, unless the case counts something else). Returns (jobs, recovered)."""
    total = rows(dbf, "SELECT count(*) FROM jobs")[0][0]
    n, distinct = rows(dbf, "SELECT count(*), count(DISTINCT job_seq) FROM results")[0]
    done = rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0]
    failed = rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'failed'")[0][0]
    orphans = rows(dbf, "SELECT count(*) FROM results r LEFT JOIN jobs j ON j.seq = r.job_seq WHERE j.seq IS NULL")[0][0]
    mismatched = rows(dbf, "SELECT count(*) FROM results r JOIN jobs j ON j.seq = r.job_seq WHERE j.status != 'done'")[0][0]
    integrity = rows(dbf, "PRAGMA integrity_check")[0][0]
    # result_totals (what `vida status` reads) holds exactly the stored results, whatever died.
    scan = ("SELECT j.stage, r.worker, count(*), sum(r.n_imp) FROM results r JOIN jobs j ON j.seq = r.job_seq"
            " GROUP BY j.stage, r.worker")
    kept = "SELECT stage, worker, results, n_imp FROM result_totals"
    off_totals = rows(dbf, f"SELECT count(*) FROM ({scan} EXCEPT {kept})")[0][0] + \
        rows(dbf, f"SELECT count(*) FROM ({kept} EXCEPT {scan})")[0][0]
    if recovered is None:
        recovered = rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done' AND attempts > 1")[0][0]
    lost = total - done - failed + (failed - expect_failed if failed > expect_failed else 0)
    duplicated = n - distinct + orphans + mismatched
    TABLE.append((case, trials, total, lost, duplicated, recovered, note))
    assert integrity == "ok", integrity
    assert off_totals == 0, f"{off_totals} (stage, worker) rows of result_totals differ from the results"
    assert failed == expect_failed, f"{failed} failed jobs, expected {expect_failed}"
    assert lost == 0 and duplicated == 0 and n == done, (total, n, done, failed, orphans, mismatched)
    return total, recovered


def stop_all(procs):
    for p in procs:
        if p.poll() is None:
            try:
                p.send_signal(signal.SIGCONT)
                p.kill()
            except ProcessLookupError:
                pass
            p.wait(timeout=60)


def case_kill_workers():
    """kill -9 of a random worker at random times, 20 times in one campaign."""
    cfg = bench_config("killw", 600, 0.05, execution="heartbeat_s: 0.2, liveness: 5, max_attempts: 20")
    dbf = os.path.join(TMP, "killw.db")
    port = free_port()
    procs = []
    with open(os.path.join(TMP, "killw.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        procs.append(s)
        live = [worker(port, 2, log, f"w{i}") for i in range(3)]
        procs += live
        kills = 0
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] > 10, 30, "first results")
        while kills < 20 and s.poll() is None:
            time.sleep(RNG.uniform(0.1, 0.4))
            victim = RNG.choice([w for w in live if w.poll() is None])
            victim.send_signal(signal.SIGKILL)
            victim.wait(timeout=60)
            kills += 1
            live.remove(victim)
            fresh = worker(port, 2, log, f"r{kills}")
            live.append(fresh)
            procs.append(fresh)
        assert kills == 20, f"the campaign ended after {kills} kills: make it longer"
        assert wait(s, 120, "scheduler") == 0
        for w in live:
            wait(w, 30, "worker")
        stop_all(procs)
    _, recovered = tally("kill -9 a worker", dbf, kills)
    assert recovered >= 1, "no job was ever re-run after a kill"


def case_kill_scheduler():
    """kill -9 of the scheduler at random times, 5 times, each followed by a restart."""
    cfg = bench_config("kills", 500, 0.03, execution="heartbeat_s: 0.2, liveness: 5, max_attempts: 20")
    dbf = os.path.join(TMP, "kills.db")
    port = free_port()
    procs = []
    with open(os.path.join(TMP, "kills.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        ws = [worker(port, 2, log, f"k{i}") for i in range(2)]
        procs += ws
        kept = {}
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 0, 30, "the database")
        for k in range(5):
            base = rows(dbf, "SELECT count(*) FROM results")[0][0]
            wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= base + RNG.randint(5, 40), 60,
                     "progress before a kill")
            time.sleep(RNG.uniform(0, 0.3))
            s.send_signal(signal.SIGKILL)
            s.wait(timeout=60)
            kept.update(dict(rows(dbf, "SELECT job_id, received_at FROM results")))
            s = scheduler(cfg, dbf, port, log)
        procs.append(s)
        assert wait(s, 180, "restarted scheduler") == 0
        for w in ws:
            wait(w, 60, "worker")
        stop_all(procs)
    after = dict(rows(dbf, "SELECT job_id, received_at FROM results"))
    assert all(after[j] == t for j, t in kept.items()), "a stored result was rewritten after a restart"
    tally("kill -9 the scheduler + restart", dbf, 5, recovered=5,
          note=f"5 restarts resumed; the {len(kept)} results stored before the last kill untouched")


def case_frozen_worker():
    """A worker SIGSTOPped past the liveness window, then SIGCONTed: its stale results dropped."""
    cfg = bench_config("frozen", 60, 0.2, execution="heartbeat_s: 0.2, liveness: 5, max_attempts: 5")
    dbf = os.path.join(TMP, "frozen.db")
    port = free_port()
    logpath = os.path.join(TMP, "frozen.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        frozen = worker(port, 2, log, "frozen")
        other = worker(port, 1, log, "other")
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results WHERE worker = 'frozen'")[0][0] >= 3, 30, "frozen to work")
        frozen.send_signal(signal.SIGSTOP)
        wait_for(lambda: rows(dbf, "SELECT status FROM workers WHERE id = 'frozen'")[0][0] == "lost", 10,
                 "the frozen worker to be declared lost")
        time.sleep(0.5)
        frozen.send_signal(signal.SIGCONT)
        assert wait(s, 90, "scheduler") == 0
        wait(frozen, 30, "frozen worker")
        wait(other, 30, "other worker")
    text = open(logpath).read()
    assert "lost" in text, text
    tally("SIGSTOP past liveness, SIGCONT", dbf, 1,
          note="stale results dropped" if "stale result" in text else "no stale result arrived")


# ---- network namespaces: workers on other "hosts" ----

class Netns:
    """A scheduler namespace linked by one veth pair to each worker namespace."""

    def __init__(self, workers):
        self.tag = f"v{os.getpid() % 10000}"
        self.sched = f"{self.tag}s"
        self.workers = [f"{self.tag}w{i}" for i in range(1, workers + 1)]
        self.created = []

    def ip(self, *args, ns=None):
        cmd = (["ip", "netns", "exec", ns] if ns else []) + ["ip", *args]
        subprocess.run(cmd, check=True, capture_output=True, timeout=120)

    def __enter__(self):
        for ns in [self.sched] + self.workers:
            subprocess.run(["ip", "netns", "add", ns], check=True, capture_output=True, timeout=120)
            self.created.append(ns)
            self.ip("link", "set", "lo", "up", ns=ns)
        for i, ns in enumerate(self.workers, start=1):
            a, b = f"{self.tag}a{i}", f"{self.tag}b{i}"
            subprocess.run(["ip", "link", "add", a, "type", "veth", "peer", "name", b], check=True, capture_output=True, timeout=120)
            subprocess.run(["ip", "link", "set", a, "netns", self.sched], check=True, capture_output=True, timeout=120)
            subprocess.run(["ip", "link", "set", b, "netns", ns], check=True, capture_output=True, timeout=120)
            self.ip("addr", "add", f"10.231.{i}.1/24", "dev", a, ns=self.sched)
            self.ip("link", "set", a, "up", ns=self.sched)
            self.ip("addr", "add", f"10.231.{i}.2/24", "dev", b, ns=ns)
            self.ip("link", "set", b, "up", ns=ns)
        return self

    def link(self, i, up):
        self.ip("link", "set", f"{self.tag}a{i}", "up" if up else "down", ns=self.sched)

    def __exit__(self, *exc):
        for ns in self.created:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=120)


def netns_available():
    r = subprocess.run(["ip", "netns", "add", f"vprobe{os.getpid()}"], capture_output=True, timeout=120)
    subprocess.run(["ip", "netns", "del", f"vprobe{os.getpid()}"], capture_output=True, timeout=120)
    return r.returncode == 0


def case_hosts_and_links():
    """Scheduler and three workers in separate namespaces over CURVE; a link cut and restored;
    a worker added and one drained mid-campaign."""
    if not netns_available():
        raise AssertionError("cannot create network namespaces (needs root / CAP_SYS_ADMIN)")
    keys = os.path.join(TMP, "nkeys")
    subprocess.run([VIDA, "keys", "generate", "--dir", keys, "--name", "scheduler"], check=True, capture_output=True, timeout=600)
    wdirs = []
    for i in (1, 2, 3):
        d = os.path.join(TMP, f"nkeys-w{i}")
        subprocess.run([VIDA, "keys", "generate", "--dir", d, "--name", f"w{i}"], check=True, capture_output=True, timeout=600)
        shutil.copy(os.path.join(keys, "scheduler.pub"), d)
        subprocess.run([VIDA, "keys", "allow", "--dir", keys, os.path.join(d, f"w{i}.pub")], check=True, capture_output=True, timeout=600)
        wdirs.append(d)
    cfg = bench_config("netns", 400, 0.05, execution="heartbeat_s: 0.2, liveness: 5, max_attempts: 20")
    dbf = os.path.join(TMP, "netns.db")
    port = 5555
    procs = []
    logpath = os.path.join(TMP, "netns.log")
    with Netns(3) as net, open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log, host="0.0.0.0", extra=("--keys", keys), prefix=("ip", "netns", "exec", net.sched))
        procs.append(s)
        wait_for(lambda: "listening on" in open(logpath).read(), 30, "the scheduler to listen")

        def start(i):
            return worker(port, 2, log, f"w{i}", host=f"10.231.{i}.1", prefix=("ip", "netns", "exec", net.workers[i - 1]),
                          extra=("--keys", wdirs[i - 1], "--key-name", f"w{i}"))

        w1, w2 = start(1), start(2)
        procs += [w1, w2]
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 40, 60, "first results")
        net.link(1, False)  # w1's host drops off the network, longer than the liveness window
        wait_for(lambda: rows(dbf, "SELECT status FROM workers WHERE id = 'w1'")[0][0] == "lost", 15, "w1 declared lost")
        w3 = start(3)  # a worker added mid-campaign
        procs.append(w3)
        time.sleep(0.5)
        net.link(1, True)
        before = rows(dbf, "SELECT count(*) FROM results WHERE worker = 'w1'")[0][0]
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results WHERE worker = 'w1'")[0][0] > before, 60,
                 "w1 to rejoin and work after the link came back")
        w2.send_signal(signal.SIGTERM)  # drained mid-campaign
        assert wait(w2, 30, "draining w2") == 0
        assert wait(s, 120, "scheduler") == 0
        for w in (w1, w3):
            wait(w, 30, "worker")
        stop_all(procs)
    assert rows(dbf, "SELECT status FROM workers WHERE id = 'w2'")[0][0] == "left"
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'w3'")[0][0] > 0
    tally("3 hosts (netns, CURVE), link cut, add, drain", dbf, 1)


def case_slow_worker():
    """Jobs of 30 s with 1 s heartbeats: the worker is never declared dead."""
    cfg = bench_config("slow", 2, 30, execution="heartbeat_s: 1.0, liveness: 3, max_attempts: 3")
    dbf = os.path.join(TMP, "slow.db")
    port = free_port()
    with open(os.path.join(TMP, "slow.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        w = worker(port, 2, log, "slow")
        assert wait(s, 120, "scheduler") == 0
        wait(w, 30, "worker")
    assert rows(dbf, "SELECT max(attempts) FROM jobs")[0][0] == 1, "a 30 s job was handed out twice"
    assert rows(dbf, "SELECT status FROM workers WHERE id = 'slow'")[0][0] == "finished"
    tally("30 s jobs, 1 s heartbeats", dbf, 1)


def case_poison_duplicates_late():
    """A poison job; a result sent twice; results after the campaign ended."""
    import zmq
    cfg = bench_config("poisond", 16, 0.2, execution="heartbeat_s: 0.2, liveness: 5, max_attempts: 3")
    dbf = os.path.join(TMP, "poisond.db")
    port = free_port()
    ctx = zmq.Context()
    with open(os.path.join(TMP, "poisond.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        # A worker that answers one job twice.
        fake = harness.fake_worker(ctx, port, "twice")
        job = harness.take_job(fake)
        result = harness.result_body(job)
        fake.send_multipart([b"vida/4 RESULT", result])
        fake.send_multipart([b"vida/4 RESULT", result])
        wait_for(lambda: rows(dbf, "SELECT duplicates FROM campaign")[0][0] == 1, 10, "the duplicate to be counted")
        # A result with a number JSON cannot hold (1e999): the message is malformed, refused and
        # counted against the worker; the job goes back when the worker is dropped or lost.
        job2 = harness.take_job(fake)
        fake.send_multipart([b"vida/4 RESULT", result.replace(job.encode(), job2.encode()).replace(b'"e_in": 0', b'"e_in": 1e999')])
        wait_for(lambda: "refused a message from worker twice" in open(os.path.join(TMP, "poisond.log")).read(), 10,
                 "the non-finite result to be refused")
        harness.keep_workers_until_done(s, port, log, 120, die_on=harness.job_ids(dbf, [3]))
        # After the end: the same result again to the closed endpoint, read by a scheduler
        # restarted on the finished campaign; nothing changes. The fake's HELLO after it, on the
        # same connection (ZeroMQ keeps a connection's order), is answered with BYE: once the
        # BYE is here, the scheduler has read the late result.
        fake.send_multipart([b"vida/4 RESULT", result])
        again = subprocess.Popen([VIDA, "scheduler", "--allow-test-jobs", cfg, "--db", dbf, "--bind",
                                  f"tcp://127.0.0.1:{port}", "--quiet"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        fake.send_multipart([b"vida/4 HELLO", b'{"worker": "twice", "host": "h", "pid": 1, "threads": 1}'])
        answers = []
        end = time.time() + 30
        while b"vida/4 BYE" not in answers and time.time() < end:
            if fake.poll(100):
                answers.append(fake.recv_multipart()[0])
            elif again.poll() is not None:
                break  # exited, and nothing more can come
        _, err = again.communicate(timeout=60)
        assert again.returncode == 0, err
        assert b"vida/4 BYE" in answers, f"the restarted scheduler did not answer: {answers}"
        assert rows(dbf, "SELECT count(*) FROM results")[0][0] == 15
        assert rows(dbf, "SELECT duplicates FROM campaign")[0][0] == 1
    fake.close()
    ctx.term()
    failed = rows(dbf, "SELECT design_point, attempts FROM jobs WHERE status = 'failed'")
    assert failed == [(3, 3)], failed
    assert rows(dbf, f"SELECT status, attempts FROM jobs WHERE id = '{job2}'")[0] == ("done", 2)
    tally("poison, duplicate, non-finite and late results", dbf, 4, expect_failed=1,
          note="poison failed after 3 attempts; 1 duplicate ignored; inf refused")


# ---- the disk ----

class LoopFs:
    """A small ext4 file system on a loop device (for ENOSPC and chattr +i)."""

    def __init__(self, mb):
        self.img = os.path.join(TMP, "disk.img")
        self.mnt = os.path.join(TMP, "disk")
        self.mb = mb

    def __enter__(self):
        subprocess.run(["truncate", "-s", f"{self.mb}M", self.img], check=True, timeout=120)
        subprocess.run(["mkfs.ext4", "-q", "-F", self.img], check=True, capture_output=True, timeout=120)
        os.makedirs(self.mnt, exist_ok=True)
        r = subprocess.run(["mount", "-o", "loop", self.img, self.mnt], capture_output=True, text=True, timeout=120)
        if r.returncode != 0:
            raise AssertionError("cannot loop-mount a file system (needs root and a loop device): " + r.stderr)
        return self

    def __exit__(self, *exc):
        subprocess.run(["chattr", "-R", "-i", self.mnt], capture_output=True, timeout=120)
        subprocess.run(["umount", self.mnt], capture_output=True, timeout=120)
        os.remove(self.img)


def disk_fault_case(name, inject, clear):
    cfg = bench_config(name, 3000, 0.002, execution="heartbeat_s: 0.2, liveness: 5, max_attempts: 20, batch_size: 64")
    port = free_port()
    logpath = os.path.join(TMP, name + ".log")
    with LoopFs(24) as fs, open(logpath, "w") as log:
        dbf = os.path.join(fs.mnt, name + ".db")
        s = scheduler(cfg, dbf, port, log)
        ws = [worker(port, 2, log, f"{name}{i}") for i in range(2)]
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 300, 60, "results before the fault")
        inject(fs, dbf)
        code = wait(s, 60, "the scheduler to stop on the fault")
        text = open(logpath).read()
        assert code != 0, "the scheduler carried on after a write failure"
        clear(fs, dbf)
        stored = rows(dbf, "SELECT count(*) FROM results")[0][0]
        s = scheduler(cfg, dbf, port, log)
        assert wait(s, 120, "the restarted scheduler") == 0
        for w in ws:
            wait(w, 60, "worker")
        stop_all(ws)
        err = [l for l in text.splitlines() if "error" in l.lower()]
        tally(name.replace("_", " "), dbf, 1,
              note=f"stopped: {err[-1].split('while committing: ')[-1][:44] if err else '?'}; {stored} kept")
    return err


def case_disk_full():
    def inject(fs, dbf):
        with open(os.path.join(fs.mnt, "filler"), "wb") as f:
            try:
                while True:
                    f.write(b"\0" * (1 << 20))
                    f.flush()
            except OSError:
                pass

    def clear(fs, dbf):
        os.remove(os.path.join(fs.mnt, "filler"))

    err = disk_fault_case("disk_full", inject, clear)
    assert any("full" in e for e in err), err


def case_read_only():
    def inject(fs, dbf):
        for p in (dbf, dbf + "-wal"):
            subprocess.run(["chattr", "+i", p], check=True, timeout=120)

    def clear(fs, dbf):
        for p in (dbf, dbf + "-wal"):
            subprocess.run(["chattr", "-i", p], check=True, timeout=120)

    err = disk_fault_case("read_only_db", inject, clear)
    assert err, "no error was reported"


CASES = [case_kill_workers, case_kill_scheduler, case_frozen_worker, case_hosts_and_links, case_slow_worker,
         case_poison_duplicates_late, case_disk_full, case_read_only]

if __name__ == "__main__":
    passed, failed = harness.run(CASES, ONLY)
    print()
    print(f"{'case':46} {'trials':>6} {'jobs':>6} {'lost':>5} {'dup':>5} {'recovered':>9}  note")
    for case, trials, jobs, lost, dup, rec, note in TABLE:
        print(f"{case:46} {trials:>6} {jobs:>6} {lost:>5} {dup:>5} {rec:>9}  {note}")
    print(f"\n{passed} passed, {failed} failed; lost {sum(r[3] for r in TABLE)}, duplicated {sum(r[4] for r in TABLE)}")
    sys.exit(1 if failed else 0)
