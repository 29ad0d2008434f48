"""Helpers shared by the multi-process tests (campaign_test.py, fault_test.py): configs,
processes, database queries. Loopback (or the test's own network namespaces) only."""
import hashlib
import os
import socket
import sqlite3
import subprocess
import sys
import time
import traceback

VIDA = SRC = TMP = MODEL = TEST_WORKER = None


def setup(vida, src, tmp):
    global VIDA, SRC, TMP, MODEL, TEST_WORKER
    VIDA, SRC, TMP = vida, src, tmp
    MODEL = open(os.path.join(SRC, "configs", "demo.yaml")).read().split("model:")[1].split("records:")[0]
    # The worker that dies or fails on the jobs it is told (tests/test_worker_main.cc), built
    # beside vida: ctest names it, a run by hand finds it in the build tree.
    TEST_WORKER = os.environ.get("VIDA_TEST_WORKER") or \
        os.path.join(os.path.dirname(os.path.abspath(VIDA)), "..", "tests", "vida_test_worker")


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def write(name, text):
    path = os.path.join(TMP, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def sim_config(name):
    return write(name + ".yaml", f"""campaign: {{name: {name}}}
model:{MODEL}records:
  synthetic: {{count: 2, seed: 5, duration: 8, dt: 0.005}}
design:
  type: grid
  factors: {{gap: [0.04, 0.06], cor: [0.3, 0.7], sa: [1.5, 2.5]}}
execution: {{heartbeat_s: 0.2, liveness: 10, max_attempts: 3, verify: {{fraction: 0}}}}
""")


def bench_config(name, jobs, work_s, extra="", execution="heartbeat_s: 0.2, liveness: 10, max_attempts: 3"):
    # Verification re-runs a random share of finished jobs: off unless the test asks for it, so
    # that each test's jobs take the same paths on every run.
    if "verify" not in execution:
        execution += ", verify: {fraction: 0}"
    return write(name + ".yaml", f"""campaign: {{name: {name}}}
model:{MODEL}records:
  synthetic: {{count: 1, duration: 2}}
design: {{type: benchmark, jobs: {jobs}, work_s: {work_s}{extra}}}
execution: {{{execution}}}
""")


def sha(path):
    """A database's content, WAL included: to check that nothing touched it."""
    h = hashlib.sha256()
    for p in (path, path + "-wal"):
        if os.path.exists(p):
            h.update(open(p, "rb").read())
    return h.hexdigest()


def db(path):
    return sqlite3.connect(path, timeout=10)


def rows(path, sql):
    with db(path) as c:
        return c.execute(sql).fetchall()


# The suites run benchmark (test) jobs, which vida runs only when told so on the command line.
TEST_JOBS = "--allow-test-jobs"


def scheduler(config, dbfile, port, log, host="127.0.0.1", extra=(), prefix=()):
    return subprocess.Popen([*prefix, VIDA, "scheduler", config, "--db", dbfile, "--bind", f"tcp://{host}:{port}",
                             "--quiet", TEST_JOBS, *extra], stdout=log, stderr=subprocess.STDOUT)


def worker(port, threads, log, name, host="127.0.0.1", extra=(), prefix=()):
    return subprocess.Popen([*prefix, VIDA, "worker", "--connect", f"tcp://{host}:{port}", "--threads", str(threads),
                             "--name", name, TEST_JOBS, *extra], stdout=log, stderr=subprocess.STDOUT)


def test_worker(port, threads, log, name, die_on=(), fail_on=(), host="127.0.0.1", extra=()):
    """`vida worker` whose process dies (exit 99) on the jobs `die_on` and which fails those of
    `fail_on` permanently (job ids: job_ids gives those of design points)."""
    assert os.access(TEST_WORKER, os.X_OK), f"{TEST_WORKER} is not built (VIDA_BUILD_TESTS=ON)"
    flags = [a for j in die_on for a in ("--die-on", j)] + [a for j in fail_on for a in ("--fail-on", j)]
    return subprocess.Popen([TEST_WORKER, "--connect", f"tcp://{host}:{port}", "--threads", str(threads),
                             "--name", name, TEST_JOBS, *flags, *extra], stdout=log, stderr=subprocess.STDOUT)


def job_ids(dbfile, points, timeout=60):
    """The ids of the jobs of design points `points` (in that order), once the scheduler starting
    on `dbfile` has stored them. Read-only: the file is never made here."""
    found = {}

    def stored():
        if not os.path.exists(dbfile):
            return False
        with sqlite3.connect(f"file:{dbfile}?mode=ro", uri=True, timeout=10) as c:
            marks = ",".join("?" * len(points))
            found.update(c.execute(f"SELECT design_point, id FROM jobs WHERE design_point IN ({marks})",
                                   list(points)).fetchall())
        return len(found) == len(points)

    wait_for(stored, timeout, f"the jobs of design points {list(points)}")
    return [found[p] for p in points]


def wait(proc, timeout, what):
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise AssertionError(f"{what} did not finish within {timeout} s")


def wait_for(predicate, timeout, what):
    end = time.time() + timeout
    while time.time() < end:
        try:
            if predicate():
                return
        except sqlite3.Error:
            pass
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def one_row_per_job(dbfile):
    total = rows(dbfile, "SELECT count(*) FROM jobs")[0][0]
    results = rows(dbfile, "SELECT count(*), count(DISTINCT job_id) FROM results")[0]
    done = rows(dbfile, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0]
    integrity = rows(dbfile, "PRAGMA integrity_check")[0][0]
    return total, results, done, integrity


# Every output of a RESULT (engine/dynamics/result_schema.h), in table order.
RESULT_OUTPUTS = ("n_imp", "n_contacts", "e_in", "e_dam", "e_imp", "e_tot", "o1", "max_abs_disp",
                  "energy_balance_residual", "contact_time", "decay_time", "n_imp_all", "n_episodes",
                  "max_impact_speed", "impulse_sum", "max_bending_stress", "max_support_force",
                  "n_energy_gain", "e_gain", "n_contact_steps")


def result_body(job, credit=0, **values):
    """A RESULT body for one job: zeros (a benchmark job's honest answer) unless overridden."""
    r = {"job": job, **{k: 0 for k in RESULT_OUTPUTS}, "cpu_s": 0}
    r.update(values)
    import json
    return json.dumps({"results": [r], "credit": credit}).encode()


def fake_worker(ctx, port, name):
    """A raw DEALER that has said HELLO and got WELCOME: a worker the test controls."""
    import zmq
    d = ctx.socket(zmq.DEALER)
    d.setsockopt(zmq.LINGER, 0)
    d.connect(f"tcp://127.0.0.1:{port}")
    d.send_multipart([b"vida/4 HELLO", ('{"worker": "%s", "host": "h", "pid": 1, "threads": 1}' % name).encode()])
    assert d.poll(5000) and d.recv_multipart()[0] == b"vida/4 WELCOME", "no WELCOME"
    return d


def take_job(d, timeout=10):
    """Asks a fake worker's scheduler for one job and returns its id."""
    import json
    d.send_multipart([b"vida/4 CREDIT", b'{"credit": 1}'])
    end = time.time() + timeout
    while time.time() < end:
        if d.poll(200):
            f = d.recv_multipart()
            if f[0] == b"vida/4 JOB":
                return json.loads(f[1])["jobs"][0]["id"]
    raise AssertionError("the fake worker got no job")


def run(tests, only):
    """Runs the test functions whose names contain `only`; prints one line each. Returns the
    number that failed."""
    passed = failed = 0
    for t in tests:
        if only and only not in t.__name__:
            continue
        start = time.time()
        try:
            t()
            passed += 1
            print(f"ok   {t.__name__} ({time.time() - start:.1f} s)")
        except Exception:
            failed += 1
            print(f"FAIL {t.__name__} ({time.time() - start:.1f} s)")
            traceback.print_exc()
        sys.stdout.flush()
    return passed, failed


def keep_workers_until_done(sched, port, log, timeout, most=10, die_on=()):
    """Keeps two workers alive (replacing those that die on the jobs `die_on`) until the
    scheduler exits; then lets go of the ones left (a worker spawned as the campaign ended may
    wait for a scheduler to come back: SIGTERM). Returns how many were spawned."""
    import signal
    live, spawned = [], 0
    end = time.time() + timeout
    while sched.poll() is None and time.time() < end:
        live = [w for w in live if w.poll() is None]
        while len(live) < 2 and spawned < most:
            live.append(test_worker(port, 1, log, f"p{spawned}", die_on=die_on))
            spawned += 1
        time.sleep(0.1)
    assert sched.poll() == 0, "scheduler did not finish"
    for w in live:
        if w.poll() is None:
            w.send_signal(signal.SIGTERM)
        wait(w, 30, "worker")
    return spawned


def zmtp_dealer(port, host="127.0.0.1"):
    """A plain TCP socket that speaks ZMTP 3.0 as a DEALER (NULL mechanism): it can send frames
    that libzmq itself would hold back until their message is complete."""
    import struct
    s = socket.create_connection((host, port), timeout=10)
    s.sendall(b"\xff" + b"\0" * 8 + b"\x7f" + b"\x03\x00" + b"NULL".ljust(20, b"\0") + b"\0" + b"\0" * 31)
    greeting = b""
    while len(greeting) < 64:
        got = s.recv(64 - len(greeting))
        assert got, "the scheduler closed the connection during the greeting"
        greeting += got
    ready = b"\x05READY" + b"\x0bSocket-Type" + struct.pack(">I", 6) + b"DEALER"
    s.sendall(b"\x04" + bytes([len(ready)]) + ready)
    return s


def memory_mb(pid, field):
    """A process's VmRSS or VmHWM (its peak) in MB, from /proc."""
    for line in open(f"/proc/{pid}/status"):
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    raise AssertionError(f"no {field} for {pid}")


def curve_keys(tag):
    """A scheduler key pair in TMP/TAG-keys and a worker's, rack1, in TMP/TAG-wkeys, allowed by
    the scheduler. Returns both folders."""
    import shutil
    keys, wkeys = os.path.join(TMP, tag + "-keys"), os.path.join(TMP, tag + "-wkeys")
    for d, n in ((keys, "scheduler"), (wkeys, "rack1")):
        r = subprocess.run([VIDA, "keys", "generate", "--dir", d, "--name", n], capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
    shutil.copy(os.path.join(keys, "scheduler.pub"), wkeys)
    r = subprocess.run([VIDA, "keys", "allow", "--dir", keys, os.path.join(wkeys, "rack1.pub")], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return keys, wkeys


def key_of(path, field):
    """The Z85 key of `field` (public-key, secret-key) in a vida key file."""
    for line in open(path):
        if line.startswith(field):
            return line.split('"')[1].encode()
    raise AssertionError(f"{field} not in {path}")


def curve_dealer(ctx, endpoint, keys, wkeys, name="rack1"):
    """A DEALER with the worker key `name` of curve_keys(), connected to `endpoint` (zmq's
    "tcp://SOURCE:0;HOST:PORT" form picks the address it connects from)."""
    import zmq
    d = ctx.socket(zmq.DEALER)
    d.setsockopt(zmq.LINGER, 0)
    d.curve_serverkey = key_of(os.path.join(keys, "scheduler.pub"), "public-key")
    d.curve_publickey = key_of(os.path.join(wkeys, name + ".key"), "public-key")
    d.curve_secretkey = key_of(os.path.join(wkeys, name + ".key"), "secret-key")
    d.connect(endpoint)
    return d


# Processes a case starts through `tracked`, killed when the case ends (a failed case leaves
# none): the suites' scheduler() and worker() start through it, and `cleaned` wraps each case.
STARTED = []


def tracked(proc):
    STARTED.append(proc)
    return proc


def cleaned(test):
    def run():
        try:
            test()
        finally:
            for p in STARTED:
                if p.poll() is None:
                    p.kill()
                    p.wait(timeout=60)
            STARTED.clear()
    run.__name__ = test.__name__
    return run
