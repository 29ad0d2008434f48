"""The report's figures as files for a document: one file a figure, sized for an A4 page.

    python3 -m vida.figures --db paper.db -o figures/ [--format pdf,svg,png]

The data are the report's own (`vida report --db DB --json`, report/report_data.cc), drawn with
matplotlib (Debian's python3-matplotlib). A database without some stage gives the figures it can
and says which it skipped and why; a file that is not a vida database, or one of a newer schema,
is an error (exit 2) with the message `vida` gives.
"""
import argparse
import json
import math
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import textwrap

# A4 is 210 mm wide: 180 mm leaves the margins of a calculation note; 3:2 for most figures.
WIDTH_IN = 180 / 25.4
HEIGHT_IN = 120 / 25.4
PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
           "#bcbd22", "#17becf", "#393b79", "#e6550d", "#006d2c", "#843c39", "#7b4173", "#08519c",
           "#fdae6b", "#74c476", "#f768a1", "#636363", "#8c6d31", "#6baed6", "#b5cf6b", "#000000"]


FRF_FLOOR_DB = -300  # the FRF axis's lower end, as the report's


class BadInput(Exception):
    """What `vida` refused (its exit code 2)."""


def report_data(db):
    """The report's data of `db` (what `vida report --json` writes)."""
    from ._campaign import vida_executable

    if not os.path.isfile(db):
        raise BadInput(f"{db}: no such file")
    with tempfile.TemporaryDirectory(prefix="vida-figures-") as tmp:
        out = os.path.join(tmp, "report.json")
        p = subprocess.run([vida_executable(), "report", "--db", str(db), "--json", "-o", out],
                           capture_output=True, text=True)
        if p.returncode != 0:
            lines = [line[len("vida: error: "):] if line.startswith("vida: error: ") else line
                     for line in p.stderr.strip().splitlines()]
            message = "\n".join(lines) or f"vida report exited {p.returncode}"
            if p.returncode == 2:
                raise BadInput(message)
            raise RuntimeError(message)
        with open(out) as f:
            return json.load(f)


def _fmt(x, digits=3):
    return "–" if x is None else f"{x:.{digits}g}"


def _short_label(label, record):
    """A record's legend entry: its event, year and magnitude and its file, without the station
    (report/record_label.h's label is "EVENT YEAR Mx.x, STATION (FILE)")."""
    head = label[:-len(f" ({record})")] if label.endswith(f" ({record})") else label
    if head == record:
        return record
    event = head.rsplit(", ", 1)[0] if ", " in head else head
    event = re.sub(r"\s*\([^)]*\)", "", event)  # "L'Aquila, Italy (mainshock 2009-04-06 ...) 2009 M6.3"
    return f"{textwrap.shorten(event, 48, placeholder='…')} ({record})"


def _cdf(sa, median, beta):
    return 0.5 * (1 + math.erf(math.log(sa / median) / (beta * math.sqrt(2))))


def _smooth(values, window):
    if window <= 1:
        return list(values)
    h = window // 2
    out = []
    for i in range(len(values)):
        part = [v for v in values[max(0, i - h):i + h + 1] if v is not None]
        out.append(sum(part) / len(part) if part else None)
    return out


class Figures:
    """Draws each figure of the report's data into `folder`, one file per format."""

    def __init__(self, data, folder, formats):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        self.plt = plt
        self.data = data
        self.folder = pathlib.Path(folder)
        self.formats = formats
        self.written = []
        self.skipped = []
        im = data["campaign"].get("im") or {"label": "Sa(T1)", "unit": "g"}
        self.im_axis = f"{im['label']}, {im['unit']}"
        self.im_unit = im["unit"]

    def figure(self, height=HEIGHT_IN):
        fig, ax = self.plt.subplots(figsize=(WIDTH_IN, height), constrained_layout=True)
        ax.grid(True, color="#e5e5e5", linewidth=0.6)
        return fig, ax

    def save(self, fig, name):
        for fmt in self.formats:
            path = self.folder / f"{name}.{fmt}"
            fig.savefig(path, dpi=200 if fmt == "png" else None)
            self.written.append(str(path))
        self.plt.close(fig)

    def legend(self, ax, n):
        if n:
            ax.legend(fontsize=7, ncol=2 if n > 6 else 1, loc="best", frameon=True, framealpha=0.85)

    def skip(self, key, title):
        section = self.data.get(key) or {}
        if section.get("empty"):
            self.skipped.append((title, section["empty"]))
            return True
        return False

    # ---- the figures, in the report's order ----

    def design(self):
        if self.skip("design", "design points"):
            return
        p = self.data["design"]["points"]
        fig, ax = self.figure()
        sc = ax.scatter([q["gap"] * 1e3 for q in p], [q["cor"] for q in p], c=[q["sa"] for q in p],
                        s=[20 + 15 * q["sa"] for q in p], cmap="viridis", edgecolors="black", linewidths=0.5)
        fig.colorbar(sc, ax=ax, label=self.im_axis)
        ax.set(xlabel="gap, mm", ylabel="COR", title="Design points (size and colour: the intensity level)")
        self.save(fig, "design-points")

    def surfaces(self):
        if self.skip("surfaces", "response surfaces"):
            return
        points = (self.data.get("design") or {}).get("points") or []
        for lv in self.data["surfaces"]["levels"]:
            here = [q for q in points if abs(q["sa"] - lv["sa"]) <= 1e-9 * max(1.0, lv["sa"])]
            for key, name in (("o1", "O1"), ("o2", "n_imp")):
                z = lv[key]
                clipped = 0
                if key == "o1":
                    clipped = sum(v < 0 for row in z for v in row)
                    z = [[max(0.0, v) for v in row] for row in z]
                fig, ax = self.figure()
                gaps = [g * 1e3 for g in lv["gap"]]
                cs = ax.contourf(gaps, lv["cor"], z, levels=14, cmap="viridis")
                fig.colorbar(cs, ax=ax, label=name)
                if lv.get(key + "_sd"):
                    sd = ax.contour(gaps, lv["cor"], lv[key + "_sd"], levels=5, colors="white", linewidths=0.7)
                    ax.clabel(sd, fontsize=6, fmt="σ %.2g")
                if here:
                    ax.scatter([q["gap"] * 1e3 for q in here], [q["cor"] for q in here], facecolors="none",
                               edgecolors="black", s=40, linewidths=1.5, label="training points (simulated)")
                if lv["pareto"]:
                    ax.scatter([q[0] * 1e3 for q in lv["pareto"]], [q[1] for q in lv["pareto"]], c="red", s=18,
                               label="Pareto points")
                note = f"; {clipped} predictions below 0 clipped to 0" if clipped else ""
                ax.set(xlabel="gap, mm", ylabel="COR",
                       title=f"{name} at {self.im_axis.split(',')[0]} = {_fmt(lv['sa'])} {self.im_unit} "
                             f"(white: Kriging σ{note})")
                self.legend(ax, bool(here) + bool(lv["pareto"]))
                self.save(fig, f"surface-{key}-{_fmt(lv['sa'])}")

    def fronts(self):
        if self.skip("fronts", "Pareto fronts"):
            return
        d = self.data["fronts"]
        ida = {(c["gap"], c["cor"]) for c in (self.data.get("ida") or {}).get("curves", [])}
        fig, ax = self.figure()
        cloud = d.get("cloud") or {}
        if cloud.get("o1"):
            ax.scatter([v + 1 for v in cloud["o2"]], cloud["o1"], s=1.5, c="#bbbbbb", alpha=0.5,
                       label=f"every prediction of the grid ({len(cloud['o1'])})", rasterized=True)
        k, starred = 0, False
        for source, dash in (("fronts", "-"), ("direct", "--")):
            for f in d.get(source) or []:
                name = "global front" if f["front"] == "global" else \
                    f"{self.im_axis.split(',')[0]} = {_fmt(f['sa_level'])} {self.im_unit}"
                ax.plot([v + 1 for v in f["o2"]], f["o1"], dash, marker="o", markersize=3, color=PALETTE[k % len(PALETTE)],
                        linewidth=2.2 if f["front"] == "global" else 1.4,
                        label=("simulated: " if source == "direct" else "") + name,
                        zorder=2 if f["front"] == "global" else 3)
                k += 1
                stars = [(x + 1, y) for x, y, g, c in zip(f["o2"], f["o1"], f["gap"], f["cor"]) if (g, c) in ida]
                if stars:
                    ax.scatter(*zip(*stars), marker="*", s=140, c="black", zorder=5,
                               label=None if starred else "IDA designs")
                    starred = True
        # The cloud spans decades of n_imp: a log axis of n_imp + 1 (0 has a place), as the report's.
        ax.set_xscale("log")
        ax.set(xlabel="n_imp + 1 (minimise; log axis, 0 impacts at 1)", ylabel="O1 (maximise)",
               title="Pareto fronts (stars: the IDA's designs)")
        self.legend(ax, k + 2)
        self.save(fig, "pareto-fronts")

    def ida(self):
        if self.skip("ida", "IDA curves"):
            return
        d = self.data["ida"]
        edp = d.get("edp") or {"name": "n_imp", "unit": ""}
        axis = f"{edp['name']}, {edp['unit']}" if edp.get("unit") else edp["name"]
        fits = (self.data.get("fragility") or {}).get("fits") or []
        for des in sorted({c["design"] for c in d["curves"]}):
            cs = [c for c in d["curves"] if c["design"] == des]
            # The records' names below the axes, in an axes of their own: 8 of them would cover the curves.
            fig, (ax, below) = self.plt.subplots(2, 1, figsize=(WIDTH_IN, HEIGHT_IN * 1.3), constrained_layout=True,
                                                 gridspec_kw={"height_ratios": [4, 1]})
            ax.grid(True, color="#e5e5e5", linewidth=0.6)
            below.axis("off")
            for i, c in enumerate(cs):
                x = c.get("edp") or c["n_imp"]
                color = PALETTE[i % len(PALETTE)]
                ax.plot(x, c["sa"], "-o", color=color, alpha=0.45, linewidth=0.8, markersize=2.5,
                        label=_short_label(c.get("label") or c["record"], c["record"]))
                ax.plot(_smooth(x, d["window"]), c["sa"], "-", color=color, linewidth=2)
            top = max(v for c in cs for v in (c.get("edp") or c["n_imp"]) if v is not None)
            scale = edp.get("scale", 1)
            for t in sorted({f["threshold"] * scale for f in fits if f["gap"] == cs[0]["gap"] and f["cor"] == cs[0]["cor"]}):
                if t <= 1.5 * top:
                    ax.axvline(t, color="#c0392b", linestyle=":", linewidth=0.8)
            ax.set(xlabel=axis, ylabel=self.im_axis,
                   title=f"IDA design {des}: gap {_fmt(cs[0]['gap'] * 1e3)} mm, COR {_fmt(cs[0]['cor'])} "
                         "(dotted: fragility thresholds)")
            below.legend(*ax.get_legend_handles_labels(), fontsize=6, ncol=2, loc="center", frameon=False)
            self.save(fig, f"ida-design-{des}")

    def fragility(self):
        if self.skip("fragility", "fragility"):
            return
        d = self.data["fragility"]
        edp = d.get("edp") or {"name": "EDP", "unit": ""}
        sa = [x for s in d["surface"] for x in s["sa"]]
        lo, hi = (min(sa), max(sa)) if sa else (0.05, 6.0)
        grid = [lo + (hi - lo) * i / 99 for i in range(100)]
        for s in d["surface"]:
            fig, ax = self.figure()
            ax.grid(False)
            z = [[float("nan") if v is None else v for v in row] for row in s["p"]]
            mesh = ax.pcolormesh(s["sa"], s["threshold"], z, cmap="YlOrRd", vmin=0, vmax=1, shading="nearest")
            fig.colorbar(mesh, ax=ax, label="P (1: dark)")
            unit = f", {edp['unit']}" if edp.get("unit") else ""
            ax.set(xlabel=self.im_axis, ylabel=f"threshold ({edp['name']}{unit})",
                   title=f"Design {s['design']}: fragility surface (blank: no fit)")
            self.save(fig, f"fragility-surface-{s['design']}")
        fitted = sorted({f["threshold"] for f in d["fits"] if f["median_sa"] is not None and (f["beta"] or 0) > 0})
        chosen = fitted if len(fitted) <= 3 else [fitted[0], fitted[len(fitted) // 2], fitted[-1]]
        for t in chosen:
            fig, ax = self.figure()
            fs = [f for f in d["fits"] if f["threshold"] == t and f["median_sa"] is not None and (f["beta"] or 0) > 0]
            for k, f in enumerate(fs):
                where = "" if f["gap"] is None else f"{_fmt(f['gap'] * 1e3)} mm, COR {_fmt(f['cor'])}; "
                ax.plot(grid, [_cdf(x, f["median_sa"], f["beta"]) for x in grid], color=PALETTE[k % len(PALETTE)],
                        linewidth=2, label=f"design {f['design']}: {where}median {_fmt(f['median_sa'])} "
                                           f"{self.im_unit}, β {_fmt(f['beta'])}")
            ax.set(xlabel=self.im_axis, ylabel="probability of exceedance", ylim=(0, 1), xlim=(lo, hi),
                   title=f"The designs side by side: P[{edp['name']} ≥ {_fmt(t, 4)}]")
            self.legend(ax, len(fs))
            self.save(fig, f"fragility-designs-{_fmt(t, 4)}")

    def histories(self):
        """Each representative IDA run simulated again (report/time_history.h): the bumper node's
        displacement with ±gap and the counted impacts over the energies, against time."""
        if self.skip("histories", "time histories"):
            return
        unit = self.im_unit
        im = self.im_axis.split(",")[0]
        seen = {}
        for r in self.data["histories"]["runs"]:
            k = seen[r["design"]] = seen.get(r["design"], -1) + 1
            h = r["history"]
            gap = r["bumper_gap"] * 1e3
            fig, (top, bottom) = self.plt.subplots(2, 1, figsize=(WIDTH_IN, HEIGHT_IN * 1.25), sharex=True,
                                                   constrained_layout=True, gridspec_kw={"height_ratios": [3, 2]})
            for ax in (top, bottom):
                ax.grid(True, color="#e5e5e5", linewidth=0.6)
            top.plot(h["t"], [v * 1e3 for v in h["disp"]], color="#1f3b73", linewidth=0.6,
                     label=f"node {r['bumper_node']} displacement")
            for side in (1, -1):
                top.axhline(side * gap, color="#c0392b", linestyle="--", linewidth=0.8)
            top.scatter(r["impacts"]["t"], [s * gap for s in r["impacts"]["side"]], marker="x", s=12, c="#c0392b",
                        linewidths=0.8, label=f"impacts counted ({r['impacts_counted']})", zorder=3)
            top.set(ylabel="displacement, mm")
            top.legend(fontsize=7, loc="upper right")
            for key, name, color, style in (("e_in", "input", "#111111", "-"), ("e_dam", "damped", "#2e8b57", "-"),
                                            ("e_imp", "dissipated by impacts", "#c0392b", "-"),
                                            ("e_mech", "kinetic + strain (held)", "#888888", ":")):
                bottom.plot(h["t"], [v / 1e3 for v in h[key]], style, color=color, linewidth=1.5, label=name)
            if h["t"] and r["duration"] < h["t"][-1]:
                bottom.axvline(r["duration"], color="#888", linestyle=":", linewidth=0.8)
            bottom.set(xlabel="time, s", ylabel="energy, kJ", xlim=(0, h["t"][-1] if h["t"] else 1))
            bottom.set_ylim(bottom=0)
            bottom.legend(fontsize=7, loc="lower right", ncol=2)
            same = "as stored" if r["n_imp"] == r["n_imp_stored"] else f"{r['n_imp_stored']} stored"
            title = (f"Design {r['design']}: {r['label']}; {im} = {_fmt(r['sa'])} {unit}, gap {_fmt(gap)} mm, "
                     f"COR {_fmt(r['cor'])}; n_imp {r['n_imp']} ({same}); {r['why']}")
            top.set_title(textwrap.fill(title, 120), fontsize=8, loc="left")
            self.save(fig, f"history-design-{r['design']}-{k}")

    def spectra(self):
        if self.skip("spectra", "record spectra"):
            return
        d = self.data["spectra"]
        fig, ax = self.figure()
        for r in d["records"]:
            ax.loglog(d["periods"], [max(v, 1e-6) for v in r["sa_g"]], color="#9aa5b8", linewidth=0.7)
        logs = [[math.log(r["sa_g"][k]) for r in d["records"] if r["sa_g"][k] > 0] for k in range(len(d["periods"]))]
        mu = [sum(v) / len(v) if v else float("nan") for v in logs]
        ax.loglog(d["periods"], [math.exp(m) for m in mu], color="#1f3b73", linewidth=2.5, label="geometric mean")
        if d.get("target"):
            ax.loglog(d["periods"], d["target"]["sa_g"], color="#c0392b", linewidth=2.5, label=d["target"]["name"])
        ax.axvline(d["t1"], color="black", linestyle=":")
        ax.annotate(f"T1 = {_fmt(d['t1'])} s", (d["t1"], 1), xycoords=("data", "axes fraction"),
                    xytext=(4, -12), textcoords="offset points", fontsize=8)
        from matplotlib.ticker import LogFormatter
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_formatter(LogFormatter(labelOnlyBase=False))
        ax.set(xlabel="period, s", ylabel="Sa, g", title=f"{len(d['records'])} records, 5 % damping")
        self.legend(ax, 2)
        self.save(fig, "spectra")

    def waves(self):
        if self.skip("waves", "dispersion and FRF"):
            return
        d = self.data["waves"]
        fmax = d["f_hz"][-1]
        edges = [0.0] + list(d.get("ppr_r_edges") or [])

        def shade(ax):
            for i in range(0, len(edges), 2):
                ax.axvspan(edges[i], edges[i + 1] if i + 1 < len(edges) else fmax, color="#1f3b73", alpha=0.1, linewidth=0)

        fig, ax = self.figure()
        shade(ax)
        for z, v in d["ppr_r"].items():
            ax.plot(d["f_hz"], v, label=f"ζ = {z}")
        ax.set(xlabel="frequency, Hz", ylabel="Re μ", xlim=(0, fmax),
               title="Attenuation per span, rigid supports (stop bands shaded)")
        self.legend(ax, len(d["ppr_r"]))
        self.save(fig, "dispersion-rigid")
        fig, ax = self.figure()
        shade(ax)
        ax.plot(d["frf"]["f_hz"], d["frf"]["db"], color="#1f3b73")
        # Eq. 9; deep in the stop bands it falls to hundreds of dB: the axis stops at FRF_FLOOR_DB.
        values = [v for v in d["frf"]["db"] if v is not None and math.isfinite(v)]
        low, top = min(values), max(0.0, max(values))
        floor = max(FRF_FLOOR_DB, low)
        ax.set_ylim(floor, top + 10)
        below = f"\n{_fmt(low)} dB in the stop bands, below the axis" if low < floor else ""
        ax.set(xlabel="frequency, Hz", ylabel="rotation transmissibility |φ_end/φ_start|, dB", xlim=(0, fmax),
               title=f"FRF of {d['frf']['spans']} spans, rigid supports, ζ = {d['frf']['zeta']}{below}")
        self.save(fig, "frf")

    def bifurcation(self):
        if self.skip("bifurcation", "bifurcation diagram"):
            return
        d = self.data["bifurcation"]
        freq = d["sweep"] == "frequency"
        fig, ax = self.figure()
        for p in d["points"]:
            x = p["frequency"] if freq else p["amplitude"]
            ax.scatter([x] * len(p["disp"]), [v * 1e3 for v in p["disp"]], s=2,
                       c="#1f3b73" if p["period"] > 0 else "#c0392b")
        for s in (1, -1):
            ax.axhline(s * d["gap"] * 1e3, color="#888", linestyle="--", linewidth=0.8)
        ax.set(xlabel="frequency, Hz" if freq else "amplitude, m/s²", ylabel="displacement, mm",
               title=f"Bifurcation diagram: gap {_fmt(d['gap'] * 1e3)} mm, COR {_fmt(d['cor'])}")
        self.save(fig, "bifurcation")

    def all(self):
        for f in (self.design, self.surfaces, self.fronts, self.ida, self.fragility, self.histories, self.spectra, self.waves,
                  self.bifurcation):
            f()


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m vida.figures",
                                 description="the report's figures of a campaign database, one file each, for an A4 page")
    ap.add_argument("--db", required=True, help="campaign database")
    ap.add_argument("-o", "--out", required=True, help="folder for the figures (made if absent)")
    ap.add_argument("--format", default="pdf", help="comma-separated: pdf, svg, png (default pdf)")
    a = ap.parse_args(argv)
    formats = [f.strip() for f in a.format.split(",") if f.strip()]
    bad = [f for f in formats if f not in ("pdf", "svg", "png")]
    if bad or not formats:
        print(f"vida.figures: error: --format: '{a.format}' is not a list of pdf, svg, png", file=sys.stderr)
        return 2
    try:
        data = report_data(a.db)
    except BadInput as e:
        print(f"vida.figures: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"vida.figures: error: {e}", file=sys.stderr)
        return 1
    os.makedirs(a.out, exist_ok=True)
    figs = Figures(data, a.out, formats)
    figs.all()
    for title, why in figs.skipped:
        print(f"vida.figures: skipped {title}: {why}", file=sys.stderr)
    print(f"vida.figures: {len(figs.written)} file(s) in {a.out} ({len(figs.skipped)} figure group(s) skipped)")
    for w in figs.written:
        print("  " + w)
    return 0


if __name__ == "__main__":
    sys.exit(main())
