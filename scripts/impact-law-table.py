#!/usr/bin/env python3
"""Measures O1 and n_imp against COR under both impact laws and rewrites the table of
docs/impact-laws.md between its marker comments.

The setup is the paper's (configs/paper.yaml: model and records) at one gap and a few Sa(T1)
levels; every cell is the mean over the records of `vida simulate` runs (exact integrator, free
decay to rest). Columns that `vida simulate` reports beyond o1/n_imp/e_imp (n_imp_all,
n_energy_gain, e_gain, when the engine has them) are added automatically, so the table can be
regenerated unchanged when the count definition changes.

    scripts/impact-law-table.py                       # rewrite docs/impact-laws.md
    scripts/impact-law-table.py --print               # print the table only
    scripts/impact-law-table.py --sa 2.0 --gap 0.064 --records DIR --cors 0.1,0.5,0.9
"""
import argparse
import concurrent.futures
import json
import os
import re
import subprocess
import sys
import time

import yaml

BEGIN = "<!-- impact-law-table:begin -->"
END = "<!-- impact-law-table:end -->"
LAWS = ("mass_impulse", "nodal_velocity")
# Optional outputs, shown when every run reports them: (JSON key, column title, format).
EXTRA = (("n_imp_all", "n_imp_all", "{:.1f}"),
         ("n_energy_gain", "gains", "{:.1f}"),
         ("e_gain", "e_gain (J)", "{:.3g}"))
# Keys of a record entry in a campaign file -> `vida simulate` options.
RECORD_FLAGS = {"format": "--format", "units": "--units", "dt": "--record-dt",
                "header_lines": "--header-lines", "column": "--column",
                "time_column": "--time-column", "fixed_width": "--fixed-width"}


def records_of(config_path, root_override):
    """(path, extra simulate flags) of every record of the campaign file."""
    with open(config_path) as f:
        cfg = yaml.safe_load(f)
    rec = cfg["records"]
    root = root_override or os.path.join(os.path.dirname(os.path.abspath(config_path)),
                                         rec.get("root", "."))
    defaults = rec.get("format") if isinstance(rec.get("format"), dict) else {}
    out = []
    for entry in rec["files"]:
        spec = dict(defaults)
        spec.update(entry if isinstance(entry, dict) else {"path": entry})
        flags = []
        for key, flag in RECORD_FLAGS.items():
            if key in spec:
                flags += [flag, str(spec[key])]
        out.append((os.path.join(root, spec["path"]), flags))
    return out


def simulate(vida, config, record, flags, gap, cor, sa, law, extra=()):
    """`vida simulate --json` of one record at one design point and Sa, as a dict."""
    cmd = [vida, "simulate", "--model", config, "--record", record, *flags, "--gap", str(gap),
           "--cor", str(cor), "--sa", str(sa), "--impact-law", law, *extra]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"failed ({run.returncode}): {' '.join(cmd)}\n{run.stderr}")
    return json.loads(run.stdout)


def write_block(doc_path, begin, end, body, print_only, done):
    """Puts `body` between the marker comments `begin` and `end` of the page (or prints it)."""
    block = begin + "\n" + body + "\n" + end
    if print_only:
        print(block)
        return
    with open(doc_path) as f:
        doc = f.read()
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    if not pattern.search(doc):
        sys.exit(f"{doc_path}: no {begin} ... {end} block")
    with open(doc_path, "w") as f:
        f.write(pattern.sub(lambda _: block, doc))
    print(f"{doc_path}: {done}")


def mean(values):
    return sum(values) / len(values)


def table(results, cors, extras):
    """Markdown: one row per COR, for each law O1, n_imp, E_imp and the extra columns."""
    per_law = ["O1", "n_imp", "E_imp (J)"] + [title for _, title, _ in extras]
    head = "| COR | " + " | ".join(f"{t} {law}" for law in LAWS for t in per_law) + " |"
    rule = "|---" * (1 + len(per_law) * len(LAWS)) + "|"
    rows = [head, rule]
    for cor in cors:
        cells = [f"{cor:g}"]
        for law in LAWS:
            runs = results[(law, cor)]
            cells += [f"{mean([r['o1'] for r in runs]):.4f}",
                      f"{mean([r['n_imp'] for r in runs]):.1f}",
                      f"{mean([r['e_imp'] for r in runs]):.1f}"]
            cells += [fmt.format(mean([r[key] for r in runs])) for key, _, fmt in extras]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    top = os.path.dirname(here)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--vida", default=os.path.join(top, "build/cli/vida"))
    p.add_argument("--config", default=os.path.join(top, "configs/paper.yaml"))
    p.add_argument("--records", help="folder the config's record files are relative to")
    p.add_argument("--doc", default=os.path.join(top, "docs/impact-laws.md"))
    p.add_argument("--gap", type=float, default=0.064, help="m")
    p.add_argument("--sa", default="1.5,3.0", help="Sa(T1) levels, g: one table each")
    p.add_argument("--cors", default="0.01,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,0.99,1")
    p.add_argument("--jobs", type=int, default=2, help="simulations at once")
    p.add_argument("--print", action="store_true", help="print the table, leave the doc")
    a = p.parse_args()

    cors = [float(c) for c in a.cors.split(",")]
    levels = [float(x) for x in a.sa.split(",")]
    records = records_of(a.config, a.records)
    start = time.monotonic()
    tasks = {}
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        for sa in levels:
            for law in LAWS:
                for cor in cors:
                    for path, flags in records:
                        tasks[pool.submit(simulate, a.vida, a.config, path, flags, a.gap, cor,
                                          sa, law)] = (sa, law, cor)
    results = {key: [] for key in set(tasks.values())}
    for future, key in tasks.items():
        results[key].append(future.result())
    elapsed = time.monotonic() - start
    runs = [r for rs in results.values() for r in rs]
    extras = [e for e in EXTRA if all(e[0] in r for r in runs)]
    worst = max(abs(r["energy_balance_residual"]) for r in runs)

    note = (f"Paper model and its {len(records)} records (record means), gap "
            f"{a.gap * 1000:g} mm, exact integrator, free decay to rest: {len(runs)} runs in "
            f"{elapsed:.0f} s wall time with {a.jobs} at once; largest energy-balance residual "
            f"{worst:.1e}. Made by `scripts/impact-law-table.py --gap {a.gap:g} --sa {a.sa}`.")
    parts = [note]
    for sa in levels:
        by_law = {(law, cor): results[(sa, law, cor)] for law in LAWS for cor in cors}
        parts.append(f"Sa(T1) = {sa:g} g:\n\n" + table(by_law, cors, extras))
    write_block(a.doc, BEGIN, END, "\n\n".join(parts), a.print,
                f"table rewritten ({len(runs)} runs, {elapsed:.0f} s)")


if __name__ == "__main__":
    main()
