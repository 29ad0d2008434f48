#!/usr/bin/python3
"""The intensity measures of a campaign end to end (docs/intensity.md): a campaign in Sa_avg
runs through IDA and fragility with its IDA x values at the levels; PGA and PGV campaigns scale
each record to its level, checked against the stored samples; the report names the measure; a
changed measure on a database is refused; bad keys exit 2 naming the key. Loopback only (the
embedded run).

Usage: intensity_test.py VIDA_BINARY SOURCE_DIR
"""
import array
import os
import shutil
import subprocess
import sys
import tempfile

import harness
from harness import rows, write

VIDA, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="vida-intensity-test-")
harness.setup(VIDA, SRC, TMP)
G = 9.80665
IDA_LEVELS = [0.5, 1.0, 1.5, 2.0]


def vida(*args, timeout=300):
    return subprocess.run([VIDA, *args], capture_output=True, text=True, timeout=timeout)


def config(name, intensity, levels="[0.6, 1.4]", stages=""):
    return write(name + ".yaml", f"""campaign: {{name: {name}}}
model:{harness.MODEL}records:
  synthetic: {{count: 3, seed: 5, duration: 8, dt: 0.005}}
intensity: {intensity}
design:
  type: grid
  factors: {{gap: [0.04, 0.06], cor: [0.5], sa: {levels}}}
execution: {{heartbeat_s: 0.2, liveness: 10, max_attempts: 3}}
{stages}""")


def samples(dbf, record_hash):
    blob = rows(dbf, f"SELECT samples, dt_s FROM records WHERE hash = '{record_hash}'")[0]
    a = array.array("d")
    a.frombytes(blob[0])
    return list(a), blob[1]


def test_sa_avg_campaign_runs_ida_and_fragility_at_its_levels():
    dbf = os.path.join(TMP, "avg.db")
    cfg = config("avg", "{measure: sa_avg}", stages=f"""stages:
  ida: {{designs: [[0.05, 0.5]], sa: {IDA_LEVELS}}}
  fragility: {{edp: n_imp, window: 1, thresholds: [45, 150], method: mle, bootstrap: 0}}
""")
    r = vida("run", cfg, "--db", dbf, "--workers", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    (measure, unit, periods, t1), = rows(dbf, "SELECT im_measure, im_unit, im_periods_json, t1_s FROM campaign")
    assert (measure, unit) == ("sa_avg", "g"), (measure, unit)
    periods = [float(x) for x in periods.strip("[]").split(",")]
    assert len(periods) == 10 and abs(periods[0] / (0.2 * t1) - 1) < 1e-12 and abs(periods[-1] / (3 * t1) - 1) < 1e-12, periods
    curve = rows(dbf, "SELECT record, sa, im, im_unit FROM ida_curves ORDER BY record, sa")
    assert len(curve) == 3 * len(IDA_LEVELS), curve
    for record in {c[0] for c in curve}:
        xs = [c[1] for c in curve if c[0] == record]
        assert xs == IDA_LEVELS, (record, xs)
    for _, sa, im, im_unit in curve:
        assert abs(im / sa - 1) < 1e-12 and im_unit == "g", (sa, im, im_unit)
    # Each job's IM is its scale factor times its record's (stored separately): the level.
    bad = rows(dbf, "SELECT j.id FROM jobs j JOIN records r ON r.hash = j.record_hash"
                    " WHERE abs(j.scale_factor * r.im / j.sa_g - 1) > 1e-12 OR abs(j.im / j.sa_g - 1) > 1e-12")
    assert not bad, bad
    # The fragility's IM axis is the measure's: its surface is sampled over the IDA's levels.
    surface = rows(dbf, "SELECT min(sa), max(sa) FROM fragility_surface")
    assert surface[0][0] is not None and surface[0][0] >= IDA_LEVELS[0] - 1e-12 and surface[0][1] <= IDA_LEVELS[-1] + 1e-12, surface
    # Each fitted median lies among the records' capacities: the first level (Sa_avg, g) at which
    # each record's n_imp reaches the threshold.
    fits = rows(dbf, "SELECT threshold, median_sa, beta FROM fragility ORDER BY threshold")
    assert len(fits) == 2 and all(f[1] is not None and f[2] > 0 for f in fits), fits
    for threshold, median, _ in fits:
        capacities = [min(sa for rec, sa, n in rows(dbf, "SELECT record, sa, n_imp FROM ida_curves")
                          if rec == record and n >= threshold) for record in {c[0] for c in curve}]
        assert min(capacities) < median < max(capacities), (threshold, median, capacities)
    html = os.path.join(TMP, "avg.html")
    r = vida("report", "--db", dbf, "-o", html)
    assert r.returncode == 0, r.stderr
    page = open(html).read()
    assert '"label":"Sa_avg(' in page and '"unit":"g"' in page, "the report's data names no Sa_avg"
    # The same database with another measure: refused, naming it, exit 2.
    r = vida("run", config("avg", "{measure: pga}"), "--db", dbf, "--workers", "1")
    assert r.returncode == 2 and "intensity.measure: sa_avg in avg.db, pga in avg.yaml" in r.stderr, r.stderr


def test_pga_and_pgv_campaigns_scale_each_record_to_its_level():
    for measure, unit in [("pga", "g"), ("pgv", "m/s")]:
        dbf = os.path.join(TMP, measure + ".db")
        levels = [0.3, 0.8] if measure == "pga" else [0.25, 0.6]
        r = vida("run", config(measure, "{measure: %s}" % measure, levels=str(levels)), "--db", dbf, "--workers", "2")
        assert r.returncode == 0, r.stdout + r.stderr
        got = rows(dbf, "SELECT record_hash, sa, scale_factor, im, im_unit FROM results_view")
        assert len(got) == 2 * 2 * 3, got
        for record_hash, level, scale, im, im_unit in got:
            assert im_unit == unit and abs(im / level - 1) < 1e-12, (measure, level, im, im_unit)
            a, dt = samples(dbf, record_hash)
            if measure == "pga":
                peak = max(abs(x) for x in a) * scale / G
                assert abs(peak / level - 1) < 1e-12, (level, peak)
            else:
                # Trapezoidal velocity at the samples: below the exact peak by at most what the
                # acceleration can add inside one step (|a| dt / 2 at most; measured: 1e-4 of the level at most).
                v = peak = 0.0
                for k in range(len(a) - 1):
                    v += 0.5 * dt * (a[k] + a[k + 1])
                    peak = max(peak, abs(v))
                peak *= scale
                bound = max(abs(x) for x in a) * scale * dt / 2
                assert level - bound <= peak <= level + 1e-12, (level, peak, bound)
    html = os.path.join(TMP, "pgv.html")
    assert vida("report", "--db", os.path.join(TMP, "pgv.db"), "-o", html).returncode == 0
    assert '"im":{"label":"PGV","measure":"pgv","periods_s":[],"unit":"m/s"}' in open(html).read()


def test_bad_intensity_keys_exit_2_naming_the_key():
    for intensity, message in [("{measure: sa_avgg}", "intensity.measure: must be sa_t1, sa, sa_avg, pga or pgv"),
                               ("{measure: pgv, period: 1.0}", "intensity.period: is not used by measure pgv"),
                               ("{measure: sa_avg, periods: {count: 0}}", "intensity.periods.count: must be in 2..100"),
                               ("{measure: sa_avg, periods: {from: 0.3, to: 0.1}}", "intensity.periods.to: must be greater")]:
        cfg = config("bad", intensity)
        r = vida("check", cfg)
        assert r.returncode == 2 and message in r.stderr and "bad.yaml:" in r.stderr, (intensity, r.returncode, r.stderr)
    r = vida("check", config("good", "{measure: pgv}", levels="[0.2, 0.5]"))
    assert r.returncode == 0 and "levels in PGV, m/s" in r.stdout, r.stdout + r.stderr


if __name__ == "__main__":
    failed = 0
    for name, fn in list(globals().items()):
        if name.startswith("test_") and callable(fn):
            try:
                fn()
                print("ok  ", name)
            except Exception:
                import traceback
                traceback.print_exc()
                print("FAIL", name)
                failed += 1
    if not failed:
        shutil.rmtree(TMP)
    sys.exit(1 if failed else 0)
