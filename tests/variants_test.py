"""A variants campaign end to end (docs/variants.md): `vida run` of a config with `variants:` on
records vida synthesises, its variants' databases, the parent's tables (variants, results_view
with a variant column, decision_robustness) checked against the variants' own databases, a second
run that computes nothing again, the commands that refuse a variants config or database, and the
DataFrames of vida.open.

Run by ctest (variants) with PYTHONPATH=build/python, VIDA_EXE and VIDA_SOURCE_DIR set;
deterministic (synthetic records, fixed seeds)."""
import json
import math
import os
import pathlib
import re
import sqlite3
import subprocess

import pytest

import vida

SRC = pathlib.Path(os.environ["VIDA_SOURCE_DIR"])
EXE = os.environ["VIDA_EXE"]

# The demo with 3 records, 6 IDA levels, a lower coverage bar (so that its variants choose), and
# three variants: the base, another impact law, and another count that shares the base's runs.
VARIANTS = """
variants:
  - {name: base}
  - name: nodal
    integrator: {impact_law: nodal_velocity}
  - name: steps
    stages: {surrogate: {o2: n_contact_steps}, fragility: {edp: n_contact_steps, thresholds: {from: 20, to: 2000, count: 12}}}
"""


def config_text():
    text = (SRC / "configs" / "demo.yaml").read_text()
    for old, new in (("count: 4", "count: 3"), ("campaign: {name: demo}", "campaign: {name: vt}"),
                     ("sa: {from: 0.25, to: 4.0, count: 12}", "sa: {from: 0.5, to: 4.0, count: 6}"),
                     ("    method: moments", "    method: moments\n    min_coverage: 0.05")):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    return text + VARIANTS


def run(*args, cwd):
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=600, cwd=cwd)


def rows(db, sql):
    with sqlite3.connect(db) as c:
        return c.execute(sql).fetchall()


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("variants")
    (d / "vt.yaml").write_text(config_text())
    r = run("run", "vt.yaml", "--workers", "2", cwd=d)
    assert r.returncode == 0, r.stderr
    return d, r


def test_each_variant_is_a_campaign_database_and_the_parent_copies_them(campaign):
    d, r = campaign
    parent = str(d / "vt.db")
    names = [n for (n,) in rows(parent, "SELECT name FROM variants ORDER BY position")]
    assert names == ["base", "nodal", "steps"]
    assert rows(parent, "SELECT DISTINCT state FROM variants") == [("done",)]
    # steps has the base's model and integrator: it started from the base's results.
    assert rows(parent, "SELECT results_from FROM variants WHERE name = 'steps'") == [("base",)]
    assert "variant 'steps' starts from the results of 'base'" in r.stderr
    ids = dict(rows(parent, "SELECT name, identity FROM variants"))
    assert ids["steps"] == ids["base"] != ids["nodal"]
    for name in names:
        db = d / "vt.variants" / f"{name}.db"
        assert db.exists(), db
        own = rows(str(db), "SELECT job_id, n_imp, e_imp FROM results_view ORDER BY job_id")
        copy = rows(parent, f"SELECT job_id, n_imp, e_imp FROM results_view WHERE variant = '{name}' ORDER BY job_id")
        assert own == copy and len(own) > 60, (name, len(own), len(copy))
        assert rows(parent, f"SELECT count(*) FROM variant_design_choice WHERE variant = '{name}'") == \
            rows(str(db), "SELECT count(*) FROM design_choice")
    # Another impact law: other results for the same job content, under other job ids.
    base_ids = {i for (i,) in rows(str(d / "vt.variants" / "base.db"), "SELECT job_id FROM results_view")}
    nodal_ids = {i for (i,) in rows(str(d / "vt.variants" / "nodal.db"), "SELECT job_id FROM results_view")}
    assert not base_ids & nodal_ids


def test_every_choice_is_scored_under_every_variant_and_the_robust_one_named(campaign):
    d, r = campaign
    parent = str(d / "vt.db")
    choices = rows(parent, "SELECT name, chosen_gap, chosen_cor FROM variants WHERE chosen_gap IS NOT NULL ORDER BY position")
    assert len(choices) >= 2, rows(parent, "SELECT name, decision, reason FROM variants")
    chosen = {(g, c) for _, g, c in choices}
    table = rows(parent, "SELECT gap, cor, variant, score, rank, regret, worst_regret, robust, chosen_by, compares "
                         "FROM decision_robustness")
    candidates = {(g, c) for g, c, *_ in table}
    assert chosen <= candidates
    assert len(table) == 3 * len(candidates)
    # Each candidate is a variant's choice, or ranks first under one, or every variant ran it.
    ran = [set(rows(str(d / "vt.variants" / f"{v}.db"), "SELECT gap, cor FROM design_choice"))
           for v in ("base", "nodal", "steps")]
    for g, c in candidates:
        firsts = [r for r in table if (r[0], r[1]) == (g, c) and r[4] == 1]
        assert (g, c) in chosen or firsts or all((g, c) in r for r in ran), (g, c)
    for gap, cor, variant, score, rank, regret, worst, robust, chosen_by, compares in table:
        db = str(d / "vt.variants" / f"{variant}.db")
        # Its score is the variant's own volume of the design (the design was run there)...
        vols = rows(db, "SELECT gap, cor, volume FROM design_choice WHERE volume IS NOT NULL AND coverage >= 0.05")
        mine = [v for g, c, v in vols if g == gap and c == cor]
        assert mine == [score], (gap, cor, variant, vols)
        best = min(v for _, _, v in vols)
        # ...its regret the share above the best the variant allows, its rank among them.
        assert math.isclose(regret, (score - best) / best, rel_tol=1e-12)
        assert rank == 1 + sum(v < score for _, _, v in vols)
        # A variant compares when it scores every candidate; the worst case is over those.
        assert compares == all(r[3] is not None for r in table if r[2] == variant)
        worst_here = [x for g, c, v, _, _, x, *_ in table if (g, c) == (gap, cor) and
                      all(r[3] is not None for r in table if r[2] == v)]
        assert worst == (max(worst_here) if worst_here else None)
        by = [n for n, g, c in choices if (g, c) == (gap, cor)]
        assert chosen_by == (", ".join(by) if by else None)
    robust = {(g, c) for g, c, _, _, _, _, _, b, _, _ in table if b}
    assert len(robust) == 1
    least = min(w for *_, w, _, _, _ in table if w is not None)
    assert [w for *_, w, b, _, _ in table if b][0] == least
    g, c = robust.pop()
    assert f"robust choice: gap {g:.4g} m, COR {c:.4g}" in r.stdout, r.stdout


def test_a_second_run_computes_nothing_again(campaign):
    d, _ = campaign
    parent = str(d / "vt.db")
    before = rows(parent, "SELECT * FROM decision_robustness ORDER BY gap, cor, variant")
    jobs = rows(parent, "SELECT name, jobs, done FROM variants ORDER BY position")
    r = run("run", "vt.yaml", "--workers", "2", cwd=d)
    assert r.returncode == 0, r.stderr
    campaigns = [line for line in r.stderr.splitlines() if "jobs (" in line and " new)" in line]
    assert len(campaigns) >= 3, r.stderr
    assert all("(0 new)" in line for line in campaigns), campaigns
    assert not re.search(r"\b[1-9][0-9]* new job", r.stderr), r.stderr
    assert rows(parent, "SELECT * FROM decision_robustness ORDER BY gap, cor, variant") == before
    assert rows(parent, "SELECT name, jobs, done FROM variants ORDER BY position") == jobs


def test_status_export_and_the_commands_that_serve_one_campaign(campaign):
    d, _ = campaign
    s = run("status", "--db", "vt.db", cwd=d)
    assert s.returncode == 0, s.stderr
    assert "a variants campaign of 3 variants" in s.stdout and "robust choice: gap" in s.stdout, s.stdout
    j = json.loads(run("status", "--db", "vt.db", "--json", cwd=d).stdout)
    assert [v["name"] for v in j["variants"]] == ["base", "nodal", "steps"]
    e = run("export", "--db", "vt.db", "--what", "robustness", "--format", "json", cwd=d)
    assert e.returncode == 0, e.stderr
    assert {"gap_m", "cor", "variant", "regret", "worst_regret", "robust"} <= set(json.loads(e.stdout)[0])
    bad = run("export", "--db", "vt.db", "--what", "ida", cwd=d)
    assert bad.returncode == 2 and "is the database of a variants campaign" in bad.stderr, bad.stderr
    # A campaign command on the parent, and a variants config where one campaign is served.
    r = run("run", str(SRC / "configs" / "demo.yaml"), "--db", "vt.db", cwd=d)
    assert r.returncode == 2 and "is the database of a variants campaign" in r.stderr, r.stderr
    r = run("scheduler", "vt.yaml", "--db", "other.db", cwd=d)
    assert r.returncode == 2 and "variants: a campaign of 3 variants runs with `vida run" in r.stderr, r.stderr
    # A campaign database given as a variants campaign's parent: refused, nothing written.
    camp = str(d / "vt.variants" / "base.db")
    before = rows(camp, "SELECT count(*) FROM results")
    r = run("run", "vt.yaml", "--db", camp, cwd=d)
    assert r.returncode == 2 and "is a campaign database, not the database of a variants campaign" in r.stderr, r.stderr
    assert rows(camp, "SELECT count(*) FROM results") == before
    c = run("check", "vt.yaml", cwd=d)
    assert c.returncode == 0 and "variant 'nodal' ({integrator: {impact_law: nodal_velocity}}) is valid" in c.stdout


def test_the_dataframes_carry_the_variant(campaign):
    d, _ = campaign
    v = vida.open(d / "vt.db")
    assert isinstance(v, vida.Variants)
    df = v.results()
    assert list(df.columns[:1]) == ["variant"]
    assert set(df["variant"]) == {"base", "nodal", "steps"}
    assert len(v.results(variant="nodal")) == len(vida.open(d / "vt.variants" / "nodal.db").results())
    rob = v.robustness()
    assert rob["robust"].sum() == 3  # one design, a row under each variant
    assert set(v.variants()["name"]) == {"base", "nodal", "steps"}
    assert len(v.variant("steps").ida_curves()) > 0
    with pytest.raises(KeyError):
        v.variant("nope")


def test_the_report_states_the_robust_choice_and_draws_the_regrets(campaign):
    d, _ = campaign
    r = run("report", "--db", "vt.db", "-o", "vt.html", cwd=d)
    assert r.returncode == 0 and "3 variants" in r.stdout, r.stderr
    j = run("report", "--db", "vt.db", "--json", "-o", "vt.json", cwd=d)
    assert j.returncode == 0, j.stderr
    data = json.loads((d / "vt.json").read_text())
    assert data["kind"] == "variants" and [v["name"] for v in data["variants"]] == ["base", "nodal", "steps"]
    assert sum(c["robust"] for c in data["candidates"]) == 1
    if not (os.path.exists("/usr/bin/chromium") and os.path.exists("/usr/bin/node")):
        pytest.skip("chromium or node is absent: the report's page is not checked in a browser")
    shot = pathlib.Path(os.environ.get("VIDA_BUILD_DIR", str(d))) / "variants-report.png"
    b = subprocess.run(["/usr/bin/node", str(SRC / "tests" / "variants_report_test.mjs"), str(d / "vt.html"), "3",
                        "--shot", str(shot)], capture_output=True, text=True, timeout=120)
    assert b.returncode == 0, b.stdout + b.stderr
