#!/usr/bin/env bash
# The main job: build DLST.fmu and simulate its built-in default excitation through fmpy,
# printing the tracking metrics (computed by the dlst CLI, also built here: one implementation
# of each metric) and writing out/default.png and out/default_spectra.png (the response spectra
# with the ±10 % band, drawn by `dlst metrics --plot`). Extra arguments go to
# scripts/run_default.py (e.g. --set layout=1 --set signal.file=/path/record.AT2).
#
# Installs only what this job needs: python3-venv and a venv with fmpy, numpy and matplotlib
# (the test command, scripts/test.sh, installs the rest). The FMU is rebuilt only when a source
# is newer than it; with the FMU and the venv in place it just runs.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
fmu=target/fmu/DLST.fmu
command -v cargo >/dev/null || { echo "run_default.sh: needs a Rust toolchain (cargo): https://rustup.rs" >&2; exit 1; }
if ! .venv/bin/python -c "import fmpy, numpy, matplotlib" 2>/dev/null; then
  bash scripts/debian.sh python3-venv
  bash scripts/venv.sh fmpy numpy matplotlib
fi
sources=(Cargo.toml Cargo.lock src fmu/src fmu/Cargo.toml modelDescription/src modelDescription/Cargo.toml)
if [ ! -f "$fmu" ] || [ -n "$(find "${sources[@]}" -newer "$fmu" -print -quit)" ]; then
  cargo run --release -p dlst-fmu -- --out "$fmu"
fi
# The CLI's own check of what is newer than it (a no-op when it is up to date).
cargo build --release -q -p dlst-cli
cli="$(cargo metadata --format-version 1 --no-deps | .venv/bin/python -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')/release/dlst"
.venv/bin/python scripts/run_default.py --fmu "$fmu" --cli "$cli" "$@"
