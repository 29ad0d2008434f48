"""What a first hour trips on, through the command line: the config
history and the latest config used by the stages, a changed model refused with nothing stored,
--new-campaign, the unit warnings, --bind HOST:PORT and a port in use found before the database
is made. Loopback only; each check waits on what vida prints, never on a clock.

Usage: ux_cli_test.py VIDA_BINARY SOURCE_DIR
"""
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness as h  # noqa: E402

failures = []


def check(ok, msg):
    print(("ok   " if ok else "FAIL ") + msg)
    if not ok:
        failures.append(msg)


def vida(*args):
    return subprocess.run([h.VIDA, *args], capture_output=True, text=True, timeout=300)


def status(dbfile):
    r = vida("status", "--db", dbfile, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def config(name, gap="[0.04, 0.06]", span="12.0", stages=""):
    model = h.MODEL.replace("span: 12.0", "span: " + span)
    return h.write(name + ".yaml", f"""campaign: {{name: {name}}}
model:{model}records:
  synthetic: {{count: 2, seed: 5, duration: 4, dt: 0.005}}
design:
  type: grid
  factors: {{gap: {gap}, cor: [0.5], sa: [1.5]}}
{stages}""")


STAGES = """stages:
  ida: {designs: [[0.05, 0.5]], sa: {from: 0.5, to: 2.0, count: 4}}
  fragility: {edp: n_imp, window: 1, thresholds: [1, 5, 20], method: moments, bootstrap: 0}
"""


def history_and_latest(tmp):
    db = os.path.join(tmp, "c.db")
    first = config("c")
    r = vida("run", first, "--db", db, "--workers", "2")
    check(r.returncode == 0, f"a first run completes ({r.returncode}: {r.stderr[-300:]})")
    s = status(db)
    check(len(s["config_history"]) == 1 and s["config_history"][0]["changed"] is None,
          f"one run in the history, changed null: {s['config_history']}")
    r = vida("fragility", "--db", db)
    check(r.returncode == 2 and "is not configured" in r.stderr, "without stages, fragility is not configured")
    # The same file with a stages section: a re-run adds it and the stored config follows.
    second = config("c", stages=STAGES)
    r = vida("run", second, "--db", db, "--workers", "2")
    check(r.returncode == 0, f"a re-run with stages completes ({r.returncode}: {r.stderr[-300:]})")
    # One progress line per stage, each counting its own jobs: the IDA's 8 after the campaign's 4.
    progress = [l for l in r.stdout.split("\n") if " done, " in l and "jobs:" not in l]
    check(progress and progress[0].startswith("campaign ") and progress[-1].startswith("ida 1 ")
          and " 8/8 done" in progress[-1] and all(" 12/" not in l for l in progress),
          "progress per stage:\n" + "\n".join(progress))
    s = status(db)
    hist = s["config_history"]
    check(len(hist) == 2 and hist[1]["changed"] == ["stages"], f"run 2 changed stages: {hist}")
    con = h.db(db)  # closed at once: an open reader would keep the WAL from being reset
    text = con.execute("SELECT config_text FROM campaign").fetchone()[0]
    con.close()
    check(text == open(second).read(), "the campaign's config_text is the latest run's")
    r = vida("fragility", "--db", db)
    check(r.returncode == 0, f"vida fragility --db reads the latest config ({r.returncode}: {r.stderr[-300:]})")
    out = vida("status", "--db", db).stdout
    check("config history (2 run(s)" in out and "changed: stages" in out and "first run" in out,
          "vida status lists the history:\n" + out)
    # A changed model: refused, exit 2, naming the section, and the file is not touched.
    before = h.sha(db)
    changed = config("c", span="12.5", stages=STAGES)
    r = vida("run", changed, "--db", db, "--workers", "2")
    check(r.returncode == 2, f"a changed model is refused with exit 2 ({r.returncode})")
    check("model.pipe.span: 12.0 in c.db, 12.5 in c.yaml" in r.stderr and
          "sections changed since the last run on " + db + ": model" in r.stderr and
          "nothing was stored" in r.stderr and "cannot be compared" in r.stderr,
          "the refusal names the key, the section and why:\n" + r.stderr)
    check(h.sha(db) == before, "the refused run stored nothing")
    # --new-campaign: the old campaign kept whole in its own file, a new history here.
    r = vida("run", changed, "--db", db, "--workers", "2", "--new-campaign")
    check(r.returncode == 0, f"--new-campaign runs ({r.returncode}: {r.stderr[-300:]})")
    archived = os.path.join(tmp, "c.1.db")
    check(os.path.exists(archived) and len(status(archived)["config_history"]) == 2,
          "the old campaign and its history are kept as c.1.db")
    check(len(status(db)["config_history"]) == 1, "the new campaign starts its own history")


def unit_warnings(tmp):
    db = os.path.join(tmp, "w.db")
    r = vida("run", config("w", gap="[0.04, 0.8]"), "--db", db, "--workers", "2")
    check(r.returncode == 0, f"a run with a suspicious gap still runs ({r.returncode})")
    check("warning:" in r.stderr and "design.factors.gap: a gap of 0.8 m is above 0.5 m" in r.stderr,
          "vida run warns about the gap on stderr:\n" + r.stderr[-400:])
    s = status(db)
    check(len(s["warnings"]) == 1 and "design.factors.gap" in s["warnings"][0], f"status --json: {s['warnings']}")
    check("WARNING (units): " in vida("status", "--db", db).stdout, "vida status prints the warning")
    # A comment added: another hash, the same sections.
    commented = config("w", gap="[0.04, 0.8]")
    open(commented, "a").write("# a comment\n")
    r = vida("run", commented, "--db", db, "--workers", "2")
    out = vida("status", "--db", db).stdout
    check(r.returncode == 0 and "same sections (comments or layout changed)" in out, "a comment is no change:\n" + out)
    check(len(status(db)["warnings"]) == 1, "the latest run's warning is still shown")
    clean = os.path.join(tmp, "c.db")
    check(status(clean)["warnings"] == [], "a campaign without slips has no warnings")
    r = vida("simulate", "--model", config("m"), "--harmonic", "1,4,1", "--gap", "0.9", "--cor", "0.5",
             "--scale", "1", "--no-decay")
    check(r.returncode == 0 and "--gap: a gap of 0.9 m" in r.stderr, "vida simulate warns about --gap:\n" + r.stderr)


def paper_count(tmp):
    """vida simulate --count-dt (n_contact_steps, docs/demands.md § 2a) and the laws of vida lyapunov."""
    m = config("m")
    runs = {}
    for dt in ("1e-4", "1e-5"):
        r = vida("simulate", "--model", m, "--harmonic", "4,4,2", "--gap", "0.064", "--cor", "0.2",
                 "--scale", "1", "--no-decay", "--count-dt", dt)
        check(r.returncode == 0, f"vida simulate --count-dt {dt} runs ({r.stderr[-200:]})")
        runs[dt] = json.loads(r.stdout) if r.returncode == 0 else {}
    a, b = runs["1e-4"], runs["1e-5"]
    if a and b:
        check(b["bumpers"][0]["count_dt"] == 1e-5 and b["bumpers"][0]["n_contact_steps"] == b["n_contact_steps"],
              f"the count and its step are printed per bumper: {b['bumpers'][0]}")
        held = b["contact_time"]
        check(a["n_contact_steps"] >= held / 1e-4 - 1 and b["n_contact_steps"] >= held / 1e-5 - 1
              and b["n_contact_steps"] > 5 * a["n_contact_steps"] and a["n_imp"] == b["n_imp"],
              f"a tenth of the step, ~10x the count, the same n_imp: {a['n_contact_steps']} -> "
              f"{b['n_contact_steps']} (held {held} s), n_imp {a['n_imp']}")
    r = vida("simulate", "--model", m, "--harmonic", "4,4,2", "--gap", "0.064", "--cor", "0.2",
             "--scale", "1", "--count-dt", "1e-9")
    check(r.returncode == 2 and "--count-dt" in r.stderr, f"--count-dt below 1e-7 s is refused: {r.stderr}")
    out = {}
    for law in ("mass_impulse", "nodal_velocity"):
        r = vida("lyapunov", m, "--gap", "0.02", "--cor", "0.6", "--amplitude", "1", "--frequency", "4",
                 "--transient", "20", "--periods", "40", "--impact-law", law, "--json")
        check(r.returncode == 0, f"vida lyapunov --impact-law {law} runs ({r.stderr[-200:]})")
        out[law] = json.loads(r.stdout) if r.returncode == 0 else {}
    if all(out.values()):
        check(out["mass_impulse"]["lle_variational"] != out["nodal_velocity"]["lle_variational"],
              "the law reaches the Lyapunov run: " + ", ".join(f"{k} {v['lle_variational']}" for k, v in out.items()))
    r = vida("lyapunov", m, "--gap", "0.02", "--cor", "0.6", "--amplitude", "1", "--frequency", "4",
             "--impact-law", "bogus")
    check(r.returncode == 2 and "--impact-law" in r.stderr, f"an unknown law is refused: {r.stderr}")


def bind(tmp):
    # A port in use: refused before the database exists.
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    port = busy.getsockname()[1]
    db = os.path.join(tmp, "b.db")
    r = vida("scheduler", config("b"), "--db", db, "--bind", f"127.0.0.1:{port}")
    busy.close()
    check(r.returncode == 2 and "cannot listen there" in r.stderr and "Address already in use" in r.stderr,
          "a port in use is bad input:\n" + r.stderr)
    check(not os.path.exists(db), "and the database was not created")
    # HOST:PORT is tcp://HOST:PORT, on loopback, and a worker given HOST:PORT finishes the campaign.
    port = h.free_port()
    sched = subprocess.Popen([h.VIDA, "scheduler", config("b"), "--db", db, "--bind", f"127.0.0.1:{port}",
                              "--quiet"], stderr=subprocess.PIPE, text=True)
    line = ""
    for line in sched.stderr:
        if "listening on" in line:
            break
    check(f"listening on tcp://127.0.0.1:{port} (loopback: only workers on this machine can connect)" in line,
          "--bind 127.0.0.1:PORT listens on loopback TCP: " + line.strip())
    w = subprocess.run([h.VIDA, "worker", "--connect", f"127.0.0.1:{port}", "--threads", "2"],
                       capture_output=True, text=True, timeout=300)
    sched.stderr.read()
    code = sched.wait(timeout=300)
    check(w.returncode == 0 and code == 0, f"a worker on 127.0.0.1:PORT finishes it (worker {w.returncode}, "
          f"scheduler {code})")
    check(status(db)["jobs"]["done"] == 4, "every job is done")


def first_hour(tmp):
    """vida check lists the records; vida status names the stage running, counts each stage and
    gives the pipeline's ETA; a resumed run names the stage of the jobs it resumes; sanity
    warnings give the number and its limit; both streams in one file are in order."""
    checks = "  checks: {max_scale: 1.0, yield_stress: 1.0e6}\n"
    cfg = config("hour", stages=STAGES + checks)
    db = os.path.join(tmp, "hour.db")
    r = vida("check", cfg)
    lines = [l for l in r.stdout.split("\n") if l.strip().startswith("synthetic-")]
    check(r.returncode == 0 and len(lines) == 2 and all(" dt 0.005 s, " in l and " PGA " in l and "Sa(T1)" in l
                                                        for l in lines), "vida check lists each record:\n" + r.stdout)
    # A scheduler with no worker yet: the campaign runs, the IDA is still to plan (from the config).
    port = h.free_port()
    logpath = os.path.join(tmp, "hour-scheduler.log")
    with open(logpath, "w") as log:
        sched = subprocess.Popen([h.VIDA, "scheduler", cfg, "--db", db, "--bind", f"tcp://127.0.0.1:{port}"],
                                 stdout=log, stderr=subprocess.STDOUT)
        h.wait_for(lambda: "listening on" in open(logpath).read(), 30, "the scheduler to listen")
        out = vida("status", "--db", db).stdout
        sched.send_signal(__import__("signal").SIGTERM)
        h.wait(sched, 30, "the scheduler")
    check("stage running: campaign" in out and "stages: campaign 0/4 finished; IDA not planned yet (8 jobs)" in out
          and "pipeline: 0 of 12 jobs finished (0.0 %), ETA n/a" in out, "status before any result:\n" + out)
    # Both streams to one file: the counts line (stdout) before the warnings logged after it.
    logpath = os.path.join(tmp, "hour-run.log")
    with open(logpath, "w") as log:
        r = subprocess.run([h.VIDA, "run", cfg, "--db", db, "--workers", "2"], stdout=log, stderr=subprocess.STDOUT,
                           timeout=300)
    text = open(logpath).read()
    counts, warn = text.find("12 jobs: 12 done"), text.find("WARNING: ida: records scaled by up to ")
    check(r.returncode == 0 and 0 <= counts < warn, "stdout and stderr in order in one file:\n" + text[-1500:])
    check("above stages.checks.max_scale 1: " in text and "bending stress up to " in text and
          "above the steel's yield 1 MPa (stages.checks.yield_stress)" in text, "sanity warnings:\n" + text[-1500:])
    out = vida("status", "--db", db).stdout
    check("stage running: none" in out and "stages: campaign 4/4 finished; IDA 8/8 finished" in out and
          "pipeline: 12 of 12 jobs finished (100.0 %), every job finished" in out and
          "WARNING (sanity): ida: records scaled by up to " in out, "status of a finished pipeline:\n" + out)
    s = status(db)
    check([x["stage"] for x in s["stages"]] == ["campaign", "ida"] and s["running"] == [] and
          s["pipeline"]["jobs"] == 12 and s["pipeline"]["eta_s"] == 0 and len(s["sanity"]) >= 2,
          f"status --json: {s['stages']}, {s['pipeline']}, {s['sanity']}")
    # The IDA's jobs pending again: the resumed run's first progress line is the IDA's.
    r = subprocess.run(["sqlite3", db, "DELETE FROM results WHERE job_seq IN (SELECT seq FROM jobs WHERE stage = 'ida');"
                        " UPDATE jobs SET status = 'pending' WHERE stage = 'ida';"], capture_output=True, text=True,
                       timeout=60)
    check(r.returncode == 0, "the IDA's results removed: " + r.stderr)
    check("stage running: ida" in vida("status", "--db", db).stdout.replace("IDA", "ida"), "the IDA is the stage running")
    r = vida("run", cfg, "--db", db, "--workers", "2")
    progress = [l for l in r.stdout.split("\n") if " done, " in l and "jobs:" not in l]
    check(r.returncode == 0 and progress and all(l.startswith("ida ") for l in progress) and " 8/8 done" in progress[-1],
          "a resumed run names the stage it resumes:\n" + "\n".join(progress))


def main():
    tmp = tempfile.mkdtemp(prefix="vida-ux-")
    h.setup(os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]), tmp)
    try:
        history_and_latest(tmp)
        unit_warnings(tmp)
        paper_count(tmp)
        bind(tmp)
        first_hour(tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print(f"{len(failures)} failure(s)")
        sys.exit(1)
    print("all checks passed")


main()
