"""Reproduce the analogues of Figs. 11-19 and Table 3 of Pan et al. (2022) and write docs/RESULTS.md.

    .venv/bin/python scripts/reproduce_paper.py [--cli PATH] [--fmu PATH] [--motions DIR] [--data DIR]

All data come from the `dlst` command-line tool (built with `cargo build --release -p dlst-cli`
unless --cli names a binary): `dlst cases` for the parameter studies (cases 1-11 of docs/MODEL.md §8 on
the four records), `dlst run` for the Taft time series, `dlst design` for the TVC design. One
figure runs DLST.fmu in fmpy (target/fmu/DLST.fmu, built with `cargo run --release -p dlst-fmu`
if missing) and overlays the CLI result; the script stops with an error unless the two agree
within 1e-9 (relative to each output's peak).

Outputs: PNGs in docs/figures/, docs/RESULTS.md; intermediate CSVs in --data (default out/paper,
not committed). Records are read from --motions, $DLST_MOTIONS or the development checkout's ground-motion folder
(scripts/project.py) and never copied.
"""
import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from project import RECORDS, REPO, build_cli, build_fmu, motions_dir, replace_section  # noqa: E402
from dlst_metrics import nrmse  # noqa: E402

FIGURES = REPO / "docs" / "figures"
RESULTS = REPO / "docs" / "RESULTS.md"
LABEL = {"taft": "Taft", "loma-prieta": "Loma Prieta", "el-centro": "El Centro", "kobe": "Kobe"}
VARIANT_FLAGS = {
    "ehst": ["--layout", "ehst"],
    "s1": ["--layout", "dlst", "--strategy", "1"],
    "s1-nobc": ["--layout", "dlst", "--strategy", "1", "--no-base-compensation"],
    "s2": ["--layout", "dlst", "--strategy", "2"],
}
VARIANT_LABEL = {
    "ehst": "EHST",
    "s1": "strategy 1",
    "s1-nobc": "strategy 1, no base compensation",
    "s2": "strategy 2",
}
FMU_TOLERANCE = 1e-9
DPI = 110

# The paper's numbers (docs/MODEL.md §8) and the independent re-implementation's Taft table.
PAPER = {
    "ehst_max_u_mm": 60.05,
    "s1_E_upper": 0.19,
    "s1_E_lower": 8.62,
    "s2_max_u1_mm": 60.19,
    "s2_max_rel_mm": 0.55,
}
REIMPL = {  # run -> (E upper/table %, E lower %, max|u2-u1| mm, max|u1| mm)
    "ehst": (3.38, None, None, 12.65),
    "s1": (1.21, 9.44, 0.97, 12.68),
    "s1-nobc": (17.5, 9.19, 3.49, 12.63),
    "s2": (6.79, 6.62, 0.66, 12.64),
}


# --------------------------------------------------------------------------- running the CLI

class Cli:
    def __init__(self, binary, motions, data):
        self.binary, self.motions, self.data = str(binary), str(motions), Path(data)
        self.seconds = 0.0

    def __call__(self, *args):
        cmd = [self.binary, *args]
        started = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        self.seconds += time.perf_counter() - started
        if p.returncode != 0:
            sys.exit(f"{' '.join(cmd)} failed with exit code {p.returncode}:\n{p.stderr}")
        return p.stdout

    def run(self, name, record, *args):
        """`dlst run`: returns (time series dict, metrics row dict)."""
        series, row = self.data / f"{name}.csv", self.data / f"{name}.metrics.csv"
        self("run", "--record", record, "--motions", self.motions, "--out", str(series),
             "--metrics-csv", str(row), *args)
        return read_series(series), read_rows(row)[0]

    def metrics(self, name, record, *args):
        return self.run(name, record, *args)[1]


def read_series(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {h: data[:, i] for i, h in enumerate(header)}


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def fnum(text):
    return float(text) if text not in ("", None) else math.nan


# --------------------------------------------------------------------------- signal helpers

def spectrum(x, dt):
    """Single-sided amplitude spectrum (2|X_k|/N), as dlst::metrics::amplitude_spectrum."""
    n = len(x)
    mags = np.abs(np.fft.rfft(x))
    amp = 2 * mags / n
    amp[0] /= 2
    if n % 2 == 0:
        amp[-1] /= 2
    return np.fft.rfftfreq(n, dt), amp


def energy_band(x, dt, share=0.95):
    """Frequency below which `share` of the spectral energy lies (Hz)."""
    f, _ = spectrum(x, dt)
    e = np.abs(np.fft.rfft(x)) ** 2
    c = np.cumsum(e) / e.sum()
    return float(f[np.searchsorted(c, share)])


def peak_window(t, a, half=0.4):
    k = int(np.argmax(np.abs(a)))
    return (t >= t[k] - half) & (t <= t[k] + half)


# --------------------------------------------------------------------------- figures

def savefig(fig, name, made):
    FIGURES.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(FIGURES / name, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    made.append(name)


def fig_force_spectra(ts, f_split, made):
    ehst, s1 = ts["ehst"], ts["s1"]
    dt = ehst["time"][1]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    f, a = spectrum(ehst["lower.F"], dt)
    ax.plot(f, a / 1e3, lw=0.8, color="C3")
    ax.axvline(f_split, color="k", ls=":", lw=0.8, label=f"f_split = {f_split:g} Hz")
    ax.set(xlim=(0, 100), xlabel="frequency (Hz)", ylabel="force amplitude (kN)",
           title="Fig. 11 analogue: EHST actuator force spectrum (Taft, c = 5)")
    ax.legend()
    savefig(fig, "fig11_ehst_force_spectrum.png", made)

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, col, name in [(axes[0], "lower.F", "lower actuator"), (axes[1], "upper.F", "upper actuator")]:
        f, a = spectrum(s1[col], dt)
        ax.plot(f, a / 1e3, lw=0.8, label=f"DLST {name} (strategy 1)")
        f, a = spectrum(ehst["lower.F"], dt)
        ax.plot(f, a / 1e3, lw=0.6, color="C3", alpha=0.5, label="EHST actuator")
        ax.axvline(f_split, color="k", ls=":", lw=0.8)
        ax.set(ylabel="force amplitude (kN)", xlim=(0, 100))
        ax.legend(loc="upper right")
    axes[0].set_title("Fig. 13 analogue: DLST actuator force spectra (Taft, c = 5)")
    axes[1].set_xlabel("frequency (Hz)")
    savefig(fig, "fig13_dlst_force_spectra.png", made)


def fig_ehst_motion(ts, made):
    e = ts["ehst"]
    t = e["time"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    axes[0].plot(t, 1e3 * e["table.u"], lw=0.9)
    axes[0].set(ylabel="displacement (mm)",
                title=f"Fig. 12 analogue: EHST table (Taft, c = 5), max |u| = {1e3 * np.abs(e['table.u']).max():.2f} mm")
    axes[1].plot(t, e["ref.a"], lw=0.8, label="target ref.a")
    axes[1].plot(t, e["table.a"], lw=0.6, alpha=0.8, label="table.a")
    axes[1].set(xlabel="table time (s)", ylabel="acceleration (m/s²)")
    axes[1].legend(loc="upper right")
    savefig(fig, "fig12_ehst_table_motion.png", made)


def fig_displacements(run, title, name, made):
    t = run["time"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    axes[0].plot(t, 1e3 * run["lower.u"], lw=0.9, label="lower table u1")
    axes[0].plot(t, 1e3 * run["upper.u"], lw=0.7, ls="--", label="upper table u2")
    axes[0].set(ylabel="displacement (mm)", title=title)
    axes[0].legend(loc="upper right")
    axes[1].plot(t, 1e3 * run["relative.u"], lw=0.8, color="C2",
                 label=f"u2 − u1 (upper actuator), max {1e3 * np.abs(run['relative.u']).max():.3f} mm")
    axes[1].set(xlabel="table time (s)", ylabel="relative displacement (mm)")
    axes[1].legend(loc="upper right")
    savefig(fig, name, made)


def fig_partial_accelerations(ts, made):
    s1, e = ts["s1"], ts["ehst"]
    t = s1["time"]
    w = peak_window(t, s1["ref.a"])
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axes[0].plot(t[w], s1["ref.a"][w], "k", lw=1.2, label="target ref.a")
    axes[0].plot(t[w], s1["upper.a"][w], lw=0.9, label="DLST upper table (strategy 1)")
    axes[0].plot(t[w], ts["s1-nobc"]["upper.a"][w], lw=0.8, ls=":", label="strategy 1 without base compensation")
    axes[0].set(ylabel="a (m/s²)", title="Fig. 15 analogue: accelerations around the peak (Taft, c = 5)")
    axes[1].plot(t[w], s1["ref.a_low"][w], "k", lw=1.2, label="target ref.a_low")
    axes[1].plot(t[w], s1["lower.a"][w], lw=0.9, label="DLST lower table (strategy 1)")
    axes[1].set(ylabel="a (m/s²)")
    axes[2].plot(t[w], e["ref.a"][w], "k", lw=1.2, label="target ref.a")
    axes[2].plot(t[w], e["table.a"][w], lw=0.9, color="C3", label="EHST table")
    axes[2].set(xlabel="table time (s)", ylabel="a (m/s²)")
    for ax in axes:
        ax.legend(loc="upper right", fontsize=8)
    savefig(fig, "fig15_partial_accelerations.png", made)


def fig_strategy2_accelerations(ts, made):
    s2 = ts["s2"]
    t = s2["time"]
    w = peak_window(t, s2["ref.a"])
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    axes[0].plot(t[w], s2["ref.a"][w], "k", lw=1.2, label="target ref.a")
    axes[0].plot(t[w], s2["upper.a"][w], lw=0.9, label="upper table, strategy 2")
    axes[0].plot(t[w], ts["s1"]["upper.a"][w], lw=0.8, ls="--", label="upper table, strategy 1")
    axes[0].set(ylabel="a (m/s²)", title="Fig. 19 analogue: strategy 2 vs 1, accelerations around the peak (Taft)")
    axes[1].plot(t[w], s2["ref.a_high"][w], "k", lw=1.2, label="target ref.a_high")
    axes[1].plot(t[w], s2["upper.a"][w] - s2["lower.a"][w], lw=0.9, label="upper − lower (strategy 2 tracks a_high)")
    axes[1].set(xlabel="table time (s)", ylabel="a (m/s²)")
    for ax in axes:
        ax.legend(loc="upper right", fontsize=8)
    savefig(fig, "fig19_strategy2_accelerations.png", made)


# Rows with metrics: `over-capacity` runs have them too (a capacity was exceeded; section 5 lists which).
HAS_METRICS = ("ok", "over-capacity")


def pick(rows, **kw):
    return [r for r in rows if all(r[k] == v for k, v in kw.items())]


def fig_sweep(rows, cases, xkey, xlabel, title, name, made, logx=False):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for rec in RECORDS:
        for variant, style in [("s1", "-o"), ("s2", "--s")]:
            xs, up, low, bad = [], [], [], []
            for c in cases:
                r = pick(rows, case=str(c), record=rec, variant=variant)[0]
                x = fnum(r[xkey])
                if r["status"] not in HAS_METRICS:
                    bad.append(x)
                    continue
                xs.append(x)
                up.append(100 * fnum(r["E_table"]))
                low.append(100 * fnum(r["E_lower"]))
            bold = rec == "taft"
            kw = dict(lw=1.8 if bold else 0.8, alpha=1 if bold else 0.55, ms=5 if bold else 3,
                      color="C0" if variant == "s1" else "C1")
            label = f"{LABEL[rec]}, {VARIANT_LABEL[variant]}" if bold or rec == "kobe" else None
            axes[0].plot(xs, up, style, label=label, **kw)
            axes[1].plot(xs, low, style, label=label, **kw)
            if bold:
                for x in bad:
                    for ax in axes:
                        ax.annotate(f"× {VARIANT_LABEL[variant]} unstable", xy=(x, 0.97), xycoords=("data", "axes fraction"),
                                    ha="right", va="top", fontsize=7, color="red")
    axes[0].set(xlabel=xlabel, ylabel="E (%)", title="upper table (vs ref.a)")
    axes[1].set(xlabel=xlabel, ylabel="E (%)", title="lower table (vs ref.a_low)")
    for ax in axes:
        if logx:
            ax.set_xscale("log", base=2)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title + " — bold: Taft; thin: Loma Prieta, El Centro, Kobe")
    savefig(fig, name, made)


def fig_fmu(fmu_res, cli, worst, made):
    t = cli["time"]
    n = len(t)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    axes[0].plot(t, cli["table.a"], lw=1.4, label="CLI (dlst run)")
    axes[0].plot(fmu_res["time"][:n], fmu_res["table.a"][:n], lw=0.6, ls="--", label="DLST.fmu in fmpy")
    axes[0].set(ylabel="table.a (m/s²)", title="DLST.fmu (fmpy) vs dlst run: Taft, strategy 1")
    axes[1].plot(t, 1e3 * cli["relative.u"], lw=1.4, label="CLI")
    axes[1].plot(t, 1e3 * fmu_res["relative.u"][:n], lw=0.6, ls="--", label="FMU")
    axes[1].set(ylabel="relative.u (mm)")
    for name in ["table.a", "lower.u", "relative.u", "upper.F"]:
        peak = np.abs(cli[name]).max()
        axes[2].semilogy(t, np.abs(fmu_res[name][:n] - cli[name]) / peak + 1e-18, lw=0.6, label=name)
    axes[2].axhline(FMU_TOLERANCE, color="k", ls=":", lw=0.8, label="tolerance 1e-9")
    axes[2].set(xlabel="table time (s)", ylabel="|FMU − CLI| / peak",
                title=f"largest difference over all 23 outputs: {worst:.1e} of the peak")
    for ax in axes:
        ax.legend(loc="upper right", fontsize=7)
    savefig(fig, "fmu_vs_cli.png", made)


ENVELOPE_VARIANTS = {"s1": ("DLST strategy 1", ["--layout", "dlst", "--strategy", "1"]),
                     "ehst": ("EHST", ["--layout", "ehst"])}


def servo_capacity(cli):
    """`(A, Ps − Pr, v_max = Kq/A)` per actuator from `dlst params` (the defaults every run here uses)."""
    values = {}
    for line in cli("params").splitlines():
        parts = line.split()
        if len(parts) >= 2:
            try:
                values[parts[0]] = float(parts[1])
            except ValueError:
                pass
    return {side: (values[f"{side}.A"], values[f"{side}.Ps"] - values[f"{side}.Pr"],
                   values[f"{side}.Kq"] / values[f"{side}.A"]) for side in ("lower", "upper")}


def fig_envelopes(cli, made):
    """Per record, the performance envelope of each actuator (DLST lower, DLST upper, EHST):
    force against piston velocity at every sample of the linear and the nonlinear run (case 3;
    Taft also case 10),
    over the capacity of a fully open valve, F = ±A·(Ps − Pr)·(1 ∓ v·|v|/v_max²) with
    v_max = Kq/A (docs/MODEL.md §10: the orifice law in steady flow)."""
    cap = servo_capacity(cli)
    # Case 3 on every record, and Taft without compression (case 10: 293 mm on a 250 mm stroke),
    # where the nonlinear table saturates.
    for record, case, name in [(r, 3, f"envelope_{r}.png") for r in LABEL] + [("taft", 10, "envelope_taft_case10.png")]:
        runs = {(v, h): cli.run(f"envelope_{record}_{case}_{v}_{h}", record, *flags, "--case", str(case), "--set",
                                f"hydraulics={h}")[0]
                for v, (_, flags) in ENVELOPE_VARIANTS.items() for h in ("linear", "nonlinear")}
        panels = [("s1", "lower"), ("s1", "upper"), ("ehst", "lower")]
        fig, axes = plt.subplots(1, len(panels), figsize=(13, 4.2))
        for ax, (v, side) in zip(axes, panels):
            area, dp, v_max = cap[side]
            f_max = area * dp
            for h, colour in (("linear", "tab:blue"), ("nonlinear", "tab:orange")):
                ts = runs[(v, h)]
                vel = ts["lower.v"] if side == "lower" else ts["upper.v"] - ts["lower.v"]
                ax.plot(vel, ts[f"{side}.F"] / 1e3, ".", ms=1.5, color=colour, alpha=0.5, label=f"{h} model")
            vv = np.linspace(-1.2 * v_max, 1.2 * v_max, 400)
            ax.plot(vv, f_max * (1 - vv * np.abs(vv) / v_max**2) / 1e3, "k-", lw=1.2,
                    label="capacity, valve fully open")
            ax.plot(vv, -f_max * (1 + vv * np.abs(vv) / v_max**2) / 1e3, "k-", lw=1.2)
            ax.axhline(0, color="0.8", lw=0.5)
            ax.axvline(0, color="0.8", lw=0.5)
            ax.set_xlim(-1.2 * v_max, 1.2 * v_max)
            ax.set_ylim(-2.2 * f_max / 1e3, 2.2 * f_max / 1e3)
            ax.set_xlabel("piston velocity relative to the cylinder (m/s)")
            ax.set_ylabel(f"{side} actuator force (kN)")
            ax.set_title(f"{ENVELOPE_VARIANTS[v][0]}, {side}: A·(Ps − Pr) = {f_max / 1e3:.0f} kN, "
                         f"Kq/A = {v_max:.3g} m/s", fontsize=9)
            ax.grid(alpha=0.3)
        axes[0].legend(loc="lower left", fontsize=8, markerscale=6)
        what = "c = 5" if case == 3 else "c = 1, no time compression"
        fig.suptitle(f"Performance envelopes: {LABEL[record]}, case {case} ({what}, PGA 8 m/s²)")
        savefig(fig, name, made)


HYDRAULICS_HEADING = "## 8. Linear vs nonlinear servo-hydraulics (`hydraulics`, docs/MODEL.md §10)"


def hydraulics_section(cli, motions, data):
    """docs/RESULTS.md §8: case 3 of every record and case 10 of Taft, DLST strategy 1 and the
    EHST, with both servo-hydraulics models (one `dlst cases` run), and the envelope figures."""
    out = Path(data) / "hydraulics.csv"
    cli("cases", "--records", ",".join(LABEL), "--cases", "3,10", "--variants", "s1,ehst", "--hydraulics",
        "linear,nonlinear", "--motions", str(motions), "--out", str(out), "--no-progress")
    rows = read_rows(out)

    def row(case, record, variant, model):
        return pick(rows, case=str(case), record=record, variant=variant, hydraulics=model)[0]

    def share(r, what):
        """`what` of the lower / upper actuator as a fraction of its capacity."""
        sides = ("lower", "upper") if r["variant"] == "s1" else ("lower",)
        return " / ".join(f"{fnum(r[f'{s}_{what}']) / (fnum(r[f'{s}_{what}_cap']) if what != 'spool' else 1.0):.2f}"
                          for s in sides)

    L = [HYDRAULICS_HEADING, ""]
    w = L.append
    w("Generated by `scripts/reproduce_paper.py` (`--section8` makes only this section and its figures).")
    w("Case 3 (c = 5, PGA 8 m/s²), strategy 1 DLST and the EHST, each record with both models")
    w("(`dlst cases --records taft,loma-prieta,el-centro,kobe --cases 3 --variants s1,ehst --hydraulics")
    w("linear,nonlinear`). Stroke, force, flow, spool and chamber pressure are peaks as a fraction of the")
    w("stroke, `A·(Ps − Pr)`, `Kq`, full opening and `Ps` (lower / upper actuator); E and NRMSE are the")
    w("specimen table's against `ref.a`.")
    w("")
    w("| record | table | model | E | NRMSE | stroke | force | flow | spool | pressure | max rel |")
    w("|---|---|---|---|---|---|---|---|---|---|---|")
    for record, label in LABEL.items():
        for variant, table in (("s1", "DLST s1"), ("ehst", "EHST")):
            for model in ("linear", "nonlinear"):
                r = row(3, record, variant, model)
                rel = f"{1e3 * fnum(r['max_rel']):.2f} mm" if variant == "s1" else "–"
                w(f"| {label} | {table} | {model} | {pct(fnum(r['E_table']))} | {pct(fnum(r['NRMSE_table']))} | "
                  + " | ".join(share(r, k) for k in ("stroke", "force", "flow", "spool", "pressure")) + f" | {rel} |")
    w("")
    lin = {v: row(10, "taft", v, "linear") for v in ("s1", "ehst")}
    non = {v: row(10, "taft", v, "nonlinear") for v in ("s1", "ehst")}
    def both(f):
        """`f` of the nonlinear DLST and EHST runs, "DLST / EHST"."""
        return " / ".join(f(non[v]) for v in ("s1", "ehst"))

    stopped = both(lambda r: f"{1e3 * fnum(r['max_u1']):.1f}")
    spool = both(lambda r: f"{fnum(r['lower_spool']):.1f}")
    cushion = both(lambda r: f"{fnum(r['lower_force']) / fnum(r['lower_force_cap']):.2f}")
    e_non = both(lambda r: pct(fnum(r["E_table"])))
    w("Within the capacities the two models are the same table to a few tenths of a percent of E (the")
    w("orifice law takes a little of the flow at these load pressures). Past them they part: Taft without")
    w(f"compression (case 10) asks for {1e3 * fnum(lin['ehst']['max_u1']):.0f} mm on the "
      f"{1e3 * fnum(lin['ehst']['lower_stroke_cap']):.0f} mm lower stroke. The linear table plays it")
    w(f"(E {pct(fnum(lin['s1']['E_table']))} DLST, {pct(fnum(lin['ehst']['E_table']))} EHST) and warns; the nonlinear "
      f"one stops on its end cushion at {stopped} mm")
    w(f"(DLST / EHST), the lower spool runs to {spool} × full opening against the stop, the cushion force")
    w(f"reaches {cushion} × `A·(Ps − Pr)`, and E rises to {e_non}: the record does not fit this table.")
    w("`dlst run --record taft --set hydraulics=nonlinear --set signal.compression=1` lists each limit")
    w("reached, for how long and from when.")
    w("")
    w("**Performance envelopes.** The picture a lab uses to decide whether a record fits its table: each")
    w("actuator's force against its piston velocity (relative to the cylinder) at every sample of the")
    w("run, over the capacity of a fully open valve, `F = ±A·(Ps − Pr)·(1 ∓ v·|v|/v_max²)` with")
    w("`v_max = Kq/A` (docs/MODEL.md §10, the orifice law in steady flow; `A`, `Ps`, `Pr`, `Kq` are the")
    w("defaults `dlst params` lists). Blue: the linear model, orange: the nonlinear one; DLST strategy 1")
    w("(lower, upper) and the EHST. At case 3 every record stays well inside (the upper actuator, the")
    w("one closest to its limits, uses about half of it), and the two models' clouds lie on top of each")
    w("other:")
    w("")
    for record, label in LABEL.items():
        w(f"![envelope, {label}](figures/envelope_{record}.png)")
    w("")
    w("Taft without compression (case 10) is where they part: the nonlinear lower piston stops on its end")
    w("cushion (the few points out to 300 kN), and the upper actuator, left to make up the difference,")
    w("runs out along its capacity curve (the spool against its stop); in the linear model the lower")
    w("table plays the whole 293 mm and the upper actuator stays near the centre.")
    w("")
    w("![envelope, Taft case 10](figures/envelope_taft_case10.png)")
    return "\n".join(L) + "\n"


def write_hydraulics_section(cli, motions, data):
    """§8 of docs/RESULTS.md, in place (the rest of the page untouched; its figures: fig_envelopes)."""
    RESULTS.write_text(replace_section(RESULTS.read_text(), HYDRAULICS_HEADING, hydraulics_section(cli, motions, data)))


def fig_table3(table, made):
    fig, ax = plt.subplots(figsize=(11, 2.2 + 0.35 * len(table["rows"])))
    ax.axis("off")
    labels = [h.replace(" (", "\n(").replace("max ", "max\n").replace(" > ", "\n> ").replace(" E", "\nE")
              .replace("95 % band", "95 %\nband") for h in table["header"]]
    tab = ax.table(cellText=table["rows"], colLabels=labels, loc="center", cellLoc="center")
    for (row, _), cell in tab.get_celld().items():
        if row == 0:
            cell.set_height(0.28)
    tab.auto_set_font_size(False)
    tab.set_fontsize(8)
    tab.scale(1, 1.5)
    ax.set_title("Table 3 analogue: time compression (Taft; EHST and DLST strategy 1)")
    savefig(fig, "table3_time_compression.png", made)


# --------------------------------------------------------------------------- FMU comparison

def fmu_comparison(fmu_path, taft, cli_run, data):
    import fmpy

    private = Path(data) / "DLST.fmu"  # a copy, so a concurrent re-package cannot change it mid-run
    shutil.copyfile(fmu_path, private)
    md = fmpy.read_model_description(str(private))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    t = cli_run["time"]
    n, dt = len(t), t[1] - t[0]
    res = fmpy.simulate_fmu(str(private), start_values={"signal.file": str(taft)}, step_size=dt,
                            output_interval=dt, stop_time=(n - 1) * dt, output=outputs)
    if len(res) < n or np.abs(res["time"][:n] - t).max() > 1e-9:
        sys.exit(f"the FMU's output grid ({len(res)} points) is not the CLI's ({n} points at {dt} s)")
    worst, worst_name = 0.0, ""
    for name in cli_run:
        if name == "time":
            continue
        if name not in outputs:
            sys.exit(f"the FMU has no output {name}")
        peak = np.abs(cli_run[name]).max()
        diff = np.abs(res[name][:n] - cli_run[name]).max()
        rel = diff / peak if peak > 0 else diff
        if rel > worst:
            worst, worst_name = rel, name
    if not worst <= FMU_TOLERANCE:
        sys.exit(f"DLST.fmu and the CLI disagree: {worst_name} differs by {worst:.3e} of its peak "
                 f"(tolerance {FMU_TOLERANCE}); is {fmu_path} built from this source?")
    return res, worst, worst_name


# --------------------------------------------------------------------------- RESULTS.md

def pct(x):
    return f"{100 * x:.2f} %"


def mm(x):
    return f"{1e3 * x:.2f} mm"


def diff_text(ours, paper, unit):
    d = ours - paper
    rel = d / paper * 100
    return f"{d:+.2f} {unit} ({rel:+.0f} %)"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cli", help="the dlst binary (default: build it with cargo --release)")
    ap.add_argument("--fmu", default=str(REPO / "target/fmu/DLST.fmu"),
                    help="DLST.fmu for the FMU figure (built with the packager if missing)")
    ap.add_argument("--motions", help="ground-motion folder (default: $DLST_MOTIONS)")
    ap.add_argument("--data", default=str(REPO / "out/paper"), help="folder for the intermediate CSVs")
    ap.add_argument("--section8", action="store_true",
                    help="only docs/RESULTS.md §8 (linear vs nonlinear hydraulics) and its envelope figures")
    args = ap.parse_args()
    started = time.perf_counter()

    motions = motions_dir(args.motions)
    missing = [f for f in RECORDS.values() if not (motions / f).is_file()]
    if missing:
        sys.exit(f"records missing in {motions}: {', '.join(missing)} (set --motions or DLST_MOTIONS)")
    taft = motions / RECORDS["taft"]
    data = Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    binary = Path(args.cli) if args.cli else build_cli()
    cli = Cli(binary, motions, data)
    if args.section8:
        made = []
        fig_envelopes(cli, made)
        write_hydraulics_section(cli, motions, data)
        print(f"wrote {RESULTS.relative_to(REPO)} §8 and {', '.join(made)} to {FIGURES.relative_to(REPO)}")
        return

    # 1. Parameter studies: every case × record × variant.
    cases_csv = data / "cases.csv"
    t0 = time.perf_counter()
    summary = cli("cases", "--motions", str(motions), "--out", str(cases_csv), "--no-progress")
    cases_seconds = time.perf_counter() - t0
    print(summary.strip().splitlines()[0])
    rows = read_rows(cases_csv)

    # 2. Taft time series at the defaults (case 3, c = 5).
    ts, met = {}, {}
    for v, flags in VARIANT_FLAGS.items():
        ts[v], met[v] = cli.run(f"taft_{v}", "taft", *flags)
    design_text = cli("design")
    (data / "design.txt").write_text(design_text)

    # 3. Time compression: the reference band and motion at c = 1, 2.5, 5 (cases 10, 11, 3).
    comp = {}
    for case, c in [(10, 1.0), (11, 2.5), (3, 5.0)]:
        series, ehst_row = cli.run(f"taft_case{case}_ehst", "taft", "--case", str(case), *VARIANT_FLAGS["ehst"])
        s1 = pick(rows, case=str(case), record="taft", variant="s1")[0]
        s2 = pick(rows, case=str(case), record="taft", variant="s2")[0]
        dt = series["time"][1]
        high = np.sum(series["ref.a_high"] ** 2) / np.sum(series["ref.a"] ** 2)
        comp[c] = dict(ehst=ehst_row, s1=s1, s2=s2, band=energy_band(series["ref.a"], dt),
                       high=high, duration=len(series["time"]) * dt)

    # 4. The compression at which our EHST moves the paper's 60.05 mm (bisection on log c).
    def ehst_u(c):
        return fnum(cli.metrics("search_ehst", "taft", *VARIANT_FLAGS["ehst"],
                                "--set", f"signal.compression={c:.12g}")["max_u1"])
    lo, hi = 1.0, 5.0
    for _ in range(30):
        mid = math.sqrt(lo * hi)
        if 1e3 * ehst_u(mid) > PAPER["ehst_max_u_mm"]:
            lo = mid
        else:
            hi = mid
    c_star = math.sqrt(lo * hi)
    at_c = {v: cli.metrics(f"taft_cstar_{v}", "taft", *VARIANT_FLAGS[v], "--set", f"signal.compression={c_star:.12g}")
            for v in ("ehst", "s1", "s2")}

    # 5. DLST.fmu in fmpy against the CLI (Taft, strategy 1).
    fmu_path = Path(args.fmu)
    if not fmu_path.is_file():
        build_fmu(fmu_path)
    fmu_res, fmu_worst, fmu_worst_name = fmu_comparison(fmu_path, taft, ts["s1"], data)
    print(f"DLST.fmu vs CLI: largest difference {fmu_worst:.2e} of the peak ({fmu_worst_name})")

    # 6. Figures.
    made = []
    f_split = fnum(met["s1"]["f_split"])
    fig_force_spectra(ts, f_split, made)
    fig_ehst_motion(ts, made)
    fig_displacements(ts["s1"], "Fig. 14 analogue: DLST table displacements, strategy 1 (Taft, c = 5)",
                      "fig14_dlst_displacements.png", made)
    fig_partial_accelerations(ts, made)
    fig_sweep(rows, [1, 2, 3, 4, 5], "mass_ratio", "mass ratio m2/m1",
              "Fig. 16 analogue: E vs mass ratio (cases 1-5)", "fig16_E_vs_mass_ratio.png", made, logx=True)
    fig_sweep(rows, [6, 7, 3, 8, 9], "k_ratio", "isolation stiffness k_iso/k0",
              "Fig. 17 analogue: E vs isolation stiffness (cases 6-9, 3)", "fig17_E_vs_isolation.png", made, logx=True)
    fig_displacements(ts["s2"], "Fig. 18 analogue: DLST table displacements, strategy 2 (Taft, c = 5)",
                      "fig18_strategy2_displacements.png", made)
    fig_strategy2_accelerations(ts, made)
    table3 = {
        "header": ["c", "duration (s)", "95 % band (Hz)", "energy > f_split", "EHST max u (mm)", "EHST E",
                   "DLST max u1 (mm)", "max u2−u1 (mm)", "E upper", "E lower", "s2 E upper", "lower spool"],
        "rows": [],
    }
    for c in (1.0, 2.5, 5.0):
        x = comp[c]
        table3["rows"].append([
            f"{c:g}", f"{x['duration']:.2f}", f"{x['band']:.2f}", f"{100 * x['high']:.1f} %",
            f"{1e3 * fnum(x['ehst']['max_u1']):.1f}", pct(fnum(x["ehst"]["E_table"])),
            f"{1e3 * fnum(x['s1']['max_u1']):.1f}", f"{1e3 * fnum(x['s1']['max_rel']):.2f}",
            pct(fnum(x["s1"]["E_table"])), pct(fnum(x["s1"]["E_lower"])), pct(fnum(x["s2"]["E_table"])),
            f"{fnum(x['s1']['lower_spool']):.2f}",
        ])
    fig_table3(table3, made)
    fig_fmu(fmu_res, ts["s1"], fmu_worst, made)
    fig_envelopes(cli, made)

    write_results(rows, met, comp, c_star, at_c, table3, made, design_text, fmu_worst, fmu_worst_name, ts)
    # 7. Drive iteration (its own script, so that it can be regenerated alone).
    sys.path.insert(0, str(REPO / "scripts"))
    import drive_iteration

    drive_iteration.update_results(binary, motions, data / "drive")
    write_hydraulics_section(cli, motions, data)
    total = time.perf_counter() - started
    print(f"wrote {len(made)} figures to {FIGURES.relative_to(REPO)} and {RESULTS.relative_to(REPO)}")
    print(f"dlst cases (full, {len(rows)} runs): {cases_seconds:.2f} s; all CLI calls: {cli.seconds:.2f} s; "
          f"script total: {total:.2f} s")


def trend_numbers(rows, rec="taft"):
    def e(case, variant, key):
        r = pick(rows, case=str(case), record=rec, variant=variant)[0]
        return fnum(r[key]) if r["status"] in HAS_METRICS else None

    s1_up = [e(c, "s1", "E_table") for c in range(1, 6)]
    s1_low = [e(c, "s1", "E_lower") for c in range(1, 6)]
    s2_up = [e(c, "s2", "E_table") for c in range(1, 6)]
    iso = {}
    for v in ("s1", "s2"):
        for key in ("E_table", "E_lower"):
            base = e(3, v, key)
            iso[(v, key)] = max(abs(e(c, v, key) - base) for c in (6, 7, 8, 9))
    beats = []
    for c in range(1, 12):
        a, b = e(c, "s1", "E_table"), e(c, "s2", "E_table")
        if a is not None and b is not None:
            beats.append(a < b)
    return dict(s1_up=s1_up, s1_low=s1_low, s2_up=s2_up, iso=iso, beats=beats,
                s2_unstable=[c for c in range(1, 12) if e(c, "s2", "E_table") is None])


def write_results(rows, met, comp, c_star, at_c, table3, made, design_text, fmu_worst, fmu_worst_name, ts):
    m = {v: {k: fnum(x) for k, x in r.items() if k not in ("record", "variant", "status", "message", "base_compensation", "hydraulics")}
         for v, r in met.items()}
    tr = trend_numbers(rows)
    bw = [l.split() for l in design_text.splitlines() if l.strip().startswith("upper.bandwidth")]
    upper_bw_hz = float(bw[0][1]) / (2 * math.pi) if bw else math.nan
    ok = [r for r in rows if r["status"] in HAS_METRICS]
    flagged = [r for r in rows if r["status"] == "over-capacity"]
    unstable = [r for r in rows if r["status"] == "unstable"]
    L = []
    w = L.append
    w("# Results: the paper's numbers beside ours")
    w("")
    w("Generated by `scripts/reproduce_paper.py` from the `dlst` command-line tool (do not edit by hand;")
    w("rerun the script). Model: `docs/MODEL.md` with its default parameters (§7) — a")
    w("**reconstruction**: the paper's Table 1 (hydraulic parameters) and Table 2 (cases) were not available,")
    w("so every comparison with the paper below compares two different parameter sets. Records: the four")
    w("PEER records of the paper (Taft RSN15 TAF021, Loma Prieta RSN753 CLS000, El Centro")
    w("RSN6 ELC180, Kobe RSN1106 KJM000), scaled to 8 m/s², compressed c = 5 unless stated, split at 15 Hz.")
    w(f"`dlst cases` ran {len(rows)} runs (11 cases × 4 records × 4 variants): {len(ok)} with metrics"
      f" ({len(flagged)} of them over a capacity, see section 5), {len(unstable)} unstable"
      f" ({', '.join(sorted({'case ' + r['case'] + ' ' + r['variant'] for r in unstable}))}, on every record).")
    w("")
    w("## 1. The numbers the paper reports (docs/MODEL.md §8), Taft")
    w("")
    w("| quantity | paper | ours (c = 5) | difference | ours at c = %.2f | why they differ |" % c_star)
    w("|---|---|---|---|---|---|")
    e_u = m["ehst"]["max_u1"]
    w(f"| EHST max displacement | {PAPER['ehst_max_u_mm']:.2f} mm | {mm(e_u)} | "
      f"{diff_text(1e3 * e_u, PAPER['ehst_max_u_mm'], 'mm')} | {mm(fnum(at_c['ehst']['max_u1']))} | "
      "the displacement is set by the record, its PGA scaling and the compression, hardly by the table; ours falls "
      f"≈ 1/c² (293 / 48 / 12.7 mm at c = 1 / 2.5 / 5) and c ≈ {c_star:.2f} gives the paper's 60.05 mm. This suggests "
      "the paper compressed Taft less than docs/MODEL.md's reconstructed c = 5 (Table 2 is not available), or processed "
      "the record differently |")
    w(f"| DLST strategy 1, E upper | {PAPER['s1_E_upper']:.2f} % | {pct(m['s1']['E_table'])} | "
      f"{diff_text(100 * m['s1']['E_table'], PAPER['s1_E_upper'], 'pp')} | {pct(fnum(at_c['s1']['E_table']))} | "
      "the reconstructed Table 1 (valve frequencies 100/200 Hz, Vt, Kce) and TVC targets (ωa = 50 rad/s) give an "
      f"upper loop with a −3 dB bandwidth of {upper_bw_hz:.0f} Hz (`dlst design`); the paper's 0.19 % implies a faster "
      "or better-damped upper loop than ours: other Table 1 values or TVC targets (we cannot tell which). The upper table also inherits the lower "
      "table's tracking error, which the base-compensated feedforward of docs/MODEL.md §5 cancels only in part "
      f"(without it: {100 * m['s1-nobc']['E_table']:.1f} %) |")
    w(f"| DLST strategy 1, E lower | {PAPER['s1_E_lower']:.2f} % | {pct(m['s1']['E_lower'])} | "
      f"{diff_text(100 * m['s1']['E_lower'], PAPER['s1_E_lower'], 'pp')} | {pct(fnum(at_c['s1']['E_lower']))} | "
      "close. Our lower-table error grows steeply with the mass ratio (3.7 → 38 %, §1 trends), i.e. it is set by "
      "the upper table's reaction on the lower table, which its loop (designed for m1 alone, docs/MODEL.md §3) does "
      "not know; the paper's mass ratio and hydraulics (Tables 1, 2) are reconstructions |")
    w(f"| DLST strategy 2, max u1 | {PAPER['s2_max_u1_mm']:.2f} mm | {mm(m['s2']['max_u1'])} | "
      f"{diff_text(1e3 * m['s2']['max_u1'], PAPER['s2_max_u1_mm'], 'mm')} | {mm(fnum(at_c['s2']['max_u1']))} | "
      "as the EHST displacement: set by the compression; at the c that matches the EHST it matches too |")
    w(f"| DLST strategy 2, max(u1 − u2) | {PAPER['s2_max_rel_mm']:.2f} mm | {mm(m['s2']['max_rel'])} | "
      f"{diff_text(1e3 * m['s2']['max_rel'], PAPER['s2_max_rel_mm'], 'mm')} | {mm(fnum(at_c['s2']['max_rel']))} | "
      "the upper stroke depends on the high-frequency content above f_split and on the upper loop's dynamics "
      "(reconstructed Table 1); same order of magnitude |")
    w("")
    ratio = PAPER["s1_E_upper"] / (100 * m["s1"]["E_table"])
    w(f"Where we do not match: the paper's **{PAPER['s1_E_upper']} %** upper-table error is ≈ {1 / ratio:.0f} times smaller than")
    w(f"ours ({pct(m['s1']['E_table'])}; {pct(fnum(at_c['s1']['E_table']))} at c = {c_star:.2f}). Nothing in docs/MODEL.md explains it, and we did")
    w("not tune parameters to reach it (that would be fitting an unknown Table 1). With c chosen so that our")
    w(f"EHST moves the paper's 60.05 mm, strategy 2's max u1 ({mm(fnum(at_c['s2']['max_u1']))}) and max(u1 − u2)")
    w(f"({mm(fnum(at_c['s2']['max_rel']))}) come out close to the paper's 60.19 mm and 0.55 mm — consistent with the")
    w("guess that the paper compressed the record less, but one fitted parameter explaining three numbers")
    w("is evidence, not proof. The accuracy differences remain and point to the hydraulic and control")
    w("parameters we had to reconstruct.")
    w("")
    w("### Trends the paper reports")
    w("")
    fmt = lambda xs: " → ".join("unstable" if x is None else f"{100 * x:.2f}" for x in xs)
    w("| trend (paper) | docs/MODEL.md §8 (independent model) | ours (Taft) | holds? |")
    w("|---|---|---|---|")
    w(f"| lower-table error grows with the mass ratio | 3.7 → 38 % | {fmt(tr['s1_low'])} % (m2/m1 = 0.25 … 4, strategy 1) | "
      f"{'yes' if all(b > a for a, b in zip(tr['s1_low'], tr['s1_low'][1:])) else 'NO'} |")
    up = [x for x in tr["s1_up"] if x is not None]
    w(f"| the upper table stays flat | 1.2–1.9 % | {100 * min(up):.2f}–{100 * max(up):.2f} % ({fmt(tr['s1_up'])}) | "
      f"{'yes' if max(up) - min(up) < 0.01 else 'NO'} |")
    w(f"| strategy 2: upper error grows, unstable at m2/m1 = 4 | 4.5 → 10.7 %, unstable at 4 | {fmt(tr['s2_up'])} % | "
      f"{'yes' if tr['s2_up'][-1] is None else 'NO'} |")
    iso = tr["iso"]
    w(f"| isolation stiffness has little effect (k_iso × 0.25 … 4) | < 0.3 pp | upper: ≤ {100 * iso[('s1', 'E_table')]:.2f} pp "
      f"(s1), ≤ {100 * iso[('s2', 'E_table')]:.2f} pp (s2); lower: ≤ {100 * iso[('s1', 'E_lower')]:.2f} pp (s1), "
      f"≤ {100 * iso[('s2', 'E_lower')]:.2f} pp (s2) | "
      f"{'yes' if max(iso.values()) < 0.003 else 'yes for the upper table; the strategy-1 lower table moves up to %.2f pp at k_iso × 4, above the 0.3 pp of docs/MODEL.md §8' % (100 * iso[('s1', 'E_lower')])} |")
    beats_all = {rec: trend_numbers(rows, rec)["beats"] for rec in RECORDS}
    w(f"| strategy 1 beats strategy 2 | yes | upper E lower with strategy 1 in {sum(tr['beats'])} of {len(tr['beats'])} "
      f"Taft cases where both are stable; all records: {sum(sum(b) for b in beats_all.values())} of "
      f"{sum(len(b) for b in beats_all.values())} | {'yes' if all(all(b) for b in beats_all.values()) else 'NO'} |")
    w("")
    w("## 2. Beside the independent re-implementation of docs/MODEL.md (§8 table), Taft, c = 5")
    w("")
    w("| run | E upper / table: §8 → ours | E lower: §8 → ours | max abs(u2 − u1): §8 → ours | max abs(u1): §8 → ours |")
    w("|---|---|---|---|---|")
    for v in ("ehst", "s1", "s1-nobc", "s2"):
        ref = REIMPL[v]
        mv = m[v]
        cells = []
        for want, got, scale, unit in [(ref[0], mv["E_table"], 100, "%"), (ref[1], mv.get("E_lower"), 100, "%"),
                                       (ref[2], mv.get("max_rel"), 1e3, "mm"), (ref[3], mv["max_u1"], 1e3, "mm")]:
            if want is None:
                cells.append("–")
            else:
                cells.append(f"{want:g} → {scale * got:.2f} {unit} ({scale * got - want:+.2f})")
        w(f"| {VARIANT_LABEL[v]} | " + " | ".join(cells) + " |")
    w("")
    w("Every number agrees within the few tenths of a percent (and 0.1 mm) that docs/MODEL.md §8 asks for; these")
    w("are also asserted by `tests/paper_taft.rs` and `tests/python/test_taft.py`.")
    w("")
    w("## 3. Time compression (Table 3 analogue), Taft")
    w("")
    w("| " + " | ".join(table3["header"]) + " |")
    w("|" + "---|" * len(table3["header"]))
    for r in table3["rows"]:
        w("| " + " | ".join(r) + " |")
    w("")
    w("Larger compression moves the record's energy up in frequency (the 95 % band scales with c) and")
    w("shrinks the displacement ≈ 1/c² (docs/MODEL.md §8: 293 / 48 / 12.7 mm). Without compression Taft needs")
    w(f"{mm(fnum(comp[1.0]['ehst']['max_u1']))} of the 250 mm lower stroke — it does not fit; that is why the")
    w("record is compressed. The upper stroke stays below its 25 mm in every case (see §5).")
    w("")
    w("![Table 3 analogue](figures/table3_time_compression.png)")
    w("")
    w("## 4. Figures")
    w("")
    w("The paper's figures were not available to us; docs/MODEL.md §6 ties Figs. 11 and 13 to the force spectra,")
    w("the other numbers are assigned by content in the order the issue lists them, so the numbering of Figs.")
    w("12 and 14–19 is our guess. All are Taft at c = 5 unless the title says otherwise.")
    w("")
    captions = {
        "fig11_ehst_force_spectrum.png": "EHST actuator force spectrum: one actuator makes the whole band.",
        "fig12_ehst_table_motion.png": "EHST table displacement and acceleration (target vs achieved).",
        "fig13_dlst_force_spectra.png": "DLST lower and upper actuator force spectra, strategy 1, with the EHST's.",
        "fig14_dlst_displacements.png": "DLST table displacements, strategy 1: the lower table makes the long stroke, the upper actuator's stroke is u2 − u1.",
        "fig15_partial_accelerations.png": "Accelerations around the peak: upper table (with and without base compensation), lower table against a_low, EHST.",
        "fig16_E_vs_mass_ratio.png": "E of both tables vs the mass ratio, strategies 1 and 2, four records (cases 1–5); × marks an unstable loop.",
        "fig17_E_vs_isolation.png": "E of both tables vs the isolation stiffness (cases 6–9 and 3).",
        "fig18_strategy2_displacements.png": "DLST table displacements, strategy 2.",
        "fig19_strategy2_accelerations.png": "Strategy 2 vs 1 around the peak; strategy 2's upper loop tracks a_high relative to the lower table.",
        "table3_time_compression.png": "Time-compression table (also in §3).",
        "fmu_vs_cli.png": f"DLST.fmu run in fmpy overlaid on `dlst run` (Taft, strategy 1): largest difference over all outputs {fmu_worst:.1e} of the output's peak ({fmu_worst_name}); the script fails above 1e-9.",
    }
    for name in made:
        if name == "table3_time_compression.png":
            continue
        w(f"**{name}** — {captions.get(name, '')}")
        w("")
        w(f"![{name}](figures/{name})")
        w("")
    w("## 5. Capacities and things a reader should know")
    w("")
    s1 = m["s1"]
    w(f"- Demands of the default DLST (strategy 1, Taft): lower actuator {1e-3 * s1['lower_force']:.0f} of "
      f"{1e-3 * s1['lower_force_cap']:.0f} kN, spool {s1['lower_spool']:.2f}; upper actuator "
      f"{1e-3 * s1['upper_force']:.0f} of {1e-3 * s1['upper_force_cap']:.0f} kN, flow "
      f"{1e3 * s1['upper_flow']:.2f} of {1e3 * s1['upper_flow_cap']:.2f} L/s, spool {s1['upper_spool']:.2f}.")
    over = [r for r in ok if r["variant"] in ("s1", "s2") and fnum(r["upper_spool"]) > 1]
    over_nobc = [r for r in ok if r["variant"] == "s1-nobc" and fnum(r["upper_spool"]) > 1]
    if over or over_nobc:
        listed = ", ".join(f"case {r['case']} {r['record']} {r['variant']} ({fnum(r['upper_spool']):.2f})" for r in over)
        w(f"- These runs use the linear model (`hydraulics = linear`, the default), which does not saturate the valve (§8 shows the nonlinear one, which does). {len(over)} base-compensated DLST runs ask the upper "
          f"spool to open beyond 1 (fully open), i.e. for more flow than the valve has: {listed or 'none'}; so do "
          f"{len(over_nobc)} of the {sum(r['variant'] == 's1-nobc' for r in ok)} runs without base compensation. Those accuracies are not achievable with the "
          "reconstructed valve (a real table would saturate, as `hydraulics = nonlinear` does, or need a larger upper valve).")
    over_low = [r for r in ok if fnum(r["lower_spool"]) > 1]
    if over_low:
        w(f"- The lower spool exceeds 1 in {len(over_low)} runs ("
          f"{', '.join(sorted({'case ' + r['case'] + ' ' + r['record'] + ' ' + r['variant'] for r in over_low}))}).")
    over_stroke = [r for r in ok if fnum(r["lower_stroke"]) > fnum(r["lower_stroke_cap"])]
    listed = ", ".join(f"case {r['case']} {r['record']} {r['variant']} ({1e3 * fnum(r['lower_stroke']):.0f} mm)"
                       for r in over_stroke)
    w(f"- The lower stroke (250 mm) is exceeded in {len(over_stroke)} runs: {listed or 'none'}.")
    dl = [r for r in ok if r["upper_stroke"]]
    big = max(dl, key=lambda r: fnum(r["upper_stroke"]))
    w(f"- The upper stroke (25 mm) is never exceeded; the largest demand is {1e3 * fnum(big['upper_stroke']):.2f} mm "
      f"(case {big['case']} {big['record']} {big['variant']}), the largest with base compensation "
      f"{1e3 * max(fnum(r['upper_stroke']) for r in dl if r['variant'] != 's1-nobc'):.2f} mm.")
    s1ts = ts["s1"]
    dt = s1ts["time"][1]
    A = np.fft.rfft(s1ts["lower.a"])
    f = np.fft.rfftfreq(len(s1ts["lower.a"]), dt)
    above = float((np.abs(A[f > 15.0]) ** 2).sum() / (np.abs(A) ** 2).sum())
    A[f > 15.0] = 0
    low_passed = np.fft.irfft(A, len(s1ts["lower.a"]))
    ref_low = s1ts["ref.a_low"]
    nrmse_lp = nrmse(low_passed, ref_low)
    w(f"- E compares spectral magnitudes only, so it ignores phase. The time-domain NRMSE of the lower table "
      f"(strategy 1, Taft) is {pct(s1['NRMSE_lower'])} against E = {pct(s1['E_lower'])}: {100 * above:.0f} % of the "
      "lower table's acceleration energy lies above f_split (Fig. 15: the lower table follows much of the whole "
      "record, not only a_low — the upper actuator and the isolation layer between the tables couple them), and even with that "
      f"part removed the NRMSE is {100 * nrmse_lp:.0f} %. The NRMSE of every run is in the CSV of `dlst cases`.")
    nobc = [fnum(pick(rows, case=str(c), record="taft", variant="s1-nobc")[0]["E_table"]) for c in range(1, 6)]
    w(f"- Without base compensation (docs/MODEL.md §5) the upper table's error is {pct(m['s1-nobc']['E_table'])} on "
      f"Taft at m2/m1 = 1 and {fmt(nobc)} % over m2/m1 = 0.25 … 4: the upper actuator only makes motion relative "
      "to the moving lower table, so feedforward on the absolute reference counts the lower table's motion twice.")
    w("")
    w("## 6. TVC design (`dlst design`, docs/MODEL.md §7 defaults)")
    w("")
    w("```")
    w(design_text.rstrip())
    w("```")
    w("")
    w("## Reproduce")
    w("")
    w("```sh")
    w(".venv/bin/python scripts/reproduce_paper.py   # builds the CLI (and DLST.fmu if missing)")
    w("```")
    w("")
    RESULTS.write_text("\n".join(L) + "\n")


if __name__ == "__main__":
    main()
