#!/usr/bin/env python3
"""Measures how n_imp and n_imp_all depend on v_min and count_speed on the paper model and
rewrites the table of docs/demands.md between its marker comments.

Every cell is the mean over configs/paper.yaml's records of `vida simulate` runs at one design
point and Sa(T1) (default: the paper's design 64 mm / 0.49 at 2 g, mass_impulse law, exact
integrator, free decay to rest). With --newmark, a row of the Newmark baseline at the paper's
step, dt 1e-5 s (v_min 1e-4), is added: about 3 minutes on 2 cores.

    scripts/count-table.py                   # rewrite docs/demands.md
    scripts/count-table.py --newmark --print # with the Newmark rows, print only
"""
import argparse
import concurrent.futures
import importlib.util
import os
import sys
import tempfile
import time

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(HERE)
BEGIN = "<!-- count-table:begin -->"
END = "<!-- count-table:end -->"
V_MINS = (1e-6, 1e-5, 1e-4, 1e-3)
COUNT_SPEEDS = (1e-3, 3e-3, 1e-2)

# The record list and the simulate call are impact-law-table.py's.
_spec = importlib.util.spec_from_file_location("impact_law_table",
                                               os.path.join(HERE, "impact-law-table.py"))
ilt = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ilt)


def model_with(config, v_min, tmp):
    """A copy of the campaign file whose bumper has this v_min (records resolved as before)."""
    with open(config) as f:
        cfg = yaml.safe_load(f)
    cfg["model"]["bumper"]["v_min"] = v_min
    path = os.path.join(tmp, f"model-{v_min:g}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump({"model": cfg["model"]}, f)
    return path


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--vida", default=os.path.join(TOP, "build/cli/vida"))
    p.add_argument("--config", default=os.path.join(TOP, "configs/paper.yaml"))
    p.add_argument("--records", help="folder the config's record files are relative to")
    p.add_argument("--doc", default=os.path.join(TOP, "docs/demands.md"))
    p.add_argument("--gap", type=float, default=0.064, help="m")
    p.add_argument("--cor", type=float, default=0.49)
    p.add_argument("--sa", type=float, default=2.0, help="Sa(T1), g")
    p.add_argument("--law", default="mass_impulse")
    p.add_argument("--newmark", action="store_true", help="add the Newmark rows")
    p.add_argument("--jobs", type=int, default=2, help="simulations at once")
    p.add_argument("--print", action="store_true", help="print the table, leave the doc")
    a = p.parse_args()

    records = ilt.records_of(a.config, a.records)
    rows = [("exact", v, None) for v in V_MINS]
    if a.newmark:
        rows.append(("newmark", 1e-4, 1e-5))
    start = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp, concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        models = {v: model_with(a.config, v, tmp) for v in V_MINS}
        tasks = {}
        for integrator, v_min, dt in rows:
            for cs in COUNT_SPEEDS:
                if cs < v_min:
                    continue
                extra = ["--count-speed", str(cs), "--integrator", integrator]
                if dt:
                    extra += ["--dt", str(dt)]
                for path, flags in records:
                    f = pool.submit(ilt.simulate, a.vida, models[v_min], path, flags, a.gap, a.cor,
                                    a.sa, a.law, extra)
                    tasks[f] = (integrator, v_min, dt, cs)
        results = {}
        done = 0
        for f in concurrent.futures.as_completed(tasks):
            results.setdefault(tasks[f], []).append(f.result())
            done += 1
            print(f"\r{done}/{len(tasks)} runs", end="", file=sys.stderr, flush=True)
        print(file=sys.stderr)
    elapsed = time.monotonic() - start

    head = ("| integrator | v_min (m/s) | " +
            " | ".join(f"n_imp, count_speed {cs:g}" for cs in COUNT_SPEEDS) + " | n_imp_all |")
    lines = [head, "|---" * (3 + len(COUNT_SPEEDS)) + "|"]
    for integrator, v_min, dt in rows:
        name = integrator if not dt else f"{integrator}, dt {dt:g} s"
        cells = [name, f"{v_min:g}"]
        all_counts = None
        for cs in COUNT_SPEEDS:
            runs = results.get((integrator, v_min, dt, cs))
            if not runs:
                cells.append("— (count_speed < v_min)")
                continue
            cells.append(f"{ilt.mean([r['n_imp'] for r in runs]):.1f}")
            all_counts = ilt.mean([r["n_imp_all"] for r in runs])
        cells.append(f"{all_counts:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    n_runs = sum(len(r) for r in results.values())
    note = (f"Paper model and its {len(records)} records (record means), gap {a.gap * 1000:g} mm, "
            f"COR {a.cor:g}, Sa(T1) = {a.sa:g} g, {a.law}, free decay to rest: {n_runs} runs in "
            f"{elapsed:.0f} s wall time with {a.jobs} at once. Made by `scripts/count-table.py"
            f"{' --newmark' if a.newmark else ''}`.")
    ilt.write_block(a.doc, BEGIN, END, note + "\n\n" + "\n".join(lines), a.print,
                    f"table rewritten ({n_runs} runs, {elapsed:.0f} s)")

if __name__ == "__main__":
    main()
