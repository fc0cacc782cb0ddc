"""Co-simulate DLST.fmu (through fmpy) with an OpenSeesPy shear-frame specimen.

    .venv/bin/python scripts/cosim_opensees.py [--record PATH] [--scheme explicit|jacobian|iterative]
        [--step 1e-3] [--masses 2000,2000,2000] [--stiffnesses 2.5e7,2.5e7,2.5e7] [--zeta 0.02]
        [--nonlinear] [--png out/coupling.png]

Why. A shaking table never reproduces its target exactly, and the specimen makes it worse: the
specimen pushes back on the table (control–structure interaction). This master steps the table
model (DLST.fmu) and a structural model from a third-party FEM solver (OpenSees) together, so the
specimen's response on a real table can be compared with its response on an ideal one.

Partition. The FMU owns the table, its hydraulics and control, and the rigid part of the specimen
(in `m2`); OpenSees owns the flexible part (the floors of the frame). Every communication step
(default 1 ms) the table's absolute motion `table.u/v/a` goes to OpenSees as base motion (the
acceleration loads the floors, see scripts/specimen/frame.py for the relative formulation and for
why `u`, `v` only place the floors absolutely) and OpenSees' base shear comes back as `F_ext`.

Sign convention: +x is the actuator push direction for all quantities. `F_ext` = force of the
specimen on the table = storey-1 shear `V_1 = k_1·z_1 + c_1·z_1'` (z: floor displacement relative
to the table). A rigid mass M gives `F_ext = −M·table.a`.

Coupling schemes (`--scheme` explicit, jacobian, iterative): see scripts/coupling.py, which this
master, scripts/iterate_with_specimen.py and scripts/coupling_map.py share.

OpenSees' revert. OpenSeesPy 3.7 has no revertToLastCommit command; `analyze` always commits. The
iterative scheme therefore reverts with OpenSees' own commands: the committed nodal displacements,
velocities and accelerations are set back (`setNodeDisp/Vel/Accel ... -commit`), the time is set
back and `domainChange` makes the Newmark integrator re-read them. That is the whole state of a
linear frame (its storey elements have no internal history) and a revert is then exact. A Steel01
storey keeps its own committed history, which no command resets, so the nonlinear frame runs with
the explicit scheme only (the script refuses the combination rather than give a wrong answer).

Comparison: the specimen on (a) an ideal table that reproduces the target `ref.a` exactly and on
the tables of `--layouts` (default both: (b) the DLST and (c) the EHST); printed as a table and plotted (`--png`).
"""
import argparse
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from coupling import SCHEMES, TableFMU, comm_times, couple, run_table_alone  # noqa: E402
from dlst_metrics import nrmse  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from project import REPO, TAFT, motions_dir, start_values  # noqa: E402
from specimen.frame import G, ShearFrame  # noqa: E402

LAYOUTS = {"dlst": 2, "ehst": 1}


# --------------------------------------------------------------------------- inputs

def default_record() -> Optional[str]:
    """The Taft record in the ground-motion folder ($DLST_MOTIONS), if present."""
    path = motions_dir() / TAFT
    return str(path) if path.is_file() else None


def floats(text: str) -> tuple:
    return tuple(float(x) for x in text.split(","))


# --------------------------------------------------------------------------- the specimen (OpenSees)

@dataclass(frozen=True)
class Steel01:
    """Nonlinear storeys: OpenSees Steel01 (bilinear, kinematic hardening) with yield force and ratio b."""

    yield_forces: tuple
    hardening: float = 0.05


class OpenSeesFrame:
    """The shear frame as an OpenSees model: zeroLength storeys on a 1-D chain of nodes.

    Node 0 is the table (fixed: the relative formulation), nodes 1…n the floors with their masses.
    Storey i is a zeroLength element with `Elastic k_i eta=c_i` (force k·d + c·d'), or Steel01 in
    parallel with the dashpot for nonlinear storeys. The table acceleration enters as nodal loads
    −m_i·a_b, updated every step through OpenSees parameters (no domain change per step).
    Integration: Newmark average acceleration (γ = 1/2, β = 1/4), unconditionally stable.
    OpenSees has one global domain per process: one instance at a time (the constructor wipes).
    """

    def __init__(self, frame: ShearFrame, nonlinear: Optional[Steel01] = None, a_b0: float = 0.0):
        import openseespy.opensees as ops

        self.ops, self.frame, self.nonlinear = ops, frame, nonlinear
        n = frame.n
        ops.wipe()
        ops.model("basic", "-ndm", 1, "-ndf", 1)
        ops.node(0, 0.0)
        ops.fix(0, 1)
        for i in range(1, n + 1):
            ops.node(i, 0.0)
            ops.mass(i, frame.masses[i - 1])
            k, c = frame.stiffnesses[i - 1], frame.dashpots[i - 1]
            if nonlinear is None:
                ops.uniaxialMaterial("Elastic", i, k, c)
            else:
                ops.uniaxialMaterial("Steel01", 100 + i, nonlinear.yield_forces[i - 1], k, nonlinear.hardening)
                ops.uniaxialMaterial("Elastic", 200 + i, 0.0, c)
                ops.uniaxialMaterial("Parallel", i, 100 + i, 200 + i)
            ops.element("zeroLength", i, i - 1, i, "-mat", i, "-dir", 1)
        ops.timeSeries("Constant", 1)
        ops.pattern("Plain", 1, 1)
        for i in range(1, n + 1):
            ops.load(i, 0.0)
            ops.parameter(i, "loadPattern", 1, "loadAtNode", i, 1)
        ops.constraints("Plain")
        ops.numberer("Plain")
        ops.system("FullGeneral")
        ops.test("NormDispIncr", 1e-12, 50)
        ops.algorithm("Linear" if nonlinear is None else "Newton")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.analysis("Transient")
        self.floors = range(1, n + 1)
        self.a_b = float(a_b0)
        if a_b0:  # at rest on a table that already accelerates: z'' = −a_b
            for i in self.floors:
                ops.setNodeAccel(i, 1, -self.a_b, "-commit")
            ops.domainChange()
        self._saved = None

    def step(self, h: float, a_b: float) -> None:
        """Advance to t + h with the table's absolute acceleration a_b at t + h."""
        ops = self.ops
        for i in self.floors:
            ops.updateParameter(i, -self.frame.masses[i - 1] * a_b)
        if ops.analyze(1, h) != 0:
            raise RuntimeError(f"OpenSees analyze failed at t = {ops.getTime():.6f} s")
        self.a_b = float(a_b)

    def base_force(self) -> float:
        """F_ext = storey-1 shear (OpenSees' basic force of element 1: k·d + c·d')."""
        return self.ops.basicForce(1)[0]

    def response(self) -> tuple:
        """(floor displacements relative to the table, absolute floor accelerations, storey shears)."""
        ops = self.ops
        return ([ops.nodeDisp(i, 1) for i in self.floors], [ops.nodeAccel(i, 1) + self.a_b for i in self.floors],
                [ops.basicForce(i)[0] for i in self.floors])

    def checkpoint(self) -> None:
        """Remember the committed state (what `revert` restores)."""
        ops = self.ops
        self._saved = (ops.getTime(), self.a_b,
                       [(i, ops.nodeDisp(i, 1), ops.nodeVel(i, 1), ops.nodeAccel(i, 1)) for i in self.floors])

    def revert(self) -> None:
        """Back to the checkpoint: committed nodal state and time, then Newmark re-reads them."""
        if self.nonlinear is not None:
            raise RuntimeError("Steel01 storeys keep a committed history that OpenSeesPy cannot revert; "
                               "use the explicit scheme for the nonlinear frame")
        ops = self.ops
        t, self.a_b, nodes = self._saved
        for i, d, v, a in nodes:
            ops.setNodeDisp(i, 1, d, "-commit")
            ops.setNodeVel(i, 1, v, "-commit")
            ops.setNodeAccel(i, 1, a, "-commit")
        ops.setTime(t)
        ops.domainChange()


# --------------------------------------------------------------------------- runs

@dataclass
class Run:
    """Time histories of one run on the communication grid t (index 0 = t = 0)."""

    label: str
    t: np.ndarray
    base_a: np.ndarray       # the specimen's base (table) absolute acceleration, m/s²
    ref_a: np.ndarray        # target acceleration ref.a
    drift: np.ndarray        # (N+1, n) floor displacements relative to the table, m
    acc: np.ndarray          # (N+1, n) absolute floor accelerations, m/s²
    shear: np.ndarray        # (N+1, n) storey shears, N; shear[:, 0] is F_ext
    table_u: Optional[np.ndarray] = None
    table_v: Optional[np.ndarray] = None
    iterations: Optional[np.ndarray] = None  # per step (iterative scheme)
    seconds: float = 0.0
    info: dict = field(default_factory=dict)

    @property
    def roof_drift(self) -> np.ndarray:
        return self.drift[:, -1]

    @property
    def base_force(self) -> np.ndarray:
        return self.shear[:, 0]

    @property
    def floor_u(self) -> Optional[np.ndarray]:
        """Absolute floor displacements u_table + z (coupled runs, which know table.u)."""
        return None if self.table_u is None else self.table_u[:, None] + self.drift


def _histories(n_points: int, n_floors: int) -> tuple:
    """Empty (drift, acc, shear) histories."""
    return tuple(np.zeros((n_points, n_floors)) for _ in range(3))


def run_on_motion(frame: ShearFrame, t: np.ndarray, base_a: np.ndarray, label: str = "ideal table",
                  nonlinear: Optional[Steel01] = None, ref_a: Optional[np.ndarray] = None) -> Run:
    """The specimen alone in OpenSees, its base moved with the prescribed acceleration base_a(t).

    With the target `ref.a` this is (a), the ideal table. With the motion a bare table achieves it
    is the specimen on that table *without* interaction (the specimen's force not fed back): the
    difference to the coupled run is then the control–structure interaction alone.
    """
    start = time.perf_counter()
    spec = OpenSeesFrame(frame, nonlinear, a_b0=base_a[0])
    drift, acc, shear = _histories(len(t), frame.n)
    drift[0], acc[0], shear[0] = spec.response()
    for k in range(len(t) - 1):
        spec.step(t[k + 1] - t[k], base_a[k + 1])
        drift[k + 1], acc[k + 1], shear[k + 1] = spec.response()
    base_a = np.asarray(base_a, dtype=float)
    return Run(label, t, base_a, base_a if ref_a is None else np.asarray(ref_a, dtype=float), drift, acc, shear,
               seconds=time.perf_counter() - start)


def cosimulate(fmu: str, frame: ShearFrame, start_values: dict, t: np.ndarray, scheme: str = "iterative",
               order: str = "sequential", rtol: float = 1e-9, max_iter: int = 50, relaxation: str = "aitken",
               nonlinear: Optional[Steel01] = None, label: str = "", specimen=None) -> Run:
    """(b)/(c) DLST.fmu and the OpenSees frame stepped together on the grid t (see the module doc).

    `specimen`: another specimen object with the interface of OpenSeesFrame (step, base_force,
    response, checkpoint, revert), e.g. an algebraic reference in the tests; default the frame
    in OpenSees. The rigid part of the specimen is the FMU's `m2` (pass it in start_values).
    """
    if scheme != "explicit" and nonlinear is not None:
        raise ValueError(f"the {scheme} scheme needs an OpenSees revert, which Steel01 storeys do not allow "
                         "(see the module doc): use --scheme explicit with --nonlinear")
    start = time.perf_counter()
    table = TableFMU(fmu, start_values, "dlst")
    spec = OpenSeesFrame(frame, nonlinear) if specimen is None else specimen
    drift, acc, shear = _histories(len(t), frame.n)
    tol = rtol * frame.total_mass * G

    def observe(k: int) -> None:
        drift[k], acc[k], shear[k] = spec.response()

    try:
        motion, iterations = couple(table, spec, t, scheme, order, tol, max_iter, relaxation, observe)
    finally:
        table.close()
    info = {"scheme": scheme, "order": {"explicit": order, "jacobian": "sequential"}.get(scheme, "gauss-seidel"),
            "h": float(t[1] - t[0]), "rtol": rtol, "tolerance (N)": tol, "relaxation": relaxation}
    return Run(label or scheme, t, motion[:, 2], motion[:, 3], drift, acc, shear, table_u=motion[:, 0],
               table_v=motion[:, 1], iterations=iterations, seconds=time.perf_counter() - start, info=info)


# --------------------------------------------------------------------------- comparison

def summary(run: Run, ideal: Optional[Run] = None) -> dict:
    """Peak responses of one run, and its errors against the ideal-table run."""
    s = {
        "max abs roof drift (mm)": 1e3 * np.abs(run.roof_drift).max(),
        "max abs table a (m/s²)": np.abs(run.base_a).max(),
    }
    for i in range(run.shear.shape[1]):
        s[f"max abs V{i + 1} (kN)"] = 1e-3 * np.abs(run.shear[:, i]).max()
    for i in range(run.acc.shape[1]):
        s[f"max abs a{i + 1} (m/s²)"] = np.abs(run.acc[:, i]).max()
    if ideal is not None and run is not ideal:
        s["NRMSE table a vs target (%)"] = 100 * nrmse(run.base_a, run.ref_a)
        s["NRMSE roof drift vs ideal (%)"] = 100 * nrmse(run.roof_drift, ideal.roof_drift)
        s["NRMSE base shear vs ideal (%)"] = 100 * nrmse(run.base_force, ideal.base_force)
    if run.info.get("scheme") in ("iterative", "jacobian"):
        s["iterations per step (mean)"] = float(run.iterations.mean())
        s["iterations per step (max)"] = int(run.iterations.max())
    return s


def format_table(runs: list, summaries: list) -> str:
    """A Markdown table: one row per quantity, one column per run."""
    keys = []
    for s in summaries:
        keys += [k for k in s if k not in keys]
    width = max(len(k) for k in keys)
    cols = [max(12, len(r.label)) for r in runs]
    lines = [f"| {'':{width}s} | " + " | ".join(f"{r.label:>{c}s}" for r, c in zip(runs, cols)) + " |",
             f"|{'-' * (width + 2)}|" + "|".join("-" * (c + 1) + ":" for c in cols) + "|"]
    for key in keys:
        cells = []
        for s, c in zip(summaries, cols):
            v = s.get(key)
            cells.append(f"{'–':>{c}s}" if v is None else f"{v:{c}d}" if isinstance(v, int) else f"{v:{c}.4g}")
        lines.append(f"| {key:{width}s} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _smoothed_spectrum(x: np.ndarray, dt: float, bandwidth: float = 1.0):
    f = np.fft.rfftfreq(len(x), dt)
    amp = np.abs(np.fft.rfft(x))
    width = max(1, int(round(bandwidth / (f[1] - f[0]))))
    return f, np.convolve(amp, np.ones(width) / width, mode="same")


def _style(label: str) -> dict:
    color = "k" if label.startswith("ideal") else "C0" if label.startswith("DLST") else "C3"
    return {"color": color, "ls": "--" if "no CSI" in label or "bare" in label else "-"}


def plot(path: str, frame: ShearFrame, runs: list, bares: dict) -> None:
    """Four panels: roof drift, peak floor accelerations, peak storey shears, table transfer."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    ideal = runs[0]
    t = ideal.t
    peak = int(np.argmax(np.abs(ideal.roof_drift)))
    window = (t > t[peak] - 0.5) & (t < t[peak] + 0.5)
    ax = axes[0, 0]
    for r in runs:
        if "no CSI" not in r.label:
            ax.plot(t[window], 1e3 * r.roof_drift[window], label=r.label, lw=1.0, **_style(r.label))
    ax.set_xlabel("table time (s)")
    ax.set_ylabel("roof drift (mm)")
    ax.set_title("roof displacement relative to the table, around its peak")
    ax.legend(fontsize=8)
    floors = np.arange(frame.n + 1)
    ax = axes[0, 1]
    for r in runs:
        ax.plot([np.abs(r.base_a).max()] + list(np.abs(r.acc).max(axis=0)), floors, "o", label=r.label,
                **_style(r.label))
    ax.set_yticks(floors, ["table"] + [f"floor {i}" for i in floors[1:]])
    ax.set_xlabel("peak absolute acceleration (m/s²)")
    ax.set_title("peak floor accelerations")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    for r in runs:
        ax.plot(1e-3 * np.abs(r.shear).max(axis=0), floors[1:], "s", label=r.label, **_style(r.label))
    ax.set_yticks(floors[1:], [f"storey {i}" for i in floors[1:]])
    ax.set_xlabel("peak storey shear (kN)")
    ax.set_title("peak storey shears")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    dt = t[1] - t[0]
    f, ref = _smoothed_spectrum(ideal.ref_a, dt)
    band = (f > 0.5) & (f < 60)
    for r in runs:
        if "coupled" in r.label:
            ax.plot(f[band], (_smoothed_spectrum(r.base_a, dt)[1] / ref)[band], label=r.label, lw=1.0,
                    **_style(r.label))
    for label, bare in bares.items():
        ax.plot(f[band], (_smoothed_spectrum(bare["table.a"], dt)[1] / ref)[band], lw=0.8,
                label=f"{label} bare table", **_style(f"{label} bare"))
    for fj in frame.frequencies():
        ax.axvline(fj, color="grey", lw=0.6, ls=":")
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_xscale("log")
    ax.set_xlabel("table-time frequency (Hz); dotted: specimen modes")
    ax.set_ylabel("|A_table| / |A_target|  (1 Hz smoothing)")
    ax.set_title("table transfer: achieved / target acceleration")
    ax.legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def compare(fmu: str, frame: ShearFrame, start_values: dict, t: np.ndarray, layouts=("dlst", "ehst"),
            nonlinear: Optional[Steel01] = None, **coupling) -> tuple:
    """(a) the ideal table, then per layout: the specimen on the bare table's motion, and coupled.

    The ideal table's target is the FMU's own `ref.a` (same record, scaling, compression).
    Returns (runs, summaries, bare-table runs).
    """
    bares = {name.upper(): run_table_alone(fmu, {**start_values, "layout": LAYOUTS[name]}, t) for name in layouts}
    target = next(iter(bares.values()))["ref.a"] if bares else run_table_alone(fmu, start_values, t)["ref.a"]
    runs = [run_on_motion(frame, t, target, "ideal table", nonlinear)]
    for name in layouts:
        bare = bares[name.upper()]
        runs.append(run_on_motion(frame, t, bare["table.a"], f"{name.upper()} no CSI", nonlinear, bare["ref.a"]))
        runs.append(cosimulate(fmu, frame, {**start_values, "layout": LAYOUTS[name]}, t, nonlinear=nonlinear,
                               label=f"{name.upper()} coupled", **coupling))
    return runs, [summary(r, runs[0]) for r in runs], bares


def frame_arguments(ap: argparse.ArgumentParser) -> None:
    """The specimen's command-line arguments (shared with scripts/cosim_libcosim.py)."""
    g = ap.add_argument_group("specimen (shear frame, floors bottom to top)")
    g.add_argument("--masses", type=floats, default=(2000.0, 2000.0, 2000.0), help="floor masses, kg")
    g.add_argument("--stiffnesses", type=floats, default=(2.5e7, 2.5e7, 2.5e7), help="storey stiffnesses, N/m")
    g.add_argument("--zeta", type=float, default=0.02,
                   help="damping ratio of mode 1, by stiffness-proportional storey dashpots")
    g.add_argument("--dashpots", type=floats, help="storey dashpots c_i, N·s/m (instead of --zeta)")


def frame_from(args) -> ShearFrame:
    if args.dashpots:
        return ShearFrame(tuple(args.masses), tuple(args.stiffnesses), tuple(args.dashpots))
    return ShearFrame.with_damping_ratio(args.masses, args.stiffnesses, args.zeta)


def fmu_arguments(ap: argparse.ArgumentParser) -> None:
    """The table's command-line arguments (shared with scripts/cosim_libcosim.py)."""
    g = ap.add_argument_group("table (DLST.fmu)")
    g.add_argument("--fmu", default=str(REPO / "target" / "fmu" / "DLST.fmu"))
    g.add_argument("--record", help=f"ground motion (.AT2/CSV); default {TAFT} from $DLST_MOTIONS, "
                                    "else the FMU's built-in synthetic record")
    g.add_argument("--duration", type=float, help="table time to simulate, s (default: the whole record)")
    g.add_argument("--step", type=float, default=1e-3, help="communication step, s")
    g.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="FMU start value")


def start_values_from(args) -> dict:
    values = {}
    record = args.record or default_record()
    if record:
        values["signal.file"] = str(Path(record).resolve())
    values.update(start_values(args.set))
    return values


def grid_from(args, start_values: dict) -> np.ndarray:
    """Communication grid: the record's duration (read from the FMU) unless --duration is given."""
    stop = args.duration
    if stop is None:
        probe = TableFMU(args.fmu, start_values, "probe")
        stop = probe.real("signal.duration")
        probe.close()
        if stop <= 0:
            sys.exit("streaming reference (signal.source = input): give --duration")
    return comm_times(stop, args.step)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    fmu_arguments(ap)
    frame_arguments(ap)
    g = ap.add_argument_group("nonlinear storeys (Steel01; explicit scheme only)")
    g.add_argument("--nonlinear", action="store_true", help="Steel01 storeys instead of linear ones")
    g.add_argument("--yield-forces", type=floats,
                   help="storey yield forces, N (default: 0.5·g·mass above each storey)")
    g.add_argument("--hardening", type=float, default=0.05, help="Steel01 post-yield stiffness ratio b")
    g = ap.add_argument_group("coupling")
    g.add_argument("--scheme", choices=SCHEMES, default="iterative")
    g.add_argument("--order", choices=("sequential", "parallel"), default="sequential",
                   help="explicit scheme: table first, or both from the start values (libcosim's)")
    g.add_argument("--rtol", type=float, default=1e-9,
                   help="iterative, jacobian: |ΔF| tolerance / specimen weight")
    g.add_argument("--max-iter", type=int, default=50)
    g.add_argument("--relaxation", choices=("aitken", "none"), default="aitken")
    ap.add_argument("--layouts", default="dlst,ehst", help="tables to couple, comma-separated: dlst, ehst")
    ap.add_argument("--png", default="out/coupling.png", help="plot ('' for none)")
    args = ap.parse_args()

    frame = frame_from(args)
    nonlinear = None
    if args.nonlinear:
        above = np.cumsum(np.asarray(frame.masses)[::-1])[::-1]
        fy = args.yield_forces or tuple(0.5 * G * above)
        nonlinear = Steel01(tuple(fy), args.hardening)
        if args.scheme != "explicit":
            print("nonlinear storeys: using the explicit scheme (OpenSees cannot revert Steel01)", file=sys.stderr)
            args.scheme = "explicit"
    start_values = start_values_from(args)
    t = grid_from(args, start_values)
    layouts = tuple(c.strip().lower() for c in args.layouts.split(",") if c.strip())
    if not set(layouts) <= set(LAYOUTS):
        sys.exit(f"--layouts: choose from {', '.join(LAYOUTS)}")
    def listed(values, fmt="{:.4g}"):
        return ", ".join(fmt.format(float(v)) for v in values)
    print(f"specimen: {frame.n} storeys; masses {listed(frame.masses)} kg; stiffnesses {listed(frame.stiffnesses)} N/m; "
          f"dashpots {listed(frame.dashpots)} N·s/m")
    print(f"  modes {listed(frame.frequencies(), '{:.2f}')} Hz; damping ratios {listed(frame.damping_ratios(), '{:.3f}')}"
          + (f"; Steel01 yield forces {listed(nonlinear.yield_forces)} N, b = {nonlinear.hardening}"
             if nonlinear else ""))
    print(f"table: {args.fmu}, start values {start_values or 'defaults'}; {len(t) - 1} steps of {args.step} s")
    detail = {"explicit": f" ({args.order})", "jacobian": f" (F_ext ramped over the step, loop solved with the ramp's ∂table.a/∂F_ext, rtol {args.rtol})"}
    print(f"coupling: {args.scheme}" + detail.get(args.scheme, f" (Gauss–Seidel, rtol {args.rtol}, "
                                                               f"relaxation {args.relaxation})"))
    try:
        runs, summaries, bares = compare(args.fmu, frame, start_values, t, layouts, nonlinear=nonlinear,
                                         scheme=args.scheme, order=args.order, rtol=args.rtol,
                                         max_iter=args.max_iter, relaxation=args.relaxation)
    except (FMICallException, RuntimeError) as e:
        # The FMU has logged why (above): the watchdog's cause, or the iteration that failed.
        sys.exit(f"the coupled run stopped: {str(e).rstrip('.')}. The message above says why; a smaller --step, or "
                 "--scheme jacobian or iterative, holds a heavier or stiffer specimen (README, the coupling map).")
    print(format_table(runs, summaries))
    print("run times: " + ", ".join(f"{r.label} {r.seconds:.1f} s" for r in runs))
    if args.png:
        plot(args.png, frame, runs, bares)
        print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
