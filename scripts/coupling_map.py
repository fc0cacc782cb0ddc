"""The coupling stability map: which scheme and step a specimen needs on DLST.fmu.

    .venv/bin/python scripts/coupling_map.py [--record PATH] [--duration 1.5] [--ratios 0.1,0.3,1,2,3]
        [--frequencies 5,10,20,50,100,200,300,inf] [--steps 1e-3,2.5e-4] [--zeta 0.02]
        [--specimen exact|newmark] [--out docs/figures/coupling_map] [--doc docs/COUPLING_MAP.md]

Why. A coupled run's result depends on the communication step and on the coupling scheme, and a
heavy or stiff specimen makes the explicit scheme diverge. This script measures, for a
single-storey specimen (mass M = ratio × m2 on the upper table, natural frequency f on a fixed base,
damping ratio ζ), every scheme of scripts/coupling.py at every step: stable or not (and how it
failed: the FMU watchdog's Discard and its time, or an iteration that did not converge) and its
error against an exact reference, so that a user can pick a scheme and a step for a specimen.

The specimen. One storey, z'' + 2ζω z' + ω² z = −a_b (z relative to the table, a_b = table.a),
F_ext = k·z + c·z'. `--specimen exact` (default) integrates it exactly for a base acceleration
linear between communication points (matrix exponential, first-order hold): the map then shows the
error of the coupling alone. `--specimen newmark` uses Newmark's average-acceleration rule
(OpenSees' integrator in scripts/cosim_opensees.py), which adds its own period error
(ω̃h = 2·atan(ωh/2): −20 % in frequency at 300 Hz and 1 ms).

The reference. The same coupled system with the iterative scheme at `--ref-step` (default
62.5 µs, h/16 of 1 ms) and the exact specimen: the table's model is exact for any step
(docs/MODEL.md §9) and the exact specimen with the iterative scheme converges to the coupled
continuous system at second order, so its error is (1/16)² of the iterative error at 1 ms (the
script's `--check-reference` measures it against half that step). For the rigid limit the
coupled system is also exactly the FMU alone with m2 + M under the same controller (`upper.designMass`
and the isolation dashpot of m2 kept): tests/python/test_coupling_map.py checks the reference
against that one.

Error: NRMSE of F_ext (the force on the table, which also measures the specimen's response) and
of table.a against the reference at the communication points; a cell shows the larger.
"""
import argparse
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
from fmpy.fmi1 import FMICallException
from scipy.linalg import expm

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from coupling import SCHEMES, TableFMU, comm_times, couple  # noqa: E402
from dlst_metrics import nrmse  # noqa: E402
from project import REPO, TAFT, motions_dir  # noqa: E402
from specimen.frame import G, NewmarkFrame, ShearFrame  # noqa: E402

FMI2_DISCARD = 2
UNSTABLE = 1.0  # a run whose error exceeds 100 % is diverging, even if it ended before the watchdog stopped it


# --------------------------------------------------------------------------- specimens

class ExactStorey:
    """One storey on the table, integrated exactly for a base acceleration linear over each step.

    State (z, z') relative to the table; over a step the base acceleration goes linearly from its
    value at the start to `a_b` (first-order hold), and x⁺ = Φx + Γ₀·a₀ + Γ₁·(a_b − a₀) with Φ,
    Γ₀, Γ₁ from one matrix exponential of the augmented system (cached per step length).
    """

    def __init__(self, mass: float, stiffness: float, dashpot: float):
        self.mass, self.k, self.c = mass, stiffness, dashpot
        self.z = self.v = self.a_b = 0.0
        self._cache, self._saved = {}, None

    def _discretised(self, h: float) -> tuple:
        if h not in self._cache:
            a = np.zeros((4, 4))
            a[0, 1] = h
            a[1, 0], a[1, 1], a[1, 2] = -self.k / self.mass * h, -self.c / self.mass * h, -h
            a[2, 3] = 1.0  # the base acceleration's increment over the step, per unit of τ = t/h
            e = expm(a)
            self._cache[h] = tuple(float(x) for x in (e[0, 0], e[0, 1], e[1, 0], e[1, 1],
                                                      e[0, 2], e[1, 2], e[0, 3], e[1, 3]))
        return self._cache[h]

    def step(self, h: float, a_b: float) -> None:
        p00, p01, p10, p11, g0z, g0v, g1z, g1v = self._discretised(h)
        da = a_b - self.a_b
        self.z, self.v = (p00 * self.z + p01 * self.v + g0z * self.a_b + g1z * da,
                          p10 * self.z + p11 * self.v + g0v * self.a_b + g1v * da)
        self.a_b = float(a_b)

    def base_force(self) -> float:
        return self.k * self.z + self.c * self.v

    def checkpoint(self) -> None:
        self._saved = (self.z, self.v, self.a_b)

    def revert(self) -> None:
        self.z, self.v, self.a_b = self._saved


class RigidMass:
    """A truly rigid specimen (the limit f → ∞): F_ext = −M·table.a at the same instant, no spring,
    no integration."""

    def __init__(self, mass: float):
        self.mass, self.a, self._saved = mass, 0.0, 0.0

    def step(self, h: float, a_b: float) -> None:
        self.a = float(a_b)

    def base_force(self) -> float:
        return -self.mass * self.a

    def response(self) -> tuple:
        return [0.0], [self.a], [self.base_force()]

    def checkpoint(self) -> None:
        self._saved = self.a

    def revert(self) -> None:
        self.a = self._saved


def same_controller(fmu: str, values: dict, mass: float) -> dict:
    """Start values of the FMU alone carrying m2 + mass under the controller of m2: the exact
    coupled system for a rigid specimen on the DLST's upper table. The TVC is designed for
    `upper.designMass` (pinned to m2) and the isolation dashpot, which the FMU sizes from m2
    (c = 2·ζ·sqrt(k·m2)), is kept by scaling isolation.zeta."""
    probe = TableFMU(fmu, values, "probe")
    m2, zeta = probe.real("m2"), probe.real("isolation.zeta")
    probe.close()
    return {**values, "m2": m2 + mass, "upper.designMass": m2, "isolation.zeta": zeta * math.sqrt(m2 / (m2 + mass))}


@dataclass(frozen=True)
class Storey:
    """A specimen of the map: mass M (kg), fixed-base frequency f (Hz, inf: rigid), damping ratio ζ."""

    mass: float
    frequency: float
    zeta: float = 0.02

    @property
    def stiffness(self) -> float:
        return self.mass * (2.0 * math.pi * self.frequency) ** 2

    @property
    def dashpot(self) -> float:
        return 2.0 * self.zeta * math.sqrt(self.stiffness * self.mass)

    def model(self, integrator: str = "exact"):
        if math.isinf(self.frequency):
            return RigidMass(self.mass)
        if integrator == "exact":
            return ExactStorey(self.mass, self.stiffness, self.dashpot)
        return NewmarkFrame(ShearFrame((self.mass,), (self.stiffness,), (self.dashpot,)))


# --------------------------------------------------------------------------- one coupled run

@dataclass
class Outcome:
    """One coupled run: `failure` is None, "discard" (the FMU watchdog) or "no convergence",
    at table time `t_end`; histories on the grid up to the failure."""

    t: np.ndarray
    table_a: np.ndarray
    force: np.ndarray
    iterations: np.ndarray
    failure: Optional[str] = None
    t_end: float = 0.0
    message: str = ""
    seconds: float = 0.0


def run(fmu: str, values: dict, storey: Storey, t: np.ndarray, scheme: str, integrator: str = "exact",
        rtol: float = 1e-9) -> Outcome:
    """Couple the FMU and the storey over t with `scheme`; a failure ends the run, not the script."""
    start = time.perf_counter()
    discards = []
    def log(status: int, message: str) -> None:
        if status == FMI2_DISCARD:
            discards.append(message)

    table = TableFMU(fmu, values, "dlst", log=log)
    spec = storey.model(integrator)
    force = np.zeros(len(t))
    reached = [0]

    def observe(k: int) -> None:
        force[k], reached[0] = spec.base_force(), k

    failure, message = None, ""
    motion = iterations = None
    try:
        motion, iterations = couple(table, spec, t, scheme, tol=rtol * storey.mass * G, observe=observe)
    except FMICallException:
        failure, message = "discard", " ".join(discards)
    except RuntimeError as e:
        failure, message = "no convergence", str(e)
    finally:
        table.close()
    n = reached[0] + 1
    if motion is None:  # the histories up to the failure: table.a = (F_ext − inertia) is not kept, F_ext is
        return Outcome(t[:n], np.full(n, np.nan), force[:n], np.zeros(0, dtype=int), failure, float(t[n - 1]),
                       message, time.perf_counter() - start)
    return Outcome(t, motion[:, 2], force, iterations, None, float(t[-1]), "", time.perf_counter() - start)


def on_grid(x: np.ndarray, h: float, h_ref: float) -> np.ndarray:
    """Samples of a series of step h_ref at the points of step h (a multiple of h_ref)."""
    return x[::int(round(h / h_ref))]


def error(outcome: Outcome, reference: Outcome, h: float, h_ref: float) -> tuple:
    """(NRMSE of F_ext, NRMSE of table.a) of a run against the reference, on the run's grid."""
    return (nrmse(outcome.force, on_grid(reference.force, h, h_ref)),
            nrmse(outcome.table_a, on_grid(reference.table_a, h, h_ref)))


def cell(fmu: str, values: dict, storey: Storey, duration: float, steps: tuple, schemes: tuple = SCHEMES,
         h_ref: float = 6.25e-5, integrator: str = "exact") -> dict:
    """Every scheme at every step for one specimen: {(scheme, h): row}, row with the outcome's
    status, failure time, errors and iterations, and the reference's run time."""
    reference = run(fmu, values, storey, comm_times(duration, h_ref), "iterative")
    if reference.failure:
        raise RuntimeError(f"the reference run failed for {storey}: {reference.message}")
    rows = {}
    for h in steps:
        for scheme in schemes:
            o = run(fmu, values, storey, comm_times(duration, h), scheme, integrator)
            row = {"mass": storey.mass, "frequency": storey.frequency, "zeta": storey.zeta, "scheme": scheme,
                   "h": h, "status": o.failure or "ok", "t_end": o.t_end, "e_force": math.nan, "e_table": math.nan,
                   "iterations": float(o.iterations.mean()) if len(o.iterations) else math.nan,
                   "seconds": o.seconds, "message": o.message}
            if o.failure is None:
                row["e_force"], row["e_table"] = error(o, reference, h, h_ref)
                if not max(row["e_force"], row["e_table"]) <= UNSTABLE:
                    row["status"] = "diverging"
            rows[(scheme, h)] = row
    return rows


# --------------------------------------------------------------------------- the map

def label(row: dict) -> str:
    """A cell of the table: the error in %, or how the run failed and when."""
    if row["status"] == "ok":
        e = 100 * max(row["e_force"], row["e_table"])
        return f"{e:.2g} %" if e >= 0.01 else "<0.01 %"
    failed = {"discard": "✗ {:.2f} s", "no convergence": "✗ it. {:.2f} s", "diverging": "✗ grows"}
    return failed[row["status"]].format(row["t_end"])


def markdown(rows: list, ratios: tuple, frequencies: tuple, m2: float, steps: tuple) -> str:
    """One table per step: rows M/m2, columns f, cells 'explicit · jacobian · iterative'."""
    index = {(r["mass"], r["frequency"], r["scheme"], r["h"]): r for r in rows}
    out = []
    for h in steps:
        out.append(f"**h = {h * 1e3:g} ms** — cells: explicit · jacobian · iterative\n")
        out.append("| M/m2 | " + " | ".join(f"{f:g} Hz" if math.isfinite(f) else "rigid" for f in frequencies) + " |")
        out.append("|---|" + "---|" * len(frequencies))
        for ratio in ratios:
            cells = [" · ".join(label(index[(ratio * m2, f, s, h)]) for s in SCHEMES) for f in frequencies]
            out.append(f"| {ratio:g} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def plot(path: Path, rows: list, ratios: tuple, frequencies: tuple, m2: float, steps: tuple) -> None:
    """Heatmaps of log10(error %), one per scheme (rows) × step (columns); failed runs black."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    index = {(r["mass"], r["frequency"], r["scheme"], r["h"]): r for r in rows}
    fig, axes = plt.subplots(len(SCHEMES), len(steps), figsize=(4.2 * len(steps) + 1.2, 3.0 * len(SCHEMES)),
                             squeeze=False, sharex=True, sharey=True)
    norm = LogNorm(1e-3, 1e2)
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("black")
    image = None
    for i, scheme in enumerate(SCHEMES):
        for j, h in enumerate(steps):
            ax = axes[i, j]
            grid = np.full((len(ratios), len(frequencies)), np.nan)
            for a, ratio in enumerate(ratios):
                for b, f in enumerate(frequencies):
                    r = index[(ratio * m2, f, scheme, h)]
                    if r["status"] == "ok":
                        grid[a, b] = max(100 * max(r["e_force"], r["e_table"]), norm.vmin)
                    ax.text(b, a, label(r).replace(" %", "").replace("✗ ", "✗\n"), ha="center", va="center",
                            fontsize=6.5, color="white" if r["status"] != "ok" or grid[a, b] < 1 else "black")
            image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap, norm=norm)
            ax.set_xticks(range(len(frequencies)), [f"{f:g}" if math.isfinite(f) else "rigid" for f in frequencies])
            ax.set_yticks(range(len(ratios)), [f"{r:g}" for r in ratios])
            ax.set_title(f"{scheme}, h = {h * 1e3:g} ms", fontsize=10)
            if i == len(SCHEMES) - 1:
                ax.set_xlabel("specimen frequency f (Hz, fixed base)")
            if j == 0:
                ax.set_ylabel("M / m2")
    fig.colorbar(image, ax=axes, label="error (%): NRMSE of F_ext or table.a vs the reference; black: failed",
                 shrink=0.8)
    fig.suptitle("Coupling DLST.fmu with a one-storey specimen: error and failures (✗: watchdog Discard at t)",
                 fontsize=11)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def page(table: str, figure: str, command: str, details: str) -> str:
    return f"""# Coupling stability map: which scheme and step a specimen needs

Generated by `scripts/coupling_map.py`; do not edit by hand, make it again with the command at the
end. {details}

A cell is one specimen — one storey of mass M on the upper table (m2), natural frequency f on a
fixed base, damping ratio ζ — coupled with DLST.fmu by one scheme of scripts/coupling.py at one
communication step h. It shows the error (NRMSE of F_ext or of table.a, the larger, against the
reference) or how the run failed: `✗ t s` the FMU's watchdog stopped it with fmi2Discard at table
time t ("the coupling with the specimen is unstable at this step"), `✗ it.` the iterative scheme
did not converge, `✗ grows` the error exceeded 100 % before the end.

The reference is the same coupled system with the iterative scheme at a small step and the specimen
integrated exactly (the table's model is exact for any step, docs/MODEL.md §9), so the error is
that of the coupling alone; a specimen integrated by Newmark's rule (OpenSees) adds its own
period error, (ωh)²/12 for ωh ≪ 1 (−20 % in frequency at 300 Hz and 1 ms).

![coupling map]({figure})

{table}
```sh
{command}
```
"""


def floats(text: str) -> tuple:
    return tuple(float(x) for x in text.split(","))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(REPO / "target" / "fmu" / "DLST.fmu"))
    ap.add_argument("--record", help=f"ground motion (.AT2/CSV); default {TAFT} from $DLST_MOTIONS, "
                                     "else the FMU's built-in synthetic record")
    ap.add_argument("--duration", type=float, default=1.5, help="table time of each run, s")
    ap.add_argument("--ratios", type=floats, default=(0.1, 0.3, 1.0, 2.0, 3.0), help="specimen mass / m2")
    ap.add_argument("--frequencies", type=floats, default=(5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 300.0, math.inf),
                    help="specimen fixed-base frequencies, Hz (inf: a rigid mass)")
    ap.add_argument("--steps", type=floats, default=(1e-3, 2.5e-4), help="communication steps, s")
    ap.add_argument("--zeta", type=float, default=0.02, help="specimen damping ratio")
    ap.add_argument("--ref-step", type=float, default=6.25e-5, help="the reference's step, s (divides every step)")
    ap.add_argument("--specimen", choices=("exact", "newmark"), default="exact", help="the specimen's integrator")
    ap.add_argument("--check-reference", action="store_true",
                    help="also measure the reference's own error (against half its step) at the heaviest, "
                         "stiffest cell")
    ap.add_argument("--out", default="docs/figures/coupling_map", help="PREFIX: writes PREFIX.png and PREFIX.csv")
    ap.add_argument("--doc", help="write a documentation page with the figure and tables (e.g. docs/COUPLING_MAP.md)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="FMU start value")
    args = ap.parse_args()

    from project import start_values

    values = dict(start_values(args.set))
    record = args.record or (str(motions_dir() / TAFT) if (motions_dir() / TAFT).is_file() else None)
    if record:
        values["signal.file"] = str(Path(record).resolve())
    probe = TableFMU(args.fmu, values, "probe")
    m2, sample_step = probe.real("m2"), probe.real("signal.sample_step")
    probe.close()
    source = Path(record).name if record else "the built-in synthetic record"
    print(f"{source}, first {args.duration:g} s (sample step {sample_step * 1e3:g} ms); m2 = {m2:g} kg; "
          f"specimen ζ = {args.zeta:g}, {args.specimen} integration; "
          f"reference: iterative at {args.ref_step * 1e6:g} µs")
    start = time.perf_counter()
    rows, checked = [], ""
    for ratio in args.ratios:
        for f in args.frequencies:
            c = cell(args.fmu, values, Storey(ratio * m2, f, args.zeta), args.duration, args.steps,
                     h_ref=args.ref_step, integrator=args.specimen)
            rows += c.values()
            print(f"M/m2 = {ratio:g}, f = {f:g} Hz: " + "; ".join(
                f"{s} {h * 1e3:g} ms {label(r)}" for (s, h), r in c.items()), flush=True)
    if args.check_reference:
        stiffest = max(f for f in args.frequencies if math.isfinite(f))
        storey = Storey(max(args.ratios) * m2, stiffest, args.zeta)
        fine = run(args.fmu, values, storey, comm_times(args.duration, args.ref_step / 2), "iterative")
        ref = run(args.fmu, values, storey, comm_times(args.duration, args.ref_step), "iterative")
        e = error(ref, fine, args.ref_step, args.ref_step / 2)
        checked = (f"The reference's own error, against half its step, at M/m2 = {max(args.ratios):g} and "
                   f"f = {stiffest:g} Hz: {100 * e[0]:.2g} % (F_ext), {100 * e[1]:.2g} % (table.a).")
        print(checked)
    seconds = time.perf_counter() - start
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    keys = [k for k in rows[0] if k != "message"]
    with open(out.with_suffix(".csv"), "w") as fh:
        fh.write(",".join(keys) + "\n")
        fh.writelines(",".join(str(r[k]) for k in keys) + "\n" for r in rows)
    plot(out.with_suffix(".png"), rows, args.ratios, args.frequencies, m2, args.steps)
    table = markdown(rows, args.ratios, args.frequencies, m2, args.steps)
    print(table)
    print(f"{len(rows)} runs in {seconds:.0f} s; wrote {out.with_suffix('.png')}, {out.with_suffix('.csv')}")
    if args.doc:
        doc = Path(args.doc)
        figure = os.path.relpath(out.with_suffix(".png"), doc.parent)
        command = " ".join([".venv/bin/python scripts/coupling_map.py"] + [
            f"--{k.replace('_', '-')} {','.join(f'{x:g}' for x in v) if isinstance(v, tuple) else v}"
            for k, v in vars(args).items() if k not in ("fmu", "record", "set", "check_reference") and v is not None]
            + (["--check-reference"] if args.check_reference else []))
        details = (f"{source}, first {args.duration:g} s (table time; sample step `signal.sample_step` = "
                   f"{sample_step * 1e3:g} ms), DLST defaults (m2 = {m2:g} kg), specimen damping ratio "
                   f"ζ = {args.zeta:g}, {args.specimen} specimen integration, reference step "
                   f"{args.ref_step * 1e6:g} µs; {len(rows)} runs in {seconds:.0f} s. {checked}")
        doc.write_text(page(table, figure, command, details))
        print(f"wrote {doc}")


if __name__ == "__main__":
    main()
