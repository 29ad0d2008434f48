#!/usr/bin/python3
"""Scheduler overhead with every result persisted, and the whole workflow: N trivial jobs (the benchmark job kind,
no simulation) through 2 and then 8 `vida worker` processes over TCP on loopback. Prints jobs/s
(target >= 100,000 through 2 workers), the scheduler's RSS as the campaign passes 10 %, 50 % and 100 %
(flat is the target), the database size; then 500 simulated workers (bench/load_test.py), the 10^7-job
expansion (--ten-million: minutes), and the paper's 15 x 12 CCD (configs/paper.yaml) embedded.

With --baseline OTHER_VIDA (e.g. a build of main) the 2- and 8-worker runs alternate between the two binaries
(baseline, this, baseline, this) on the same machine and print the ratio of the medians.

Baselines named by the issue: 46,221 jobs/s through 2 workers before batching (main, idle machine), Dask
distributed ~500 tasks/s here, a bare ROUTER/DEALER loop ~80,000 messages/s.

Usage: bench_scheduler.py VIDA_BINARY SOURCE_DIR [JOBS] [--baseline OTHER_VIDA] [--runs N] [--ten-million]
                          [--simulated N] [--skip-workflows]
"""
import os
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time

import argparse

ap = argparse.ArgumentParser()
ap.add_argument("vida")
ap.add_argument("src")
ap.add_argument("jobs", type=int, nargs="?", default=100000)
ap.add_argument("--baseline", help="another vida binary to alternate with (e.g. main's)")
ap.add_argument("--runs", type=int, default=2, help="runs of each binary with --baseline")
ap.add_argument("--ten-million", action="store_true", help="also expand a 10^7-job campaign (minutes, ~1.5 GB)")
ap.add_argument("--big-jobs", type=int, default=10_000_000, help="jobs of the --ten-million campaign")
ap.add_argument("--big-run", action="store_true",
                help="with --ten-million: then run its jobs through 2 workers to the end (the scheduler under "
                     "/usr/bin/time -v: wall, CPU, peak RSS)")
ap.add_argument("--big-db", help="with --ten-million: the database path (default: in the temporary folder; kept)")
ap.add_argument("--simulated", type=int, default=500, help="simulated workers for load_test.py (0: skip)")
ap.add_argument("--skip-workflows", action="store_true", help="skip the paper and demo workflows")
args = ap.parse_args()
vida, src, jobs = args.vida, args.src, args.jobs
tmp = tempfile.mkdtemp(prefix="vida-bench-")
model = open(os.path.join(src, "configs", "demo.yaml")).read().split("model:")[1].split("records:")[0]
cfg = os.path.join(tmp, "bench.yaml")
open(cfg, "w").write(f"""campaign: {{name: bench}}
model:{model}records:
  synthetic: {{count: 1, duration: 2}}
design: {{type: benchmark, jobs: {jobs}}}
execution: {{heartbeat_s: 1.0, liveness: 5, batch_size: 4096}}
""")


def rss_mb(pid):
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def load(nworkers, binary=None, tag=""):
    """The campaign through `nworkers` worker processes (one thread each); returns jobs/s."""
    binary = binary or vida
    db = os.path.join(tmp, f"bench-{nworkers}{tag}.db")
    for p in (db, db + "-wal", db + "-shm"):
        if os.path.exists(p):
            os.remove(p)
    s = socket.socket(); s.bind(("127.0.0.1", 0)); port = s.getsockname()[1]; s.close()
    logpath = os.path.join(tmp, f"bench-{nworkers}.log")
    log = open(logpath, "w")
    t_setup = time.time()
    sched = subprocess.Popen([binary, "scheduler", "--allow-test-jobs", cfg, "--db", db, "--bind", f"tcp://127.0.0.1:{port}", "--quiet"],
                             stdout=log, stderr=log)
    # Wait until the jobs are in the database and the socket listens.
    while True:
        time.sleep(0.05)
        if "listening on" in open(logpath).read():
            break
        if sched.poll() is not None:
            sys.exit("scheduler failed: " + open(logpath).read())
    setup_s = time.time() - t_setup
    workers = [subprocess.Popen([binary, "worker", "--allow-test-jobs", "--connect", f"tcp://127.0.0.1:{port}", "--threads", "1",
                                 "--name", f"b{i}"], stdout=log, stderr=log) for i in range(nworkers)]
    marks = {int(jobs * f): None for f in (0.1, 0.5, 1.0)}
    last_rss = float("nan")
    conn = sqlite3.connect(db, timeout=30)
    start = time.time()
    while sched.poll() is None:
        try:
            done = conn.execute("SELECT count(*) FROM results").fetchone()[0]
        except sqlite3.Error:
            done = 0
        try:
            r = rss_mb(sched.pid)  # nan once the scheduler is a zombie
        except OSError:
            break
        if r == r:
            last_rss = r
        for m in marks:
            if marks[m] is None and done >= m:
                marks[m] = last_rss
        time.sleep(0.1)
    wall = time.time() - start
    for m in marks:  # the scheduler exits at 100 %: its last reading stands for it
        if marks[m] is None:
            marks[m] = last_rss
    for w in workers:
        w.wait()
    first, last, n = conn.execute("SELECT min(received_at), max(received_at), count(*) FROM results").fetchone()
    distinct = conn.execute("SELECT count(DISTINCT job_seq) FROM results").fetchone()[0]
    rate = (n - 1) / (last - first) if last > first else float("nan")
    size_mb = sum(os.path.getsize(p) for p in (db, db + "-wal") if os.path.exists(p)) / 2**20
    print(f"bench_scheduler{tag}: {n} trivial jobs ({distinct} distinct), {nworkers} worker processes over TCP loopback, "
          f"results persisted (WAL), {binary}")
    print(f"  setup (expand + insert {jobs} jobs): {setup_s:.2f} s")
    cores = os.cpu_count()
    if nworkers <= cores:
        verdict = f"target >= 100,000 -> {'met' if rate >= 100000 else 'NOT MET'}; vs 46,221 (main, idle machine): {rate / 46221:.2f} x"
    else:
        verdict = f"({nworkers} worker processes and the scheduler share {cores} cores: oversubscribed, no target)"
    print(f"  throughput: {rate:,.0f} jobs/s first-to-last result ({wall:.2f} s wall)   {verdict}")
    print(f"  vs Dask distributed (~500 tasks/s): {rate / 500:.0f} x;  vs bare ROUTER/DEALER (~80,000/s): {rate / 80000:.2f} x")
    print("  scheduler RSS: " + ", ".join(f"{m:,} jobs {v:.1f} MB" for m, v in marks.items() if v is not None))
    print(f"  database: {size_mb:.1f} MB ({size_mb * 2**20 / max(n, 1):.0f} bytes per job)")
    return rate


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if len(v) % 2 else (v[len(v) // 2 - 1] + v[len(v) // 2]) / 2


print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start")
for nw in (2, 8):
    if args.baseline:
        base, this = [], []
        for r in range(args.runs):  # alternating, so that the machine's load falls on both alike
            base.append(load(nw, args.baseline, f" [baseline run {r + 1}]"))
            this.append(load(nw, vida, f" [this run {r + 1}]"))
        print(f"{nw} workers: median {median(this):,.0f} jobs/s vs baseline {median(base):,.0f} jobs/s: "
              f"{median(this) / median(base):.2f} x (runs: this {', '.join(f'{x:,.0f}' for x in this)}; "
              f"baseline {', '.join(f'{x:,.0f}' for x in base)}; load average now {os.getloadavg()[0]:.1f})")
    else:
        load(nw)

if args.simulated > 0:
    subprocess.run([sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), "load_test.py"), vida, src,
                    "--workers", str(args.simulated)])

if args.ten_million:
    n = args.big_jobs
    big = os.path.join(tmp, "big.yaml")
    open(big, "w").write(open(cfg).read().replace(f"jobs: {jobs}", f"jobs: {n}"))
    bdb = args.big_db or os.path.join(tmp, "big.db")
    for p in (bdb, bdb + "-wal", bdb + "-shm"):
        if os.path.exists(p):
            os.remove(p)
    logpath = os.path.join(tmp, "big.log")
    timepath = os.path.join(tmp, "big.time")
    s = socket.socket(); s.bind(("127.0.0.1", 0)); port = s.getsockname()[1]; s.close()
    t0 = time.time()
    cmd = [vida, "scheduler", "--allow-test-jobs", big, "--db", bdb, "--bind", f"tcp://127.0.0.1:{port}", "--quiet"]
    sched = subprocess.Popen(cmd, stdout=open(logpath, "w"), stderr=subprocess.STDOUT)
    # The rows committed so far (max(seq): the table's last page), read once a second: the insert rate as the table
    # grows. A fresh expansion builds the id index after its rows, so the last step is the sort, without rows.
    poll = None
    marks, last = [], (t0, 0)
    while "listening on" not in open(logpath).read():
        if sched.poll() is not None:
            sys.exit("scheduler failed: " + open(logpath).read())
        time.sleep(0.2)
        try:
            poll = poll or (sqlite3.connect(f"file:{bdb}?mode=ro", uri=True, timeout=1) if os.path.exists(bdb) else None)
            rows = poll.execute("SELECT coalesce(max(seq), 0) FROM jobs").fetchone()[0] if poll else 0
        except sqlite3.Error:
            continue
        if rows >= (len(marks) + 1) * n // 10:
            now = time.time()
            marks.append((rows, now - t0, (rows - last[1]) / max(now - last[0], 1e-9)))
            last = (now, rows)
    expand_s = time.time() - t0
    if poll:
        poll.close()
    for rows, at, rate in marks:
        print(f"  {rows:>12,} rows committed at {at:7.1f} s: {rate:9,.0f} jobs/s since the previous line")
    if marks:
        print(f"  the last row to 'listening on' (the id index built, the commit): {expand_s - marks[-1][1]:.1f} s")
    hwm = [int(l.split()[1]) / 1024 for l in open(f"/proc/{sched.pid}/status") if l.startswith("VmHWM:")][0]
    t1 = time.time()
    r = subprocess.run([vida, "status", "--connect", f"tcp://127.0.0.1:{port}"], capture_output=True, text=True)
    connect_s = time.time() - t1
    sched.terminate()
    sched.wait()
    t1 = time.time()
    r2 = subprocess.run([vida, "status", "--db", bdb], capture_output=True, text=True)
    status_s = time.time() - t1
    size = sum(os.path.getsize(p) for p in (bdb, bdb + "-wal") if os.path.exists(p))
    print(f"{n:,} jobs: expansion streamed to the database in {expand_s:.1f} s (peak RSS {hwm:.0f} MB, target < 300 MB -> "
          f"{'met' if hwm < 300 else 'NOT MET'}); {size / 2**20:,.0f} MB, {size / n:.0f} bytes per job")
    print(f"  vida status --db: {status_s:.2f} s (target < 1 s -> {'met' if status_s < 1 else 'NOT MET'}), exit {r2.returncode}: "
          f"{r2.stdout.splitlines()[1] if r2.returncode == 0 else r2.stderr.strip()}")
    print(f"  vida status --connect (the running scheduler): {connect_s:.2f} s, exit {r.returncode}")
    if args.big_run:
        # The expanded campaign resumed (a restart re-expands into the full table: every id looked up, none
        # inserted) and run to the end through 2 worker processes.
        print(f"  load average {os.getloadavg()[0]:.1f}; running the {n:,} jobs through 2 workers", flush=True)
        t1 = time.time()
        sched = subprocess.Popen(["/usr/bin/time", "-v", "-o", timepath] + cmd, stdout=open(logpath, "w"),
                                 stderr=subprocess.STDOUT)
        while "listening on" not in open(logpath).read():
            if sched.poll() is not None:
                sys.exit("scheduler failed: " + open(logpath).read())
            time.sleep(0.2)
        resume_s = time.time() - t1
        workers = [subprocess.Popen([vida, "worker", "--allow-test-jobs", "--connect", f"tcp://127.0.0.1:{port}",
                                     "--threads", "1", "--name", f"big{i}"], stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL) for i in range(2)]
        sched.wait()
        run_s = time.time() - t1
        for w in workers:
            w.wait()
        c = sqlite3.connect(bdb)
        done, first, last_at = c.execute("SELECT count(*), min(received_at), max(received_at) FROM results").fetchone()
        c.close()
        tv = {k.strip(): v.strip() for k, v in (l.split(": ", 1) for l in open(timepath) if ": " in l)}
        size = sum(os.path.getsize(p) for p in (bdb, bdb + "-wal") if os.path.exists(p))
        print(f"  resumed (re-expansion into the full table) in {resume_s:.1f} s; {done:,} results in {run_s:.1f} s "
              f"wall from the restart, {(done - 1) / (last_at - first):,.0f} jobs/s first to last result")
        print(f"  scheduler (/usr/bin/time -v): {tv.get('Elapsed (wall clock) time (h:mm:ss or m:ss)')} wall, "
              f"{float(tv.get('User time (seconds)', 'nan')) + float(tv.get('System time (seconds)', 'nan')):.1f} s CPU, "
              f"peak RSS {int(tv.get('Maximum resident set size (kbytes)', '0')) / 1024:.0f} MB; exit {sched.returncode}")
        print(f"  database at the end: {size / 2**20:,.0f} MB, {size / n:.0f} bytes per job")
        t1 = time.time()
        r3 = subprocess.run([vida, "status", "--db", bdb], capture_output=True, text=True)
        print(f"  vida status --db on {done:,} results: {time.time() - t1:.2f} s, exit {r3.returncode}")
    if not args.big_db:
        for p in (bdb, bdb + "-wal", bdb + "-shm"):
            if os.path.exists(p):
                os.remove(p)

if args.skip_workflows:
    sys.exit(0)

paper = os.path.join(src, "configs", "paper.yaml")
if os.path.exists(os.path.join(src, "..", "shared", "records", "index.json")):
    pdb = os.path.join(tmp, "paper.db")
    t0 = time.time()
    r = subprocess.run([vida, "run", paper, "--db", pdb], capture_output=True, text=True)
    t = time.time() - t0
    pc = sqlite3.connect(pdb)
    done, cpu = pc.execute("SELECT count(*), sum(cpu_s) FROM results").fetchone()
    ccd = pc.execute("SELECT count(*) FROM jobs WHERE stage = 'campaign'").fetchone()[0]
    ida = pc.execute("SELECT count(*) FROM jobs WHERE stage = 'ida'").fetchone()[0]
    chosen = pc.execute("SELECT gap, cor, volume FROM design_choice WHERE chosen = 1").fetchone()
    print(f"paper workflow (configs/paper.yaml through vida run): {ccd} CCD + {ida} IDA simulations, surrogate, "
          f"Pareto, fragility in {t:.2f} s wall on {os.cpu_count()} cores ({cpu:.2f} s CPU)   target < 120 s -> "
          f"{'met' if t < 120 else 'NOT MET'}; chosen design gap {chosen[0]:.4g} m, COR {chosen[1]:.4g} (volume {chosen[2]:.0f})")
    print(f"  the paper's MATLAB: ~20 s per simulation (Table 3) -> ~{(ccd + ida) * 20 / 3600:.1f} h for the same runs")
else:
    print("paper workflow: skipped (../shared/records is absent)")
ddb = os.path.join(tmp, "demo.db")
t0 = time.time()
r = subprocess.run([vida, "run", os.path.join(src, "configs", "demo.yaml"), "--db", ddb], capture_output=True, text=True)
t = time.time() - t0
print(f"demo workflow (configs/demo.yaml, every stage): {t:.2f} s wall   target < 30 s -> {'met' if t < 30 else 'NOT MET'}")
