"""The "Drive iteration" section of docs/RESULTS.md and its figures, from `dlst iterate`.

    .venv/bin/python scripts/drive_iteration.py [--cli PATH] [--motions DIR] [--data DIR]

For each of the four records and each table (DLST strategy 1 at the defaults, EHST; 5 iterations
at g = 0.8; and DLST strategy 1 with nonlinear servo-hydraulics, 8 iterations), runs `dlst iterate`
(identification with the default noise) and tabulates the
per-iteration errors, the best drive's laboratory metrics (all computed by the CLI) and the content
the table cannot follow; checks the targets; draws docs/figures/drive_iteration.png (convergence,
matplotlib) and docs/figures/drive_iteration_taft.png (the CLI's own --png). The section replaces
the one in docs/RESULTS.md (inserted before "## Reproduce"); scripts/reproduce_paper.py calls
`update_results` too, so a full regeneration keeps it.
"""
import argparse
import csv
import math
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from project import REPO, build_cli, motions_dir, replace_section  # noqa: E402

FIGURES = REPO / "docs" / "figures"
RESULTS = REPO / "docs" / "RESULTS.md"
RECORDS = {"taft": "Taft", "el-centro": "El Centro", "loma-prieta": "Loma Prieta", "kobe": "Kobe"}
TABLES = {
    "s1": ("DLST strategy 1", []),
    "ehst": ("EHST", ["--layout", "ehst"]),
    "nl": ("DLST strategy 1, nonlinear hydraulics", ["--set", "hydraulics=nonlinear", "--iterations", "8"]),
}
# The linear tables' iterations, and the nonlinear one's.
ITERATIONS = {"s1": 5, "ehst": 5, "nl": 8}
# Near a capacity: Taft at 12 m/s² with nonlinear hydraulics, where the iteration stops at a limit.
CAPACITY_RUN = ("taft", "nl12", ["--set", "hydraulics=nonlinear", "--set", "signal.pga=12", "--iterations", "8"])
HEADING = "## 7. Drive iteration"
# The targets of the drive iteration (fractions): DLST E, raw and aligned NRMSE, spectrum share
# 0.02–2 s; EHST raw NRMSE; nonlinear hydraulics raw NRMSE.
TARGETS = {"E": 2e-4, "NRMSE": 5e-3, "NRMSE_aligned": 5e-3, "share": 0.95, "ehst_NRMSE": 1e-2, "nl_NRMSE": 5e-2}


# What limited the iteration with the specimen on, measured with scripts/iterate_with_specimen.py
# (Taft, the default 3-storey frame, iterative coupling, 5 iterations at g = 0.8); not regenerated
# here (the coupled runs take minutes): rerun that script to check it.
SPECIMEN = """**With the specimen on: what stalled the iteration.** Identified at the bare table's 0.25 Hz resolution
(4 s Welch segments, 40 s of noise), the coupled iteration levelled off: NRMSE 35.5 % (the target as drive),
20.0 %, 19.1 %, 19.0 %, 19.0 %, 18.9 % (iterations 0–5). The residual error was 99.9 % in 7–9 Hz: the
first mode of the frame (7.92 Hz, ζ = 2 %) makes a sharp antiresonance of the table with the specimen on
(|H| down to 0.44, the phase swinging by 60°) whose half-power band, 2ζ·f = 0.32 Hz, is narrower than the
resolution, and whose decay, 1/(ζ·ω) = 1 s, is not short against a 4 s segment. Welch smeared it: the
coherence fell to 0.89 / 0.79 / 0.85 at 7.57 / 7.81 / 8.06 Hz, below the update's 0.9, so the drive was not
corrected where the target has 14 % of its energy. (The identification was with the specimen on, the
coupling converged, and the achieved signal is the specimen table's: the delay left was 0.09 ms.) Lowest
coherence in 7–9 Hz from the same noise run: 0.79 at 0.25 Hz, 0.895 at 0.125 Hz, 0.968 at 0.0625 Hz. The
script now identifies at 0.0625 Hz (16 s segments, 80 s of noise), and the iteration converges as on the
bare table: NRMSE 35.5 %, 7.29 %, 1.52 %, 0.326 %, 0.0805 %, 0.0418 % (E 0.0039 %, spectrum within ±10 %
over 100 % of the periods), against 24.9 % for the drive iterated on the bare table.
"""


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def run_all(cli, motions, data):
    """{(record, table): {"rows": per-iteration rows, "summary": name -> value}}."""
    data.mkdir(parents=True, exist_ok=True)
    out = {}
    runs = [(rec, key, flags) for rec in RECORDS for key, (_, flags) in TABLES.items()] + [CAPACITY_RUN]
    for rec, key, flags in runs:
        stem = data / f"{rec}_{key}"
        cmd = [cli, "iterate", "--record", rec, "--motions", str(motions), *flags,
               "--out", f"{stem}.drive.csv", "--table", f"{stem}.iterations.csv",
               "--summary", f"{stem}.summary.csv"]
        if rec == "taft" and key == "s1":
            cmd += ["--png", str(FIGURES / "drive_iteration_taft.png")]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
        summary = {r["name"]: r["value"] for r in read_rows(f"{stem}.summary.csv")}
        out[rec, key] = {"rows": read_rows(f"{stem}.iterations.csv"), "summary": summary}
    return out


def pct(x, digits=3):
    x = float(x)
    return "–" if math.isnan(x) else f"{100 * x:.{digits}g} %"


def figure(results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(17, 4.2), sharey=True)
    for ax, (key, (label, _)) in zip(axes, TABLES.items()):
        for i, (rec, name) in enumerate(RECORDS.items()):
            rows = results[rec, key]["rows"]
            k = [int(r["iteration"]) for r in rows]
            ax.semilogy(k, [100 * float(r["NRMSE"]) for r in rows], "o-", color=f"C{i}", label=f"{name} NRMSE")
            ax.semilogy(k, [100 * float(r["E"]) for r in rows], "s--", color=f"C{i}", ms=4, lw=0.8,
                        label=f"{name} E")
        target = {"s1": TARGETS["NRMSE"], "ehst": TARGETS["ehst_NRMSE"], "nl": TARGETS["nl_NRMSE"]}[key]
        ax.axhline(100 * target, color="k", lw=0.7, ls=":")
        if key == "s1":
            ax.axhline(100 * TARGETS["E"], color="grey", lw=0.7, ls=":")
        ax.set(xlabel="iteration (0 = the target as drive)", title=f"{label}: error against the iteration")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("error (%)")
    axes[-1].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    FIGURES.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURES / "drive_iteration.png", dpi=110)
    plt.close(fig)


def section(results):
    L = [HEADING, ""]
    w = L.append
    w("Generated by `scripts/drive_iteration.py` from `dlst iterate` (rerun it, or `scripts/reproduce_paper.py`).")
    w("Labs do not play the record itself: they iterate a *drive* offline until the table reproduces the target.")
    w("`dlst iterate` identifies the table's frequency response H (drive → specimen-table acceleration) from a")
    w("noise run with Welch H1 averaging (10 % of the target's RMS, 0.5 Hz – Nyquist, 40 s, 0.25 Hz resolution),")
    w("starts from the target and corrects the drive with `conj(H)/(|H|² + ε·max|H|²)`, ε = 1e-3, gain g = 0.8,")
    w("5 iterations, correcting only from tvc.f0 = 0.1 Hz up where the coherence is ≥ 0.9. Linear hydraulics,")
    w("default parameters, PGA 8 m/s², c = 5. Iteration 0 is the target played as it is (the TVC alone).")
    w("")
    w("The nonlinear servo-hydraulics (`--set hydraulics=nonlinear`, docs/MODEL.md §10) are iterated the same")
    w("way, 8 iterations; a step that makes the error grow is halved (a line search on g, twice at most) before")
    w("the iteration stops, and a drive beyond a capacity stops it, names the limit and keeps the best drive")
    w("within the capacities.")
    w("")
    w("Targets: DLST strategy 1 E ≤ 0.02 % (ten times below the paper's 0.19 %), raw and delay-aligned")
    w("NRMSE ≤ 0.5 %, 5 %-damped response spectrum within ±10 % over ≥ 95 % of the periods 0.02–2 s; EHST raw")
    w("NRMSE ≤ 1 %; nonlinear hydraulics raw NRMSE ≤ 5 % within 8 iterations. The spectrum share is computed on 100 log-spaced periods; the metrics CSV of `dlst run` and")
    w("`dlst cases` reports it over the whole 0.01–5 s range, this section over 0.02–2 s (and 0.01–5 s beside it).")
    w("")
    w("| record | table | iterations | E | NRMSE | delay-aligned NRMSE | delay | spectrum ±10 % (0.02–2 s / 0.01–5 s) "
      "| unreachable content | NRMSE floor | targets |")
    w("|---|---|---|---|---|---|---|---|---|---|---|")
    met_all = True
    for rec, name in RECORDS.items():
        for key, (label, _) in TABLES.items():
            s = results[rec, key]["summary"]
            f = {k: float(v) for k, v in s.items() if k != "stop"}
            if key == "s1":
                ok = (f["E"] <= TARGETS["E"] and f["NRMSE"] <= TARGETS["NRMSE"]
                      and f["NRMSE_aligned"] <= TARGETS["NRMSE_aligned"] and f["spectrum_share_0.02-2s"] >= TARGETS["share"])
            elif key == "ehst":
                ok = f["NRMSE"] <= TARGETS["ehst_NRMSE"]
            else:
                ok = f["NRMSE"] <= TARGETS["nl_NRMSE"]
            ok = ok and f["best_iteration"] <= ITERATIONS[key]
            met_all &= ok
            w(f"| {name} | {label} | {int(f['best_iteration'])} | {pct(f['E'])} | {pct(f['NRMSE'])} | "
              f"{pct(f['NRMSE_aligned'])} | {1e3 * f['delay_s']:.3g} ms | {pct(f['spectrum_share_0.02-2s'])} / "
              f"{pct(f['spectrum_share'])} | {pct(f['unreachable_share'])} | {pct(f['unreachable_floor'])} | "
              f"{'met' if ok else 'NOT met'} |")
    w("")
    w("All targets met." if met_all else "**Some targets are not met** (see the table).")
    w("")
    w("*Unreachable content* is the share of the target's energy at frequencies the drive is not corrected at:")
    w("below tvc.f0 (the signal generator's corner), where |H|² < ε·max|H|² (above the loop's reach) or the")
    w("coherence is poor. The *NRMSE floor* is the error that content leaves, plus the first sample (the table")
    w("starts at rest, so a record that does not start at zero is missed there by any drive). The iteration")
    w("stops before the floor when the error no longer falls.")
    w("")
    w("Per record, every run (E, NRMSE and delay-aligned NRMSE of the specimen table, its delay, the peak")
    w("error and the most-used capacity):")
    w("")
    for rec, name in RECORDS.items():
        w(f"**{name}**")
        w("")
        w("| table | iteration | gain | E | NRMSE | delay-aligned NRMSE | delay | peak error | capacity use |")
        w("|---|---|---|---|---|---|---|---|---|")
        for key, (label, _) in TABLES.items():
            for r in results[rec, key]["rows"]:
                w(row_line(label, r))
        stops = {TABLES[k][0]: results[rec, k]["summary"]["stop"] for k in TABLES}
        w("")
        w("Stopped: " + "; ".join(f"{k}: {v}" for k, v in stops.items()) + ".")
        w("")
    rec, key, _ = CAPACITY_RUN
    cap = results[rec, key]
    f = {k: float(v) for k, v in cap["summary"].items() if k != "stop"}
    w(f"**Near a capacity: {RECORDS[rec]} at 12 m/s², nonlinear hydraulics** (the target needs the upper valve")
    w("almost fully open; the limit the iteration names is in the last row):")
    w("")
    w("| table | iteration | gain | E | NRMSE | delay-aligned NRMSE | delay | peak error | capacity use |")
    w("|---|---|---|---|---|---|---|---|---|")
    for r in cap["rows"]:
        w(row_line("DLST strategy 1, nonlinear hydraulics", r))
    w("")
    w(f"Stopped: {cap['summary']['stop']}. The kept drive (iteration {int(f['best_iteration'])}) reaches NRMSE "
      f"{pct(f['NRMSE'])}, E {pct(f['E'])}, at {pct(f['capacity_use'])} of its most-used capacity.")
    w("")
    w("![drive iteration, all records](figures/drive_iteration.png)")
    w("")
    w("![drive iteration, Taft, DLST strategy 1 (drawn by dlst iterate --png)](figures/drive_iteration_taft.png)")
    w("")
    w("Play a drive in any master with `signal.file = drive.csv`, `signal.pga = 0`, `signal.compression = 1`.")
    w("With a flexible specimen on the table the bare-table drive is no longer right; `scripts/iterate_with_specimen.py`")
    w("iterates through DLST.fmu coupled with an OpenSees frame and compares the two drives.")
    w("")
    w(SPECIMEN)
    return "\n".join(L)


def row_line(label, r):
    """One run of an iteration table (the gain of the step that made the drive; – for the target)."""
    gain = "–" if int(r["iteration"]) == 0 else f"{float(r['gain']):.3g}"
    return (f"| {label} | {r['iteration']} | {gain} | {pct(r['E'])} | {pct(r['NRMSE'])} | {pct(r['NRMSE_aligned'])} | "
            f"{1e3 * float(r['delay_s']):.3g} ms | {float(r['peak_error']):.3g} m/s² | {pct(r['capacity_use'], 4)} |")


def update_results(cli, motions, data):
    results = run_all(str(cli), motions, Path(data))
    figure(results)
    RESULTS.write_text(replace_section(RESULTS.read_text(), HEADING, section(results)))
    return results


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cli", help="the dlst binary (default: build it with cargo --release)")
    ap.add_argument("--motions", help="ground-motion folder (default: $DLST_MOTIONS)")
    ap.add_argument("--data", default=str(REPO / "out" / "drive"), help="folder for the drives and CSVs")
    args = ap.parse_args()
    motions = motions_dir(args.motions)
    cli = args.cli or build_cli()
    update_results(cli, motions, args.data)
    print(f"wrote {RESULTS.relative_to(REPO)} ({HEADING[3:]}) and figures/drive_iteration*.png")


if __name__ == "__main__":
    main()
