#!/usr/bin/python3
"""No SQL text outside store/: every query and write lives in store/ as a
typed, parameterised function. Scans the C++ sources of cli/ config/ engine/ proto/ report/
scheduler/ stages/ worker/ and bench/*.cc for SQL statements in string literals and fails naming
file:line of each. Tests are not scanned: tests/ is not, nor a component's *_test.cc beside its
code (a test may hand-edit a database through tests/raw_sql.h, what the store never lets a
caller do).

Only string literals are searched (comments and prose outside strings are not code), adjacent
literals joined as the compiler joins them, so a statement split over lines is one statement.
A statement is recognised by SQL's own structure, not by a keyword alone: SELECT ... FROM
(upper case) or a literal that starts with SELECT <column> (the head of a statement built
with +), or select <columns> from <table> followed by a clause or the end; INSERT INTO t
(...|VALUES|SELECT); UPDATE t SET c =; DELETE FROM t (WHERE|;|end); CREATE/DROP/ALTER
TABLE|VIEW|INDEX|TRIGGER; PRAGMA name; WITH t AS (SELECT; REPLACE INTO t; ATTACH DATABASE; and
a literal that is only BEGIN/COMMIT/ROLLBACK/VACUUM. Words such as "select the records from
the pool" in a message do not match. Before scanning, the patterns are checked against planted
statements (which must be found) and prose (which must not), so a pattern that stops matching
fails the test too.

Usage: sql_outside_store_test.py SOURCE_DIR [--count]
"""
import pathlib
import re
import sys

FOLDERS = ["cli", "config", "engine", "proto", "report", "scheduler", "stages", "worker"]

CI = re.IGNORECASE | re.DOTALL
PATTERNS = [
    re.compile(r"\bSELECT\b.*?\bFROM\b", re.DOTALL),
    re.compile(r"^\s*SELECT\s+(DISTINCT\s+)?[\w*(]"),  # the head of a statement built by +
    re.compile(r"\bselect\s+\S.*?\s+from\s+\w+(\s+(where|order|group|limit|join|left|inner|cross|as)\b|\s*;|\s*$)", CI),
    re.compile(r"\binsert\s+(or\s+\w+\s+)?into\s+\w+\s*(\(|values\b|select\b|default\b)", CI),
    re.compile(r"\breplace\s+into\s+\w+\s*(\(|values\b|select\b)", CI),
    re.compile(r"\bupdate\s+\w+\s+set\s+\w+\s*=", CI),
    re.compile(r"\bdelete\s+from\s+\w+\s*(where\b|;|$)", CI),
    re.compile(r"\b(create|drop|alter)\s+(temp\w*\s+|unique\s+|virtual\s+)?(table|view|index|trigger)\b", CI),
    re.compile(r"\bpragma\s+\w+\s*(=|\(|;|$)", CI),
    re.compile(r"\bwith\s+(recursive\s+)?\w+\s+as\s*\(\s*select\b", CI),
    re.compile(r"\battach\s+database\b", CI),
    re.compile(r"^\s*(BEGIN(\s+(IMMEDIATE|EXCLUSIVE|DEFERRED))?(\s+TRANSACTION)?|COMMIT|ROLLBACK|VACUUM)\s*;?\s*$"),
]

IDENT = re.compile(r"[A-Za-z0-9_]")


def literals(text):
    """(line, joined text) of each run of adjacent string literals, comments skipped."""
    out = []
    i, n, line = 0, len(text), 1
    group, group_line, last_end = None, 0, 0

    def close():
        nonlocal group
        if group is not None:
            out.append((group_line, "".join(group)))
        group = None

    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            line += text.count("\n", i, j)
            i = j
        elif c == '"' or (c == "R" and text.startswith('R"', i) and (i == 0 or not IDENT.match(text[i - 1])
                                                                      or text[max(0, i - 2):i] in ("u8",)
                                                                      or text[i - 1] in "uUL")):
            start_line = line
            if c == "R":
                k = text.find("(", i + 2)
                delim = text[i + 2:k]
                end = text.find(")" + delim + '"', k)
                end = n if end < 0 else end
                body = text[k + 1:end]
                i = end + len(delim) + 2
            else:
                j = i + 1
                while j < n and text[j] != '"':
                    j += 2 if text[j] == "\\" else 1
                body = text[i + 1:j]
                i = j + 1
            line += body.count("\n")
            if group is not None and text[last_end:start_pos].strip() == "":
                group.append(body)
            else:
                close()
                group, group_line = [body], start_line
            last_end = i
            continue
        elif c == "'" and (i == 0 or not IDENT.match(text[i - 1])):
            j = i + 1
            while j < n and text[j] != "'" and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            i = j + 1
        else:
            if not c.isspace() and group is not None:
                close()
            i += 1
        start_pos = i
    close()
    return out


def statements(text):
    """(line, literal) of each literal group that holds SQL."""
    return [(ln, s) for ln, s in literals(text) if any(p.search(s) for p in PATTERNS)]


# The patterns must find these (a planted statement each) ...
PLANTED = [
    'auto r = Q(st, "SELECT gap, cor FROM pareto_front WHERE front = \'global\' ORDER BY rank");',
    'auto r = q("SELECT count(*), coalesce(sum(status = \'pending\'), 0),"\n           " (SELECT 1) FROM jobs");',
    'st.Execute("DELETE FROM surrogate_models");',
    'st.Execute("INSERT INTO pareto_grid VALUES (?, ?, ?)", {a, b, c});',
    'st.Execute("insert or ignore into t (a) values (1)");',
    'std::string q = "UPDATE jobs SET status = \'done\' WHERE seq = " + std::to_string(s);',
    'const char* k = R"SQL(\nCREATE TABLE IF NOT EXISTS x (a INTEGER)\n)SQL";',
    'db.Run("PRAGMA integrity_check");',
    'db.Run("select hash, name from records order by name");',
    'db.Run("COMMIT");',
    'Q(st, "SELECT sa, " + edp + " FROM ida_curves WHERE design = " + std::to_string(d));',
    'db.Run("WITH t AS (SELECT 1) SELECT * FROM t");',
]
# ... and not these: prose in messages and SQL in comments.
PROSE = [
    'Error{"select the records from the pool with --count"};',
    'Fail("delete from the queue what was never leased");',
    'LogLine("run", "update the set of workers = those alive");',
    '// SELECT gap, cor FROM results_view: a user\'s query, in a comment',
    '/* DELETE FROM x; */ int a = 1;',
    'p.Fail("design", "insert into the list the axial points");',
    'LogLine("scheduler", "commit the batch");',
    'char q = \'"\'; const char* s = "not SQL";',
]


def self_test():
    bad = [s for s in PLANTED if len(statements(s)) != 1] + [s for s in PROSE if statements(s)]
    for s in bad:
        print("sql_outside_store_test: the pattern is wrong for this sample:\n  " + s.replace("\n", "\n  "))
    return not bad


def main():
    if not self_test():
        return 1
    src = pathlib.Path(sys.argv[1])
    files = [p for d in FOLDERS for p in sorted((src / d).rglob("*")) if p.suffix in (".cc", ".h")]
    files += sorted((src / "bench").glob("*.cc"))
    files = [p for p in files if "node_modules" not in p.parts and not p.name.endswith("_test.cc")]
    found = []
    for p in files:
        for ln, s in statements(p.read_text(errors="replace")):
            found.append(f"{p.relative_to(src)}:{ln}: SQL outside store/: {' '.join(s.split())[:90]}")
    if "--count" in sys.argv:
        print(len(found))
        return 0
    for f in found:
        print(f)
    print(f"sql_outside_store_test: {len(files)} files, {len(found)} SQL statement(s) outside store/")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
