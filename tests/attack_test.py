#!/usr/bin/python3
"""Hostile peers: a peer lying about jobs it does not hold, hoarding credit or
sending numbers out of their physical range; a peer that floods and never reads; idle
connections before authentication with CURVE on. Raw peers are python3-zmq DEALERs and plain
TCP sockets on loopback; every case checks that an honest worker still completes the campaign.

Usage: attack_test.py VIDA_BINARY SOURCE_DIR [CASE-SUBSTRING]
"""
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time

import harness
from harness import bench_config, curve_dealer, curve_keys, free_port, memory_mb, rows, wait, wait_for, zmtp_dealer

def scheduler(*args, **kwargs):
    return harness.tracked(harness.scheduler(*args, **kwargs))


def worker(*args, **kwargs):
    return harness.tracked(harness.worker(*args, **kwargs))


cleaned = harness.cleaned

VIDA, SRC = sys.argv[1], sys.argv[2]
ONLY = sys.argv[3] if len(sys.argv) > 3 else os.environ.get("VIDA_TEST", "")
TMP = tempfile.mkdtemp(prefix="vida-attack-test-")
harness.setup(VIDA, SRC, TMP)


result = harness.result_body


def jobs_of(frames):
    return [j["id"] for j in json.loads(frames[1])["jobs"]] if frames[0] == b"vida/4 JOB" else []


def receive_until(d, predicate, timeout, what):
    """Reads a fake worker's messages until one satisfies `predicate`; returns it."""
    end = time.time() + timeout
    while time.time() < end:
        if d.poll(100):
            f = d.recv_multipart()
            if predicate(f):
                return f
    raise AssertionError(f"timed out waiting for {what}")


def finish_with_honest_worker(s, port, log, name="honest"):
    w = worker(port, 2, log, name)
    assert wait(s, 60, "scheduler") == 0
    assert wait(w, 30, "worker") == 0


# ---- item 2: a peer is believed only about the jobs it holds ----

def test_result_or_failure_from_another_session_is_dropped():
    import zmq
    cfg = bench_config("forged", 6, 0)
    dbf = os.path.join(TMP, "forged.db")
    port = free_port()
    ctx = zmq.Context()
    with open(os.path.join(TMP, "forged.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        holder = harness.fake_worker(ctx, port, "holder")
        j1, j2 = harness.take_job(holder), harness.take_job(holder)
        # Another session, never given these jobs, fails one and answers the other.
        liar = harness.fake_worker(ctx, port, "liar")
        liar.send_multipart([b"vida/4 FAILURE", json.dumps({"job": j1, "retryable": False, "message": "forged",
                                                            "credit": 0}).encode()])
        liar.send_multipart([b"vida/4 RESULT", result(j2, n_imp=424242, n_imp_all=424242, e_in=1e6, e_dam=1e6, e_tot=1e6)])
        # Its pipe is read in order: once it gets a job, the two lies have been handled.
        liar_job = harness.take_job(liar)
        liar.send_multipart([b"vida/4 RESULT", result(liar_job)])
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] == 1, 10, "the liar's own result")
        assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'failed'")[0][0] == 0, "a forged FAILURE failed a job"
        assert rows(dbf, "SELECT worker FROM results")[0][0] == "liar"
        # The holder's answers are the ones stored.
        holder.send_multipart([b"vida/4 RESULT", result(j1)])
        holder.send_multipart([b"vida/4 RESULT", result(j2)])
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] == 3, 10, "the holder's results")
        finish_with_honest_worker(s, port, log)
    holder.close()
    liar.close()
    ctx.term()
    stored = dict(rows(dbf, f"SELECT job_id, worker FROM results WHERE job_id IN ('{j1}', '{j2}')"))
    assert stored == {j1: "holder", j2: "holder"}, stored
    assert rows(dbf, "SELECT max(n_imp) FROM results")[0][0] == 0
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 6
    assert "stale result(s) or failure(s)" in open(os.path.join(TMP, "forged.log")).read()


def test_credit_is_capped_by_threads_and_prefetch():
    import zmq
    cfg = bench_config("hoard", 40, 0.01)  # jobs that take time: prefetch_per_thread is 2
    dbf = os.path.join(TMP, "hoard.db")
    port = free_port()
    ctx = zmq.Context()
    logpath = os.path.join(TMP, "hoard.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        hoarder = harness.fake_worker(ctx, port, "hoarder")  # 1 thread, prefetch 2
        hoarder.send_multipart([b"vida/4 CREDIT", b'{"credit": 1000000000}'])
        held = jobs_of(receive_until(hoarder, lambda f: f[0] == b"vida/4 JOB", 10, "jobs for the hoarder"))
        assert len(held) == 2, f"the hoarder got {len(held)} jobs with one thread"
        # It stays alive, renewing every lease it can name, while an honest worker runs the rest.
        beat = json.dumps({"held": held, "running": held}).encode()
        w = worker(port, 2, log, "honest")

        def others_done():
            hoarder.send_multipart([b"vida/4 HEARTBEAT", beat])
            while hoarder.poll(0):
                hoarder.recv_multipart()
            return rows(dbf, "SELECT count(*) FROM results WHERE worker = 'honest'")[0][0] == 38

        wait_for(others_done, 30, "the honest worker to run every job the hoarder does not hold")
        # Credit that is not a non-negative integer is a protocol violation.
        for bad in (b'{"credit": -5}', b'{"credit": 1.5}', b'{"credit": -1}'):
            hoarder.send_multipart([b"vida/4 CREDIT", bad])
        bye = receive_until(hoarder, lambda f: f[0] == b"vida/4 BYE", 10, "the hoarder to be dropped")
        assert b"malformed" in bye[1], bye
        assert wait(s, 60, "scheduler") == 0
        assert wait(w, 30, "worker") == 0
    hoarder.close()
    ctx.term()
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 40
    assert "credit is capped" in open(logpath).read()


def test_out_of_range_results_are_bad_results():
    import zmq
    cfg = bench_config("range", 8, 0)
    dbf = os.path.join(TMP, "range.db")
    port = free_port()
    ctx = zmq.Context()
    logpath = os.path.join(TMP, "range.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        d = harness.fake_worker(ctx, port, "absurd")
        bad = []
        for values in ({"e_in": 1e300, "e_tot": 1e300, "e_dam": 1e300}, {"n_imp": -1}, {"o1": 1.5}):
            job = harness.take_job(d)
            bad.append(job)
            d.send_multipart([b"vida/4 RESULT", result(job, **values)])
        # Three bad results: the third is the last violation it is allowed.
        bye = receive_until(d, lambda f: f[0] == b"vida/4 BYE", 10, "the peer to be dropped")
        assert b"malformed" in bye[1], bye
        finish_with_honest_worker(s, port, log)
    d.close()
    ctx.term()
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'absurd'")[0][0] == 0
    assert rows(dbf, "SELECT count(*) FROM results WHERE e_in_j > 1e12 OR n_imp < 0 OR o1 > 1")[0][0] == 0
    ids = "', '".join(bad)
    # Each bad answer was an attempt charged; the honest worker's was the second.
    assert rows(dbf, f"SELECT status, attempts FROM jobs WHERE id IN ('{ids}')") == [("done", 2)] * 3
    text = open(logpath).read()
    assert "an energy beyond" in text and "negative impact" in text and "'o1' is outside" in text, text


# ---- item 3: a peer that never reads ----

def flood(d, count, seconds):
    """Sends up to `count` HEARTBEATs without ever reading, for at most `seconds`; stops early
    when the scheduler stops taking them. Returns how many went."""
    import zmq
    sent, end = 0, time.time() + seconds
    while sent < count and time.time() < end:
        try:
            d.send_multipart([b"vida/4 HEARTBEAT", b"{}"], zmq.NOBLOCK)
            sent += 1
        except zmq.Again:
            time.sleep(0.001)
    return sent


def never_reading_dealer(ctx, port):
    import zmq
    d = ctx.socket(zmq.DEALER)
    d.setsockopt(zmq.LINGER, 0)
    d.setsockopt(zmq.RCVHWM, 1)
    d.setsockopt(zmq.RCVBUF, 4096)
    d.connect(f"tcp://127.0.0.1:{port}")
    return d


def test_a_flood_from_a_peer_that_never_reads():
    import zmq
    cfg = bench_config("flood", 300, 0)
    dbf = os.path.join(TMP, "flood.db")
    port = free_port()
    ctx = zmq.Context()
    logpath = os.path.join(TMP, "flood.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        wait_for(lambda: "listening on" in open(logpath).read(), 30, "the scheduler to listen")
        # A session that never said HELLO sends heartbeats and reads nothing; the scheduler
        # keeps reading (the campaign waits for a worker, so it is there to read).
        d = never_reading_dealer(ctx, port)
        start = time.time()
        sent = flood(d, 400000, 20)
        assert sent == 400000, f"the scheduler stopped reading after {sent} messages"
        w = worker(port, 2, log, "honest")
        flood(d, 20000, 5)  # still flooding while the honest worker runs
        assert wait(s, 60, "scheduler under a flood") == 0
        wait(w, 30, "worker")
        # At most one BYE per heartbeat interval (0.2 s) went to it.
        byes = 0
        while d.poll(200):
            byes += d.recv_multipart()[0] == b"vida/4 BYE"
        assert 1 <= byes <= (time.time() - start) / 0.2 + 2, f"{byes} BYEs in {time.time() - start:.1f} s"
        d.close()
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 300

    # SIGTERM is honoured while the flood goes on.
    cfg = bench_config("floodterm", 20, 30)
    dbf = os.path.join(TMP, "floodterm.db")
    port = free_port()
    with open(os.path.join(TMP, "floodterm.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        wait_for(lambda: "listening on" in open(os.path.join(TMP, "floodterm.log")).read(), 30, "the scheduler")
        d = never_reading_dealer(ctx, port)
        assert flood(d, 400000, 20) == 400000, "the scheduler stopped reading"
        s.send_signal(signal.SIGTERM)
        end = time.time() + 5
        while s.poll() is None and time.time() < end:
            flood(d, 1000, 0.1)
        assert s.poll() is not None, "SIGTERM was not honoured within 5 s under a flood"
        s.wait(timeout=60)
        d.close()
    ctx.term()


# ---- item 4: a message that never ends ----

def endless_message(tag, chunk, limit_bytes, seconds, max_growth_mb, what):
    """Sends `chunk` (frames marked MORE) over raw ZMTP until limit_bytes, a cut or `seconds`;
    the scheduler must cut the connection before the limit, grow by less than max_growth_mb,
    and still finish a campaign with an honest worker."""
    cfg = bench_config(tag, 20, 0.05)
    dbf = os.path.join(TMP, tag + ".db")
    port = free_port()
    logpath = os.path.join(TMP, tag + ".log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        wait_for(lambda: "listening on" in open(logpath).read(), 30, "the scheduler to listen")
        before = memory_mb(s.pid, "VmRSS")
        c = zmtp_dealer(port)
        c.settimeout(3)
        sent, end = 0, time.time() + seconds
        while sent < limit_bytes and time.time() < end:
            try:
                c.sendall(chunk)
                sent += len(chunk)
            except OSError:  # reset by the scheduler (or, once cut, no longer read: a timeout)
                break
        c.close()
        peak = memory_mb(s.pid, "VmHWM") - before
        assert sent < limit_bytes and peak < max_growth_mb, \
            f"{sent >> 20} MiB of {what} taken, the scheduler grew by {peak:.0f} MB"
        wait_for(lambda: "frames that never end" in open(logpath).read(), 10, "the connection to be cut")
        finish_with_honest_worker(s, port, log)
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'honest'")[0][0] == 20


def test_a_message_whose_frames_never_end():
    # 1 MiB frames, MORE | LONG. The largest inbound message is 8 MiB; 4 MiB of buffers; what
    # arrives in a 50 ms check.
    frame = b"\x03" + struct.pack(">Q", 1 << 20) + b"x" * (1 << 20)
    endless_message("endless", frame, 300 * len(frame), 20, 160, "one message")


def test_a_message_of_empty_frames_that_never_ends():
    # Empty frames marked MORE, 2 bytes each on the wire: each costs libzmq a 64 B msg_t. Cut
    # beyond 12 MiB on the wire (inbound message bound and buffers): ~32x that in frames (~400 MB
    # measured), plus what arrives in a 50 ms check.
    endless_message("empty", b"\x01\x00" * (1 << 15), 20 << 20, 15, 600, "empty frames")


# ---- item 5: idle connections before authentication ----

def test_idle_connections_before_the_curve_handshake():
    import zmq
    keys, wkeys = curve_keys("idle")
    cfg = bench_config("idle", 30, 0.2)
    dbf = os.path.join(TMP, "idle.db")
    port = free_port()
    logpath = os.path.join(TMP, "idle.log")
    idle = []
    with open(logpath, "w") as log:
        # The soft open-file limit of a service by default is 1024 (here 256, below the 300
        # connections below); the hard limit is higher.
        s = scheduler(cfg, dbf, port, log, extra=("--keys", keys), prefix=("prlimit", "--nofile=256:4096"))
        wait_for(lambda: "listening on" in open(logpath).read(), 30, "the scheduler to listen")
        # Another host on loopback (127.0.0.2) holds 300 connections that never shake hands.
        for _ in range(300):
            idle.append(socket.create_connection(("127.0.0.1", port), source_address=("127.0.0.2", 0)))
        w = worker(port, 1, log, "rack1", extra=("--keys", wkeys, "--key-name", "rack1"))
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 1, 15, "the allowed worker to get in")
        # From that host an allowed key gets in all the same: connections that never authenticate
        # do not count against it (they are bounded on their own: tests/admission_test.py).
        ctx = zmq.Context()
        probe = curve_dealer(ctx, f"tcp://127.0.0.2:0;127.0.0.1:{port}", keys, wkeys)
        probe.send_multipart([b"vida/4 HELLO", b'{"worker": "crowd", "host": "h", "pid": 1, "threads": 1}'])
        assert probe.poll(10000) and probe.recv_multipart()[0] == b"vida/4 WELCOME", \
            "an allowed key was refused beside idle connections of its host"
        probe.close()
        ctx.term()
        # Beyond 64 that host's idle connections are closed, the oldest first, once they have
        # waited 2 s.
        wait_for(lambda: "more than 64 from this host waiting" in open(logpath).read(), 10,
                 "the idle connections beyond 64 to be closed")
        assert s.poll() is None, "the campaign ended before the bound was seen"
        # Every idle connection goes away before its handshake: each is a failed handshake.
        for c in idle:
            c.close()
        assert wait(s, 60, "secure scheduler") == 0
        assert wait(w, 30, "worker") == 0
    text = open(logpath, errors="replace").read()
    lines = [l for l in text.splitlines() if "refused" in l or "handshake" in l or "authenticated" in l]
    assert len(lines) <= 6, f"{len(lines)} log lines for 300 connections from one host:\n" + "\n".join(lines[:6])
    assert all(len(l) < 400 for l in lines), max(lines, key=len)
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'rack1'")[0][0] == 30


TESTS = [test_result_or_failure_from_another_session_is_dropped, test_credit_is_capped_by_threads_and_prefetch,
         test_out_of_range_results_are_bad_results, test_a_flood_from_a_peer_that_never_reads,
         test_a_message_whose_frames_never_end, test_a_message_of_empty_frames_that_never_ends,
         test_idle_connections_before_the_curve_handshake]

if __name__ == "__main__":
    passed, failed = harness.run([cleaned(t) for t in TESTS], ONLY)
    print(f"{passed} passed, {failed} failed")
    shutil.rmtree(TMP, ignore_errors=True)
    sys.exit(1 if failed else 0)
