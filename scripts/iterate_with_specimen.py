"""Drive iteration with a specimen on the table: DLST.fmu (fmpy) coupled with an OpenSeesPy frame.

    .venv/bin/python scripts/iterate_with_specimen.py [--record PATH] [--iterations 5] [--gain 0.8]
        [--resolution 0.0625] [--noise-duration 80] [--masses ...] [--stiffnesses ...]
        [--set NAME=VALUE] [--out out/specimen] [--png FILE]

Why. A drive iterated on the bare table does not reproduce the target once a flexible specimen
stands on it: the specimen pushes back (control–structure interaction) and changes the table's
frequency response. Labs therefore iterate with the specimen (or a dummy) mounted. This script
does exactly that on the model: the table is DLST.fmu, the specimen the OpenSees shear frame of
scripts/cosim_opensees.py (whose coupling functions are imported, not copied), and every piece of
signal processing — identification, the drive update, every metric — is the `dlst` CLI's
(`dlst identify`, `dlst iterate`, `dlst drive-update`), so there is one implementation of each.

Steps (all drives are records in table time, played with signal.pga = 0, signal.compression = 1):
1. target: the FMU's ref.a for the record (scaled and compressed as the FMU does);
2. bare-table drive: `dlst iterate` on the target with the table alone (the Rust model of the same
   FMU parameters);
3. identification with the specimen on: the noise of `dlst identify --write-noise` played through
   the coupled FMU + OpenSees, H estimated with `dlst identify --from-run` at a resolution that
   resolves the specimen's modes (see RESOLUTION);
4. iteration with the specimen on: the coupled run of each drive, `dlst drive-update` for the next
   one; an iteration that makes the error grow stops it and the best drive is kept;
5. side by side: the specimen-table motion with the target itself, the bare-table drive and the
   drive iterated with the specimen on (laboratory metrics from `dlst drive-update --report`).
"""
import argparse
import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from project import build_cli  # noqa: E402
from cosim_opensees import (  # noqa: E402
    REPO, SCHEMES, TableFMU, comm_times, cosimulate, fmu_arguments, frame_arguments, frame_from, start_values_from,
)

DRIVE_PLAYBACK = {"signal.pga": 0.0, "signal.compression": 1.0}
# The identification resolves the specimen's lightly damped modes: the half-power band of a mode is
# 2ζ·f wide (0.32 Hz for the default frame's 7.9 Hz mode at ζ = 2 %), and Welch segments that are
# short against the mode's decay (1/(ζ·ω) = 1 s) smear its antiresonance on the table — a biased H
# and a coherence below the update's 0.9 there, so that band is left uncorrected and the error
# levels off (23 % NRMSE at 0.25 Hz). 0.0625 Hz (16 s segments) resolves it; 80 s of noise give
# nine half-overlapping segments.
RESOLUTION = 0.0625
NOISE_DURATION = 80.0
METRICS = ("E", "NRMSE", "NRMSE_aligned", "delay_s", "peak_error", "correlation", "pga_error", "spectrum_share",
           "spectrum_share_0.02-2s")


class Cli:
    """Runs `dlst`; a failure stops the script with the CLI's message."""

    def __init__(self, binary: str):
        self.binary = binary

    def __call__(self, *args) -> str:
        p = subprocess.run([self.binary, *map(str, args)], capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"dlst {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
        return p.stdout + p.stderr

    def metrics(self, target: Path, achieved: Path, report: Path) -> dict:
        """The laboratory metrics of `achieved` against `target` (`dlst drive-update --report`)."""
        self("drive-update", "--target", target, "--achieved", achieved, "--report", report)
        with open(report, newline="") as f:
            row = next(csv.DictReader(f))
        return {k: float(row[k]) for k in METRICS}


def write_record(path: Path, dt: float, values: np.ndarray) -> Path:
    """A two-column record (time s, acceleration m/s²): what the FMU reads as signal.file."""
    t = np.arange(len(values)) * dt
    np.savetxt(path, np.column_stack([t, values]), delimiter=",", header="time,accel", comments="", fmt="%.17g")
    return path


def read_record(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1)[:, 1]


def settings_flags(start_values: dict) -> list:
    """FMU start values as `dlst --set` flags (the record and its scaling stay with the caller)."""
    skip = {"signal.file", "signal.pga", "signal.compression"}
    flags = []
    for name, value in start_values.items():
        if name not in skip:
            flags += ["--set", f"{name}={str(value).lower() if isinstance(value, bool) else value}"]
    return flags


class Lab:
    """The coupled table + specimen, run for one drive at a time on the drive's sample grid."""

    def __init__(self, fmu: str, frame, start_values: dict, scheme: str):
        self.fmu, self.frame, self.start_values, self.scheme = fmu, frame, start_values, scheme

    def play(self, drive: Path, n: int, dt: float) -> np.ndarray:
        """table.a of the coupled run of `drive` (n samples every dt)."""
        values = {**self.start_values, **DRIVE_PLAYBACK, "signal.file": str(drive.resolve())}
        t = comm_times(n * dt, dt)[:n]
        run = cosimulate(self.fmu, self.frame, values, t, scheme=self.scheme, label=drive.stem)
        return run.base_a


def target_of(fmu: str, start_values: dict) -> tuple:
    """(dt, ref.a) of the FMU for the record: the target every drive is iterated towards."""
    probe = TableFMU(fmu, start_values, "probe")
    dt, duration = probe.real("signal.sample_step"), probe.real("signal.duration")
    probe.close()
    n = int(round(duration / dt))
    table = TableFMU(fmu, start_values, "target")
    ref = [table.motion(0.0)[3]]
    for k in range(n - 1):
        table.step(k * dt, dt, 0.0)
        ref.append(table.motion(0.0)[3])
    table.close()
    return dt, np.array(ref)


def iterate_with_specimen(cli: Cli, lab: Lab, target: Path, dt: float, n: int, frf: Path, out: Path,
                          iterations: int, gain: float) -> tuple:
    """Drive iteration through the coupled run; returns (best drive path, rows, best achieved)."""
    drive, rows, best = target, [], None
    for k in range(iterations + 1):
        achieved = write_record(out / f"specimen_achieved_{k}.csv", dt, lab.play(drive, n, dt))
        m = cli.metrics(target, achieved, out / f"specimen_metrics_{k}.csv")
        rows.append({"iteration": k, **m})
        print(f"  iteration {k}: E {100 * m['E']:.4f} %, NRMSE {100 * m['NRMSE']:.4f} %, "
              f"delay-aligned {100 * m['NRMSE_aligned']:.4f} %", flush=True)
        if best is not None and m["NRMSE"] > best[1]["NRMSE"]:
            print(f"  iteration {k} made the error grow: stopping, keeping iteration {best[0]}'s drive")
            break
        best = (k, m, drive, achieved)
        if k < iterations:
            following = out / f"specimen_drive_{k + 1}.csv"
            cli("drive-update", "--target", target, "--achieved", achieved, "--drive", drive, "--frf", frf,
                "--gain", gain, "--out", following)
            drive = following
    return best[2], rows, read_record(best[3])


def format_table(columns: dict) -> str:
    """Markdown: one row per metric, one column per drive."""
    names = list(columns)
    lines = ["| metric | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    scale = {"delay_s": (1e3, "ms"), "correlation": (1.0, ""), "peak_error": (1.0, "m/s²")}
    for key in METRICS:
        s, unit = scale.get(key, (100.0, "%"))
        lines.append(f"| {key} | " + " | ".join(f"{s * columns[c][key]:.4g} {unit}".strip() for c in names) + " |")
    return "\n".join(lines)


def plot(path: Path, dt: float, target: np.ndarray, runs: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(13, 4.5))
    k = int(np.argmax(np.abs(target)))
    w = slice(max(0, k - int(0.4 / dt)), k + int(0.4 / dt))
    t = np.arange(len(target)) * dt
    ax[0].plot(t[w], target[w], "k", lw=1.6, label="target")
    for (label, a), c in zip(runs.items(), ("C3", "C1", "C0")):
        ax[0].plot(t[w], a[w], c, lw=1.0, label=label)
        ax[1].plot(t, a - target, c, lw=0.7, label=label)
    ax[0].set(xlabel="table time (s)", ylabel="specimen-table acceleration (m/s²)", title="around the target's peak")
    ax[1].set(xlabel="table time (s)", ylabel="achieved − target (m/s²)", title="tracking error, specimen on")
    for a in ax:
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    fmu_arguments(ap)
    frame_arguments(ap)
    ap.add_argument("--cli", help="the dlst binary (default: this checkout's target/release/dlst)")
    ap.add_argument("--iterations", type=int, default=5)
    ap.add_argument("--gain", type=float, default=0.8)
    ap.add_argument("--noise-duration", type=float, default=NOISE_DURATION, help="identification noise run, s")
    ap.add_argument("--resolution", type=float, default=RESOLUTION,
                    help="frequency resolution of the identification, Hz (fine enough for the specimen's modes)")
    ap.add_argument("--scheme", choices=SCHEMES, default="iterative",
                    help="coupling scheme of scripts/cosim_opensees.py")
    ap.add_argument("--out", default=str(REPO / "out" / "specimen"), help="folder for the records and CSVs")
    ap.add_argument("--png", default=None, help="figure (default: OUT/iterate_with_specimen.png; '' for none)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cli = Cli(args.cli or build_cli())
    frame = frame_from(args)
    start_values = start_values_from(args)
    lab = Lab(args.fmu, frame, start_values, args.scheme)
    flags = settings_flags(start_values)

    dt, ref = target_of(args.fmu, start_values)
    n = len(ref)
    target = write_record(out / "target.csv", dt, ref)
    print(f"target: {n} samples at {dt} s (table time); specimen modes "
          f"{', '.join(f'{f:.2f}' for f in frame.frequencies())} Hz")

    # 2. The drive iterated on the bare table (the Rust model of the same parameters).
    bare_drive = out / "drive_bare.csv"
    cli("iterate", "--record", target, "--set", "signal.pga=0", "--set", "signal.compression=1", *flags,
        "--iterations", args.iterations, "--gain", args.gain, "--out", bare_drive, "--table", out / "bare_table.csv",
        "--noise-duration", args.noise_duration, "--resolution", args.resolution)

    # 3. Identification with the specimen on.
    noise = out / "noise.csv"
    cli("identify", "--record", target, "--set", "signal.pga=0", "--set", "signal.compression=1", *flags,
        "--noise-duration", args.noise_duration, "--resolution", args.resolution, "--write-noise", noise,
        "--out", out / "frf_bare.csv")
    noise_n = len(read_record(noise))
    noise_achieved = write_record(out / "noise_achieved.csv", dt, lab.play(noise, noise_n, dt))
    frf = out / "frf_specimen.csv"
    cli("identify", "--from-run", f"{noise},{noise_achieved}", "--resolution", args.resolution, "--out", frf)

    # 4. Iteration with the specimen on.
    print("iterating with the specimen on:")
    drive, rows, achieved_best = iterate_with_specimen(cli, lab, target, dt, n, frf, out, args.iterations, args.gain)

    # 5. Side by side.
    runs = {"target as drive": read_record(out / "specimen_achieved_0.csv"),
            "bare-table drive": lab.play(bare_drive, n, dt),
            "drive iterated with the specimen": achieved_best}
    columns = {}
    for label, a in runs.items():
        path = write_record(out / f"compare_{label.replace(' ', '_')}.csv", dt, a)
        columns[label] = cli.metrics(target, path, out / f"compare_{label.replace(' ', '_')}.metrics.csv")
    print("\nspecimen-table replication (specimen on), by drive:")
    print(format_table(columns))
    png = Path(args.png) if args.png else out / "iterate_with_specimen.png"
    if args.png != "":
        plot(png, dt, ref, runs)
        print(f"wrote {png}")
    return {"columns": columns, "rows": rows, "drive": str(drive), "dt": dt, "n": n}


if __name__ == "__main__":
    main()
