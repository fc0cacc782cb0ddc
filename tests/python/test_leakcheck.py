"""The leak and memory-safety check (scripts/leakcheck.sh, docs/RELIABILITY.md) on the FMU under
test: 1000 load → instantiate → simulate → free → unload cycles of a C host under valgrind
memcheck, with no memcheck error, no lost block and no growth of still-reachable memory.

Without valgrind the test is skipped, except with ``CI=true``, where it fails: CI must not pass
by skipping.
"""

import os
import shutil
import subprocess

import pytest

from conftest import REPO, is_ci

CYCLES = 1000  # what the issue asks for


@pytest.mark.slow  # valgrind: 1000 cycles take minutes, not for the quick tier
def test_leakcheck(fmu):
    if shutil.which("valgrind") is None:
        if is_ci():
            pytest.fail("valgrind not found; CI=true requires it (Debian package valgrind)")
        pytest.skip("valgrind not found (Debian package valgrind)")
    p = subprocess.run(["bash", str(REPO / "scripts" / "leakcheck.sh"), str(CYCLES)],
                       env={**os.environ, "DLST_FMU": str(fmu)}, capture_output=True, text=True,
                       timeout=3600)
    assert p.returncode == 0, f"leakcheck.sh failed ({p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-6000:]}"
