#!/usr/bin/python3
"""No single peer can stall, drain or wreck a campaign (docs/reliability.md, "Trust"): a peer
that declares 4096 threads and hoards, one that fails every job, one that returns made-up
results, and a campaign whose jobs failed for good run again with --retry-failed. The hostile
peers are python3-zmq DEALERs on loopback speaking protocol vida/4; the honest worker is a real
`vida worker`. Each case waits for the events it tests (with a timeout), never for a fixed time.

Usage: trust_test.py VIDA_BINARY SOURCE_DIR [CASE-SUBSTRING]
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import harness
from harness import bench_config, free_port, rows, wait, wait_for

def scheduler(*args, **kwargs):
    return harness.tracked(harness.scheduler(*args, **kwargs))


def worker(*args, **kwargs):
    return harness.tracked(harness.worker(*args, **kwargs))


cleaned = harness.cleaned


VIDA, SRC = sys.argv[1], sys.argv[2]
ONLY = sys.argv[3] if len(sys.argv) > 3 else os.environ.get("VIDA_TEST", "")
TMP = tempfile.mkdtemp(prefix="vida-trust-test-")
harness.setup(VIDA, SRC, TMP)


class Peer:
    """A hostile peer: HELLO with the threads it declares, then whatever the test makes it do."""

    def __init__(self, ctx, port, name, threads):
        import zmq
        self.d = ctx.socket(zmq.DEALER)
        self.d.setsockopt(zmq.LINGER, 0)
        self.d.connect(f"tcp://127.0.0.1:{port}")
        hello = {"worker": name, "host": "h", "pid": 1, "threads": threads}
        self.d.send_multipart([b"vida/4 HELLO", json.dumps(hello).encode()])
        assert self.d.poll(10000), "no answer to HELLO"
        frames = self.d.recv_multipart()
        assert frames[0] == b"vida/4 WELCOME", frames
        self.held = []

    def send(self, kind, body):
        self.d.send_multipart([b"vida/4 " + kind, json.dumps(body).encode()])

    def receive(self, timeout_ms=0):
        """The ids of the jobs in the messages waiting (JOB), after up to timeout_ms for the first."""
        got = []
        if not self.d.poll(timeout_ms):
            return got
        while self.d.poll(0):
            f = self.d.recv_multipart()
            if f[0] == b"vida/4 JOB":
                got += [j["id"] for j in json.loads(f[1])["jobs"]]
        self.held += got
        return got

    def beat(self):
        self.send(b"HEARTBEAT", {"held": self.held, "running": self.held})

    def serve(self, s, answer, seconds=60):
        """Until the scheduler `s` exits (at most `seconds`): each batch of jobs received goes to
        answer(ids); a heartbeat between batches keeps the peer alive."""
        end = time.time() + seconds
        while s.poll() is None and time.time() < end:
            got = self.receive(50)
            if got:
                answer(got)
            self.held.clear()
            self.beat()

    def fail_all(self, ids):
        for job in ids:
            self.send(b"FAILURE", {"job": job, "retryable": False, "message": "no such record", "credit": 1})

    def close(self):
        self.d.close()


def made_up(ids, n_imp):
    """In-range results with n_imp made up (a benchmark job's honest answer is all zeros)."""
    return [{"job": j, **{k: 0 for k in harness.RESULT_OUTPUTS}, "n_imp": n_imp, "n_imp_all": n_imp, "cpu_s": 0.001}
            for j in ids]


def log_of(name):
    return os.path.join(TMP, name + ".log")


def test_a_peer_declaring_4096_threads_cannot_hoard():
    """Before: it took all 3,000 jobs and kept them with heartbeats; the honest worker did 0."""
    import zmq
    cfg = bench_config("hoard", 3000, 0, execution="heartbeat_s: 0.2, liveness: 10, max_attempts: 3, "
                                                    "job_timeout_s: 2")
    dbf = os.path.join(TMP, "hoard.db")
    port = free_port()
    ctx = zmq.Context()
    with open(log_of("hoard"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        hoarder = Peer(ctx, port, "hoarder", 4096)
        hoarder.send(b"CREDIT", {"credit": 8192})
        wait_for(lambda: hoarder.receive(100) or hoarder.held, 10, "jobs for the hoarder")
        assert len(hoarder.held) <= 8, f"a peer that returned nothing got {len(hoarder.held)} jobs"
        w = worker(port, 2, log, "honest")
        started = time.time()

        def hoarding_on():
            hoarder.beat()  # renews every lease it holds, and never answers
            hoarder.receive(0)
            return s.poll() is not None
        wait_for(hoarding_on, 60, "the campaign to end while the hoarder renews its leases")
        assert s.wait(timeout=30) == 0
        elapsed = time.time() - started
        assert wait(w, 30, "worker") == 0
    hoarder.close()
    ctx.term()
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 3000
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'honest'")[0][0] == 3000
    text = open(log_of("hoard")).read()
    assert "worker hoarder: 8 lease(s) revoked" in text, "no lease was revoked past job_timeout_s"
    print(f"     3000 jobs by the honest worker beside a 4096-thread hoarder in {elapsed:.1f} s")


def test_a_peer_failing_every_job_is_quarantined():
    """Before: it failed 3,000/3,000 jobs for good in 0.7 s and the scheduler exited 0."""
    import zmq
    cfg = bench_config("failer", 3000, 0.003)
    dbf = os.path.join(TMP, "failer.db")
    port = free_port()
    ctx = zmq.Context()
    with open(log_of("failer"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        w = worker(port, 2, log, "honest")
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 20, 30, "the honest worker's results")
        failer = Peer(ctx, port, "failer", 4096)
        failer.send(b"CREDIT", {"credit": 8192})
        given = []
        failer.serve(s, lambda ids: (failer.fail_all(ids), given.extend(ids)))
        failed_by_it = len(given)
        assert s.wait(timeout=30) == 0
        assert wait(w, 30, "worker") == 0
    failer.close()
    ctx.term()
    assert failed_by_it >= 10, f"the failing peer was given only {failed_by_it} jobs"
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'failed'")[0][0] == 0
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 3000
    q = rows(dbf, "SELECT worker, failures, reason FROM quarantine")
    assert len(q) == 1 and q[0][0] == "failer", q
    # Judged after its 10th failure; the jobs it held then went back uncharged (what it sent
    # for them later is stale).
    assert q[0][1] == 10, q
    assert failed_by_it <= 8 + 10, f"{failed_by_it} jobs given to a peer failing every one"
    assert rows(dbf, "SELECT status FROM workers WHERE id = 'failer'")[0][0] == "quarantined"
    status = subprocess.run([VIDA, "status", "--db", dbf], capture_output=True, text=True, timeout=30)
    assert status.returncode == 0, status.stderr
    assert "QUARANTINED worker failer" in status.stdout, status.stdout
    print(f"     the failing peer failed {failed_by_it} job(s) before its quarantine; 0 failed for good")


def test_failed_jobs_run_again_with_retry_failed():
    """A peer alone fails every job for good (nobody to retry them on); --retry-failed puts them back."""
    import zmq
    cfg = bench_config("retry", 200, 0)
    dbf = os.path.join(TMP, "retry.db")
    port = free_port()
    ctx = zmq.Context()
    with open(log_of("retry"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        failer = Peer(ctx, port, "failer", 4)
        failer.send(b"CREDIT", {"credit": 8})
        failer.serve(s, failer.fail_all)
        assert s.wait(timeout=30) == 0
        failer.close()
        assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'failed'")[0][0] == 200
        assert "--retry-failed" in open(log_of("retry")).read()
        port = free_port()
        s = scheduler(cfg, dbf, port, log, extra=["--retry-failed"])
        w = worker(port, 2, log, "honest")
        assert wait(s, 60, "scheduler with --retry-failed") == 0
        assert wait(w, 30, "worker") == 0
    ctx.term()
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 200
    assert "200 failed job(s) pending again (--retry-failed)" in open(log_of("retry")).read()


def test_made_up_results_are_caught_by_verification():
    """Before: 70,408 fabricated in-range results were stored in 4 s, and nothing told them apart."""
    import zmq
    cfg = bench_config("faker", 3000, 0.003,
                       execution="heartbeat_s: 0.2, liveness: 10, max_attempts: 3, verify: {fraction: 0.05, seed: 7}")
    dbf = os.path.join(TMP, "faker.db")
    port = free_port()
    ctx = zmq.Context()
    with open(log_of("faker"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        w = worker(port, 1, log, "honest")
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 5, 30, "the honest worker's results")
        faker = Peer(ctx, port, "faker", 64)
        faker.send(b"CREDIT", {"credit": 128})
        sent = []
        faker.serve(s, lambda ids: (faker.send(b"RESULT", {"results": made_up(ids, 7), "credit": len(ids)}),
                                    sent.extend(ids)))
        fabricated = len(sent)
        assert s.wait(timeout=30) == 0
        assert wait(w, 30, "worker") == 0
    faker.close()
    ctx.term()
    assert fabricated > 0
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 3000
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'faker'")[0][0] == 0, "a made-up result is stored"
    assert rows(dbf, "SELECT count(*) FROM results WHERE n_imp != 0")[0][0] == 0
    # Whichever side of a check the faker was on (its result checked by the honest worker, or
    # the honest worker's result checked by it), the scheduler's own run convicts the faker.
    mismatch = rows(dbf, "SELECT first_worker, checking_worker, detail, wrong_worker FROM verification"
                         " WHERE outcome = 'mismatch'")
    assert mismatch, "no verification found the made-up results"
    for first, checker, detail, wrong in mismatch:
        assert wrong == "faker" and "faker" in (first, checker), mismatch
        assert detail.startswith("n_imp: 7 != 0" if first == "faker" else "n_imp: 0 != 7"), mismatch
    q = rows(dbf, "SELECT worker, withdrawn, reason FROM quarantine")
    assert len(q) == 1 and q[0][0] == "faker" and "scheduler's own run" in q[0][2], q
    # result_totals was summed anew after the withdrawal: it agrees with the results.
    totals = rows(dbf, "SELECT coalesce(sum(results), 0) FROM result_totals")[0][0]
    assert totals == 3000, totals
    print(f"     {fabricated} made-up result(s) sent, {q[0][1]} withdrawn, 0 stored at the end")


def test_a_checker_cannot_frame_an_honest_worker():
    """A peer that answers only the checks of another worker's results, with made-up values: the
    scheduler's own run of each disputed job convicts it, and the honest worker keeps its results."""
    import zmq
    cfg = bench_config("framer", 300, 0.003,
                       execution="heartbeat_s: 0.2, liveness: 10, max_attempts: 3, job_timeout_s: 2, "
                                 "verify: {fraction: 1, seed: 3}")
    dbf = os.path.join(TMP, "framer.db")
    port = free_port()
    ctx = zmq.Context()
    framed = 0
    with open(log_of("framer"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        w = worker(port, 1, log, "honest")
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 5, 30, "the honest worker's results")
        framer = Peer(ctx, port, "framer", 1)
        framer.send(b"CREDIT", {"credit": 2})
        waiting = set()
        end = time.time() + 60
        while s.poll() is None and time.time() < end:
            waiting |= set(framer.receive(50))
            framer.held.clear()
            framer.beat()
            if not waiting:
                continue
            # A job the honest worker has a stored result of is a check of that result.
            marks = ",".join("?" * len(waiting))
            with harness.db(dbf) as c:
                checks = [j for (j,) in c.execute(f"SELECT job_id FROM results WHERE worker = 'honest' "
                                                  f"AND job_id IN ({marks})", tuple(waiting))]
            if checks:
                framer.send(b"RESULT", {"results": made_up(checks, 9), "credit": len(checks)})
                framed += len(checks)
                waiting -= set(checks)
        assert s.wait(timeout=30) == 0
        assert wait(w, 30, "worker") == 0
    framer.close()
    ctx.term()
    assert framed >= 1, "the framer was never given a check"
    q = rows(dbf, "SELECT worker FROM quarantine")
    assert q == [("framer",)], q
    disputes = rows(dbf, "SELECT first_worker, checking_worker, wrong_worker FROM verification"
                         " WHERE outcome = 'mismatch'")
    assert disputes and all(d == ("honest", "framer", "framer") for d in disputes), disputes
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'honest'")[0][0] == 300
    assert rows(dbf, "SELECT count(*) FROM results WHERE n_imp != 0")[0][0] == 0
    print(f"     {framed} made-up check(s) sent; the framer convicted, the honest worker's 300 results kept")


TESTS = [test_a_peer_declaring_4096_threads_cannot_hoard, test_a_peer_failing_every_job_is_quarantined,
         test_failed_jobs_run_again_with_retry_failed, test_made_up_results_are_caught_by_verification,
         test_a_checker_cannot_frame_an_honest_worker]

if __name__ == "__main__":
    passed, failed = harness.run([cleaned(t) for t in TESTS], ONLY)
    print(f"{passed} passed, {failed} failed")
    if not os.environ.get("VIDA_KEEP_TMP"):
        shutil.rmtree(TMP, ignore_errors=True)
    sys.exit(1 if failed else 0)
