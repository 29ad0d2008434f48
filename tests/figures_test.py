"""python3 -m vida.figures (docs/python.md): the report's figures of a campaign database as files,
one a figure, sized for an A4 page; a database without some stage gives the figures it can and
says which it skipped and why; a file that is not a vida database, or one of a newer schema, is a
clear error (exit 2). Synthesised records only: no shared data needed.

Run by ctest (figures) with PYTHONPATH=build/python, VIDA_EXE and VIDA_SOURCE_DIR set."""
import os
import pathlib
import sqlite3
import subprocess
import sys

import pytest

import vida

SRC = pathlib.Path(os.environ["VIDA_SOURCE_DIR"])
MODEL = (SRC / "configs" / "demo.yaml").read_text()
MODEL = MODEL[MODEL.index("model:"):MODEL.index("records:")]


def figures(*args):
    return subprocess.run([sys.executable, "-m", "vida.figures", *map(str, args)], capture_output=True,
                          text=True, timeout=600)


def campaign(d, name, stages):
    cfg = d / f"{name}.yaml"
    cfg.write_text(f"campaign: {{name: {name}}}\n" + MODEL +
                   "records:\n  synthetic: {count: 5, seed: 2, duration: 6, dt: 0.01}\n"
                   "design:\n  type: ccd\n  variant: face_centered\n  center_points: 1\n"
                   "  factors: {gap: [0.04, 0.08], cor: [0.01, 0.99], sa: [0.6, 3.4]}\n" + stages)
    return vida.run(cfg, db=d / f"{name}.db", workers=2).path


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    return campaign(tmp_path_factory.mktemp("full"), "full",
                    "stages:\n  surrogate: {starts: 2}\n  pareto: {grid: 11, sa_levels: [0.6, 2.0]}\n"
                    "  ida: {pick: 2, sa: {from: 0.5, to: 3.0, count: 4}}\n"
                    "  fragility: {edp: n_imp, window: 1, levels: 4, method: moments, bootstrap: 0}\n")


def test_every_figure_of_a_full_campaign_one_file_each_a4_sized(full, tmp_path):
    out = tmp_path / "figs"
    p = figures("--db", full, "-o", out, "--format", "pdf,svg")
    assert p.returncode == 0, p.stderr
    names = sorted(f.name for f in out.iterdir())
    stems = {n.rsplit(".", 1)[0] for n in names}
    # Both formats of each figure, and every figure group the campaign has data for.
    assert all(f"{s}.pdf" in names and f"{s}.svg" in names for s in stems), names
    for want in ("design-points", "pareto-fronts", "ida-design-0", "ida-design-1", "spectra", "dispersion-rigid", "frf",
                 "history-design-0-0", "history-design-1-0"):
        assert want in stems, (want, sorted(stems))
    assert any(s.startswith("surface-o1-") for s in stems) and any(s.startswith("fragility-designs-") for s in stems)
    # Only the bifurcation is skipped, with its reason.
    assert "skipped bifurcation diagram: no bifurcation runs in this database" in p.stderr, p.stderr
    assert p.stderr.count("skipped") == 1, p.stderr
    # A4-sized: 180 mm x 120 mm (the PDF's MediaBox in points).
    box = (out / "spectra.pdf").read_bytes().split(b"/MediaBox")[1].split(b"]")[0]
    w, h = [float(v) for v in box.strip(b" [").split()[2:4]]
    assert abs(w - 180 / 25.4 * 72) < 1 and abs(h - 120 / 25.4 * 72) < 1, (w, h)


def test_a_campaign_without_the_later_stages_gives_what_it_can(tmp_path):
    db = campaign(tmp_path, "bare", "")
    out = tmp_path / "figs"
    p = figures("--db", db, "-o", out, "--format", "png")
    assert p.returncode == 0, p.stderr
    stems = {f.name.rsplit(".", 1)[0] for f in out.iterdir()}
    assert {"design-points", "spectra"} <= stems and not any(s.startswith(("ida", "pareto", "fragility")) for s in stems)
    for what, why in [("Pareto fronts", "the pareto stage has not run"), ("IDA curves", "the ida stage has not run"),
                      ("fragility", "the fragility stage has not run")]:
        assert f"skipped {what}: " in p.stderr and why in p.stderr, (what, p.stderr)


def test_not_a_vida_database_or_a_newer_schema_is_exit_2(full, tmp_path):
    other = tmp_path / "other.db"
    with sqlite3.connect(other) as c:
        c.execute("CREATE TABLE t (x)")
    p = figures("--db", other, "-o", tmp_path / "o1")
    assert p.returncode == 2 and "vida.figures: error: " in p.stderr, (p.returncode, p.stderr)
    newer = tmp_path / "newer.db"
    newer.write_bytes(pathlib.Path(full).read_bytes())
    with sqlite3.connect(newer) as c:
        c.execute("UPDATE meta SET value = '999' WHERE key = 'schema_version'")
    p = figures("--db", newer, "-o", tmp_path / "o2")
    assert p.returncode == 2 and "newer than this vida understands" in p.stderr, (p.returncode, p.stderr)
    p = figures("--db", tmp_path / "missing.db", "-o", tmp_path / "o3")
    assert p.returncode == 2 and "missing.db: no such file" in p.stderr, p.stderr


def test_time_histories_are_the_stored_runs_run_again_and_their_energy_balances(full):
    """The report's time histories (report/time_history.h): per IDA design the record nearest the
    records' median EDP at the middle level and the run with the most impacts, simulated again:
    the same n_imp as stored, the displacement within the rigid stops, the impacts at the stops,
    and the input energy equal to what was damped, dissipated by impacts and is still held."""
    from vida.figures import report_data

    data = report_data(full)
    runs = data["histories"]["runs"]
    curves = data["ida"]["curves"]
    assert {r["design"] for r in runs} == {c["design"] for c in curves}, runs
    for design in {c["design"] for c in curves}:
        cs = [c for c in curves if c["design"] == design]
        mine = [r for r in runs if r["design"] == design]
        levels = sorted({sa for c in cs for sa in c["sa"]})
        mid = levels[(len(levels) - 1) // 2]
        at = sorted(c["n_imp"][c["sa"].index(mid)] for c in cs if mid in c["sa"])
        median = at[len(at) // 2] if len(at) % 2 else 0.5 * (at[len(at) // 2 - 1] + at[len(at) // 2])
        first = mine[0]
        assert first["sa"] == mid and "median" in first["why"], first["why"]
        assert abs(first["n_imp_stored"] - median) == min(abs(v - median) for v in at)
        most = max(v for c in cs for v in c["n_imp"])
        assert any(r["n_imp_stored"] == most and "most impacts" in r["why"] for r in mine), (most, [r["why"] for r in mine])
    for r in runs:
        h = r["history"]
        assert r["n_imp"] == r["n_imp_stored"] == r["impacts_counted"], r
        assert len(r["impacts"]["t"]) == r["n_imp"] and all(s in (-1, 1) for s in r["impacts"]["side"])
        assert 0 < len(h["t"]) <= 2000 and h["t"] == sorted(h["t"]) and h["t"][-1] >= r["duration"]
        gap = r["bumper_gap"]
        assert max(abs(v) for v in h["disp"]) <= gap * (1 + 1e-9), (max(abs(v) for v in h["disp"]), gap)
        scale = r["e_in_end"]
        for ein, edam, eimp, emech in zip(h["e_in"], h["e_dam"], h["e_imp"], h["e_mech"]):
            assert abs(ein - edam - eimp - emech) <= 1e-9 * scale, (ein, edam, eimp, emech)
        assert r["label"] and r["record"] and r["scale_factor"] > 0
