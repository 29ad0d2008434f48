"""Helpers shared by the multi-process tests (campaign_test.py, fault_test.py): configs,
processes, database queries. Loopback (or the test's own network namespaces) only."""
import os
import socket
import sqlite3
import subprocess
import time

VIDA = SRC = TMP = MODEL = None


def setup(vida, src, tmp):
    global VIDA, SRC, TMP, MODEL
    VIDA, SRC, TMP = vida, src, tmp
    MODEL = open(os.path.join(SRC, "configs", "demo.yaml")).read().split("model:")[1].split("records:")[0]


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
execution: {{heartbeat_s: 0.2, liveness: 10, max_attempts: 3}}
""")


def bench_config(name, jobs, work_s, extra="", execution="heartbeat_s: 0.2, liveness: 10, max_attempts: 3"):
    return write(name + ".yaml", f"""campaign: {{name: {name}}}
model:{MODEL}records:
  synthetic: {{count: 1, duration: 2}}
design: {{type: benchmark, jobs: {jobs}, work_s: {work_s}{extra}}}
execution: {{{execution}}}
""")


def db(path):
    return sqlite3.connect(path, timeout=10)


def rows(path, sql):
    with db(path) as c:
        return c.execute(sql).fetchall()


def scheduler(config, dbfile, port, log, host="127.0.0.1", extra=(), prefix=()):
    return subprocess.Popen([*prefix, VIDA, "scheduler", config, "--db", dbfile, "--bind", f"tcp://{host}:{port}",
                             "--quiet", *extra], stdout=log, stderr=subprocess.STDOUT)


def worker(port, threads, log, name, host="127.0.0.1", extra=(), prefix=()):
    return subprocess.Popen([*prefix, VIDA, "worker", "--connect", f"tcp://{host}:{port}", "--threads", str(threads),
                             "--name", name, *extra], stdout=log, stderr=subprocess.STDOUT)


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
