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
    for want in ("design-points", "pareto-fronts", "ida-design-0", "ida-design-1", "spectra", "dispersion-rigid", "frf"):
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
