#!/usr/bin/env bash
# The main job: build DLST.fmu and simulate its built-in default excitation through fmpy,
# printing the tracking metrics and writing out/default.png. Extra arguments go to
# scripts/run_default.py (e.g. --set layout=1 --set signal.file=/path/record.AT2).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
cargo run --release -p dlst-fmu -- --out target/fmu/DLST.fmu
.venv/bin/python scripts/run_default.py --fmu target/fmu/DLST.fmu "$@"
