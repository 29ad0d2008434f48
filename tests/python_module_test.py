"""The Python module vida (docs/python.md): every function against the
vida command it shares its code with, the DataFrames against `vida export`, the record
metadata, and missing values as NaN / empty / null, never 0.

Run by ctest (python_module) with PYTHONPATH=build/python, VIDA_EXE, VIDA_SOURCE_DIR and
VIDA_SHARED_DIR set; deterministic (records from ../shared/records or written here)."""
import csv
import io
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pandas as pd
import pytest

import shared_data
import vida

SRC = pathlib.Path(os.environ["VIDA_SOURCE_DIR"])
SHARED = pathlib.Path(shared_data.shared_dir(str(SRC))) / "records"
EXE = os.environ["VIDA_EXE"]
MODEL = str(SRC / "configs" / "demo.yaml")
RINALDI = str(SHARED / "Northridge_1994" / "Rinaldi228.AT2")
G = 9.80665


@pytest.fixture(scope="session")
def shared_records():
    """../shared/records: the tests that read it skip without it, and fail in CI
    (tests/shared_data.py)."""
    shared_data.pytest_require(str(SHARED / "index.json"), "the tests of its records are not run")
    return SHARED


needs_shared = pytest.mark.usefixtures("shared_records")


def cli(*args):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=600)


def cli_error(*args):
    """The message `vida` prints (exit code 2): its error line without "vida: error: ", or the
    first line of a usage error (CLI11 prints "--gap: must be ..." alone)."""
    p = cli(*args)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("vida: error: "):
            return "\n".join([line[len("vida: error: "):]] + lines[i + 1:])
    return lines[0]


def index_entry(relative):
    for e in json.loads((SHARED / "index.json").read_text()):
        if e["file"] == relative:
            return e
    raise KeyError(relative)


# ---- records ----

def test_read_record_gives_dt_and_si_samples(tmp_path):
    f = tmp_path / "x.AT2"
    f.write_text("PEER NGA STRONG MOTION DATABASE RECORD\nEv, 1/2/2000, St, 90\n"
                 "ACCELERATION TIME SERIES IN UNITS OF G\nNPTS=    5, DT=   .0200 SEC\n"
                 "0.1 -0.2 0.3\n0.0 0.05\n")
    dt, a = vida.read_record(f)
    assert dt == 0.02
    assert isinstance(a, np.ndarray) and a.dtype == np.float64
    np.testing.assert_array_equal(a, np.array([0.1, -0.2, 0.3, 0.0, 0.05]) * G)
    t = tmp_path / "x.txt"
    t.write_text("1.0\n-2.0\n4.0\n")
    dt, a = vida.read_record(t, format="text", units="cm/s2", dt=0.01)
    assert dt == 0.01
    np.testing.assert_array_equal(a, np.array([1.0, -2.0, 4.0]) * 0.01)


@needs_shared
def test_read_record_of_a_shared_record_agrees_with_its_index():
    e = index_entry("Northridge_1994/Rinaldi228.AT2")
    dt, a = vida.read_record(RINALDI)
    assert dt == e["dt"] and len(a) == e["npts"]
    assert abs(np.abs(a).max() / G - e["pga_g"]) < 1e-3  # the index rounds to 4 digits


@needs_shared
def test_read_record_errors_are_the_commands(tmp_path):
    with pytest.raises(ValueError, match=r"^--format: unknown record format 'xyz'"):
        vida.read_record(RINALDI, format="xyz")
    missing = tmp_path / "none.AT2"
    with pytest.raises(ValueError, match="none.AT2"):
        vida.read_record(missing)


@needs_shared
def test_record_metadata_from_header_and_index():
    m = vida.record_metadata(RINALDI)
    assert m["event"] == "Northridge" and m["station"] == "Rinaldi Receiving Sta"
    assert m["magnitude"] == 6.69 and m["event_year"] == 1994
    assert m["event_date"] == "1994-01-17"  # header line 2, as yyyy-mm-dd
    assert m["metadata_source"] == "AT2 header + index.json"


# ---- model and simulation: the command's JSON, built by the same code ----

def test_model_info_is_what_the_command_prints():
    p = cli("model", "info", MODEL, "--json")
    assert p.returncode == 0, p.stderr
    assert vida.model_info(MODEL) == json.loads(p.stdout)


def test_model_info_error_is_the_commands(tmp_path):
    bad = tmp_path / "nope.yaml"
    with pytest.raises(ValueError) as e:
        vida.model_info(bad)
    assert str(e.value) == cli_error("model", "info", bad, "--json")


def without_timing(d):
    return {k: v for k, v in d.items() if k != "cpu_seconds"}


@needs_shared
def test_simulate_is_what_the_command_prints():
    args = dict(gap=0.05, cor=0.5, sa=1.0)
    r = vida.simulate(MODEL, RINALDI, **args)
    p = cli("simulate", "--model", MODEL, "--record", RINALDI, "--gap", 0.05, "--cor", 0.5,
            "--sa", 1.0)
    assert p.returncode == 0, p.stderr
    assert without_timing(r) == without_timing(json.loads(p.stdout))
    assert r["n_imp"] > 0  # the case impacts: the comparison is not vacuous
    n = vida.simulate(MODEL, RINALDI, integrator="newmark", newmark_dt=1e-4, count_speed=0.01,
                      **args)
    p = cli("simulate", "--model", MODEL, "--record", RINALDI, "--gap", 0.05, "--cor", 0.5,
            "--sa", 1.0, "--integrator", "newmark", "--dt", 1e-4, "--count-speed", 0.01)
    assert without_timing(n) == without_timing(json.loads(p.stdout))
    assert n["dt"] == 1e-4 and n["bumpers"][0]["count_speed"] == 0.01


@needs_shared
def test_simulate_an_array_equals_the_file_it_came_from():
    dt, a = vida.read_record(RINALDI)
    f = vida.simulate(MODEL, RINALDI, gap=0.05, cor=0.5, sa=1.0)
    s = vida.simulate(MODEL, accel=a, dt=dt, gap=0.05, cor=0.5, sa=1.0)
    assert s["record"] == "array"
    for k in f:
        if k not in ("record", "cpu_seconds"):
            assert s[k] == f[k], k
    # A list works as an array; a plain scale factor instead of Sa.
    s2 = vida.simulate(MODEL, accel=list(a), dt=dt, gap=0.05, cor=0.5, scale=f["scale_factor"])
    assert s2["n_imp"] == f["n_imp"] and s2["e_imp"] == pytest.approx(f["e_imp"], rel=1e-12)


@needs_shared
@pytest.mark.parametrize("python_args,cli_args", [
    (dict(gap=20, cor=0.5), ["--gap", 20, "--cor", 0.5]),
    (dict(gap=0.05, cor=1.5), ["--gap", 0.05, "--cor", 1.5]),
    (dict(gap=0.05, cor=0.5, sa=50), ["--gap", 0.05, "--cor", 0.5, "--sa", 50]),
    (dict(gap=0.05, cor=0.5, integrator="rk4"), ["--gap", 0.05, "--cor", 0.5, "--integrator", "rk4"]),
    (dict(gap=0.05, cor=0.5, impact_law="bogus"), ["--gap", 0.05, "--cor", 0.5, "--impact-law", "bogus"]),
])
def test_simulate_bad_input_raises_the_commands_message(python_args, cli_args):
    with pytest.raises(ValueError) as e:
        vida.simulate(MODEL, RINALDI, **python_args)
    expected = cli_error("simulate", "--model", MODEL, "--record", RINALDI, *cli_args)
    assert str(e.value) == expected
    assert str(e.value).startswith("--")


def test_simulate_needs_exactly_one_excitation():
    with pytest.raises(ValueError, match="exactly one of record= and accel="):
        vida.simulate(MODEL, gap=0.05, cor=0.5)
    with pytest.raises(ValueError, match="accel= needs dt="):
        vida.simulate(MODEL, accel=[0.0, 1.0], gap=0.05, cor=0.5)
    with pytest.raises(ValueError, match="not finite"):
        vida.simulate(MODEL, accel=[0.0, float("nan")], dt=0.01, gap=0.05, cor=0.5)


# ---- a campaign: run, DataFrames, metadata, exports ----

@pytest.fixture(scope="module")
def campaign(tmp_path_factory, shared_records):
    d = tmp_path_factory.mktemp("campaign")
    model = MODEL_YAML = pathlib.Path(MODEL).read_text()
    model = MODEL_YAML[MODEL_YAML.index("model:"):MODEL_YAML.index("records:")]
    (d / "mini.yaml").write_text(
        "campaign: {name: mini}\n" + model +
        f"records:\n  root: {SHARED}\n  files:\n"
        "    - Northridge_1994/Rinaldi228.AT2\n"
        "    - Landers_1992/RSN884_LANDERS_PSA000.AT2\n"
        "    - Imperial_Valley_1940/elCentro.AT2\n"
        "  synthetic: {count: 1, seed: 1, duration: 10, dt: 0.01}\n"
        "design:\n  type: ccd\n  variant: face_centered\n  center_points: 1\n"
        "  factors: {gap: [0.04, 0.08], cor: [0.01, 0.99], sa: [0.6, 3.4]}\n"
        "integrator: {type: exact}\n"
        "stages:\n  surrogate: {trend: quadratic, kernel: gaussian, starts: 2}\n"
        "  pareto: {grid: 11, sa_levels: [0.6, 2.0]}\n"
        "  ida: {pick: 2, sa: {from: 0.5, to: 3.0, count: 4}}\n"
        "  fragility: {edp: max_abs_disp, window: 1, thresholds: {from: 0.045, to: 0.08, count: 3},"
        " method: moments, bootstrap: 0}\n")
    c = vida.run(d / "mini.yaml", db=d / "mini.db", workers=2)
    return c


def test_run_returns_the_database_with_every_table(campaign):
    assert isinstance(campaign, vida.Campaign) and campaign.info["name"] == "mini"
    # What `vida run` printed: the campaign's size, each stage in order, the final count (the
    # progress lines between them carry rates and times, and are not compared).
    lines = campaign.run_log.splitlines()
    assert lines[0].startswith("vida scheduler: campaign 'mini': 60 jobs (60 new), T1 = "), lines[0]
    assert [l for l in lines if l.startswith("vida stages: ")] == [
        "vida stages: surrogate done", "vida stages: pareto done",
        "vida stages: ida round 1: 32 new job(s)", "vida stages: fragility done"], lines
    # The final count, then only the sanity warnings of the end of a run (stages.checks: this
    # campaign scales one record beyond max_scale), each naming its limit.
    final = "92 jobs: 92 done, 0 failed, 0 pending; 0 duplicate result(s) ignored"
    assert final in lines, lines[-3:]
    after = lines[lines.index(final) + 1:]
    assert all(l.startswith("vida scheduler: WARNING: ") and "stages.checks." in l for l in after), after
    res = campaign.results()
    ccd = campaign.results(stage="campaign")
    assert len(ccd) == 15 * 4  # face-centred CCD, 1 centre point, 4 records
    assert set(res["stage"]) == {"campaign", "ida"}
    ida = campaign.ida_curves()
    assert len(ida) == 2 * 4 * 4  # 2 designs x 4 records x 4 Sa levels
    assert sorted(set(ida["sa_g"])) == pytest.approx([0.5, 0.5 + 2.5 / 3, 0.5 + 5 / 3, 3.0])
    means = campaign.design_means(stage="campaign")
    assert len(means) == 15 and (means["records"] == 4).all()
    frag = campaign.fragility()
    assert len(frag) == 2 * 3 and "threshold_m" in frag.columns  # max_abs_disp: metres
    assert frag.attrs["units"]["threshold_m"] == "m"
    fronts = campaign.fronts()
    assert set(fronts["source"]) == {"surrogate"} and len(fronts) > 0
    assert fronts["records"].isna().all()  # the surrogate's fronts have no record count


def test_results_carry_the_record_metadata(campaign):
    res = campaign.results(stage="campaign")
    by = res.drop_duplicates("record").set_index("record")
    r = by.loc["Rinaldi228.AT2"]
    assert (r["event"], r["station"], r["component"]) == ("Northridge", "Rinaldi Receiving Sta", "228")
    assert (r["event_date"], r["event_year"], r["magnitude"]) == ("1994-01-17", 1994, 6.69)
    e = by.loc["elCentro.AT2"]  # a free-text header: all from index.json
    assert e["magnitude"] == 6.95 and e["component"] == "NS" and e["event_date"] is None
    s = by.loc[[n for n in by.index if n.startswith("synthetic")][0]]
    assert s["event"] is None and s["station"] is None and math.isnan(s["magnitude"])
    assert s["record_description"].startswith("synthetic, spectrum-compatible")
    # Missing in the column's own type: NaN for REAL, <NA> for INTEGER (pandas Int64), not 0.
    assert res["magnitude"].dtype == "float64" and res["event_year"].dtype == "Int64"
    assert pd.isna(s["event_year"]) and r["event_year"] == 1994
    assert res["n_imp"].dtype == "int64"  # a column without missing values keeps numpy's int
    ida = campaign.ida_curves()
    assert set(ida[ida["record"] == "Rinaldi228.AT2"]["magnitude"]) == {6.69}


def test_units_are_in_the_column_names(campaign):
    res = campaign.results()
    for col in ("gap_m", "sa_g", "e_imp_j", "max_abs_disp_m", "max_impact_speed_ms", "cpu_s"):
        assert col in res.columns, col
    assert "gap" not in res.columns and "cor" in res.columns
    u = res.attrs["units"]
    assert (u["gap_m"], u["sa_g"], u["e_imp_j"], u["max_impact_speed_ms"]) == ("m", "g", "J", "m/s")
    assert "cor" not in u and "magnitude" not in u


def cells_equal(df, text):
    """The CSV `text` holds df's values: empty where df has NaN/None, the same double else."""
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == list(df.columns)
    assert len(rows) - 1 == len(df)
    for i, row in enumerate(rows[1:]):
        for col, field in zip(df.columns, row):
            v = df.iloc[i][col]
            if pd.isna(v):
                assert field == "", (i, col, field)
            elif isinstance(v, str):
                assert field == v, (i, col)
            else:
                assert float(field) == float(v), (i, col, field, v)


@pytest.mark.parametrize("what,method", [("results", "results"), ("design_means", "design_means"),
                                         ("ida", "ida_curves"), ("fragility", "fragility"),
                                         ("fronts", "fronts")])
def test_csv_export_equals_the_dataframe(campaign, what, method, tmp_path):
    out = tmp_path / f"{what}.csv"
    p = cli("export", "--db", campaign.path, "--what", what, "--format", "csv", "-o", out)
    assert p.returncode == 0, p.stderr
    df = getattr(campaign, method)()
    assert len(df) > 0
    cells_equal(df, out.read_text())
    # pandas reads it back to the same doubles (its default parser may differ in the last bit).
    back = pd.read_csv(out, float_precision="round_trip")
    for col in ("gap_m", "cor"):
        if col in df.columns:
            np.testing.assert_array_equal(back[col].to_numpy(), df[col].to_numpy())


def test_design_values_are_the_decimals_written(campaign):
    # The CCD's levels as written in the config: an equality finds them (in pandas and in SQL).
    ccd = campaign.results(stage="campaign")
    assert (ccd.gap_m == 0.04).sum() == 5 * 4 and (ccd.gap_m == 0.08).sum() == 5 * 4
    assert (ccd.sa_g == 3.4).sum() == 5 * 4 and (ccd.cor == 0.01).sum() == 5 * 4
    import sqlite3
    with sqlite3.connect(f"file:{campaign.path}?mode=ro", uri=True) as db:
        assert db.execute("SELECT count(*) FROM results_view WHERE gap = 0.04").fetchone()[0] == 20
        # The IDA's design means: one row per design and Sa level, named apart from the CCD's.
        rows = db.execute("SELECT point, sa, records FROM design_means WHERE stage = 'ida'"
                          " ORDER BY point, sa").fetchall()
        ccd_points = {r[0] for r in db.execute(
            "SELECT point FROM design_means WHERE stage = 'campaign'")}
    assert len(rows) == 2 * 4 and all(n == 4 for _, _, n in rows), rows
    assert sorted({sa for _, sa, _ in rows}) == [0.5, 0.5 + 2.5 / 3, 0.5 + 5 / 3, 3.0], rows
    assert not ({p for p, _, _ in rows} & ccd_points)


def test_json_export_is_what_pandas_reads_as_records(campaign):
    p = cli("export", "--db", campaign.path, "--what", "results", "--format", "json")
    assert p.returncode == 0, p.stderr
    df = pd.read_json(io.StringIO(p.stdout), orient="records")
    assert len(df) == len(campaign.results())
    assert {"gap_m", "cor", "sa_g", "n_imp", "record"} <= set(df.columns)
    assert sorted(df.gap_m.unique()) == sorted(campaign.results().gap_m.unique())


@pytest.mark.parametrize("what", ["surface", "pareto_grid", "records", "validation"])
def test_export_of_the_other_tables(campaign, what):
    p = cli("export", "--db", campaign.path, "--what", what, "--format", "json")
    assert p.returncode == 0, (what, p.stderr)
    rows = json.loads(p.stdout)
    assert isinstance(rows, list), what
    if what == "validation":  # the stage did not run here: no rows, no error
        assert rows == [], rows[:1]
        return
    assert rows, what
    if what == "records":
        assert "samples" not in rows[0] and {"name", "dt_s", "pga_g"} <= set(rows[0]), rows[0]
    if what == "surface":
        assert {"design", "gap_m", "threshold", "sa_g", "probability"} <= set(rows[0]), rows[0]


def test_json_export_has_units_and_null_for_missing(campaign):
    p = cli("export", "--db", campaign.path, "--what", "results", "--format", "json-table")
    assert p.returncode == 0, p.stderr
    j = json.loads(p.stdout)
    cols = {c["name"]: c["unit"] for c in j["columns"]}
    assert cols["gap_m"] == "m" and cols["cor"] is None and cols["magnitude"] is None
    synthetic = [r for r in j["rows"] if r["record"].startswith("synthetic")]
    assert synthetic and all(r["magnitude"] is None and r["event"] is None for r in synthetic)
    real = [r for r in j["rows"] if r["record"] == "Rinaldi228.AT2"]
    assert real and all(r["magnitude"] == 6.69 for r in real)
    assert len(j["rows"]) == len(campaign.results())


def test_export_missing_values_are_empty_csv_fields(campaign):
    p = cli("export", "--db", campaign.path, "--what", "results")
    rows = list(csv.DictReader(io.StringIO(p.stdout)))
    synthetic = [r for r in rows if r["record"].startswith("synthetic")]
    assert synthetic and all(r["magnitude"] == "" and r["event"] == "" for r in synthetic)


@pytest.mark.parametrize("args,flag", [(["--what", "everything"], "--what: 'everything' is not one of"),
                                       (["--what", "results", "--format", "xml"], "--format: 'xml' is not one of csv, json")])
def test_export_bad_flags_exit_2_naming_the_flag(campaign, args, flag):
    assert cli_error("export", "--db", campaign.path, *args).startswith(flag)


def test_export_and_open_of_a_missing_database(tmp_path):
    missing = tmp_path / "none.db"
    assert cli_error("export", "--db", missing, "--what", "results").startswith("--db: ")
    with pytest.raises(ValueError, match="none.db: no such file"):
        vida.open(missing)
    assert not missing.exists()  # reading never creates it


def test_run_bad_config_raises_the_commands_message(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("campaign: {name: x}\nmodle: {}\n")
    with pytest.raises(ValueError) as e:
        vida.run(bad, db=tmp_path / "bad.db", workers=1)
    assert str(e.value) == cli_error("run", bad, "--db", tmp_path / "bad2.db", "--workers", 1).replace("bad2.db", "bad.db")
    with pytest.raises(ValueError, match="--workers"):
        vida.run(bad, workers="two")
