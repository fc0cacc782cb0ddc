"""Shared fixtures and helpers of the Python test suite of DLST.fmu.

Run as ``.venv/bin/python -m pytest tests/python`` from the repository root.

- ``fmu``: the FMU under test. ``$DLST_FMU`` if set, else ``<repo>/target/fmu/DLST.fmu``, built
  with the packager if missing. The tests use a private copy made once per session, so all of
  them see the same bytes even if someone re-packages the FMU while the suite runs.
- ``motions_dir`` / ``taft``: the recorded ground motions (never copied into the repository):
  ``scripts/project.py``'s ``motions_dir()`` (``$DLST_MOTIONS``). Missing records skip the
  test, except with ``CI=true`` (any case), where they fail it: CI must not pass by skipping.
- ``slaves``: a factory of ``fmpy.fmi2.FMU2Slave`` instances that records the FMU's log
  messages and frees every instance at teardown.
"""

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))
from fmpy_callbacks import callbacks  # noqa: E402
from project import TAFT  # noqa: E402,F401 (re-exported for the tests)
from project import build_cli  # noqa: E402
from project import motions_dir as project_motions_dir  # noqa: E402
FMI2_ERROR = 3
FMI2_DISCARD = 2
FMI2_WARNING = 1


# --------------------------------------------------------------------------- environment

def pytest_configure(config):
    config.addinivalue_line("markers", "slow: runs for more than 30 s (deselect with -m 'not slow')")


def is_ci() -> bool:
    return os.environ.get("CI", "").lower() == "true"


def skip_or_fail(reason: str):
    """Skip locally; fail under CI=true, where a missing prerequisite must not pass silently."""
    if is_ci():
        pytest.fail(f"{reason}; CI=true requires the ground motions (set DLST_MOTIONS)")
    pytest.skip(f"{reason} (set DLST_MOTIONS)")


def run_packager(*args: str, timeout: float = 3600) -> None:
    """`cargo run --release -p dlst-fmu -- ARGS` in the repository (waits for the cargo lock)."""
    cmd = ["cargo", "run", "--release", "-p", "dlst-fmu", "--", *args]
    p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-4000:]}"


@pytest.fixture(scope="session")
def fmu(tmp_path_factory) -> Path:
    """Path of (a session copy of) the FMU under test."""
    env = os.environ.get("DLST_FMU")
    if env:
        source = Path(env)
        if not source.is_file():
            pytest.fail(f"DLST_FMU={env} is not a file")
    else:
        source = REPO / "target" / "fmu" / "DLST.fmu"
        if not source.is_file():
            run_packager()
    copy = tmp_path_factory.mktemp("fmu") / "DLST.fmu"
    shutil.copyfile(source, copy)
    return copy


# Start values baked into FMUs by the packager's `--set` (the `baked_fmus` fixture): the
# configurations the FMU Compliance Checker cannot set itself, and one of Reals, a Boolean and an
# Integer to check that every type is baked to the bit.
BAKED_CASES = {
    "EHST": {"layout": 1},
    "strategy 2": {"strategy": 2},
    "nonlinear": {"hydraulics": 2},
    "types": {"m2": 12345.678901234567, "isolation.zeta": 0.1, "baseCompensation": "false", "signal.seed": 3},
}


def packager_args(values: dict) -> list:
    return [a for name, value in values.items() for a in ("--set", f"{name}={value}")]


@pytest.fixture(scope="session")
def baked_fmus(fmu, tmp_path_factory) -> dict:
    """case of BAKED_CASES → an FMU packaged with those `--set` start values, around the session
    FMU's own binary (`--library`), so the binary is built once."""
    d = tmp_path_factory.mktemp("baked")
    library = d / "DLST.so"
    with zipfile.ZipFile(fmu) as z:
        library.write_bytes(z.read("binaries/linux64/DLST.so"))
    out = {}
    for case, values in BAKED_CASES.items():
        out[case] = d / f"{case.replace(' ', '_')}.fmu"
        run_packager("--library", str(library), "--out", str(out[case]), *packager_args(values))
    return out


@pytest.fixture(scope="session")
def md(fmu):
    return fmpy.read_model_description(str(fmu))


@pytest.fixture(scope="session")
def unzipdir(fmu, tmp_path_factory) -> str:
    return fmpy.extract(str(fmu), unzipdir=str(tmp_path_factory.mktemp("unzipped")))


@pytest.fixture(scope="session")
def vr(md) -> dict:
    """Variable name → value reference."""
    return {v.name: v.valueReference for v in md.modelVariables}


@pytest.fixture(scope="session")
def outputs(md) -> list:
    """Names of all Real outputs, in model-description order."""
    return [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `dlst` binary: ``$DLST_CLI``, else built (``cargo build --release -p dlst-cli``)."""
    return Path(os.environ.get("DLST_CLI") or build_cli())


@pytest.fixture(scope="session")
def motions_dir() -> Path:
    d = project_motions_dir()
    if not d.is_dir():
        skip_or_fail(f"ground motion folder {d} not found")
    return d


@pytest.fixture(scope="session")
def taft(motions_dir) -> Path:
    """The Taft record of docs/MODEL.md §8 (PEER RSN15 TAF021)."""
    p = motions_dir / TAFT
    if not p.is_file():
        skip_or_fail(f"ground motion file {p} not found")
    return p


def at2_header(path: Path) -> tuple:
    """(NPTS, DT) from a PEER .AT2 header; spaces around '=' are allowed (see SOURCES.md)."""
    m = re.search(r"NPTS\s*=\s*(\d+)\s*,\s*DT\s*=\s*([0-9.Ee+-]+)", Path(path).read_text())
    assert m, f"{path}: no NPTS/DT header"
    return int(m.group(1)), float(m.group(2))


def default_compression(md) -> float:
    return float(next(v.start for v in md.modelVariables if v.name == "signal.compression"))


# --------------------------------------------------------------------------- FMU2Slave helpers

_RECORDERS = []  # never freed: fmpy's proxy may call the newest one after its test ended


class LogRecorder:
    """An fmi2 logger that keeps (instance, status, category, message) of every message.

    fmpy's C proxy formats the variadic message (ctypes cannot), but it keeps *one* Python
    logger per process: the newest recorder receives the messages of every instance. Hence one
    recorder per test (the `slaves` fixture), and recorders are never garbage-collected.
    """

    def __init__(self):
        self.messages = []
        self.callbacks, self._logger = callbacks(self._log)
        _RECORDERS.append(self)

    def _log(self, env, instance, status, category, message):
        self.messages.append((instance.decode() if instance else None, status, category.decode(), message.decode()))

    def clear(self):
        self.messages.clear()

    def with_status(self, status: int) -> list:
        return [m for _, s, _, m in self.messages if s == status]


@pytest.fixture
def slaves(md, unzipdir):
    """`new(name)` → an instantiated FMU2Slave logging into `new.log`; all freed at teardown."""
    created = []
    log = LogRecorder()

    def new(name: str = "dlst") -> FMU2Slave:
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        s.instantiate(callbacks=log.callbacks)
        created.append(s)
        return s

    new.log = log
    yield new
    for s in created:
        try:
            s.freeInstance()
        except Exception:  # an instance in an odd state must not hide the test's own result
            pass


def set_values(slave: FMU2Slave, md, values: dict) -> None:
    """Set variables by name, with the FMI setter of their type."""
    by_name = {v.name: v for v in md.modelVariables}
    for name, value in values.items():
        v = by_name[name]
        if v.type == "Real":
            slave.setReal([v.valueReference], [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            slave.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            slave.setBoolean([v.valueReference], [bool(value)])
        else:
            slave.setString([v.valueReference], [str(value)])


def initialize(slave: FMU2Slave, md, values: dict = None) -> None:
    """Set `values`, then setupExperiment(t = 0), enter and exit initialisation."""
    set_values(slave, md, values or {})
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()


def run_steps(slave: FMU2Slave, vrs: list, n: int, h: float, k0: int = 0) -> np.ndarray:
    """Steps k0 … n-1 of size h (communication point k·h); row i = `vrs` after step k0 + i."""
    rows = []
    for k in range(k0, n):
        slave.doStep(k * h, h)
        rows.append(slave.getReal(vrs))
    return np.array(rows)
