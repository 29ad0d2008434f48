#!/usr/bin/python3
"""A bifurcation campaign through `vida run` on this machine's cores (target: minutes
at most on 2 cores): configs/bifurcation.yaml with 200 frequencies, each run 100 forcing
periods of transient and 100 sampled (200 periods in all), stroboscopic samples into SQLite.
Prints the wall time, the ratio to the target's 120 s, the jobs per second and what the
diagram holds; then the largest Lyapunov exponent of the chaotic and the periodic example.

Usage: bench_bifurcation.py VIDA_BINARY SOURCE_DIR
"""
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
import time

vida, src = sys.argv[1], sys.argv[2]
tmp = tempfile.mkdtemp(prefix="vida-bench-bif-")
cfg = os.path.join(src, "configs", "bifurcation.yaml")
db = os.path.join(tmp, "bifurcation.db")
t0 = time.time()
subprocess.run([vida, "run", cfg, "--db", db], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
wall = time.time() - t0
con = sqlite3.connect(db)
points, samples = con.execute("SELECT count(DISTINCT point), count(*) FROM bifurcation").fetchone()
periodic = con.execute("SELECT count(*) FROM harmonic_results WHERE orbit_period > 0").fetchone()[0]
cpu = con.execute("SELECT sum(cpu_s) FROM results").fetchone()[0]
print(f"bench_bifurcation: {points} frequencies x 200 forcing periods through vida run on {os.cpu_count()} cores")
print(f"  wall {wall:.2f} s   target < 120 s -> {'met' if wall < 120 else 'NOT MET'}   (ratio to target {wall / 120:.3f})")
print(f"  {points / wall:.1f} jobs/s, worker CPU {cpu:.2f} s in all, {samples} stroboscopic samples, "
      f"{periodic} periodic points")
for f, label in ((4.0, "chaotic"), (4.05, "periodic")):
    t = time.time()
    out = subprocess.run([vida, "lyapunov", cfg, "--gap", "0.02", "--cor", "0.6", "--amplitude", "1",
                          "--frequency", str(f), "--json"], check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    print(f"  lyapunov {label} ({f} Hz, 1200 periods, both methods): {time.time() - t:.2f} s, "
          f"variational {d['lle_variational']:+.4f} 1/s, twin {d['lle_twin']:+.4f} 1/s, {d['n_imp']} impacts")
