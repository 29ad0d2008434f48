#!/usr/bin/python3
"""A thousand workers' worth of load on one scheduler: N simulated workers, one
DEALER socket each, all in this one process, speaking vida/4 to a real `vida scheduler` over TCP
loopback. A simulated worker runs nothing: it answers each JOB at once with a RESULT of zeros for
every job in it (credit = the jobs returned) and heartbeats once per heartbeat interval with the
jobs it holds.

Prints: jobs/s through the scheduler (every result persisted), lease latency p50/p99 (from a
worker's credit, "ready", to the JOB that answers it), the scheduler's CPU per heartbeat (a first
phase in which every worker only heartbeats), the scheduler's RSS (largest and at the end), and
starvation: the longest any worker waited for its first job after its first credit, against
2 heartbeat intervals.

This process is Python: at a few tens of thousands of messages per second it, not the scheduler,
is the limit; the jobs/s here are a floor for N workers, not the scheduler's ceiling
(bench_scheduler.py measures that with real workers).

Usage: load_test.py VIDA_BINARY SOURCE_DIR [--workers N] [--jobs J] [--heartbeat-phase S]
"""
import argparse
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time

import zmq


def rss_mb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def cpu_s(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def percentile(sorted_values, q):
    if not sorted_values:
        return float("nan")
    return sorted_values[min(len(sorted_values) - 1, int(q * len(sorted_values)))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("vida")
    ap.add_argument("src")
    ap.add_argument("--workers", type=int, default=500)
    ap.add_argument("--jobs", type=int, default=200000)
    ap.add_argument("--heartbeat-phase", type=float, default=3.0, help="seconds of heartbeats only")
    a = ap.parse_args()

    # A result row: job, cpu_s, then every output of engine/dynamics/result_schema.h, all zero.
    outputs = re.findall(r"X\((long|double),\s*(\w+),", open(os.path.join(a.src, "engine/dynamics/result_schema.h")).read())
    fields = ["job", "cpu_s"] + [name for _, name in outputs]
    zeros = [0.0] + [0 if kind == "long" else 0.0 for kind, _ in outputs]

    tmp = tempfile.mkdtemp(prefix="vida-load-")
    model = open(os.path.join(a.src, "configs", "demo.yaml")).read().split("model:")[1].split("records:")[0]
    cfg = os.path.join(tmp, "load.yaml")
    heartbeat_s = 1.0
    open(cfg, "w").write(f"""campaign: {{name: load}}
model:{model}records:
  synthetic: {{count: 1, duration: 2}}
design: {{type: benchmark, jobs: {a.jobs}}}
execution: {{heartbeat_s: {heartbeat_s}, liveness: 5, batch_size: 4096}}
""")
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    db = os.path.join(tmp, "load.db")
    logpath = os.path.join(tmp, "load.log")
    log = open(logpath, "w")
    sched = subprocess.Popen([a.vida, "scheduler", "--allow-test-jobs", cfg, "--db", db, "--bind", f"tcp://127.0.0.1:{port}",
                              "--quiet"], stdout=log, stderr=log)
    while "listening on" not in open(logpath).read():
        if sched.poll() is not None:
            sys.exit("scheduler failed: " + open(logpath).read())
        time.sleep(0.05)

    ctx = zmq.Context(io_threads=1)
    socks = []
    poller = zmq.Poller()
    for i in range(a.workers):
        d = ctx.socket(zmq.DEALER)
        d.setsockopt(zmq.LINGER, 0)
        d.setsockopt(zmq.RCVHWM, 0)
        d.setsockopt(zmq.SNDHWM, 0)
        d.connect(f"tcp://127.0.0.1:{port}")
        d.send_multipart([b"vida/4 HELLO", json.dumps({"worker": f"sim{i}", "host": "load", "pid": i, "threads": 1}).encode()])
        socks.append(d)
        poller.register(d, zmq.POLLIN)
    index = {d: i for i, d in enumerate(socks)}
    welcomed = set()
    end = time.time() + 60
    while len(welcomed) < a.workers and time.time() < end:
        for d, _ in poller.poll(100):
            while d.poll(0):
                if d.recv_multipart()[0] == b"vida/4 WELCOME":
                    welcomed.add(index[d])
    if len(welcomed) < a.workers:
        sys.exit(f"only {len(welcomed)} of {a.workers} simulated workers were welcomed")

    # Phase 1: heartbeats only (no credit, so no jobs): the scheduler's cost per heartbeat, its
    # own heartbeats to every peer and their store updates included.
    empty = json.dumps({"held": [], "running": []}).encode()
    cpu0, t0, beats = cpu_s(sched.pid), time.time(), 0
    next_beat = t0
    while time.time() - t0 < a.heartbeat_phase:
        if time.time() >= next_beat:
            for d in socks:
                d.send_multipart([b"vida/4 HEARTBEAT", empty])
            beats += a.workers
            next_beat += heartbeat_s
        for d, _ in poller.poll(20):
            while d.poll(0):
                d.recv_multipart()
    hb_cpu = cpu_s(sched.pid) - cpu0
    hb_wall = time.time() - t0

    # Phase 2: every worker is ready (credit 2, its WELCOME's threads x prefetch) and answers each
    # JOB at once.
    held = [set() for _ in socks]
    ready_at = [None] * a.workers  # when its last credit went out, still unanswered
    first_ready = [None] * a.workers
    first_job = [None] * a.workers
    latencies = []
    results = 0
    rss_max = 0.0
    start = time.time()
    for i, d in enumerate(socks):
        d.send_multipart([b"vida/4 CREDIT", b'{"credit": 2}'])
        ready_at[i] = first_ready[i] = time.time()
    next_beat = time.time() + heartbeat_s
    next_rss = time.time()
    done = False
    while not done:
        now = time.time()
        if now >= next_rss:
            try:
                rss_max = max(rss_max, rss_mb(sched.pid))
            except OSError:
                pass
            next_rss = now + 0.2
        if now >= next_beat:
            for i, d in enumerate(socks):
                d.send_multipart([b"vida/4 HEARTBEAT", json.dumps({"held": sorted(held[i]), "running": []}).encode()])
            next_beat += heartbeat_s
        if sched.poll() is not None:
            break
        for d, _ in poller.poll(50):
            i = index[d]
            while d.poll(0):
                frames = d.recv_multipart()
                if frames[0] == b"vida/4 BYE":
                    done = b"campaign complete" in frames[1]
                    continue
                if frames[0] != b"vida/4 JOB":
                    continue
                t = time.time()
                if ready_at[i] is not None:
                    latencies.append(t - ready_at[i])
                    ready_at[i] = None
                if first_job[i] is None:
                    first_job[i] = t
                ids = [j["id"] for j in json.loads(frames[1])["jobs"]]
                rows = [[job] + zeros for job in ids]
                d.send_multipart([b"vida/4 RESULT", json.dumps({"results": rows, "fields": fields, "credit": len(ids)}).encode()])
                results += len(ids)
                ready_at[i] = time.time()
    wall = time.time() - start
    try:
        rss_end = rss_mb(sched.pid)
    except OSError:
        rss_end = float("nan")
    sched.wait(timeout=60)
    for d in socks:
        d.close()
    ctx.term()
    import sqlite3
    stored, distinct = sqlite3.connect(db).execute("SELECT count(*), count(DISTINCT job_seq) FROM results").fetchone()
    latencies.sort()
    waits = [first_job[i] - first_ready[i] for i in range(a.workers) if first_job[i] is not None]
    starved = sum(1 for i in range(a.workers) if first_job[i] is None or first_job[i] - first_ready[i] > 2 * heartbeat_s)
    print(f"load_test: {a.workers} simulated workers (one DEALER each, one Python process) on one scheduler, "
          f"{a.jobs} benchmark jobs over TCP loopback, every result persisted")
    print(f"  jobs/s: {stored / wall:,.0f} ({stored} results stored, {distinct} distinct, in {wall:.2f} s; the Python side is the limit)")
    print(f"  lease latency (ready -> JOB): p50 {percentile(latencies, 0.5) * 1e3:.2f} ms, "
          f"p99 {percentile(latencies, 0.99) * 1e3:.2f} ms over {len(latencies)} leases")
    print(f"  heartbeat handling: {hb_cpu / max(beats, 1) * 1e6:.1f} us of scheduler CPU per worker heartbeat "
          f"({beats} heartbeats in {hb_wall:.1f} s, {hb_cpu:.3f} s CPU, its own heartbeats and worker rows included)")
    print(f"  scheduler RSS: {rss_max:.1f} MB at most, {rss_end:.1f} MB at the end")
    print(f"  starvation: longest wait for a first job {max(waits) * 1e3 if waits else float('nan'):.1f} ms; "
          f"workers without a job within 2 heartbeats: {starved} of {a.workers}")
    log.close()
    return 0 if stored == a.jobs and distinct == a.jobs and starved == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
