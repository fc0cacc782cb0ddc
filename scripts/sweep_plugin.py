"""The Dask worker plugin of scripts/sweep.py: puts the worker side of a sweep on a worker process
in one step — the modules sweep_worker.py and fmpy_callbacks.py, the FMU and the `dlst` binary.

Dask adds the plugins of a joining or restarted worker concurrently, and an uploaded file of 10 kB
or more is written in a thread: a plugin whose class lived in an uploaded module could be unpickled
while that module was still being written, and the restarted worker failed to start. This module is
pickled by value (it registers itself with cloudpickle), so unpickling the plugin needs nothing on
the worker's disk, and `setup` writes the modules before it imports them.
"""

import importlib
import os
import sys
from pathlib import Path

import cloudpickle
from distributed import WorkerPlugin

# The worker's modules, in import order (sweep_worker imports fmpy_callbacks).
MODULES = ("fmpy_callbacks", "sweep_worker")


class SweepFiles(WorkerPlugin):
    """The worker modules' sources, the FMU and the dlst binary, installed once per worker process."""

    name = "dlst-sweep-files"

    def __init__(self, fmu: bytes, dlst: bytes):
        here = Path(__file__).resolve().parent
        self.sources = {m: (here / f"{m}.py").read_bytes() for m in MODULES}
        self.fmu, self.dlst = fmu, dlst

    def setup(self, worker):
        where = Path(worker.local_directory)
        for name, source in self.sources.items():
            path = where / f"{name}.py"
            if not path.is_file() or path.read_bytes() != source:
                part = path.with_suffix(".part")
                part.write_bytes(source)
                os.replace(part, path)
        if sys.path[:1] != [str(where)]:
            sys.path.insert(0, str(where))
        importlib.invalidate_caches()
        for name, source in self.sources.items():
            # A module of another source (another version of the sweep) is replaced.
            module = sys.modules.get(name)
            if module is not None and Path(module.__file__).read_bytes() != source:
                del sys.modules[name]
            importlib.import_module(name)
        sys.modules["sweep_worker"].install(self.fmu, self.dlst, where / "dlst-sweep")


cloudpickle.register_pickle_by_value(sys.modules[__name__])
