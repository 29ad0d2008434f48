"""Every example of README.md and docs/guide.md runs.

Usage: docs_examples_test.py VIDA_BINARY SOURCE_DIR

Each fenced block is taken from the page and run in a fresh folder (one per page) with `vida` on
PATH, in the order of the page, so a later block reads the databases an earlier one made:

  sh      each command (continuation lines and multi-line quoted SQL joined) must exit 0; a
          `sqlite3` query must print at least one row (a query that returns nothing is the bug
          this test was written for), except one on the `failures` view, empty when nothing
          failed; and one on `design_means` must choose its stage (that view has the design
          points of every stage: unfiltered, the IDA's rows mix with the campaign's)
  python  runs with /usr/bin/python3 and must exit 0
  yaml    its top-level sections replace those of configs/demo.yaml and `vida check` must
          accept the result
  text    output: the HTML comment `<!-- docs-test: output COMMAND -->` before it names the
          command; every line of the block must appear in that command's output, digits and
          hexadecimal hashes aside

A block that cannot run here is marked on the line before it with
`<!-- docs-test: skip REASON -->`; the test counts and lists those, and fails on a block of any
other language that has no marker.

"A small campaign": the pages' commands are run as written, with three substitutions, printed at
the start: configs/paper*.yaml are the paper's files cut to 3 records, a 4-level IDA and an
11-point Pareto grid (the same model, design and stages); configs/bifurcation.yaml sweeps 12
points with short transients; FILE (a placeholder for a record) is a real record from
../shared/records (VIDA_SHARED_DIR), and the example port 8080 is a free one. Without the shared
records the test is skipped (exit 77), and fails in CI.
"""
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import shared_data  # noqa: E402

VIDA, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
RECORDS = os.path.join(shared_data.shared_dir(SRC), "records")
RECORD = os.path.join(RECORDS, "Imperial_Valley_1940", "elCentro.AT2")
PAGES = ["README.md", os.path.join("docs", "guide.md")]
failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def blocks(page):
    """(line, language, marker, text) of every fenced block; marker is the docs-test comment on
    the line before the fence, or None."""
    lines = open(os.path.join(SRC, page)).read().split("\n")
    out, i = [], 0
    while i < len(lines):
        m = re.match(r"^```(\w*)\s*$", lines[i])
        if not m:
            i += 1
            continue
        start, lang = i + 1, m.group(1)
        prev = lines[i - 1].strip() if i > 0 else ""
        marker = re.match(r"^<!-- docs-test: (.*) -->$", prev)
        j = i + 1
        while j < len(lines) and lines[j].strip() != "```":
            j += 1
        if j == len(lines):
            fail(f"{page}:{start}: a code block that never ends")
        out.append((start, lang, marker.group(1) if marker else None, "\n".join(lines[i + 1 : j])))
        i = j + 1
    return out


def commands(text):
    """The shell commands of a block: comment lines dropped, a trailing backslash or an open
    quote joins the next line."""
    out, cur, quote = [], "", None
    for line in text.split("\n"):
        if not cur and (not line.strip() or line.lstrip().startswith("#")):
            continue
        for k, c in enumerate(line):
            if quote:
                if c == quote:
                    quote = None
            elif c in "'\"" and (k == 0 or line[k - 1] != "\\"):
                quote = c
            elif c == "#" and (k == 0 or line[k - 1].isspace()):
                break  # a comment: its quotes do not count
        if line.endswith("\\"):
            cur += line[:-1] + " "
        elif quote:
            cur += line + "\n"
        else:
            out.append(cur + line)
            cur = ""
    if cur:
        out.append(cur)
    return out


def small_configs(work):
    """configs/ of the sandbox: the demo as it is, the paper's files cut down, a short sweep."""
    os.makedirs(os.path.join(work, "configs"))
    cut = []
    for name in sorted(os.listdir(os.path.join(SRC, "configs"))):
        src = os.path.join(SRC, "configs", name)
        dst = os.path.join(work, "configs", name)
        text = open(src).read()
        if name.startswith("paper"):
            c = yaml.safe_load(text)
            r = c["records"]
            r["root"] = RECORDS
            r["files"] = r["files"][:3]
            kept = [os.path.basename(f if isinstance(f, str) else f["path"]) for f in r["files"]]
            st = c.get("stages", {})
            if "ida" in st:
                if "records" in st["ida"]:
                    st["ida"]["records"] = [x for x in st["ida"]["records"] if x in kept] or kept
                if "sa" in st["ida"] and isinstance(st["ida"]["sa"], dict):
                    st["ida"]["sa"]["count"] = 4
            if "pareto" in st:
                st["pareto"]["grid"] = 11
            if "fragility" in st and isinstance(st["fragility"].get("thresholds"), dict):
                st["fragility"]["thresholds"]["count"] = 5
            text = yaml.safe_dump(c, sort_keys=False)
            cut.append(name)
        elif name == "bifurcation.yaml":
            text = (text.replace("points: 200", "points: 12")
                    .replace("transient_periods: 100", "transient_periods: 20")
                    .replace("kept_periods: 100", "kept_periods: 10"))
            cut.append(name)
        open(dst, "w").write(text)
    return cut


def shape(line):
    """A line with its numbers, hashes and times reduced to placeholders, blanks collapsed."""
    line = re.sub(r"\b[0-9a-f]{12,64}\b", "H", line)
    line = re.sub(r"\d+(\.\d+)?", "N", line)
    return " ".join(line.split())


def run(cmd, work, env, timeout=600):
    return subprocess.run(["bash", "-c", cmd], cwd=work, env=env, capture_output=True, text=True,
                          timeout=timeout)


def main():
    shared_data.require(os.path.join(RECORDS, "paper-set.json"),
                        "the pages' examples run the paper's configs on its records")
    counts = {"commands": 0, "python": 0, "yaml": 0, "output": 0}
    skipped = []
    # The pages' python3 is Debian's (the one the Python module is built for), ahead of any other.
    env = dict(os.environ, PATH=os.pathsep.join([os.path.dirname(VIDA), "/usr/bin", os.environ["PATH"]]))
    build = os.path.dirname(os.path.dirname(os.path.abspath(VIDA)))  # build/cli/vida
    port = str(free_port())
    print(f"substitutions: configs/paper*.yaml and bifurcation.yaml cut down (see the docstring); "
          f"FILE = {RECORD}; port 8080 = {port}")
    demo = yaml.safe_load(open(os.path.join(SRC, "configs", "demo.yaml")))
    for page in PAGES:
        work = tempfile.mkdtemp(prefix="vida-docs-")
        try:
            small_configs(work)
            # The pages run from the source folder, where the build is build/ (build/python).
            os.symlink(build, os.path.join(work, "build"))
            for line, lang, marker, text in blocks(page):
                at = f"{page}:{line}"
                if marker and marker.startswith("skip"):
                    skipped.append(f"{at} ({marker[5:]})")
                    continue
                if lang == "sh":
                    for cmd in commands(text):
                        c = re.sub(r"(?<![\w/.-])FILE(?![\w/.-])", RECORD, cmd).replace(":8080", ":" + port)
                        r = run(c, work, env)
                        counts["commands"] += 1
                        if r.returncode != 0:
                            fail(f"{at}: `{cmd}` exited {r.returncode}: {r.stderr.strip()[-600:]}")
                        elif cmd.startswith("sqlite3") and "FROM failures" not in cmd and not r.stdout.strip():
                            fail(f"{at}: `{cmd}` returned no rows")
                        elif "FROM design_means" in cmd and "stage" not in cmd:
                            # design_means has a row per design point of every stage: unfiltered,
                            # the IDA's and validation's points mix with the campaign's.
                            fail(f"{at}: `{cmd}` reads design_means without choosing a stage")
                elif lang == "python":
                    r = subprocess.run(["/usr/bin/python3", "-c", text], cwd=work, capture_output=True,
                                       text=True, timeout=600)
                    counts["python"] += 1
                    if r.returncode != 0:
                        fail(f"{at}: the Python block failed: {r.stderr.strip()[-600:]}")
                elif lang == "yaml":
                    config = dict(demo)
                    config.update(yaml.safe_load(text))
                    path = os.path.join(work, f"block-{line}.yaml")
                    open(path, "w").write(yaml.safe_dump(config, sort_keys=False))
                    r = run(f"vida check {path}", work, env)
                    counts["yaml"] += 1
                    if r.returncode != 0:
                        fail(f"{at}: the YAML block in configs/demo.yaml is refused: {r.stderr.strip()}")
                elif lang == "text" and marker and marker.startswith("output "):
                    r = run(marker[len("output "):], work, env)
                    counts["output"] += 1
                    got = {shape(l) for l in r.stdout.split("\n")}
                    for l in text.split("\n"):
                        if l.strip() and shape(l) not in got:
                            fail(f"{at}: `{l.strip()}` is not in the output of `{marker[7:]}`:\n{r.stdout}")
                else:
                    fail(f"{at}: a ```{lang} block with neither a runner here nor a docs-test marker")
        finally:
            shutil.rmtree(work, ignore_errors=True)
    print(f"ran {counts['commands']} shell commands, {counts['python']} Python, {counts['yaml']} YAML "
          f"and {counts['output']} output blocks; skipped {len(skipped)} marked blocks:")
    for s in skipped:
        print("  skipped", s)
    if failures:
        print(f"{len(failures)} failure(s)")
        sys.exit(1)
    print("every example ran")


main()
