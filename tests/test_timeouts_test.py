"""Every test has a timeout, so that a hang fails one test instead of stopping the suite: each
add_test of every CMakeLists.txt has a TIMEOUT property, each gtest_discover_tests sets one on
the tests it finds, and every subprocess a Python test runs is waited for with a timeout
(subprocess.run/call/check_call/check_output, Popen.wait/communicate). Fails naming each
file:line that has none.

Usage: test_timeouts_test.py SOURCE_DIR
"""
import ast
import os
import re
import sys

SRC = os.path.abspath(sys.argv[1])
SKIP = {"build", "node_modules", ".git"}
CALLS = {"run", "call", "check_call", "check_output"}
missing = []


def line_of(text, at):
    return text.count("\n", 0, at) + 1


def cmake_files():
    for root, dirs, files in os.walk(SRC):
        dirs[:] = [d for d in dirs if d not in SKIP and not d.startswith("build-")]
        if "CMakeLists.txt" in files:
            yield os.path.join(root, "CMakeLists.txt")


def check_cmake(path):
    text = open(path).read()
    rel = os.path.relpath(path, SRC)
    timed = set()
    for m in re.finditer(r"set_tests_properties\(([^)]*)\)", text, re.S):
        names, _, props = m.group(1).partition("PROPERTIES")
        if re.search(r"\bTIMEOUT\b", props):
            timed.update(names.split())
    for m in re.finditer(r"add_test\(\s*NAME\s+(\S+)", text):
        if m.group(1) not in timed:
            missing.append(f"{rel}:{line_of(text, m.start())}: add_test {m.group(1)} has no TIMEOUT property")
    for m in re.finditer(r"gtest_discover_tests\(([^)]*)\)", text, re.S):
        if not re.search(r"PROPERTIES[^)]*\bTIMEOUT\b", m.group(1)):
            missing.append(f"{rel}:{line_of(text, m.start())}: gtest_discover_tests without PROPERTIES TIMEOUT")


def check_python(path):
    rel = os.path.relpath(path, SRC)
    for node in ast.walk(ast.parse(open(path).read(), path)):
        if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Attribute):
            continue
        f = node.func
        spawn = isinstance(f.value, ast.Name) and f.value.id == "subprocess" and f.attr in CALLS
        wait = f.attr in ("wait", "communicate") and not node.args
        if (spawn or wait) and not any(k.arg == "timeout" for k in node.keywords):
            what = f"subprocess.{f.attr}" if spawn else f".{f.attr}()"
            missing.append(f"{rel}:{node.lineno}: {what} without a timeout")


def main():
    files = list(cmake_files())
    for path in files:
        check_cmake(path)
    tests = os.path.join(SRC, "tests")
    scripts = sorted(os.path.join(tests, n) for n in os.listdir(tests) if n.endswith(".py"))
    for path in scripts:
        check_python(path)
    for m in missing:
        print("FAIL", m)
    if missing:
        sys.exit(f"{len(missing)} test(s) or wait(s) without a timeout")
    print(f"every test of {len(files)} CMakeLists.txt and every wait of {len(scripts)} Python tests "
          "has a timeout")


main()
