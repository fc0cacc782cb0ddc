"""Simulate DLST.fmu through fmpy, print the tracking metrics, plot target vs achieved motion and
the response spectra.

    .venv/bin/python scripts/run_default.py --fmu target/fmu/DLST.fmu [--cli target/release/dlst]
        [--set NAME=VALUE ...] [--png out/default.png]

Without --set, the FMU runs its built-in default: the synthetic Kanai-Tajimi record, DLST layout,
strategy 1, scaled to 8 m/s^2 and compressed 5 times. Every output is sampled at the reference's
own sample step, and the metrics are the `dlst` CLI's (`dlst metrics` on the recorded outputs): the
one implementation `dlst run` and `dlst cases` use, not a copy in Python; `dlst metrics --plot`
draws the response spectra of target and achieved with the ±10 % band beside the --png
(out/default_spectra.png).
"""
import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import fmpy
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from project import cargo_target_dir, start_values  # noqa: E402


def layout_name(value) -> str:
    """`layout` as given (1, 2, or an item name in any case) as its item name, EHST or DLST."""
    names = {1: "EHST", 2: "DLST"}
    if isinstance(value, str) and not value.strip().isdigit():
        if value.strip().upper() not in names.values():
            sys.exit(f"run_default.py: layout = {value!r} is not one of 1 (EHST), 2 (DLST)")
        return value.strip().upper()
    if int(value) not in names:
        sys.exit(f"run_default.py: layout = {value!r} is not one of 1 (EHST), 2 (DLST)")
    return names[int(value)]


def cli_metrics(cli: str, result, settings: list, spectra_png: str) -> str:
    """The metrics of the recorded outputs, computed by `dlst metrics` with the run's start values;
    it also draws the response spectra (with the ±10 % band) into `spectra_png`."""
    with tempfile.TemporaryDirectory() as tmp:
        run = os.path.join(tmp, "run.npy")
        np.save(run, result)
        flags = [f for item in settings for f in ("--set", item)]
        p = subprocess.run([cli, "metrics", "--input", run, "--label", "DLST.fmu", *flags, "--plot", spectra_png,
                            "--out", os.path.join(tmp, "row.csv")], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"run_default.py: dlst metrics failed ({p.returncode}):\n{p.stderr}{p.stdout}")
    return p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default="target/fmu/DLST.fmu")
    ap.add_argument("--cli", help="the dlst binary (default: cargo's target/release/dlst)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="FMU start value")
    ap.add_argument("--png", default="out/default.png")
    args = ap.parse_args()
    start = start_values(args.set)
    layout = layout_name(start.get("layout", 2))
    if "layout" in start:
        start["layout"] = {"EHST": 1, "DLST": 2}[layout]  # fmpy sets an Enumeration by its code

    # The reference's sample step and duration come from the FMU itself.
    probe = fmpy.simulate_fmu(args.fmu, start_values=start, stop_time=0.0,
                              output=["signal.duration", "signal.sample_step"])
    duration, dt = float(probe["signal.duration"][-1]), float(probe["signal.sample_step"][-1])
    if duration <= 0:
        sys.exit("run_default.py compares a whole record with its target: use signal.source = record")
    stop = duration
    outputs = [v.name for v in fmpy.read_model_description(args.fmu).modelVariables
               if v.causality == "output" and v.type == "Real"]
    result = fmpy.simulate_fmu(args.fmu, start_values=start, stop_time=stop, step_size=min(1e-3, dt),
                               output_interval=dt, output=outputs)
    n = int(round(stop / dt))
    result = result[:n]
    dlst = layout == "DLST"
    print(f"DLST.fmu ({layout}), {len(result)} samples over {stop:.3f} s (signal.duration), "
          f"start values {start or 'defaults'}")
    os.makedirs(os.path.dirname(os.path.abspath(args.png)), exist_ok=True)
    spectra_png = str(Path(args.png).with_name(Path(args.png).stem + "_spectra.png"))
    print(cli_metrics(args.cli or str(cargo_target_dir() / "release" / "dlst"), result, args.set, spectra_png), end="")

    t = result["time"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    ax1.plot(t, result["ref.a"], label="target ref.a", lw=1.0)
    ax1.plot(t, result["table.a"], label="achieved table.a", lw=0.8, alpha=0.8)
    ax1.set_ylabel("acceleration (m/s²)")
    ax1.legend(loc="upper right")
    table = "upper (specimen) table" if dlst else "single table"
    ax1.set_title(f"DLST.fmu, {layout} layout: target vs achieved acceleration of the {table}")
    if dlst:
        ax2.plot(t, 1e3 * result["lower.u"], label="lower.u")
        ax2.plot(t, 1e3 * result["upper.u"], label="upper.u")
        ax2.plot(t, 1e3 * result["relative.u"], label="relative.u (upper stroke)")
    else:
        # The EHST has one table: the upper.* outputs are 0 and not drawn.
        ax2.plot(t, 1e3 * result["lower.u"], label="table.u (= lower.u)")
    ax2.set_xlabel("table time (s)")
    ax2.set_ylabel("displacement (mm)")
    ax2.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
