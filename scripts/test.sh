#!/usr/bin/env bash
# Runs every test: Rust unit and integration tests (physics, FMI wrapper, the FMU through the
# `fmi` importer crate), the Python suite (fmpy, fmutool, libcosimpy, the state-table sweep,
# valgrind leak check, cross-check package) on the packaged FMU, and a short fuzzing run of every
# cargo-fuzz target (DLST_FUZZ_SECONDS each, default 10; 0 skips it).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
cargo run --release -p dlst-fmu -- --out target/fmu/DLST.fmu
export DLST_FMU="$root/target/fmu/DLST.fmu"
cargo test --workspace
.venv/bin/python -m pytest -q tests/python
if [ "${DLST_FUZZ_SECONDS:-10}" -gt 0 ]; then
  bash scripts/fuzz.sh "${DLST_FUZZ_SECONDS:-10}"
fi
