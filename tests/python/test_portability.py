"""The shipped binary loads on older Linux distributions: `binaries/linux64/DLST.so` may need no
glibc symbol version above 2.17 (RHEL 7; so RHEL 8, Ubuntu 20.04 and most HPC clusters load it).
Linked against the build machine's glibc it needed 2.34 (`pthread_key_*`); the packager links it
with cargo-zigbuild against 2.17 (fmu/src/lib.rs, `build_cdylib`).
"""

import re
import shutil
import subprocess
import zipfile

import pytest

from conftest import is_ci

GLIBC_MAX = (2, 17)
BINARY = "binaries/linux64/DLST.so"


def glibc_version(text: str) -> tuple:
    return tuple(int(x) for x in text.split("."))


def objdump() -> str:
    path = shutil.which("objdump")
    if path is None:
        reason = "objdump not found (Debian package binutils, installed by scripts/setup.sh)"
        if is_ci():
            pytest.fail(reason)
        pytest.skip(reason)
    return path


def test_binary_is_linked_nodelete(fmu, tmp_path):
    """`dlclose` must not unmap DLST.so (its statics would leak per load cycle, docs/RELIABILITY.md):
    the packager links it with `-z nodelete`, which sets NODELETE in the dynamic section's FLAGS_1."""
    with zipfile.ZipFile(fmu) as z:
        so = z.extract(BINARY, tmp_path)
    headers = subprocess.run([objdump(), "-p", so], capture_output=True, text=True, check=True).stdout
    flags = re.search(r"^\s*FLAGS_1\s+(0x[0-9a-f]+)", headers, re.M)
    assert flags, f"{BINARY} has no FLAGS_1 entry (not linked with -z nodelete):\n{headers[-2000:]}"
    assert int(flags.group(1), 16) & 0x8, f"DF_1_NODELETE not set in FLAGS_1 {flags.group(1)}"


def test_binary_needs_glibc_2_17_at_most(fmu, tmp_path):
    objdump_path = objdump()
    with zipfile.ZipFile(fmu) as z:
        so = z.extract(BINARY, tmp_path)
    table = subprocess.run([objdump_path, "-T", so], capture_output=True, text=True, check=True).stdout
    # One line per dynamic symbol, e.g. "0000… DF *UND*  0000… (GLIBC_2.34) pthread_key_create".
    needed = {}
    for line in table.splitlines():
        for version in re.findall(r"\bGLIBC_(\d+(?:\.\d+)+)\b", line):
            needed.setdefault(glibc_version(version), []).append(line.split()[-1])
    assert needed, f"no GLIBC_ symbol versions in {BINARY}: not a glibc binary?\n{table[:2000]}"
    too_new = {".".join(map(str, v)): sorted(set(symbols)) for v, symbols in needed.items() if v > GLIBC_MAX}
    assert not too_new, f"{BINARY} needs glibc above 2.17: {too_new}"
    # The build links what it needs from glibc: at least the 2.2.5 baseline of x86-64.
    assert max(needed) >= (2, 2, 5)
