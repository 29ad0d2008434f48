"""`vida status --http` and its token: a non-loopback address is refused
without --http-token (exit 2 naming the flag); with a token, the page and its JSON answer 401
without it and 200 with it (query parameter, Authorization header, X-Vida-Token header, or the
cookie the page is answered with); without a token, loopback serves as before. And, as root, in a
network namespace of its own: 0.0.0.0 with a token serves (only with the token).
Usage: http_token_test.py VIDA_BINARY SOURCE_DIR"""
import http.client
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402
from harness import free_port  # noqa: E402

TOKEN = "0123456789abcdef0123456789abcdef"
passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL:", what)


def get(port, path, headers=None):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    c.request("GET", path, headers={"Host": f"127.0.0.1:{port}", **(headers or {})})
    r = c.getresponse()
    body = r.read().decode(errors="replace")
    c.close()
    return r.status, dict(r.getheaders()), body


def serve(args, log):
    """vida status --http ...; returns the process once it says it is serving."""
    p = subprocess.Popen([harness.VIDA, "status", *args], stdout=log, stderr=subprocess.STDOUT)
    for _ in range(600):
        if "serving" in open(log.name).read():
            return p
        if p.poll() is not None:
            raise RuntimeError("vida status --http exited %s: %s" % (p.returncode, open(log.name).read()))
        time.sleep(0.05)
    raise RuntimeError("vida status --http did not start")


def stop(p):
    p.terminate()
    return p.wait(30)


def refused(args, needle, what):
    r = subprocess.run([harness.VIDA, "status", *args], capture_output=True, text=True, timeout=600)
    check(r.returncode == 2 and needle in r.stderr, f"{what}: exit {r.returncode}, {r.stderr.strip()!r}")


def main():
    vida, src = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    tmp = tempfile.mkdtemp(prefix="vida-http-")
    try:
        harness.setup(vida, src, tmp)
        cfg = harness.sim_config("web")
        dbf = os.path.join(tmp, "web.db")
        r = subprocess.run([vida, "run", cfg, "--db", dbf, "--workers", "2"], capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr

        # Refusals: exit 2, the flag named, nothing served.
        refused(["--db", dbf, "--http", "0.0.0.0:1"], "--http-token", "0.0.0.0 without a token")
        refused(["--db", dbf, "--http", "10.1.2.3:1"], "--http-token", "a LAN address without a token")
        refused(["--db", dbf, "--http", "127.0.0.1:1", "--http-token", "short"], "--http-token",
                "a 5-character token")
        refused(["--db", dbf, "--http", "127.0.0.1:1", "--http-token", TOKEN[:-1] + "/"], "--http-token",
                "a token with a '/'")
        refused(["--db", dbf, "--http-token", TOKEN], "--http-token: needs --http", "a token without --http")
        refused(["--db", os.path.join(tmp, "none.db"), "--http", "127.0.0.1:1"], "no such file", "a missing --db")

        # Loopback, no token: served as before.
        port = free_port()
        with open(os.path.join(tmp, "plain.log"), "w") as log:
            p = serve(["--db", dbf, "--http", f"127.0.0.1:{port}"], log)
            st, _, body = get(port, "/api/status")
            check(st == 200 and json.loads(body)["jobs"]["done"] == 16, f"no token: /api/status {st} {body[:80]}")
            st, _, _ = get(port, "/api/status", {"Host": f"evil.example:{port}"})
            check(st == 421, f"no token: a foreign Host answered {st}")
            check(stop(p) == 0, "vida status --http did not exit 0 on SIGTERM")

        # Loopback with a token: required on the page and on the JSON.
        port = free_port()
        with open(os.path.join(tmp, "token.log"), "w") as log:
            p = serve(["--db", dbf, "--http", f"127.0.0.1:{port}", "--http-token", TOKEN], log)
            check(TOKEN not in open(log.name).read(), "the token was printed")
            for path in ("/", "/api/status", "/api/report"):
                st, h, _ = get(port, path)
                check(st == 401 and "Bearer" in h.get("WWW-Authenticate", ""), f"{path} without the token: {st}")
                st, _, _ = get(port, path + "?token=" + TOKEN[:-1] + "0")
                check(st == 401, f"{path} with a wrong token: {st}")
                st, _, _ = get(port, path, {"Authorization": "Bearer " + TOKEN[:-1]})
                check(st == 401, f"{path} with a token one character short: {st}")
            st, h, body = get(port, "/?token=" + TOKEN)
            check(st == 200 and "<html" in body.lower(), f"/ with ?token=: {st}")
            cookie = h.get("Set-Cookie", "")
            check(cookie.startswith("vida_token=" + TOKEN + ";") and "HttpOnly" in cookie, f"cookie: {cookie!r}")
            st, _, body = get(port, "/api/status", {"Cookie": "other=1; vida_token=" + TOKEN})
            check(st == 200 and json.loads(body)["jobs"]["done"] == 16, f"/api/status with the cookie: {st}")
            st, _, body = get(port, "/api/status", {"Authorization": "Bearer " + TOKEN})
            check(st == 200 and json.loads(body)["jobs"]["done"] == 16, f"/api/status with Authorization: {st}")
            st, _, _ = get(port, "/api/report", {"X-Vida-Token": TOKEN})
            check(st == 200, f"/api/report with X-Vida-Token: {st}")
            st, _, _ = get(port, "/api/status", {"Cookie": "vida_token=" + TOKEN + "x"})
            check(st == 401, f"/api/status with a wrong cookie: {st}")
            check(stop(p) == 0, "vida status --http --http-token did not exit 0 on SIGTERM")

        # The token from the environment (kept off the command line, which `ps` shows).
        port = free_port()
        with open(os.path.join(tmp, "env.log"), "w") as log:
            env = dict(os.environ, VIDA_HTTP_TOKEN=TOKEN)
            p = subprocess.Popen([vida, "status", "--db", dbf, "--http", f"127.0.0.1:{port}"], stdout=log,
                                 stderr=subprocess.STDOUT, env=env)
            for _ in range(600):
                if "serving" in open(log.name).read() or p.poll() is not None:
                    break
                time.sleep(0.05)
            check(get(port, "/api/status")[0] == 401, "VIDA_HTTP_TOKEN: served without the token")
            check(get(port, "/api/status?token=" + TOKEN)[0] == 200, "VIDA_HTTP_TOKEN: refused the token")
            stop(p)

        # vida scheduler: --insecure (the workers' endpoint) does not open the page; the token does.
        bench = harness.bench_config("sched", 4, 0.01)
        sdb = os.path.join(tmp, "sched.db")
        r = subprocess.run([vida, "scheduler", bench, "--db", sdb, "--insecure", "--bind", "tcp://127.0.0.1:%d" % free_port(),
                            "--http", "0.0.0.0:1", harness.TEST_JOBS], capture_output=True, text=True, timeout=600)
        check(r.returncode == 2 and "--http-token" in r.stderr and not os.path.exists(sdb),
              f"scheduler --insecure --http 0.0.0.0: exit {r.returncode}, {r.stderr.strip()!r}")
        port = free_port()
        with open(os.path.join(tmp, "sched.log"), "w") as log:
            p = subprocess.Popen([vida, "scheduler", bench, "--db", sdb, "--bind", "tcp://127.0.0.1:%d" % free_port(),
                                  "--http", f"127.0.0.1:{port}", "--http-token", TOKEN, harness.TEST_JOBS, "--quiet"],
                                 stdout=log, stderr=subprocess.STDOUT)
            for _ in range(600):
                if "live status at" in open(log.name).read() or p.poll() is not None:
                    break
                time.sleep(0.05)
            check(get(port, "/api/status")[0] == 401, "scheduler --http-token: served without the token")
            st, _, body = get(port, "/api/status", {"Authorization": "Bearer " + TOKEN})
            check(st == 200 and json.loads(body)["jobs"]["total"] == 4, f"scheduler --http-token: {st} {body[:80]}")
            check(TOKEN not in open(log.name).read(), "the scheduler printed the token")
            p.terminate()
            check(p.wait(30) == 3, "the scheduler did not stop resumable")

        # Every interface, with a token: only inside a network namespace of its own (root).
        if os.geteuid() == 0 and shutil.which("unshare"):
            port = 8080
            code = f"""
import subprocess, sys, time, http.client
subprocess.run(["ip", "link", "set", "lo", "up"], check=True)
p = subprocess.Popen([{vida!r}, "status", "--db", {dbf!r}, "--http", "0.0.0.0:{port}", "--http-token", {TOKEN!r}],
                     stderr=subprocess.PIPE, text=True)
line = p.stderr.readline()
def get(path):
    c = http.client.HTTPConnection("127.0.0.1", {port}, timeout=10)
    c.request("GET", path, headers={{"Host": "pipe-rack.example.org:{port}"}})
    return c.getresponse().status
print(get("/api/status"), get("/api/status?token={TOKEN}"), "0.0.0.0" in line)
p.terminate(); p.wait(30)
"""
            r = subprocess.run(["unshare", "--net", "/usr/bin/python3", "-c", code], capture_output=True, text=True, timeout=600)
            check(r.stdout.strip() == "401 200 True", f"0.0.0.0 with a token: {r.stdout!r} {r.stderr[-300:]!r}")
        elif os.environ.get("CI", "") not in ("", "0", "false"):
            # CI runs as root: a skip there would hide the only check of a non-loopback page.
            check(False, "0.0.0.0 with a token: CI runs as root with unshare, this run is not")
        else:
            print("SKIP: 0.0.0.0 with a token needs root (a network namespace)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"http_token_test: {passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
