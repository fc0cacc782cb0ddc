#!/usr/bin/env bash
# Runs every test: Rust unit and integration tests (physics, FMI wrapper, the FMU through the
# `fmi` importer crate) and the Python suite (fmpy, fmutool, libcosimpy) on the packaged FMU.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
cargo run --release -p dlst-fmu -- --out target/fmu/DLST.fmu
export DLST_FMU="$root/target/fmu/DLST.fmu"
cargo test --workspace
.venv/bin/python -m pytest -q tests/python
