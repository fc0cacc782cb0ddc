"""The Dask side of scripts/sweep.py that must need nothing on the cluster's machines: the worker
plugin that puts the worker side of a sweep on each worker process in one step — the modules
sweep_worker.py and fmpy_callbacks.py, the FMU and the `dlst` binary — and the function through
which the client submits the worker's functions (`task_function`).

Both are pickled by value (this module registers itself with cloudpickle; the task function is a
local one, which only cloudpickle can pickle), so neither the scheduler nor a worker imports this
module or the worker's:
- Dask adds the plugins of a joining or restarted worker concurrently, and an uploaded file of
  10 kB or more is written in a thread: a plugin whose class lived in an uploaded module could be
  unpickled while that module was still being written, and the restarted worker failed to start.
  `SweepFiles.setup` writes the modules itself and then runs them.
- The scheduler unpickles every task it receives, and a plugin reaches only the workers: a task
  that named `sweep_worker.run_batch` could not reach a `dask scheduler` on a machine without the
  repository. A task carries the task function and the name of the worker's function instead.
"""

import hashlib
import importlib
import os
import sys
import types
from pathlib import Path

import cloudpickle
from distributed import WorkerPlugin

# The worker's modules, in import order (sweep_worker imports fmpy_callbacks).
MODULES = ("fmpy_callbacks", "sweep_worker")
# Set on each module that SweepFiles runs: the SHA-256 of its source.
DIGEST = "__dlst_sweep_source_sha256__"


def task_function():
    """`call(name, *args)`: `sweep_worker.<name>(*args)` on a worker (where SweepFiles has run
    the module). A local function, so a task holds its code, not a reference to this module."""

    def call(name: str, *args):
        return getattr(importlib.import_module("sweep_worker"), name)(*args)

    return call


class SweepFiles(WorkerPlugin):
    """The worker modules' sources, the FMU and the dlst binary, installed once per worker process."""

    name = "dlst-sweep-files"

    def __init__(self, fmu: bytes, dlst: bytes):
        here = Path(__file__).resolve().parent
        self.sources = {m: (here / f"{m}.py").read_bytes() for m in MODULES}
        self.fmu, self.dlst = fmu, dlst

    def setup(self, worker):
        where = Path(worker.local_directory)
        stale = False
        for name in MODULES:
            source = self.sources[name]
            digest = hashlib.sha256(source).hexdigest()
            module = sys.modules.get(name)
            # A module of another source (another version of the sweep), and every module after
            # it (which imported from it), is run again.
            stale = stale or module is None or getattr(module, DIGEST, None) != digest
            if stale:
                _run(name, source, digest, where / f"{name}.py")
        sys.modules["sweep_worker"].install(self.fmu, self.dlst, where / "dlst-sweep")


def _run(name: str, source: bytes, digest: str, path: Path) -> None:
    """Runs `source` as the module `name` (in sys.modules). The file is written for tracebacks only: the source is
    compiled here, never from a cached .pyc of an earlier file of the same size and time."""
    part = path.with_suffix(".part")
    part.write_bytes(source)
    os.replace(part, path)
    module = types.ModuleType(name)
    module.__file__ = str(path)
    setattr(module, DIGEST, digest)
    sys.modules[name] = module
    try:
        exec(compile(source, str(path), "exec"), module.__dict__)
    except BaseException:
        del sys.modules[name]
        raise


cloudpickle.register_pickle_by_value(sys.modules[__name__])
