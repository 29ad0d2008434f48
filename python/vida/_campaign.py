"""Campaign databases as DataFrames, and campaigns run from Python (vida.open, vida.run)."""
import builtins
import os
import pathlib
import shutil
import subprocess

import pandas as pd

from . import _vida


class Campaign:
    """A campaign database, read-only. Each table is a pandas DataFrame with the columns of
    `vida export --what ...`: names carry their unit (gap_m, sa_g, e_imp_j) and
    `df.attrs["units"]` maps each such column to its unit. A missing value is NaN / None, never 0.
    The record metadata (event, event_date, event_year, station, component, magnitude,
    record_description) are columns of results() and ida_curves()."""

    def __init__(self, path):
        self.path = os.fspath(path)
        self.info = _vida._campaign_info(self.path)  # ValueError: not a campaign database
        self.run_log = None  # vida.run: what `vida run` printed

    def __repr__(self):
        return f"vida.Campaign({self.path!r}, name={self.info['name']!r})"

    def _table(self, what):
        names, units, types, rows = _vida._export_table(self.path, what)
        df = pd.DataFrame.from_records(rows, columns=names)
        # Missing values stay missing, in the column's own type: NaN in a REAL column, <NA> in
        # an INTEGER one that has any (pandas' nullable Int64), never 0.
        for name, kind in zip(names, types):
            if kind == "REAL":
                df[name] = df[name].astype("float64")
            elif kind == "INTEGER" and df[name].isna().any():
                df[name] = df[name].astype("Int64")
        df.attrs["units"] = {n: u for n, u in zip(names, units) if u is not None}
        return df

    def results(self, stage=None):
        """One row per stored result (results_view), optionally of one stage ("campaign",
        "ida", "validation", ...)."""
        df = self._table("results")
        return df if stage is None else df[df["stage"] == stage].reset_index(drop=True)

    def design_means(self, stage=None):
        """The record means of each design point (design_means); stage="campaign" for the
        design's own points without the IDA's."""
        df = self._table("design_means")
        return df if stage is None else df[df["stage"] == stage].reset_index(drop=True)

    def ida_curves(self):
        """The IDA runs of the designs now in ida_designs, with the record metadata."""
        return self._table("ida")

    def fragility(self):
        """The fragility fits per design and EDP threshold (NaN where no fit exists), with
        each design's gap and COR."""
        return self._table("fragility")

    def fronts(self):
        """The Pareto fronts: source "surrogate" (pareto_front) and "simulated"
        (direct_front)."""
        return self._table("fronts")


class Variants(Campaign):
    """The database of a variants campaign (docs/variants.md), read-only: every variant's
    results, decision tables and the decision's robustness, each with a `variant` column;
    variant(name) is that variant's own campaign database."""

    def __repr__(self):
        return f"vida.Variants({self.path!r}, variants={self.info['variants']!r})"

    def results(self, stage=None, variant=None):
        """One row per stored result of every variant (results_view), optionally of one stage
        or one variant."""
        df = self._table("results")
        if stage is not None:
            df = df[df["stage"] == stage]
        if variant is not None:
            if variant not in self.info["variants"]:
                raise KeyError(f"{self.path}: no variant {variant!r} (variants: {self.info['variants']})")
            df = df[df["variant"] == variant]
        return df.reset_index(drop=True)

    def design_choice(self):
        """Each variant's design_choice (volume or risk of every IDA design, and its decision)."""
        return self._table("design_choice")

    def fragility(self):
        """Each variant's fragility fits."""
        return self._table("fragility")

    def robustness(self):
        """decision_robustness: every candidate design scored under every variant, its regret
        there, its worst case, and the robust choice (robust = 1)."""
        return self._table("robustness")

    def variants(self):
        """The variants: what each overrides, its state, and the design it chose."""
        return self._table("variants")

    def variant(self, name):
        """The campaign database of the variant `name`."""
        for n, db in zip(self.info["variants"], self.info["databases"]):
            if n == name:
                return Campaign(db)
        raise KeyError(f"{self.path}: no variant {name!r} (variants: {self.info['variants']})")

    def design_means(self, stage=None):
        raise TypeError("a variants database has no design_means: use "
                        "variants.variant(name).design_means()")

    def ida_curves(self):
        raise TypeError("a variants database has no ida_curves: use variants.variant(name).ida_curves()")

    def fronts(self):
        raise TypeError("a variants database has no fronts: use variants.variant(name).fronts()")


def open(db):  # noqa: A001 - vida.open, as the issue names it
    """The campaign database `db`, read-only (a Variants for a variants campaign's)."""
    c = Campaign(db)
    if c.info.get("kind") == "variants":
        v = Variants.__new__(Variants)
        v.__dict__.update(c.__dict__)
        return v
    return c


def vida_executable():
    """The vida command vida.run starts: $VIDA_EXE, the installed one beside this module
    (PREFIX/bin/vida), the build tree's, or the first on PATH."""
    if os.environ.get("VIDA_EXE"):
        return os.environ["VIDA_EXE"]
    here = pathlib.Path(__file__).resolve().parent
    # PREFIX/lib/python3.X/dist-packages/vida -> PREFIX/bin/vida
    installed = None
    if here.parent.name in ("dist-packages", "site-packages") and len(here.parents) > 3:
        installed = here.parents[3] / "bin" / "vida"
    candidates = []
    try:
        from ._build_tree import VIDA_EXE

        candidates.append(pathlib.Path(VIDA_EXE))
    except ImportError:
        pass
    if installed is not None:
        candidates.insert(0, installed)
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    found = shutil.which("vida")
    if found:
        return found
    raise RuntimeError("cannot find the vida command: set VIDA_EXE or put vida on PATH")


def _error(text):
    """The last "vida: error: ..." message of `vida run`'s output, or all of its output."""
    lines = text.strip().splitlines()
    for i, line in enumerate(lines):
        if line.startswith("vida: error: "):
            return "\n".join([line[len("vida: error: "):]] + lines[i + 1:])
    return text.strip() or "vida run failed"


def run(config, db=None, workers=None, records=None, new_campaign=False, echo=False):
    """Runs the campaign `config` as `vida run` does (scheduler and local workers in one
    process, every stage its config asks for) and returns the database, opened.

    db: default the config's name with .db, in the current folder (as `vida run`);
    workers: local workers (default the number of cores); records: the folder the config's
    record files are relative to; new_campaign: `--new-campaign`. echo=True prints the
    command's output as it runs; it is kept in the result's .run_log either way.
    Bad input raises ValueError with the command's message; a failed or interrupted run
    RuntimeError."""
    config = os.fspath(config)
    db = os.fspath(db) if db is not None else pathlib.Path(config).stem + ".db"
    cmd = [vida_executable(), "run", config, "--db", db]
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int):
            raise ValueError(f"--workers: must be an integer, not {workers!r}")
        cmd += ["--workers", str(workers)]
    if records is not None:
        cmd += ["--records", os.fspath(records)]
    if new_campaign:
        cmd.append("--new-campaign")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = []
    for line in proc.stdout:
        out.append(line)
        if echo:
            builtins.print(line, end="")
    code = proc.wait()
    log = "".join(out)
    if code == 2:
        raise ValueError(_error(log))
    if code == 3:
        raise RuntimeError(f"{config}: interrupted with jobs pending (every result is stored: "
                           f"run it again to resume)")
    if code != 0:
        raise RuntimeError(_error(log))
    c = open(db)
    c.run_log = log
    return c
