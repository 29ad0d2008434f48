#!/usr/bin/python3
"""Admission and bounded peers: connections that never authenticate beside an allowed worker,
many workers with one key on one host (one Slurm node, a NAT), names of megabytes and a status
reader in a loop, and many messages that never end. Hostile peers are python3-zmq sockets and
plain TCP sockets on loopback; every case checks what an honest worker still gets.

Usage: admission_test.py VIDA_BINARY SOURCE_DIR [CASE-SUBSTRING]
"""
import json
import os
import select
import shutil
import signal
import socket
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
TMP = tempfile.mkdtemp(prefix="vida-admission-test-")
harness.setup(VIDA, SRC, TMP)


def listening(logpath):
    wait_for(lambda: "listening on" in open(logpath, errors="replace").read(), 30, "the scheduler to listen")


class IdleCrowd:
    """`count` TCP connections from `source` that never start a handshake; `keep()` opens a new
    one for each the scheduler has closed, as an attacker would."""

    def __init__(self, port, source, count):
        self.port, self.source = port, source
        self.open = [self.connect() for _ in range(count)]
        self.closed = 0

    def connect(self):
        return socket.create_connection(("127.0.0.1", self.port), source_address=(self.source, 0))

    def closed_by_peer(self):
        """Forgets the connections the scheduler has closed; returns how many are left open."""
        readable, _, _ = select.select(self.open, [], [], 0)
        for c in readable:
            try:
                gone = c.recv(4096, socket.MSG_DONTWAIT) == b""
            except (BlockingIOError, InterruptedError):
                gone = False
            except OSError:
                gone = True
            if gone:
                c.close()
                self.open.remove(c)
                self.closed += 1
        return len(self.open)

    def keep(self, count):
        while self.closed_by_peer() < count:
            self.open.append(self.connect())

    def close(self):
        for c in self.open:
            c.close()
        self.open = []


def hello(name, host="h"):
    return [b"vida/4 HELLO", json.dumps({"worker": name, "host": host, "pid": 1, "threads": 1}).encode()]


# ---- pre-authentication connections cannot push allowed workers out ----

def test_idle_connections_beside_an_allowed_worker():
    keys, wkeys = curve_keys("crowd")
    cfg = bench_config("crowd", 600, 0.01)
    dbf = os.path.join(TMP, "crowd.db")
    port = free_port()
    logpath = os.path.join(TMP, "crowd.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log, extra=("--keys", keys))
        listening(logpath)
        # 70 connections from the workers' own host that never shake hands, reopened as soon as
        # the scheduler closes one; another host holds 100 the same way.
        crowd = IdleCrowd(port, "127.0.0.1", 70)
        other = IdleCrowd(port, "127.0.0.2", 100)
        w = worker(port, 2, log, "rack1", extra=("--keys", wkeys, "--key-name", "rack1"))

        def ran(jobs):
            def predicate():
                crowd.keep(70)
                other.closed_by_peer()
                return rows(dbf, "SELECT count(*) FROM results WHERE worker = 'rack1'")[0][0] >= jobs
            return predicate

        try:
            wait_for(ran(100), 20, "the allowed worker to run jobs beside 70 idle connections")
            # A host keeps at most 64 connections that have not authenticated: the oldest go first.
            wait_for(lambda: ran(0)() and other.closed_by_peer() <= 64, 10, "the other host's surplus to be closed")
            assert s.poll() is None, "the campaign ended before the bound was seen"
            assert other.closed >= 36, other.closed
            wait_for(ran(600), 30, "the allowed worker to run its 600 jobs beside 70 idle connections")
        finally:
            print(f"    the allowed worker ran {rows(dbf, 'SELECT count(*) FROM results')[0][0]} of 600 jobs; "
                  f"{crowd.closed} of the crowd's connections and {other.closed} of the other host's closed")
        crowd.close()
        other.close()
        assert wait(s, 30, "secure scheduler") == 0
        assert wait(w, 30, "worker") == 0
    text = open(logpath, errors="replace").read()
    assert "not authenticated" in text and "127.0.0.2" in text, text[-2000:]
    lines = [l for l in text.splitlines() if "refused" in l or "handshake" in l or "closed" in l]
    assert len(lines) <= 12, f"{len(lines)} log lines for 170 idle connections:\n" + "\n".join(lines[:12])


def test_two_hundred_workers_with_one_key_on_one_host():
    import zmq
    keys, wkeys = curve_keys("node")
    cfg = bench_config("node", 50, 0)
    dbf = os.path.join(TMP, "node.db")
    port = free_port()
    logpath = os.path.join(TMP, "node.log")
    ctx = zmq.Context()
    peers = []
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log, extra=("--keys", keys))
        listening(logpath)
        # One big node: 200 tasks, one key, one address, all starting at once. They are peers of
        # one process here, doing the CURVE handshake and HELLO as `vida worker` does: 200 worker
        # processes would share this machine's 2 cores with the scheduler.
        start = time.time()
        for i in range(200):
            d = curve_dealer(ctx, f"tcp://127.0.0.1:{port}", keys, wkeys)
            d.send_multipart(hello(f"task{i}", "node-1"))
            peers.append(d)
        welcomed = set()
        end = time.time() + 30
        while len(welcomed) < len(peers) and time.time() < end:
            for i, d in enumerate(peers):
                while i not in welcomed and d.poll(0):
                    if d.recv_multipart()[0] == b"vida/4 WELCOME":
                        welcomed.add(i)
            if len(welcomed) < len(peers):
                zmq.select(peers, [], [], 0.1)
        print(f"    {len(welcomed)} of 200 workers with one key on one host admitted in {time.time() - start:.1f} s")
        assert len(welcomed) == 200, f"{len(welcomed)} of 200 workers with one key on one host admitted"
        for d in peers:
            d.close()
        w = worker(port, 2, log, "rack1", extra=("--keys", wkeys, "--key-name", "rack1"))
        assert wait(s, 30, "secure scheduler") == 0
        assert wait(w, 30, "worker") == 0
    ctx.term()
    assert rows(dbf, "SELECT count(*) FROM workers WHERE host = 'node-1'")[0][0] == 200
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 50


# ---- names of megabytes, escapes, and a status reader in a loop ----

def honest_rate(dbf, seconds, during=None):
    """Results of the worker 'honest' per second over `seconds`, with `during(deadline)` run
    meanwhile (it returns at the deadline)."""
    def count():
        return rows(dbf, "SELECT count(*) FROM results WHERE worker = 'honest'")[0][0]
    start, c0 = time.time(), count()
    if during:
        during(start + seconds)
    else:
        time.sleep(seconds)  # a measurement window, not a wait for an event
    return (count() - c0) / (time.time() - start)


def test_long_names_and_status_requests_in_a_loop():
    import zmq
    cfg = bench_config("names", 20000, 0.005)  # more than the case needs: it ends with SIGTERM
    dbf = os.path.join(TMP, "names.db")
    port = free_port()
    logpath = os.path.join(TMP, "names.log")
    ctx = zmq.Context()
    escape = "evil\x1b[2J\x1b]0;owned\x07\x9b31m"
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        listening(logpath)
        w = worker(port, 2, log, "honest")
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 100, 20, "the honest worker to run")
        before = honest_rate(dbf, 1.5)
        # 60 sessions say HELLO with 4 MB names and hosts; one with terminal escapes in its name.
        huge = "x" * (4 << 20)
        liars = []
        for name, host in [(f"{i}{huge}", huge) for i in range(60)] + [("y" * 256, "h")]:
            d = ctx.socket(zmq.DEALER)
            d.setsockopt(zmq.LINGER, 0)
            d.connect(f"tcp://127.0.0.1:{port}")
            d.send_multipart(hello(name, host))
            liars.append(d)
        evil = ctx.socket(zmq.DEALER)
        evil.setsockopt(zmq.LINGER, 0)
        evil.connect(f"tcp://127.0.0.1:{port}")
        evil.send_multipart(hello(escape, escape))
        assert evil.poll(10000) and evil.recv_multipart()[0] == b"vida/4 WELCOME", "no WELCOME for a short name"
        def handled():  # refused, or (before names were bounded) stored
            refused = open(logpath, errors="replace").read().count("refused a message")
            return refused + rows(dbf, "SELECT count(*) FROM workers WHERE length(CAST(id AS BLOB)) > 255")[0][0] \
                >= len(liars)

        wait_for(handled, 60, "the long names to be handled")
        # Three readers ask for the status every 0.1 s, five times the rate a reader is answered.
        readers = []
        for _ in range(3):
            r = ctx.socket(zmq.DEALER)
            r.setsockopt(zmq.LINGER, 0)
            r.connect(f"tcp://127.0.0.1:{port}")
            readers.append(r)
        replies = [0, 0, 0]

        def spam(deadline):
            while time.time() < deadline:
                for r in readers:
                    r.send_multipart([b"vida/4 STATUS_REQUEST", b"{}"])
                paced = time.time() + 0.1
                while time.time() < paced:
                    for i, r in enumerate(readers):
                        while r.poll(0):
                            replies[i] += r.recv_multipart()[0] == b"vida/4 STATUS"
                    zmq.select(readers, [], [], max(0.0, paced - time.time()))

        window = 4.0
        during = honest_rate(dbf, window, spam)
        start = time.time()
        r = subprocess.run([VIDA, "status", "--connect", f"tcp://127.0.0.1:{port}", "--json"], capture_output=True,
                           text=True, timeout=30)
        asked = time.time() - start
        size = sum(os.path.getsize(p) for p in (dbf, dbf + "-wal") if os.path.exists(p))
        print(f"    honest worker {before:.0f} jobs/s before, {during:.0f} jobs/s under the status readers, "
              f"lost {open(logpath, errors='replace').read().count('worker honest lost')} times; replies per "
              f"reader {replies} in {window:.0f} s; status --connect {asked:.2f} s; database {size / 1e6:.1f} MB, "
              f"log {os.path.getsize(logpath) / 1e6:.2f} MB")
        sys.stdout.flush()
        for d in liars + readers + [evil]:
            d.close()
        s.send_signal(signal.SIGTERM)
        assert wait(s, 30, "scheduler") == 3  # interrupted, resumable
        w.send_signal(signal.SIGTERM)
        wait(w, 30, "worker")
    ctx.term()
    text = open(logpath, errors="replace").read()
    start = time.time()
    st = subprocess.run([VIDA, "status", "--db", dbf], capture_output=True, timeout=60)
    took = time.time() - start
    out = st.stdout.decode("utf-8", errors="replace")
    print(f"    vida status --db {took:.2f} s")
    assert "worker honest lost" not in text, [l for l in text.splitlines() if "honest lost" in l]
    assert during >= 0.5 * before, f"the honest worker ran {during:.0f} jobs/s under status readers, {before:.0f} before"
    assert all(1 <= n <= window / 0.5 + 2 for n in replies), f"replies per reader: {replies}"
    assert r.returncode == 0 and asked < 5, f"vida status --connect took {asked:.1f} s: {r.stderr}"
    live = json.loads(r.stdout)
    assert all(len(w["worker"].encode()) <= 255 and len(w["host"].encode()) <= 255 for w in live["workers"])
    # Nothing of the 4 MB names was stored or logged; the log says why they were refused.
    assert os.path.getsize(logpath) < 1 << 20, f"log of {os.path.getsize(logpath)} bytes"
    assert size < 20 << 20, f"database of {size} bytes"
    assert rows(dbf, "SELECT max(length(CAST(id AS BLOB))), max(length(CAST(host AS BLOB))) FROM workers")[0] <= (255, 255)
    assert "HELLO: a body of 8388" in text and "HELLO: field 'worker' is longer than 255 bytes" in text, text[-3000:]
    # Printed escaped: in the log and by vida status, no raw control character.
    assert "\x1b" not in text and "\x07" not in text and "\u009b" not in text
    assert "evil\\x1b[2J" in text, [l for l in text.splitlines() if "evil" in l]
    assert st.returncode == 0, st.stderr
    assert "\x1b" not in out and "\x07" not in out and "\u009b" not in out, out
    assert "evil\\x1b[2J" in out, out
    assert took < 5, f"vida status --db took {took:.1f} s"


# ---- messages that never end, on many connections ----

def test_twenty_messages_that_never_end():
    cfg = bench_config("endless20", 20, 0.05)
    dbf = os.path.join(TMP, "endless20.db")
    port = free_port()
    logpath = os.path.join(TMP, "endless20.log")
    frames = b"\x01\x00" * (1 << 15)  # empty frames marked MORE, 2 bytes each on the wire
    limit = 20 << 20
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        listening(logpath)
        base = memory_mb(s.pid, "VmRSS")
        conns = [zmtp_dealer(port) for _ in range(20)]
        for c in conns:
            c.setblocking(False)
        sent = {c: 0 for c in conns}
        live = set(conns)
        end = time.time() + 40
        growth = 0
        while live and time.time() < end and growth < 1500:
            readable, writable, _ = select.select(list(live), list(live), [], 0.05)
            for c in readable:  # the scheduler's READY, then the end of a connection it cut
                try:
                    if c.recv(4096) == b"":
                        live.discard(c)
                except BlockingIOError:
                    pass
                except OSError:
                    live.discard(c)
            for c in writable:
                if c not in live:
                    continue
                try:
                    sent[c] += c.send(frames[sent[c] % len(frames):])
                except BlockingIOError:
                    continue
                except OSError:  # cut by the scheduler
                    live.discard(c)
                    continue
                if sent[c] >= limit:
                    live.discard(c)
            growth = memory_mb(s.pid, "VmHWM") - base
        for c in conns:
            c.close()
        uncut = sum(1 for n in sent.values() if n >= limit)
        print(f"    {sum(sent.values()) >> 20} MiB sent on 20 connections, {uncut} reached {limit >> 20} MiB; "
              f"scheduler peak {growth:.0f} MB above its start")
        assert growth < 1000, f"20 endless messages cost the scheduler {growth:.0f} MB"
        assert uncut == 0, f"{uncut} of 20 connections sent {limit >> 20} MiB without being cut"
        wait_for(lambda: "frames that never end" in open(logpath).read(), 10, "the connections to be cut")
        w = worker(port, 2, log, "honest")
        assert wait(s, 60, "scheduler") == 0
        assert wait(w, 30, "worker") == 0
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'honest'")[0][0] == 20


TESTS = [test_idle_connections_beside_an_allowed_worker, test_two_hundred_workers_with_one_key_on_one_host,
         test_long_names_and_status_requests_in_a_loop, test_twenty_messages_that_never_end]

if __name__ == "__main__":
    passed, failed = harness.run([cleaned(t) for t in TESTS], ONLY)
    print(f"{passed} passed, {failed} failed")
    if not os.environ.get("VIDA_KEEP"):
        shutil.rmtree(TMP, ignore_errors=True)
    sys.exit(1 if failed else 0)
