"""Coupling DLST.fmu with a specimen: the FMU as a master sees it and the three coupling schemes.

One implementation serves every master script: scripts/cosim_opensees.py (OpenSees frame),
scripts/iterate_with_specimen.py (drive iteration with the specimen on) and
scripts/coupling_map.py (the stability and accuracy map over specimen mass and frequency).

A specimen is any object with
- `step(h, a_b)`: advance to t + h, the table's absolute acceleration being a_b at t + h;
- `base_force()`: F_ext now, the force of the specimen on the table (+x, docs/MODEL.md);
- `checkpoint()` / `revert()`: remember the committed state / go back to it (iterative and
  jacobian schemes only).

Schemes (`couple(..., scheme=...)`):
- explicit: each model steps once per communication step. `order="sequential"` (default): the
  table steps first with the force of the previous communication point held over the step (the
  FMU holds inputs), then the specimen steps with the table motion just computed. The only lag is
  the force's: one step, a first-order error in h. `order="parallel"`: both step from the other's
  values at the start of the step (Jacobi, what libcosim's fixed-step algorithm does; a lag on
  both sides, so about twice the error).
- jacobian: the interface-Jacobian scheme, a fixed two table steps per step. F_ext is passed as
  the ramp from F_n to F_{n+1} (fmi2SetRealInputDerivatives; the linear model integrates it
  exactly), so table.a(t_{n+1}) is affine in F_{n+1}: a(F) = a_p + S·(F − F_p). The table steps
  once from a saved state with the predicted end force F_p (extrapolated from the last two points),
  the specimen alone solves F = specimen(a(F)) (reverted, secant, exact after two steps for a
  linear specimen), and the table steps again from the saved state on the ramp to that F: every
  step is then the monolithic coupled step, with no lag to extrapolate. S, the instantaneous
  ∂table.a/∂F_ext = 1/m2 plus the state's response to the ramp, is measured by one probe step
  (the end force moved by m2·1 m/s²); with the linear hydraulics the table is time-invariant and
  one probe per step length serves the run, with the nonlinear one each step probes again (three
  table steps). It holds heavy, stiff specimens at 1 ms (20 t at 300 Hz on m2 = 10 t, where the
  held, extrapolated force diverged) and is about half the iterative scheme's error, whose force is
  held constant over the step.
- iterative: Gauss–Seidel within the step. The FMU state is saved (fmi2GetFMUstate) and the
  specimen's committed state is remembered; each iteration restores both, steps the table with the
  force guess, steps the specimen with the resulting table motion and compares the new base shear
  with the guess, until |ΔF| <= tol. The FMU holds the mean of the forces at both ends of the step
  (the best constant over the step: second order in h) and its outputs at the end are read with
  the end force (`table.a` depends on `F_ext` directly). Aitken relaxation (default) keeps the
  iteration convergent when the specimen's instantaneous mass exceeds m2, where plain Gauss–Seidel
  would diverge; the iteration counts are returned.
"""
import atexit
import ctypes
import os
import shutil
from typing import Callable, Optional

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

from fmpy_callbacks import callbacks

SCHEMES = ("explicit", "jacobian", "iterative")
ORDERS = ("sequential", "parallel")


def comm_times(stop: float, h: float) -> np.ndarray:
    """Communication points k·h on a nanosecond grid, as libcosim computes them.

    Both masters then pass bit-identical (t, h) pairs to the FMU, which makes their runs
    comparable to round-off (the last bits of h vary, as in libcosim).
    """
    h_ns = round(h * 1e9)
    n = int(round(stop * 1e9)) // h_ns
    return np.arange(n + 1) * h_ns / 1e9


_EXTRACTED = {}
_LOGGERS = []  # never freed: fmpy's native proxy may still call the newest one after its instance is gone


def _extracted(fmu: str):
    """(model description, unzip directory) of an FMU, extracted once per process."""
    key = os.path.abspath(fmu)
    st = os.stat(key)
    if _EXTRACTED.get(key, (None,))[0] != (st.st_mtime_ns, st.st_size):
        md = fmpy.read_model_description(key)
        unzipdir = fmpy.extract(key)
        atexit.register(shutil.rmtree, unzipdir, ignore_errors=True)
        _EXTRACTED[key] = ((st.st_mtime_ns, st.st_size), md, unzipdir)
    return _EXTRACTED[key][1:]


class TableFMU:
    """DLST.fmu through fmpy's FMU2Slave: start values, steps, outputs, state save/restore."""

    MOTION = ("table.u", "table.v", "table.a")

    def __init__(self, fmu: str, start_values: dict, name: str = "dlst",
                 log: Optional[Callable[[int, str], None]] = None):
        """log(status, message) receives the FMU's messages instead of fmpy printing them."""
        self.md, unzipdir = _extracted(fmu)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        own = None
        if log is not None:
            own = callbacks(lambda env, inst, status, cat, msg: log(status, msg.decode()))
            _LOGGERS.append(own)
        self.slave.instantiate(callbacks=None if own is None else own[0])
        for key, value in start_values.items():
            self.set(key, value)
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.vr_f = [self.vars["F_ext"].valueReference]
        self.vr_motion = [self.vars[n].valueReference for n in self.MOTION]
        self.vr_ref = [self.vars["ref.a"].valueReference]
        self._state = None

    def set(self, name: str, value) -> None:
        v = self.vars[name]
        if v.type == "Real":
            self.slave.setReal([v.valueReference], [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.slave.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.slave.setBoolean([v.valueReference], [bool(value)])
        else:
            self.slave.setString([v.valueReference], [str(value)])

    def real(self, name: str) -> float:
        return self.slave.getReal([self.vars[name].valueReference])[0]

    def step(self, t: float, h: float, force: float) -> None:
        """One communication step with F_ext = force held over it."""
        self.slave.setReal(self.vr_f, [force])
        self.slave.doStep(t, h)

    def ramp_step(self, t: float, h: float, start: float, end: float) -> float:
        """One communication step with F_ext the ramp from `start` at t to `end` at t + h
        (fmi2SetRealInputDerivatives, integrated exactly by the linear model); returns table.a at
        t + h with F_ext = end."""
        self.slave.setReal(self.vr_f, [start])
        self.slave.setRealInputDerivatives(self.vr_f, [1], [(end - start) / h])
        self.slave.doStep(t, h)
        return self.motion(end)[2]

    def motion(self, force: float) -> tuple:
        """(table.u, table.v, table.a, ref.a) now, with F_ext = force (table.a feeds F_ext through)."""
        self.slave.setReal(self.vr_f, [force])
        return tuple(self.slave.getReal(self.vr_motion)) + (self.slave.getReal(self.vr_ref)[0],)

    def linear(self) -> bool:
        """The linearised hydraulics (`hydraulics` = 1): the table is linear time-invariant, so its
        response to F_ext's ramp over a step of a given length is the same at every step."""
        return self.slave.getInteger([self.vars["hydraulics"].valueReference])[0] == 1

    def feedthrough(self) -> float:
        """∂table.a/∂F_ext now (fmi2GetDirectionalDerivative): 1/m2, or 1/(m1 + m2) for the EHST."""
        return self.slave.getDirectionalDerivative(self.vr_motion[2:], self.vr_f, [1.0])[0]

    def save(self) -> None:
        """Save the FMU state (into the same buffer after the first time)."""
        if self._state is None:
            self._state = self.slave.getFMUstate()
        else:
            self.slave.fmi2GetFMUstate(self.slave.component, ctypes.byref(self._state))

    def restore(self) -> None:
        self.slave.setFMUstate(self._state)

    def close(self) -> None:
        """Free the instance; after an FMU error only free it (terminate is illegal then)."""
        try:
            if self._state is not None:
                self.slave.freeFMUstate(self._state)
            self.slave.terminate()
        except Exception:  # noqa: BLE001 - the error that stopped the run is the one to report
            pass
        finally:
            self.slave.freeInstance()


def run_table_alone(fmu: str, start_values: dict, t: np.ndarray) -> dict:
    """The FMU alone (F_ext = 0): table motion and target on the grid t."""
    table = TableFMU(fmu, start_values, "bare")
    try:
        rows = [table.motion(0.0)]
        for k in range(len(t) - 1):
            table.step(t[k], t[k + 1] - t[k], 0.0)
            rows.append(table.motion(0.0))
    finally:
        table.close()
    rows = np.array(rows)
    return {"t": t, "table.u": rows[:, 0], "table.v": rows[:, 1], "table.a": rows[:, 2], "ref.a": rows[:, 3]}


def solve_interface(spec, h: float, a_guess: float, slope: float, f_guess: float, tol: float, max_iter: int,
                    t: float) -> tuple:
    """The jacobian scheme's algebraic loop at the end of a step: the force F with
    F = V(a_guess + slope·(F − f_guess)), V the specimen's base shear after a step to the base
    acceleration given. The table's end acceleration is affine in the end force of the ramp
    (slope measured by `couple`), so the table is not stepped in the loop; the specimen is
    (reverted each time) in a secant iteration, exact after two evaluations for a linear specimen.
    Returns (F, specimen steps)."""
    spec.checkpoint()
    force, previous = f_guess, None
    for it in range(1, max_iter + 1):
        if it > 1:
            spec.revert()
        spec.step(h, a_guess + slope * (force - f_guess))
        r = spec.base_force() - force
        if abs(r) <= tol:
            return spec.base_force(), it
        step = r if previous is None or r == previous[1] else -r * (force - previous[0]) / (r - previous[1])
        previous, force = (force, r), force + step
    raise RuntimeError(f"jacobian coupling did not converge in {max_iter} specimen steps at t = {t:.6f} s "
                       f"(|ΔF| = {abs(r):.3e} N, tolerance {tol:.3e} N)")


def couple(table: TableFMU, spec, t: np.ndarray, scheme: str = "iterative", order: str = "sequential",
           tol: float = 1e-6, max_iter: int = 50, relaxation: str = "aitken",
           observe: Optional[Callable[[int], None]] = None) -> tuple:
    """Step `table` and `spec` together over the grid t with a coupling scheme (module doc).

    tol: |ΔF| tolerance in N of the iterative and jacobian schemes. observe(k) is called at every
    communication point k once both models are there (k = 0 first), e.g. to record the
    specimen's response. Returns (motion, iterations): motion[k] = (table.u, table.v, table.a,
    ref.a) at t[k], iterations[k] = specimen steps of step k. An FMU Discard (the watchdog) raises
    fmpy's FMICallException and a failed iteration RuntimeError, both at the step that failed.
    """
    if scheme not in SCHEMES or order not in ORDERS:
        raise ValueError(f"unknown scheme {scheme!r} / order {order!r}")
    n_points = len(t)
    motion = np.zeros((n_points, 4))
    iterations = np.zeros(n_points - 1, dtype=int)
    f_n = f_prev = 0.0                 # base shear at t_n and t_{n−1}
    slopes = {}                        # jacobian: ∂table.a(t + h)/∂F_ext(t + h) over a ramp, per step h in ns
    linear = scheme == "jacobian" and table.linear()
    motion[0] = table.motion(0.0)
    if observe:
        observe(0)
    for k in range(n_points - 1):
        tk, h = t[k], t[k + 1] - t[k]
        if scheme == "explicit":
            a_start = motion[k, 2]
            table.step(tk, h, f_n)
            motion[k + 1] = table.motion(f_n)
            spec.step(h, motion[k + 1, 2] if order == "sequential" else a_start)
            f_new = spec.base_force()
            iterations[k] = 1
        elif scheme == "jacobian":
            table.save()
            guess = 2.0 * f_n - f_prev   # linear predictor of the end force
            a_guess = table.ramp_step(tk, h, f_n, guess)
            slope = slopes.get(round(h * 1e9)) if linear else None
            if slope is None:  # probe: the same step with the end force moved by m2·1 m/s²
                delta = 1.0 / table.feedthrough()
                table.restore()
                slope = (table.ramp_step(tk, h, f_n, guess + delta) - a_guess) / delta
                slopes[round(h * 1e9)] = slope
            f_new, iterations[k] = solve_interface(spec, h, a_guess, slope, guess, tol, max_iter, tk)
            table.restore()
            table.ramp_step(tk, h, f_n, f_new)
            motion[k + 1] = table.motion(f_new)
        else:
            table.save()
            spec.checkpoint()
            guess = 2.0 * f_n - f_prev   # linear predictor
            omega, r_old = 1.0, None
            for it in range(1, max_iter + 1):
                if it > 1:
                    table.restore()
                    spec.revert()
                table.step(tk, h, 0.5 * (f_n + guess))
                motion[k + 1] = table.motion(guess)
                spec.step(h, motion[k + 1, 2])
                f_new = spec.base_force()
                r = f_new - guess
                if abs(r) <= tol:
                    break
                if relaxation == "aitken" and r_old is not None and r != r_old:
                    omega = -omega * r_old / (r - r_old)
                guess, r_old = guess + omega * r, r
            else:
                raise RuntimeError(f"iterative coupling did not converge in {max_iter} iterations at "
                                   f"t = {tk:.6f} s (|ΔF| = {abs(r):.3e} N, tolerance {tol:.3e} N)")
            iterations[k] = it
        f_prev, f_n = f_n, f_new
        if observe:
            observe(k + 1)
    return motion, iterations
