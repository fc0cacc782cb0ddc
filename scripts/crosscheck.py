"""Write the FMI cross-check package of DLST.fmu: fmus/2.0/cs/linux64/dlst/<version>/DLST/.

    .venv/bin/python scripts/crosscheck.py [--fmu target/fmu/DLST.fmu] [--out <repo root>]

The layout and the files (DLST.fmu, DLST_in.csv, DLST_ref.opt, DLST_ref.csv, ReadMe.md) follow the
rules of the Modelica fmi-cross-check repository (FMI-CROSS-CHECK-RULES.md), so the directory can be
submitted as is and checked with `python -m fmpy.cross_check.validate_vendor_repo <out>`.
<version> is the FMU's own `version` attribute. The reference is the FMU itself simulated by fmpy
with all start values at their defaults (the built-in synthetic record) and the input of
DLST_in.csv; the package is generated, never committed (`/fmus/` in .gitignore).
"""
import argparse
import shutil
import sys
from pathlib import Path

import fmpy
import numpy as np

REPO = Path(__file__).resolve().parents[1]
TOOL = "dlst"
PLATFORM = "linux64"
# The experiment (DLST_ref.opt). 4 s hold the strong motion of the built-in record and its decay.
# In fmpy's co-simulation the output interval is the communication step; the FMU holds its inputs
# over a step, so the reference is for this step.
START_TIME, STOP_TIME, STEP_SIZE, REL_TOL = 0.0, 4.0, 1e-3, 1e-6
# At most 10 key variables (rules §9.1.4): target, both tables, the isolation stroke, upper actuator.
OUTPUTS = ["ref.a", "lower.u", "lower.a", "upper.u", "upper.a", "relative.u", "upper.F"]
# F_ext: a 20 kN specimen force pulse on the upper table (10 ms ramps, 0.1 s hold) after the strong
# motion, where the disturbance it causes stands out. Corner points; linear in between (rules §9.1.4).
PULSE = [(0.0, 0.0), (3.0, 0.0), (3.01, 2e4), (3.11, 2e4), (3.12, 0.0), (STOP_TIME, 0.0)]
MAX_CSV_BYTES = 1_000_000  # rules, Appendix B


def package_dir(out: Path, md) -> Path:
    """fmus/<FMI version>/cs/<platform>/<tool>/<tool version>/<model> under `out`."""
    model = md.coSimulation.modelIdentifier
    return Path(out) / "fmus" / md.fmiVersion / "cs" / PLATFORM / TOOL / md.version / model


def input_signal() -> np.ndarray:
    """DLST_in.csv: every input of the FMU. a_in stays 0: it is read only when signal.source = input."""
    dtype = [("time", float), ("F_ext", float), ("a_in", float)]
    return np.array([(t, f, 0.0) for t, f in PULSE], dtype=dtype)


def write_csv(path: Path, table: np.ndarray) -> None:
    """A cross-check CSV: quoted names, first column time, shortest round-trip numbers, no comments."""
    names = table.dtype.names
    lines = [",".join(f'"{n}"' for n in names)]
    lines += [",".join(repr(float(row[n])) for n in names) for row in table]
    path.write_text("\n".join(lines) + "\n")
    size = path.stat().st_size
    if size > MAX_CSV_BYTES:
        raise SystemExit(f"{path} is {size} bytes, the cross-check rules allow {MAX_CSV_BYTES}")


def write_opt(path: Path) -> None:
    """DLST_ref.opt: the four required elements, `name, value` per line."""
    opts = {"StartTime": START_TIME, "StopTime": STOP_TIME, "StepSize": STEP_SIZE, "RelTol": REL_TOL}
    path.write_text("".join(f"{k}, {v!r}\n" for k, v in opts.items()))


def simulate(fmu: Path, signal: np.ndarray) -> np.ndarray:
    """The reference: fmpy's co-simulation with communication step = output interval = StepSize."""
    return fmpy.simulate_fmu(str(fmu), start_time=START_TIME, stop_time=STOP_TIME, output_interval=STEP_SIZE,
                             relative_tolerance=REL_TOL, input=signal, output=OUTPUTS)


def readme(md) -> str:
    """ReadMe.md: what the FMU is, the experiment, what the reference shows, how it was made."""
    t0, t1, peak = PULSE[1][0], PULSE[-2][0], max(f for _, f in PULSE)
    return f"""# DLST — double-layer shaking table ({TOOL} {md.version})

`DLST.fmu` is an FMI {md.fmiVersion} Co-Simulation FMU ({PLATFORM}) exported by `{md.generationTool}`, an
open-source Rust model of the double-layer shaking table of Pan et al. (2022). A long-stroke lower
table makes the large, low-frequency motion; a short-stroke upper table on an isolation layer, which
carries the specimen, adds the high-frequency motion. Each table has an electrohydraulic servo system
(linearised by default, `hydraulics` = 1, which this reference uses; `hydraulics` = 2 is the
nonlinear one) and a three-variable controller designed by pole placement.

## Experiment

- All parameters at their start values: the built-in synthetic Kanai–Tajimi accelerogram (PGA 8 m/s²,
  time-compressed 5 times), split at 15 Hz between the lower and the upper table.
- `DLST_ref.opt`: {START_TIME:g} to {STOP_TIME:g} s, communication step {STEP_SIZE:g} s, which is also the
  output interval. The FMU integrates its (linear, by default) closed loop exactly (`RelTol` is not used) and holds
  its inputs over each communication step, so `StepSize` as the
  communication step reproduces the reference exactly.
- `DLST_in.csv`: `F_ext`, the force of a specimen on the upper table, is a {peak / 1e3:g} kN
  pulse from {t0:g} s to {t1:g} s (10 ms ramps, linear between the samples: set the interpolated value
  at every communication point). `a_in` is 0: it is read only when `signal.source` = input.

## Reference

`DLST_ref.csv`: the target acceleration `ref.a`; displacement and acceleration of the lower
(`lower.u`, `lower.a`) and upper table (`upper.u`, `upper.a`); the isolation-layer stroke
`relative.u` = `upper.u` − `lower.u`; the upper actuator force `upper.F`. The upper table tracks the
target; the pulse at {t0:g} s shows as a disturbance of both tables and a reaction of `upper.F`.

## How it was made

`scripts/crosscheck.py` of the `{TOOL}` repository: fmpy {fmpy.__version__} `simulate_fmu` with the
input and the options above; the package is checked with `fmpy.cross_check.validate_vendor_repo`.

## License

{md.license}
"""


def write_package(fmu: Path, out: Path) -> Path:
    """Write the package into a fresh model directory (no stale files) and return the directory."""
    md = fmpy.read_model_description(str(fmu))
    if PLATFORM not in fmpy.supported_platforms(str(fmu)):
        raise SystemExit(f"{fmu} has no {PLATFORM} binary")
    d = package_dir(out, md)
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    model = d.name
    shutil.copyfile(fmu, d / f"{model}.fmu")
    signal = input_signal()
    write_csv(d / f"{model}_in.csv", signal)
    write_opt(d / f"{model}_ref.opt")
    write_csv(d / f"{model}_ref.csv", simulate(d / f"{model}.fmu", signal))
    (d / "ReadMe.md").write_text(readme(md))
    return d


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", type=Path, default=REPO / "target" / "fmu" / "DLST.fmu")
    ap.add_argument("--out", type=Path, default=REPO, help="vendor repository root (default: this repository)")
    args = ap.parse_args(argv)
    if not args.fmu.is_file():
        sys.exit(f"{args.fmu} not found (build it: cargo run --release -p dlst-fmu)")
    print(write_package(args.fmu, args.out))


if __name__ == "__main__":
    main()
