"""scripts/run_default.py (the main job) reports the metrics of the `dlst` CLI, and the one metric
kept in Python (scripts/dlst_metrics.py's NRMSE, for the coupling scripts) equals the CLI's."""
import csv
import subprocess
import sys

import fmpy
import numpy as np

from conftest import REPO

sys.path.insert(0, str(REPO / "scripts"))
import dlst_metrics  # noqa: E402
import run_default  # noqa: E402


def test_run_default_prints_the_clis_metrics(fmu, cli, tmp_path):
    png = tmp_path / "default.png"
    p = subprocess.run([sys.executable, str(REPO / "scripts" / "run_default.py"), "--fmu", str(fmu), "--cli", str(cli),
                        "--png", str(png)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    # The lines of `dlst metrics` (docs/MODEL.md §6 and the laboratory metrics), not a Python copy.
    for name in ("E_table", "E_lower", "NRMSE_table", "delay_table", "NRMSE_aligned", "spectrum_share", "max_u1"):
        assert f"  {name} " in p.stdout, p.stdout
    assert png.is_file()
    assert (tmp_path / "default_spectra.png").is_file(), p.stdout  # drawn by `dlst metrics --plot`


def test_python_metrics_are_the_clis(fmu, cli, tmp_path):
    md = fmpy.read_model_description(str(fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    probe = fmpy.simulate_fmu(str(fmu), stop_time=0.0, output=["signal.duration", "signal.sample_step"])
    duration, dt = float(probe["signal.duration"][-1]), float(probe["signal.sample_step"][-1])
    result = fmpy.simulate_fmu(str(fmu), stop_time=duration, step_size=min(1e-3, dt), output_interval=dt,
                               output=outputs)[:int(round(duration / dt))]
    run = tmp_path / "run.npy"
    np.save(run, result)
    row = tmp_path / "row.csv"
    subprocess.run([str(cli), "metrics", "--input", str(run), "--out", str(row)], check=True, capture_output=True)
    with open(row, newline="") as f:
        cli_row = next(csv.DictReader(f))
    # The TVC alone on the default record: a delay-dominated NRMSE of tens of percent, the same
    # number from both to round-off.
    py = dlst_metrics.nrmse(result["table.a"], result["ref.a"])
    assert 0.1 < py < 0.9
    assert abs(py - float(cli_row["NRMSE_table"])) < 1e-12 * py
    e = dlst_metrics.frequency_error(result["table.a"], result["ref.a"])
    assert 0.005 < e < 0.05
    assert abs(e - float(cli_row["E_table"])) < 1e-9 * e, (e, cli_row["E_table"])
    # run_default's own call gives the same text as the CLI on these outputs.
    assert "NRMSE_table" in run_default.cli_metrics(str(cli), result, [], str(tmp_path / "spectra.png"))
