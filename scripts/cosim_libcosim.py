"""A second, independent master: libcosim couples DLST.fmu with a pythonfmu shear-frame FMU.

    .venv/bin/python scripts/cosim_libcosim.py [--record PATH] [--duration 3] [--step 1e-3]
        [--masses ...] [--stiffnesses ...] [--zeta ...] [--specimen-fmu PATH] [--tol 1e-9]

Why. scripts/cosim_opensees.py is our own master loop around fmpy. This one shows that the FMU
couples the same way in a tool that shares no code with it: libcosim (through libcosimpy) loads
both FMUs with its own FMI loader (FMI Library), and the variable connections are declared in
libcosim, not in a Python loop:

    DLST.table.a      ──►  specimen.base.a
    specimen.F_base   ──►  DLST.F_ext

The specimen is built by a third-party tool, pythonfmu, from scripts/specimen/shear_frame_fmu.py
(numerics in scripts/specimen/frame.py). libcosim's fixed-step algorithm steps both FMUs from the
values exchanged at the start of the step (Jacobi, no iteration), which is the explicit parallel
scheme of cosim_opensees.py. The script runs that fmpy master on the same record with the OpenSees
frame and reports the difference: both masters pass the same (t, h) pairs (nanosecond grid) and
both specimens solve the same Newmark equations, so the runs agree to round-off (default tolerance
1e-9 normalised RMS; the exit status is 1 above it).

libcosim drops Enumeration variables from its model description, so it cannot set `layout`,
`strategy`, `signal.source`, `signal.units` or `hydraulics` themselves; DLST.fmu has an Integer
mirror `NAME.code` of each (the same parameter), which this script sets for `--set NAME=CODE`
(e.g. `--set layout=1 --set hydraulics=2`).
"""
import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cosim_opensees as fmpy_master  # noqa: E402
from dlst_metrics import nrmse  # noqa: E402
from specimen.frame import ShearFrame  # noqa: E402

SPECIMEN_DIR = Path(__file__).resolve().parent / "specimen"
STOREYS = 3  # the specimen FMU's fixed number of storeys
OBSERVED_TABLE = ("table.a", "ref.a")
OBSERVED_SPECIMEN = ("F_base", "roof.drift") + tuple(f"floor{i}.a" for i in range(1, STOREYS + 1)) + \
    tuple(f"storey{i}.V" for i in range(1, STOREYS + 1))


def build_specimen_fmu(dest: str) -> str:
    """Build the pythonfmu shear-frame FMU into the folder dest; returns its path."""
    cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(SPECIMEN_DIR / "shear_frame_fmu.py"),
           str(SPECIMEN_DIR / "frame.py"), "-d", dest]
    p = subprocess.run(cmd, capture_output=True, text=True)
    path = Path(dest) / "ShearFrameSpecimen.fmu"
    if p.returncode != 0 or not path.is_file():
        raise RuntimeError(f"pythonfmu build failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return str(path)


def _set_initial(execution, index: int, variables: dict, name: str, value) -> None:
    """Start value through libcosim, by the variable's type. libcosim drops Enumeration variables:
    one of those is set through DLST.fmu's Integer mirror `NAME.code`, by its code."""
    from libcosimpy.CosimEnums import CosimVariableType

    if name not in variables and f"{name}.code" in variables:
        name = f"{name}.code"
    if name not in variables:
        raise ValueError(f"libcosim has no variable {name}")
    ref, kind = variables[name]
    if kind == CosimVariableType.REAL:
        ok = execution.real_initial_value(index, ref, float(value))
    elif kind == CosimVariableType.INTEGER:
        if isinstance(value, str) or int(value) != value:
            raise ValueError(f"{name} = {value!r}: libcosim sets it by its integer code")
        ok = execution.integer_initial_value(index, ref, int(value))
    elif kind == CosimVariableType.BOOLEAN:
        ok = execution.boolean_initial_value(index, ref, bool(value))
    elif kind == CosimVariableType.STRING:
        ok = execution.string_initial_value(index, ref, str(value))
    else:
        raise ValueError(f"libcosim cannot set {name} (type {kind})")
    if not ok:
        raise RuntimeError(f"libcosim refused the start value {name} = {value!r}")


def run_libcosim(fmu: str, specimen_fmu: str, frame: ShearFrame, start_values: dict, t: np.ndarray) -> dict:
    """Co-simulate in libcosim on the grid t; returns the observed series at t[1:] (and 't')."""
    from libcosimpy.CosimEnums import CosimErrorCode, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    if frame.n != STOREYS:
        raise ValueError(f"the specimen FMU has {STOREYS} storeys, the frame {frame.n}")
    log_output_level(CosimLogLevel.WARNING)  # libcosim traces every FMI call at its default level
    step_ns = round((t[1] - t[0]) * 1e9)
    n = len(t) - 1
    execution = CosimExecution.from_step_size(step_size=step_ns)
    table = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="dlst"))
    spec = execution.add_local_slave(CosimLocalSlave(fmu_path=str(specimen_fmu), instance_name="specimen"))
    variables = {index: {v.name.decode(): (v.reference, CosimVariableType(v.type))
                         for v in execution.slave_variables(index)} for index in (table, spec)}
    for name, value in start_values.items():
        _set_initial(execution, table, variables[table], name, value)
    for i in range(STOREYS):
        for prefix, values in (("m", frame.masses), ("k", frame.stiffnesses), ("c", frame.dashpots)):
            _set_initial(execution, spec, variables[spec], f"{prefix}{i + 1}", values[i])
    ref = {index: {name: r for name, (r, _) in variables[index].items()} for index in (table, spec)}
    execution.connect_real_variables(table, ref[table]["table.a"], spec, ref[spec]["base.a"])
    execution.connect_real_variables(spec, ref[spec]["F_base"], table, ref[table]["F_ext"])
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer=observer)
    observed = [(table, name) for name in OBSERVED_TABLE] + [(spec, name) for name in OBSERVED_SPECIMEN]
    for index, name in observed:
        if not observer.start_time_series(index, value_reference=ref[index][name], variable_type=CosimVariableType.REAL):
            raise RuntimeError(f"libcosim cannot observe {name}")
    stop_ns = n * step_ns
    if not execution.simulate_until(target_time=stop_ns):
        raise RuntimeError("libcosim simulation failed (see its log above)")
    status = execution.status()
    if status.current_time != stop_ns or CosimErrorCode(status.error_code) != CosimErrorCode.SUCCESS:
        raise RuntimeError(f"libcosim stopped at {status.current_time} ns: {CosimErrorCode(status.error_code)}")
    out = {"t": t[1:]}
    for index, name in observed:
        # From step 1: libcosimpy 0.0.6 trims its sample arrays by counting zero step numbers,
        # which drops a sample whenever step 0 is among them (see tests/python/test_libcosim.py).
        times, steps, values = observer.time_series_real_samples(index, ref[index][name], from_step=1, sample_count=n)
        if list(steps) != list(range(1, n + 1)):
            raise RuntimeError(f"libcosim observed {len(steps)} samples of {name}, expected {n}")
        out[name] = np.array(values)
    return out


def compare_with_fmpy(lc: dict, run) -> dict:
    """NRMSE and max abs difference, libcosim vs the fmpy master, per compared quantity (at t[1:])."""
    pairs = {
        "table.a": (lc["table.a"], run.base_a[1:]),
        "F_ext / F_base": (lc["F_base"], run.base_force[1:]),
        "roof drift": (lc["roof.drift"], run.roof_drift[1:]),
    }
    for i in range(STOREYS):
        pairs[f"floor{i + 1}.a"] = (lc[f"floor{i + 1}.a"], run.acc[1:, i])
        pairs[f"storey{i + 1}.V"] = (lc[f"storey{i + 1}.V"], run.shear[1:, i])
    return {k: (nrmse(a, b), float(np.abs(a - b).max())) for k, (a, b) in pairs.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    fmpy_master.fmu_arguments(ap)
    fmpy_master.frame_arguments(ap)
    ap.add_argument("--specimen-fmu", help="use this pythonfmu specimen FMU instead of building one")
    ap.add_argument("--tol", type=float, default=1e-9, help="largest accepted NRMSE libcosim vs fmpy")
    args = ap.parse_args()
    frame = fmpy_master.frame_from(args)
    start_values = fmpy_master.start_values_from(args)
    t = fmpy_master.grid_from(args, start_values)
    with tempfile.TemporaryDirectory() as tmp:
        specimen_fmu = args.specimen_fmu or build_specimen_fmu(tmp)
        print(f"libcosim: {args.fmu} + {Path(specimen_fmu).name} (pythonfmu), {len(t) - 1} steps of {args.step} s")
        lc = run_libcosim(args.fmu, specimen_fmu, frame, start_values, t)
    run = fmpy_master.cosimulate(args.fmu, frame, start_values, t, scheme="explicit", order="parallel",
                                 label="fmpy + OpenSees")
    diffs = compare_with_fmpy(lc, run)
    print(f"libcosim + pythonfmu specimen vs fmpy + OpenSees specimen (explicit, parallel), tolerance {args.tol:g}:")
    print(f"  {'quantity':16s} {'NRMSE':>10s} {'max |diff|':>11s}")
    for name, (e, d) in diffs.items():
        print(f"  {name:16s} {e:10.2e} {d:11.2e}")
    print(f"  peaks: roof drift {1e3 * np.abs(lc['roof.drift']).max():.3f} mm, "
          f"F_ext {1e-3 * np.abs(lc['F_base']).max():.2f} kN, table.a {np.abs(lc['table.a']).max():.3f} m/s²")
    worst = max(e for e, _ in diffs.values())
    print("equal within tolerance" if worst <= args.tol else f"DIFFERENT: worst NRMSE {worst:.3e}", flush=True)
    # Leave without the interpreter's teardown: the pythonfmu specimen's binary, loaded into this
    # very interpreter by libcosim, keeps Python objects that its static destructors release after
    # Python has finalised, which once aborted the process ("corrupted double-linked list") after
    # the results were printed.
    sys.stderr.flush()
    os._exit(0 if worst <= args.tol else 1)


if __name__ == "__main__":
    main()
