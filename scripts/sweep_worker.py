"""The worker side of scripts/sweep.py: one run of DLST.fmu through fmpy, its metrics by `dlst metrics`.

A Dask worker process receives this module, the FMU and the `dlst` binary once (the `SweepFiles`
plugin of sweep_plugin.py writes them into the worker's local directory and extracts the FMU);
each thread of the worker keeps one FMU instance and calls fmi2Reset before every run, so what a
run computes never depends on the worker, the thread or the runs before it. The FMU is stepped on the reference's sample grid
(`signal.sample_step`), every output recorded; `dlst metrics` turns the outputs (a .npy array on
its stdin) into the metrics row, so the numbers are those of the Rust library, computed once.

This file and fmpy_callbacks.py travel in that plugin, so a remote worker needs only the Python
packages.
"""

import csv
import ctypes
import hashlib
import io
import math
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

from fmpy_callbacks import callbacks

FMI2_WARNING = 1
# Grace added to stop_time / dt before flooring it to a sample count (times are multiples of dt).
GRID_SLACK = 1e-9
# Longest a `dlst metrics` call may take (a run of 2^20 samples takes well under a second).
METRICS_TIMEOUT = 300


# --------------------------------------------------------------------------- files on a worker

class Files:
    """The FMU (model description, unzip directory) and the dlst binary of this process."""

    def __init__(self, fmu: Path, dlst: Path, unzipdir: Path):
        self.fmu, self.dlst, self.unzipdir = fmu, dlst, unzipdir
        self.md = fmpy.read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.records = unzipdir.parent / "records"


_FILES = None


def install(fmu: bytes, dlst: bytes, where: Path) -> Files:
    """Writes the FMU and the binary into `where` (once per content) and extracts the FMU."""
    global _FILES
    digest = hashlib.sha256(fmu + dlst).hexdigest()[:16]
    if _FILES is not None and _FILES.fmu.parent.name == digest:
        return _FILES
    d = Path(where) / digest
    d.mkdir(parents=True, exist_ok=True)
    fmu_path, dlst_path, unzipdir = d / "DLST.fmu", d / "dlst", d / "fmu"
    fmu_path.write_bytes(fmu)
    dlst_path.write_bytes(dlst)
    dlst_path.chmod(0o755)
    if unzipdir.exists():
        shutil.rmtree(unzipdir)
    fmpy.extract(str(fmu_path), unzipdir=str(unzipdir))
    _FILES = Files(fmu_path, dlst_path, unzipdir)
    return _FILES


def files() -> Files:
    """This worker's files (installed by the SweepFiles plugin, or by `install` in one process)."""
    if _FILES is None:
        raise RuntimeError("the sweep's files are not installed on this worker (SweepFiles plugin)")
    return _FILES


def record_bytes(data: bytes) -> bytes:
    """The task that holds a record's bytes on the cluster (its result is the record)."""
    return data


def record_file(data: bytes, digest: str, name: str) -> Path:
    """The record `data` as a file of this worker (written once; the name keeps its extension)."""
    path = files().records / digest / name
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, delete=False) as f:
            f.write(data)
        os.replace(f.name, path)
    return path


# --------------------------------------------------------------------------- FMU instances

class _Log:
    """The FMU's log messages, by instance name. fmpy's native proxy formats the variadic
    messages but keeps one Python logger per process, so every instance of the process shares
    this one and the messages are sorted by the instance name."""

    def __init__(self):
        self.messages = {}
        self.callbacks, self._logger = callbacks(self._log)

    def _log(self, env, instance, status, category, message):
        if status > FMI2_WARNING:
            name = instance.decode(errors="replace") if instance else ""
            self.messages.setdefault(name, []).append(message.decode(errors="replace"))


_LOG = None
_LOG_LOCK = threading.Lock()


def _log() -> _Log:
    global _LOG
    with _LOG_LOCK:
        if _LOG is None:
            _LOG = _Log()
    return _LOG


class FmuError(Exception):
    """An FMI call returned discard, error or fatal; the text is the FMU's own message."""


class Instance:
    """One FMU instance, reset before each use, set through the raw FMI functions (a run makes
    two calls per sample, so fmpy's Python wrappers would cost more than the model)."""

    def __init__(self, md, unzipdir: Path, name: str):
        self.md, self.name = md, name
        self.vars = {v.name: v for v in md.modelVariables}
        self.items = {t.name: {i.name.lower(): int(i.value) for i in t.items} for t in md.typeDefinitions}
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate(callbacks=_log().callbacks)
        self.c = self.slave.component
        self.dll = self.slave.dll

    def check(self, status: int, what: str) -> None:
        """FmuError with the FMU's last message (which names the function) if `status` is a failure."""
        if status > FMI2_WARNING:
            messages = _log().messages.pop(self.name, [])
            raise FmuError(messages[-1] if messages else f"{what}: status {status}")

    def reset(self) -> None:
        _log().messages.pop(self.name, None)
        self.check(self.dll.fmi2Reset(self.c), "fmi2Reset")

    def set(self, name: str, value) -> None:
        v = self.vars[name]
        vr = (ctypes.c_uint * 1)(v.valueReference)
        if v.type == "Real":
            status = self.dll.fmi2SetReal(self.c, vr, 1, (ctypes.c_double * 1)(value))
        elif v.type in ("Integer", "Enumeration"):
            status = self.dll.fmi2SetInteger(self.c, vr, 1, (ctypes.c_int * 1)(value))
        elif v.type == "Boolean":
            status = self.dll.fmi2SetBoolean(self.c, vr, 1, (ctypes.c_int * 1)(1 if value else 0))
        else:
            status = self.dll.fmi2SetString(self.c, vr, 1, (ctypes.c_char_p * 1)(str(value).encode()))
        self.check(status, f"{name} = {value}")

    def real(self, names: list) -> list:
        vrs = (ctypes.c_uint * len(names))(*(self.vars[n].valueReference for n in names))
        out = (ctypes.c_double * len(names))()
        self.check(self.dll.fmi2GetReal(self.c, vrs, len(names), out), "fmi2GetReal")
        return list(out)

    def boolean(self, name: str) -> bool:
        vr = (ctypes.c_uint * 1)(self.vars[name].valueReference)
        out = (ctypes.c_int * 1)()
        self.check(self.dll.fmi2GetBoolean(self.c, vr, 1, out), f"fmi2GetBoolean {name}")
        return bool(out[0])

    def initialize(self) -> None:
        self.check(self.dll.fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment")
        self.check(self.dll.fmi2EnterInitializationMode(self.c), "fmi2EnterInitializationMode")
        self.check(self.dll.fmi2ExitInitializationMode(self.c), "fmi2ExitInitializationMode")

    def sample(self, outputs: list, n: int, dt: float) -> np.ndarray:
        """`time` and `outputs` at t_k = k·dt, k = 0 … n−1 (one fmi2DoStep of dt between samples)."""
        data = np.empty((n, 1 + len(outputs)))
        data[:, 0] = np.arange(n) * dt
        vrs = (ctypes.c_uint * len(outputs))(*(self.vars[o].valueReference for o in outputs))
        buf = (ctypes.c_double * len(outputs))()
        values = np.ctypeslib.as_array(buf)
        step, get, c, m = self.dll.fmi2DoStep, self.dll.fmi2GetReal, self.c, len(outputs)
        for k in range(n):
            if k:
                status = step(c, (k - 1) * dt, dt, 1)
                if status > FMI2_WARNING:
                    self.check(status, f"fmi2DoStep at t = {(k - 1) * dt:.6g} s")
            status = get(c, vrs, m, buf)
            if status > FMI2_WARNING:
                self.check(status, "fmi2GetReal")
            data[k, 1:] = values
        return data

    def free(self) -> None:
        try:
            self.slave.freeInstance()
        except Exception:  # noqa: BLE001 - an instance in an odd state is dropped anyway
            pass


_THREAD = threading.local()


def _instance() -> Instance:
    """This thread's instance of this worker's FMU (a new one after a failed reset, or when a
    later sweep installed another FMU)."""
    inst = getattr(_THREAD, "instance", None)
    if inst is not None and inst.md is not files().md:
        inst.free()
        inst = _THREAD.instance = None
    if inst is None:
        f = files()
        inst = Instance(f.md, f.unzipdir, f"dlst-sweep-{os.getpid()}-{threading.get_ident()}")
        _THREAD.instance = inst
    try:
        inst.reset()
    except FmuError:
        inst.free()
        _THREAD.instance = None
        return _instance()
    return inst


# --------------------------------------------------------------------------- one run

def cli_value(value) -> str:
    """A typed parameter value as `dlst --set` reads it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_field(text: str):
    """A field of the metrics CSV: empty → None, true/false → bool, a number → float, else text."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return float(text)
    except ValueError:
        return text


def metrics(outputs: list, data: np.ndarray, label: str, settings: list) -> dict:
    """`dlst metrics` on the sampled outputs: the metrics row as a dict (text fields parsed)."""
    dtype = np.dtype([("time", "<f8")] + [(o, "<f8") for o in outputs])
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(data).view(dtype).reshape(len(data)))
    cmd = [str(files().dlst), "metrics", "--input", "-", "--out", "-", "--label", label]
    for name, value in settings:
        cmd += ["--set", f"{name}={cli_value(value)}"]
    p = subprocess.run(cmd, input=buf.getvalue(), capture_output=True, timeout=METRICS_TIMEOUT)
    lines = p.stdout.decode().splitlines()
    if p.returncode not in (0, 1) or len(lines) != 2:
        raise RuntimeError(f"dlst metrics failed ({p.returncode}): {p.stderr.decode().strip()[-2000:]}")
    header, values = next(csv.reader([lines[0]])), next(csv.reader([lines[1]]))
    return {h: parse_field(v) for h, v in zip(header, values)}


def run(task: dict, record: bytes = None) -> dict:
    """One run: `task` from sweep.py (base row, parameters, record, stop time) → the result row.

    The base row (run key, record, variant, parameters) is completed with `status`, `message` and
    the metrics row of `dlst metrics`. A run the FMU refuses or that fails on the way has no
    samples: `dlst metrics` still classifies the parameter set (infeasible design, unstable loop),
    and otherwise the row is an error with the FMU's message.
    """
    f = files()
    inst = _instance()
    fmu_error = None
    data = np.empty((0, 1 + len(f.outputs)))
    try:
        for name, value in task["set"]:
            inst.set(name, value)
        if record is not None:
            inst.set("signal.file", str(record_file(record, task["record_digest"], task["record_name"])))
        else:
            inst.set("signal.seed", task["seed"])
        inst.initialize()
        if inst.boolean("closedLoop.stable"):
            dt, duration = inst.real(["signal.sample_step", "signal.duration"])
            n = int(round(duration / dt))
            if task.get("stop_time") is not None:
                n = min(n, int(math.floor(task["stop_time"] / dt + GRID_SLACK)) + 1)
            data = inst.sample(f.outputs, n, dt)
    except FmuError as e:
        fmu_error = str(e)
        data = data[:0]
    row = dict(task["base"])
    m = metrics(f.outputs, data, row["record"], task["set"])
    status, message = m.pop("status"), m.pop("message") or ""
    if fmu_error is not None and status not in ("infeasible", "unstable"):
        status, message = "error", fmu_error
    row["status"], row["message"] = status, message
    for name, value in m.items():
        row.setdefault(name, value)
    return row


def run_batch(tasks: list, record: bytes = None) -> list:
    """`run` of each task (runs of one record): the rows, in order. A run that raises is a row with
    its error, so one run never takes the others of its batch with it."""
    rows = []
    for t in tasks:
        try:
            rows.append(run(t, record))
        except Exception as e:  # noqa: BLE001 - any failure of one run is that run's row
            rows.append(error_row(t["base"], e))
    return rows


def error_row(base: dict, e: BaseException) -> dict:
    """The row of a run that failed with `e`: its base row, status error and the exception."""
    row = dict(base)
    row["status"], row["message"] = "error", f"{type(e).__name__}: {e}"
    return row


def refusal(inst: Instance, values: list):
    """The first of `values` (name, typed value) that a reset instance refuses: (name, message), or None."""
    inst.reset()
    for name, value in values:
        try:
            inst.set(name, value)
        except FmuError as e:
            return name, str(e)
    return None
