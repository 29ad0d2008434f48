#!/usr/bin/python3
"""End-to-end campaign tests: embedded vs distributed, killed workers, a killed scheduler,
poison jobs (a job that kills every worker running it: vida_test_worker --die-on), bad configs,
and protocol garbage. Loopback only.

Usage: campaign_test.py VIDA_BINARY SOURCE_DIR
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import harness
from harness import (bench_config, free_port, one_row_per_job, rows, scheduler, sha, sim_config, wait, wait_for, worker,
                     write)

VIDA, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="vida-campaign-test-")
harness.setup(VIDA, SRC, TMP)


def test_embedded_equals_distributed():
    cfg = sim_config("same")
    a = os.path.join(TMP, "embedded.db")
    r = subprocess.run([VIDA, "run", cfg, "--db", a, "--workers", "2"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    b = os.path.join(TMP, "distributed.db")
    port = free_port()
    with open(os.path.join(TMP, "same.log"), "w") as log:
        # The workers first: both are connecting when the scheduler binds, so both join before
        # 16 short jobs are done (a worker that joins a finished campaign is never answered).
        ws = [worker(port, 1, log, f"w{i}") for i in range(2)]
        s = scheduler(cfg, b, port, log)
        assert wait(s, 120, "scheduler") == 0
        for w in ws:
            assert wait(w, 30, "worker") == 0
    q = ("SELECT job_id, n_imp, n_contacts, e_in_j, e_dam_j, e_imp_j, o1, max_abs_disp_m,"
         " energy_balance_residual FROM results ORDER BY job_id")
    ra, rb = rows(a, q), rows(b, q)
    assert len(ra) == 16, len(ra)
    assert ra == rb, "embedded and distributed results differ"
    assert rows(a, "SELECT id FROM jobs ORDER BY id") == rows(b, "SELECT id FROM jobs ORDER BY id")
    workers = rows(b, "SELECT count(*) FROM workers WHERE status = 'finished'")[0][0]
    assert workers == 2, workers
    # The question users ask, in one query.
    means = rows(a, "SELECT gap, cor, avg(o1), avg(n_imp) FROM results_view WHERE abs(sa - 1.5) < 1e-9 GROUP BY gap, cor")
    assert len(means) == 4 and all(0 <= m[2] <= 1 for m in means), means
    st = subprocess.run([VIDA, "status", "--db", b], capture_output=True, text=True, timeout=600)
    assert st.returncode == 0 and "16 done" in st.stdout, st.stdout


def test_stages_end_to_end_on_demo():
    dbf = os.path.join(TMP, "stages.db")
    t0 = time.time()
    r = subprocess.run([VIDA, "run", os.path.join(SRC, "configs", "demo.yaml"), "--db", dbf, "--workers", "2"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    elapsed = time.time() - t0
    assert rows(dbf, "SELECT count(*) FROM surrogate_models")[0][0] == 2
    assert rows(dbf, "SELECT count(*) FROM pareto_grid")[0][0] == 41 ** 3
    nfront = rows(dbf, "SELECT count(*) FROM pareto_front WHERE front = 'global'")[0][0]
    assert nfront > 0
    dominated = rows(dbf, "SELECT count(*) FROM pareto_front f JOIN pareto_grid g ON g.o1 >= f.o1 AND g.o2 <= f.o2"
                          " AND (g.o1 > f.o1 OR g.o2 < f.o2) WHERE f.front = 'global'")[0][0]
    assert dominated == 0, f"{dominated} grid points dominate a front point"
    assert rows(dbf, "SELECT count(DISTINCT sa_level) FROM pareto_front WHERE front = 'sa'")[0][0] == 5
    assert rows(dbf, "SELECT count(*) FROM ida_designs")[0][0] == 3
    assert rows(dbf, "SELECT count(*), sum(status = 'done') FROM jobs WHERE stage = 'ida'")[0] == (144, 144)
    assert rows(dbf, "SELECT count(*) FROM ida_curves")[0][0] == 144
    assert rows(dbf, "SELECT count(*) FROM fragility")[0][0] == 3 * 20
    assert rows(dbf, "SELECT count(*) FROM fragility_surface")[0][0] == 3 * 20 * 12
    assert rows(dbf, "SELECT count(*) FROM fragility_surface WHERE probability < 0 OR probability > 1")[0][0] == 0
    # No probability where no fit exists (NULL, never 0), and one wherever a fit does.
    assert rows(dbf, "SELECT count(*) FROM fragility_surface s JOIN fragility f USING (design, threshold)"
                     " WHERE (f.median_sa IS NULL) != (s.probability IS NULL)")[0][0] == 0
    assert rows(dbf, "SELECT count(*) FROM fragility WHERE used + censored != 4")[0][0] == 0
    choice = rows(dbf, "SELECT design, volume, chosen, coverage, volume_lo, volume_hi, decision, reason"
                       " FROM design_choice ORDER BY volume IS NULL, volume")
    # The least volume is chosen when it rests on enough of its surface and its interval overlaps
    # no other's; else no design is, and every row says why (docs/fragility.md, "The choice").
    assert len(choice) == 3, choice
    if choice[0][2] == 1:
        assert choice[0][6] == "chosen" and sum(c[2] for c in choice) == 1, choice
    else:
        assert sum(c[2] for c in choice) == 0 and all(c[6] == "none" and c[7] for c in choice), choice
    assert all(0 <= c[3] <= 1 and (c[1] is None) == (c[3] == 0) for c in choice), choice
    # Every stage re-runs alone without repeating a simulation, to the same tables.
    before = rows(dbf, "SELECT * FROM design_choice ORDER BY design")
    for stage in ("surrogate", "pareto", "ida", "fragility"):
        r = subprocess.run([VIDA, stage, "--db", dbf], capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, (stage, r.stderr)
    assert rows(dbf, "SELECT count(*) FROM results")[0][0] == 204
    assert rows(dbf, "SELECT duplicates FROM campaign")[0][0] == 0
    assert rows(dbf, "SELECT * FROM design_choice ORDER BY design") == before
    print(f"     (demo.yaml with every stage: {elapsed:.1f} s wall)")


def test_hunt_and_fill_ida():
    text = open(os.path.join(SRC, "configs", "demo.yaml")).read()
    old = "    sa: {from: 0.25, to: 4.0, count: 12}"
    assert old in text
    cfg = write("huntfill.yaml", text.replace(old, "    hunt_fill: {budget: 6, start: 0.3, step: 0.5, growth: 0.25, target: 500}"))
    dbf = os.path.join(TMP, "huntfill.db")
    r = subprocess.run([VIDA, "run", cfg, "--db", dbf, "--workers", "2"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    per = rows(dbf, "SELECT design, record_hash, count(*), count(DISTINCT sa), min(sa) FROM ida_curves GROUP BY 1, 2")
    assert len(per) == 3 * 4, per
    assert all(n == 6 and d == 6 and abs(lo - 0.3) < 1e-12 for _, _, n, d, lo in per), per
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE stage = 'ida' AND point_kind = 'hunt_fill'")[0][0] == 72
    decisions = rows(dbf, "SELECT decision, count(*) FROM design_choice GROUP BY decision ORDER BY 1")
    assert decisions in ([("chosen", 1), (None, 2)], [(None, 2), ("chosen", 1)], [("none", 3)]), decisions


def test_kill_worker():
    cfg = bench_config("killw", 40, 0.1)
    dbf = os.path.join(TMP, "killw.db")
    port = free_port()
    with open(os.path.join(TMP, "killw.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        victim = worker(port, 1, log, "victim")
        other = worker(port, 1, log, "other")
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results WHERE worker = 'victim'")[0][0] >= 2, 30, "victim to work")
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=60)
        assert wait(s, 60, "scheduler") == 0
        assert wait(other, 30, "worker") == 0
    total, (n, distinct), done, integrity = one_row_per_job(dbf)
    assert total == 40 and n == 40 and distinct == 40 and done == 40 and integrity == "ok", (total, n, done, integrity)
    twice = rows(dbf, "SELECT count(*) FROM jobs WHERE attempts = 2")[0][0]
    assert twice >= 1, "the victim's job should show 2 attempts"
    assert rows(dbf, "SELECT max(attempts) FROM jobs")[0][0] == 2


def test_kill_scheduler_and_restart():
    cfg = bench_config("kills", 80, 0.05)
    dbf = os.path.join(TMP, "kills.db")
    port = free_port()
    with open(os.path.join(TMP, "kills.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        ws = [worker(port, 2, log, f"k{i}") for i in range(2)]
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results")[0][0] >= 15, 30, "some results")
        s.send_signal(signal.SIGKILL)
        s.wait(timeout=60)
        before = dict(rows(dbf, "SELECT job_id, received_at FROM results"))
        assert 0 < len(before) < 80, len(before)
        s = scheduler(cfg, dbf, port, log)
        assert wait(s, 60, "restarted scheduler") == 0
        for w in ws:
            assert wait(w, 30, "worker") == 0
    total, (n, distinct), done, integrity = one_row_per_job(dbf)
    assert total == 80 and n == 80 and distinct == 80 and done == 80 and integrity == "ok", (total, n, done, integrity)
    after = dict(rows(dbf, "SELECT job_id, received_at FROM results"))
    assert all(after[j] == t for j, t in before.items()), "a stored result was rewritten"
    assert rows(dbf, "SELECT duplicates FROM campaign")[0][0] == 0, "a stored result was recomputed"


def test_sigterm_drains_a_worker():
    cfg = bench_config("drain", 30, 0.1)
    dbf = os.path.join(TMP, "drain.db")
    port = free_port()
    with open(os.path.join(TMP, "drain.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        leaver = worker(port, 2, log, "leaver")
        wait_for(lambda: rows(dbf, "SELECT count(*) FROM results WHERE worker = 'leaver'")[0][0] >= 3, 30, "leaver to work")
        leaver.send_signal(signal.SIGTERM)
        assert wait(leaver, 30, "draining worker") == 0, "a drained worker exits 0"
        stayer = worker(port, 2, log, "stayer")
        assert wait(s, 60, "scheduler") == 0
        assert wait(stayer, 30, "worker") == 0
    total, (n, distinct), done, integrity = one_row_per_job(dbf)
    assert total == n == distinct == done == 30 and integrity == "ok", (total, n, done)
    # Nothing the leaver handed back or finished was charged twice.
    assert rows(dbf, "SELECT max(attempts) FROM jobs")[0][0] == 1
    assert rows(dbf, "SELECT status FROM workers WHERE id = 'leaver'")[0][0] == "left"


def test_poison_job():
    cfg = bench_config("poison", 12, 0.3)
    dbf = os.path.join(TMP, "poison.db")
    port = free_port()
    with open(os.path.join(TMP, "poison.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)
        harness.keep_workers_until_done(s, port, log, 90, die_on=harness.job_ids(dbf, [3]))
    failed = rows(dbf, "SELECT design_point, attempts, error FROM jobs WHERE status = 'failed'")
    assert len(failed) == 1 and failed[0][0] == 3 and failed[0][1] == 3, failed
    assert "lost" in failed[0][2], failed[0][2]
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE status = 'done'")[0][0] == 11
    assert rows(dbf, "SELECT count(*) FROM failures")[0][0] == 1


def test_test_jobs_need_the_flag():
    """Benchmark jobs are test hooks: a campaign file alone cannot start them, and a worker not
    told --allow-test-jobs fails them instead."""
    cfg = bench_config("hooks", 4, 0)
    dbf = os.path.join(TMP, "hooks.db")
    for cmd in (["run", cfg, "--db", dbf], ["scheduler", cfg, "--db", dbf]):
        r = subprocess.run([VIDA, *cmd], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and "design.type: benchmark" in r.stderr and "--allow-test-jobs" in r.stderr, \
            (cmd, r.returncode, r.stderr)
        assert not os.path.exists(dbf), "a refused campaign created its database"
    port = free_port()
    with open(os.path.join(TMP, "hooks.log"), "w") as log:
        s = scheduler(cfg, dbf, port, log)  # told --allow-test-jobs (harness)
        w = subprocess.Popen([VIDA, "worker", "--connect", f"tcp://127.0.0.1:{port}", "--threads", "1",
                              "--name", "production"], stdout=log, stderr=subprocess.STDOUT)
        assert wait(s, 60, "the scheduler") == 0
        assert wait(w, 30, "the production worker") == 0, "the worker did not leave normally"
    failed = rows(dbf, "SELECT attempts, error FROM jobs WHERE status = 'failed'")
    assert len(failed) == 4 and all(a == 1 and "test job refused" in e and "--allow-test-jobs" in e
                                    for a, e in failed), failed


def test_bad_configs_leave_db_untouched():
    dbf = os.path.join(TMP, "keep.db")
    good = sim_config("keep")
    r = subprocess.run([VIDA, "run", good, "--db", dbf, "--workers", "1"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    text = open(good).read()
    cases = [
        ("cor: [0.3, 0.7]", "cor: [0.3, 1.7]", "design.factors.cor"),
        ("gap: [0.04, 0.06]", "gap: [0, 0.06]", "design.factors.gap"),
        ("sa: [1.5, 2.5]", "sa: [-1.5, 2.5]", "design.factors.sa"),
        ("max_attempts: 3", "max_attempts: many", "execution.max_attempts"),
        ("bumper: {node: 5,", "bumper: {node: 42,", "model.bumper.node"),
        ("liveness: 10", "liveness: 10, colour: blue", "execution.colour: unknown key"),
        ("synthetic: {count: 2", "files: [missing.AT2]\n  synthetic: {count: 2", "missing.AT2: no such file"),
    ]
    before = sha(dbf)
    for old, new, key in cases:
        assert old in text, old
        bad = write("bad.yaml", text.replace(old, new))
        r = subprocess.run([VIDA, "run", bad, "--db", dbf], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, (key, r.returncode, r.stderr)
        assert key in r.stderr and "bad.yaml" in r.stderr, (key, r.stderr)
        assert sha(dbf) == before, f"the database changed after a bad config ({key})"
    # A database of another campaign is refused too, untouched.
    other = write("other.yaml", text.replace("name: keep", "name: other").replace("mass: 11440", "mass: 5000"))
    r = subprocess.run([VIDA, "run", other, "--db", dbf], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "model.supports.0.mass: " in r.stderr, r.stderr
    assert sha(dbf) == before


def test_protocol_garbage_is_refused():
    import zmq
    cfg = bench_config("garbage", 20, 0)
    dbf = os.path.join(TMP, "garbage.db")
    port = free_port()
    logpath = os.path.join(TMP, "garbage.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        ctx = zmq.Context()
        d = ctx.socket(zmq.DEALER)
        d.setsockopt(zmq.LINGER, 0)
        d.connect(f"tcp://127.0.0.1:{port}")
        time.sleep(0.3)
        for frames in ([b"junk"], [b"vida/4 HELLO", b"not json"], [b"vida/4 HELLO", b"{}"],
                       [b"vida/4 HELLO"], [b"vida/4 UNKNOWN", b"{}"], [b"\xff\xfe", b"\x00" * 100],
                       [b"vida/4 RESULT", b'{"results": [{"job": "x"}], "credit": 1}'],
                       [b"vida/4 CREDIT", b'{"credit": "lots"}']):
            d.send_multipart(frames)
        d.send_multipart([b"vida/9 HELLO", b"{}"])
        # A worker of version 2 (before batched results): refused in its own header, so it can say why.
        old = ctx.socket(zmq.DEALER)
        old.setsockopt(zmq.LINGER, 0)
        old.connect(f"tcp://127.0.0.1:{port}")
        old.send_multipart([b"vida/2 HELLO", b'{"worker": "old", "host": "h", "pid": 1, "threads": 1}'])
        assert old.poll(5000), "no answer to a version-2 HELLO"
        refusal = old.recv_multipart()
        assert refusal[0] == b"vida/2 REFUSE" and b"version 2 is not supported (this is version 4)" in refusal[1], refusal
        old.close()
        poller = zmq.Poller()
        poller.register(d, zmq.POLLIN)
        got = []
        end = time.time() + 5
        while time.time() < end and not any(b"REFUSE" in f[0] for f in got):
            if poller.poll(200):
                got.append(d.recv_multipart())
        assert any(f[0] == b"vida/9 REFUSE" and b"version 9" in f[1] for f in got), got
        assert any(f[0] == b"vida/4 BYE" for f in got), got  # results from an unknown session
        assert s.poll() is None, "the scheduler died on garbage"
        w = worker(port, 1, log, "honest")
        assert wait(s, 60, "scheduler") == 0
        assert wait(w, 30, "worker") == 0
        d.close()
        ctx.term()
    text = open(logpath, errors="replace").read()
    assert text.count("refused a message") >= 5, text
    assert rows(dbf, "SELECT count(*) FROM results")[0][0] == 20


def key_field(path, field):
    for line in open(path):
        if line.startswith(field):
            return line.split('"')[1].encode()
    raise AssertionError(f"{field} not in {path}")


def test_curve_authentication():
    import zmq
    assert zmq.has("curve"), "pyzmq without CURVE"
    keys = os.path.join(TMP, "keys")
    wkeys = os.path.join(TMP, "wkeys")
    bad = os.path.join(TMP, "badkeys")
    for d, n in ((keys, "scheduler"), (wkeys, "rack1"), (bad, "intruder")):
        r = subprocess.run([VIDA, "keys", "generate", "--dir", d, "--name", n], capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
    assert oct(os.stat(os.path.join(keys, "scheduler.key")).st_mode & 0o777) == "0o600"
    r = subprocess.run([VIDA, "keys", "generate", "--dir", keys, "--name", "scheduler"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and "exists already" in r.stderr, r.stderr  # never overwrites a key
    subprocess.run(["cp", os.path.join(keys, "scheduler.pub"), wkeys], check=True, timeout=120)
    r = subprocess.run([VIDA, "keys", "allow", "--dir", keys, os.path.join(wkeys, "rack1.pub")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    cfg = bench_config("auth", 10, 0)
    dbf = os.path.join(TMP, "auth.db")
    # Off loopback without keys: refused before anything is bound or stored.
    r = subprocess.run([VIDA, "scheduler", cfg, "--db", dbf, "--bind", "tcp://0.0.0.0:1"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and "--insecure" in r.stderr and not os.path.exists(dbf), r.stderr
    r = subprocess.run([VIDA, "scheduler", cfg, "--db", dbf, "--keys", bad], capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and "scheduler.key" in r.stderr and not os.path.exists(dbf), r.stderr
    port = free_port()
    logpath = os.path.join(TMP, "auth.log")
    with open(logpath, "w") as log:
        s = subprocess.Popen([VIDA, "scheduler", "--allow-test-jobs", cfg, "--db", dbf, "--bind", f"tcp://127.0.0.1:{port}", "--keys", keys,
                              "--quiet"], stdout=log, stderr=subprocess.STDOUT)
        wait_for(lambda: "listening on" in open(logpath).read(), 30, "the scheduler to listen")
        ctx = zmq.Context()
        server = key_field(os.path.join(keys, "scheduler.pub"), "public-key")
        rack = os.path.join(wkeys, "rack1.key")
        intruder = os.path.join(bad, "intruder.key")

        def answered(server_key, key_file):
            d = ctx.socket(zmq.DEALER)
            d.setsockopt(zmq.LINGER, 0)
            if server_key:
                d.curve_serverkey = server_key
                d.curve_publickey = key_field(key_file, "public-key")
                d.curve_secretkey = key_field(key_file, "secret-key")
            d.connect(f"tcp://127.0.0.1:{port}")
            d.send_multipart([b"vida/4 HELLO", b'{"worker": "probe", "host": "h", "pid": 1, "threads": 1}'])
            got = d.poll(1500)
            d.close()
            return bool(got)

        assert not answered(server, intruder), "an unknown key was admitted"
        assert not answered(None, None), "a NULL-mechanism client was admitted"
        assert not answered(key_field(os.path.join(bad, "intruder.pub"), "public-key"), rack), "a wrong server key worked"
        ctx.term()
        # A vida worker with an unlisted key says why it gets nowhere.
        shutil.copy(os.path.join(keys, "scheduler.pub"), bad)
        try:
            subprocess.run([VIDA, "worker", "--allow-test-jobs", "--connect", f"tcp://127.0.0.1:{port}", "--keys", bad, "--key-name", "intruder",
                            "--threads", "1"], capture_output=True, text=True, timeout=3)
            raise AssertionError("the refused worker exited")
        except subprocess.TimeoutExpired as e:
            said = (e.stderr or b"").decode() + (e.stdout or b"").decode()
        assert "refused this worker's key" in said, said
        # Nothing was handed out to the refused clients.
        assert rows(dbf, "SELECT count(*) FROM jobs WHERE attempts > 0")[0][0] == 0
        assert rows(dbf, "SELECT count(*) FROM workers")[0][0] == 0
        # vida status --connect over CURVE: the allowed key gets the summary; no keys, or a key
        # not allowed, gets nothing (and says so, exit 1).
        r = subprocess.run([VIDA, "status", "--connect", f"tcp://127.0.0.1:{port}", "--keys", wkeys, "--key-name", "rack1"],
                           capture_output=True, text=True, timeout=30)
        assert r.returncode == 0 and "campaign auth (tcp://127.0.0.1:" in r.stdout and "jobs: 10 total, 0 done" in r.stdout, (r.stdout, r.stderr)
        r = subprocess.run([VIDA, "status", "--connect", f"tcp://127.0.0.1:{port}", "--timeout", "1"],
                           capture_output=True, text=True, timeout=30)
        assert r.returncode == 1 and "no status from" in r.stderr and "--keys" in r.stderr and "campaign" not in r.stdout, (r.stdout, r.stderr)
        r = subprocess.run([VIDA, "status", "--connect", f"tcp://127.0.0.1:{port}", "--keys", bad, "--key-name", "intruder",
                            "--timeout", "1"], capture_output=True, text=True, timeout=30)
        assert r.returncode == 1 and "does not allow this key" in r.stderr and r.stdout == "", (r.stdout, r.stderr)
        # A worker without keys cannot join either; the allowed one runs the campaign.
        w = subprocess.Popen([VIDA, "worker", "--allow-test-jobs", "--connect", f"tcp://127.0.0.1:{port}", "--keys", wkeys,
                              "--key-name", "rack1", "--threads", "1", "--name", "rack1"], stdout=log, stderr=subprocess.STDOUT)
        assert wait(s, 60, "secure scheduler") == 0
        assert wait(w, 30, "secure worker") == 0
    text = open(logpath).read()
    assert "not in " + keys + "/allowed" in text and "refused 127.0.0.1" in text, text
    assert "handshake failed" in text, text
    refused = int(text.split(" connection(s) refused by authentication")[0].rsplit(" ", 1)[-1])
    assert refused >= 3, text  # the unknown key, the NULL client, the wrong server key (and their retries)
    assert rows(dbf, "SELECT count(*), count(DISTINCT worker) FROM results")[0] == (10, 1)
    assert rows(dbf, "SELECT id FROM workers")[0][0] == "rack1"


def test_garbage_worker_is_dropped():
    import zmq
    cfg = bench_config("dropped", 6, 0)
    dbf = os.path.join(TMP, "dropped.db")
    port = free_port()
    logpath = os.path.join(TMP, "dropped.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        ctx = zmq.Context()
        d = harness.fake_worker(ctx, port, "liar")
        for _ in range(3):
            d.send_multipart([b"vida/4 RESULT", b"{not json"])
        got = []
        end = time.time() + 5
        while time.time() < end and not any(f[0] == b"vida/4 BYE" for f in got):
            if d.poll(200):
                got.append(d.recv_multipart())
        assert any(f[0] == b"vida/4 BYE" and b"malformed" in f[1] for f in got), got
        d.close()
        ctx.term()
        w = worker(port, 1, log, "honest")
        assert wait(s, 60, "scheduler") == 0
        assert wait(w, 30, "worker") == 0
    assert "dropped worker liar" in open(logpath).read()
    assert rows(dbf, "SELECT status FROM workers WHERE id = 'liar'")[0][0] == "lost"
    assert rows(dbf, "SELECT count(*) FROM results WHERE worker = 'honest'")[0][0] == 6


def test_status_api_is_consistent_while_running():
    import json
    import urllib.request
    cfg = bench_config("api", 120, 0.05)
    dbf = os.path.join(TMP, "api.db")
    port, http = free_port(), free_port()
    logpath = os.path.join(TMP, "api.log")
    with open(logpath, "w") as log:
        s = subprocess.Popen([VIDA, "scheduler", "--allow-test-jobs", cfg, "--db", dbf, "--bind", f"tcp://127.0.0.1:{port}", "--quiet",
                              "--http", f"127.0.0.1:{http}"], stdout=log, stderr=subprocess.STDOUT)
        wait_for(lambda: "live status at" in open(logpath).read(), 30, "the status server")
        ws = [worker(port, 2, log, f"api{i}") for i in range(2)]
        seen, last_done = [], -1
        while s.poll() is None:
            try:
                st = json.load(urllib.request.urlopen(f"http://127.0.0.1:{http}/api/status", timeout=5))
            except OSError:
                break  # the scheduler has finished and closed the server
            j = st["jobs"]
            assert j["total"] == 120 and j["pending"] + j["leased"] + j["done"] + j["failed"] == j["total"], j
            assert j["done"] >= last_done, (j, last_done)
            last_done = j["done"]
            seen.append(j["done"])
            assert all(w["host"] and w["threads"] == 2 for w in st["workers"]), st["workers"]
            time.sleep(0.1)
        assert wait(s, 60, "scheduler") == 0
        for w in ws:
            wait(w, 30, "worker")
    assert len(seen) >= 5 and len(set(seen)) >= 3, seen  # it was watched while it ran
    page = subprocess.run([VIDA, "scheduler", cfg, "--db", dbf, "--http", "0.0.0.0:1"], capture_output=True, text=True, timeout=600)
    assert page.returncode == 2 and "--insecure" in page.stderr, page.stderr


def test_status_page_answers_only_to_its_own_host():
    """DNS rebinding: a page under an attacker's name pointed at 127.0.0.1 must not read the API."""
    import http.client
    cfg = bench_config("host", 4, 0.01)
    dbf = os.path.join(TMP, "host.db")
    port, web = free_port(), free_port()
    logpath = os.path.join(TMP, "host.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log, extra=("--http", f"127.0.0.1:{web}"))
        try:
            wait_for(lambda: "live status at" in open(logpath).read(), 30, "the status server")

            def get(host):
                c = http.client.HTTPConnection("127.0.0.1", web, timeout=10)
                c.request("GET", "/api/status", headers={"Host": host})
                r = c.getresponse()
                body = r.read().decode()
                c.close()
                return r.status, body
            for host in (f"127.0.0.1:{web}", f"localhost:{web}", f"LOCALHOST:{web}", f"[::1]:{web}"):
                status, body = get(host)
                assert status == 200 and '"jobs"' in body, (host, status, body)
            for host in (f"evil.example:{web}", f"127.0.0.1.evil.example:{web}", f"127.0.0.1:{web + 1}", "127.0.0.1", ""):
                status, body = get(host)
                assert status == 421 and f"answers only to Host 127.0.0.1:{web}" in body, (host, status, body)
        finally:
            s.terminate()
            wait(s, 30, "scheduler")
def test_malformed_job_is_failed_not_dropped():
    """A job the worker cannot read (a gap that was infinite arrives as JSON null) is answered
    with a permanent FAILURE naming the field, not dropped to wait out its lease."""
    import json
    import zmq
    ctx = zmq.Context()
    # A real scheduler's WELCOME (model and integrator), replayed by the fake one below.
    cfg = bench_config("malformed", 1, 0)
    port = free_port()
    with open(os.path.join(TMP, "malformed-sched.log"), "w") as log:
        s = scheduler(cfg, os.path.join(TMP, "malformed.db"), port, log)
        d = ctx.socket(zmq.DEALER)
        d.setsockopt(zmq.LINGER, 0)
        d.connect(f"tcp://127.0.0.1:{port}")
        d.send_multipart([b"vida/4 HELLO", b'{"worker": "probe", "host": "h", "pid": 1, "threads": 1}'])
        assert d.poll(10000), "no WELCOME"
        welcome = d.recv_multipart()
        assert welcome[0] == b"vida/4 WELCOME", welcome
        d.close()
        s.kill()
        s.wait(timeout=60)
    router = ctx.socket(zmq.ROUTER)
    router.setsockopt(zmq.LINGER, 0)
    port = free_port()
    router.bind(f"tcp://127.0.0.1:{port}")
    with open(os.path.join(TMP, "malformed-worker.log"), "w") as log:
        w = worker(port, 1, log, "reader")
        try:
            assert router.poll(10000), "the worker said nothing"
            ident, header, _ = router.recv_multipart()
            assert header == b"vida/4 HELLO", header
            router.send_multipart([ident, *welcome])
            job = {"id": "j-null-gap", "kind": "benchmark", "gap": None, "cor": 0.5, "sa": 1.0, "scale": 1.0}
            router.send_multipart([ident, b"vida/4 JOB", json.dumps({"jobs": [job]}).encode()])
            failure = None
            end = time.time() + 10
            while failure is None and time.time() < end:
                if router.poll(200):
                    f = router.recv_multipart()
                    if f[1] == b"vida/4 FAILURE":
                        failure = json.loads(f[2])
            assert failure is not None, "the malformed job was dropped without a word"
            assert failure["job"] == "j-null-gap" and failure["retryable"] is False, failure
            assert "gap is missing or not a finite number" in failure["message"], failure
            router.send_multipart([ident, b"vida/4 BYE", b'{"reason": "campaign complete"}'])
            assert wait(w, 30, "worker") == 0
        finally:
            if w.poll() is None:
                w.kill()
            router.close()
            ctx.term()


def test_ida_rerun_with_other_designs():
    # IDA designs are identified by (gap, COR). A re-run with other designs on
    # the same database computes only the new designs' runs, and its curves and fragility are
    # those of a fresh database: no old design's runs, whatever position it had.
    text = open(os.path.join(SRC, "configs", "demo.yaml")).read()
    for old, new in (("    pick: 3                           # designs spread along the global front",
                      "    designs: DESIGNS"),
                     ("    sa: {from: 0.25, to: 4.0, count: 12}", "    sa: {from: 0.25, to: 4.0, count: 6}")):
        assert old in text, old
        text = text.replace(old, new)
    a = write("ida-a.yaml", text.replace("DESIGNS", "[[0.05, 0.3], [0.07, 0.6]]"))
    # The kept design (0.07, 0.6) moves from position 1 to 0; two new ones take 1 and 2.
    b = write("ida-b.yaml", text.replace("DESIGNS", "[[0.07, 0.6], [0.06, 0.5], [0.045, 0.8]]"))
    dbf, fresh = os.path.join(TMP, "ida-rerun.db"), os.path.join(TMP, "ida-fresh.db")

    def run(*args):
        r = subprocess.run([VIDA, *args, "--workers", "2"], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, (args, r.stderr)
        return r.stderr

    def ida_rounds(log):
        return [int(n) for n in re.findall(r"ida round \d+: (\d+) new job", log)]

    per_design = "SELECT design, gap, cor, count(*), count(DISTINCT record_hash) FROM ida_curves GROUP BY 1 ORDER BY 1"
    fragility = ("SELECT d.design, d.gap, d.cor, f.threshold, f.median_sa, f.beta, f.used, f.censored FROM fragility f"
                 " JOIN design_choice d ON d.design = f.design ORDER BY 1, 4")
    choice = "SELECT design, gap, cor, volume, chosen FROM design_choice ORDER BY design"

    assert ida_rounds(run("run", a, "--db", dbf)) == [2 * 4 * 6]
    a_choice, a_fragility = rows(dbf, choice), rows(dbf, fragility)
    assert rows(dbf, per_design) == [(0, 0.05, 0.3, 24, 4), (1, 0.07, 0.6, 24, 4)]
    # Other designs: only the two new ones are computed.
    assert ida_rounds(run("run", b, "--db", dbf)) == [2 * 4 * 6]
    assert ida_rounds(run("run", b, "--db", fresh)) == [3 * 4 * 6]
    expected = [(0, 0.07, 0.6, 24, 4), (1, 0.06, 0.5, 24, 4), (2, 0.045, 0.8, 24, 4)]
    assert rows(dbf, per_design) == expected, rows(dbf, per_design)
    assert rows(fresh, per_design) == expected
    assert rows(dbf, choice) == rows(fresh, choice), (rows(dbf, choice), rows(fresh, choice))
    assert rows(dbf, fragility) == rows(fresh, fragility)
    assert rows(dbf, "SELECT count(*) FROM jobs WHERE stage = 'ida'")[0][0] == 4 * 4 * 6
    # The same designs again: nothing is recomputed.
    assert ida_rounds(run("run", b, "--db", dbf)) == []
    assert rows(dbf, choice) == rows(fresh, choice)
    # `vida ida --db` plans the latest run's config (b's designs): stored runs
    # only, and the fragility of b's designs is what it was.
    assert ida_rounds(run("ida", "--db", dbf)) == []
    subprocess.run([VIDA, "fragility", "--db", dbf], check=True, capture_output=True, timeout=120)
    assert rows(dbf, per_design) == expected
    assert rows(dbf, choice) == rows(fresh, choice)
    assert rows(dbf, fragility) == rows(fresh, fragility)
    # Run a's config again: its designs are stored, nothing is recomputed, and its fragility is
    # what it was.
    assert ida_rounds(run("run", a, "--db", dbf)) == []
    assert rows(dbf, per_design) == [(0, 0.05, 0.3, 24, 4), (1, 0.07, 0.6, 24, 4)]
    assert rows(dbf, choice) == a_choice
    assert rows(dbf, fragility) == a_fragility
    assert rows(dbf, "SELECT count(*) FROM results")[0][0] == 60 + 4 * 4 * 6


def test_status_connect_asks_the_running_scheduler():
    """vida status --connect: the summary vida status --db prints, from the scheduler itself."""
    import json
    cfg = bench_config("live", 30, 0.05)
    dbf = os.path.join(TMP, "live.db")
    port = free_port()
    logpath = os.path.join(TMP, "live.log")
    with open(logpath, "w") as log:
        s = scheduler(cfg, dbf, port, log)
        wait_for(lambda: "listening on" in open(logpath).read(), 30, "the scheduler to listen")
        endpoint = f"tcp://127.0.0.1:{port}"
        r = subprocess.run([VIDA, "status", "--connect", endpoint], capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, r.stderr
        assert f"campaign live ({endpoint}), T1 = " in r.stdout and "jobs: 30 total, 0 done, 0 failed, 0 running, 30 pending" in r.stdout, r.stdout
        live = json.loads(subprocess.run([VIDA, "status", "--connect", endpoint, "--json"], capture_output=True, text=True,
                                         timeout=30, check=True).stdout)
        w = worker(port, 2, log, "w-live")
        assert wait(s, 60, "scheduler") == 0 and wait(w, 30, "worker") == 0
    # The same document as the file gives once the run is over (the counts moved on, the keys did not).
    done = json.loads(subprocess.run([VIDA, "status", "--db", dbf, "--json"], capture_output=True, text=True, check=True, timeout=600).stdout)
    assert sorted(live) == sorted(done) and live["campaign"] == done["campaign"] == "live", (live, done)
    assert live["jobs"]["total"] == done["jobs"]["total"] == 30 and done["jobs"]["done"] == 30, (live, done)
    # Bad usage: both sources, or neither, or --keys without --connect (exit 2, naming the flags).
    for args in (["--db", dbf, "--connect", endpoint], [], ["--db", dbf, "--keys", TMP]):
        r = subprocess.run([VIDA, "status", *args], capture_output=True, text=True, timeout=600)
        assert r.returncode == 2 and ("--connect" in r.stderr or "excludes" in r.stderr), (args, r.stderr)
    r = subprocess.run([VIDA, "status", "--connect", "127.0.0.1:5555"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and "did you mean tcp://127.0.0.1:5555" in r.stderr, r.stderr


def test_worker_idle_exit():
    """vida worker --idle-exit: with no scheduler ever there, the worker leaves with code 0 and says why."""
    endpoint = f"tcp://127.0.0.1:{free_port()}"  # nobody listens
    r = subprocess.run([VIDA, "worker", "--connect", endpoint, "--threads", "1", "--idle-exit", "0.5"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, (r.returncode, r.stderr)
    assert f"idle for 0.5 s (no scheduler at {endpoint}): exiting (--idle-exit)" in r.stderr, r.stderr
    r = subprocess.run([VIDA, "worker", "--connect", endpoint, "--idle-exit", "-1"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--idle-exit" in r.stderr, r.stderr


TESTS = [test_embedded_equals_distributed, test_stages_end_to_end_on_demo, test_hunt_and_fill_ida,
         test_ida_rerun_with_other_designs, test_kill_worker, test_kill_scheduler_and_restart, test_test_jobs_need_the_flag,
         test_sigterm_drains_a_worker, test_poison_job, test_bad_configs_leave_db_untouched, test_protocol_garbage_is_refused,
         test_curve_authentication, test_garbage_worker_is_dropped, test_status_api_is_consistent_while_running,
         test_status_page_answers_only_to_its_own_host,
         test_malformed_job_is_failed_not_dropped, test_status_connect_asks_the_running_scheduler, test_worker_idle_exit]

if __name__ == "__main__":
    passed, failed = harness.run(TESTS, os.environ.get("VIDA_TEST"))
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)
