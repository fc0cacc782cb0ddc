"""scripts/iterate_with_specimen.py: drive iteration through DLST.fmu coupled with an OpenSees frame.

The signal processing is the CLI's (one implementation): these tests check the script's own
plumbing (records the FMU reads, the start values it forwards) and, in the slow test, that
iterating with the specimen on beats the drive iterated on the bare table and converges like the
bare table's iteration. (Identified at 0.25 Hz, the default 3-storey frame's 7.9 Hz mode was
smeared — coherence 0.79 there, so 7.6–8.1 Hz was left uncorrected — and the error levelled off
near 19–23 % NRMSE; at 0.0625 Hz it falls by about 1 − g per iteration: docs/RESULTS.md §7.)
"""
import sys

import numpy as np
import pytest

from conftest import REPO

sys.path.insert(0, str(REPO / "scripts"))
import iterate_with_specimen as its  # noqa: E402


def test_records_round_trip_and_settings_are_forwarded(tmp_path):
    values = np.sin(np.arange(50) * 0.3) * 1e-3
    path = its.write_record(tmp_path / "r.csv", 0.002, values)
    assert np.array_equal(its.read_record(path), values)
    lines = path.read_text().splitlines()
    assert lines[0] == "time,accel" and lines[2].startswith("0.002,")
    flags = its.settings_flags({"signal.file": "x", "signal.pga": 0, "m2": 12000.0, "baseCompensation": False})
    assert flags == ["--set", "m2=12000.0", "--set", "baseCompensation=false"]


@pytest.mark.slow
def test_iterating_with_the_specimen_beats_the_bare_table_drive(fmu, taft, cli, tmp_path):
    pytest.importorskip("openseespy")
    result = its.main(["--fmu", str(fmu), "--record", str(taft), "--cli", str(cli), "--iterations", "2",
                       "--noise-duration", "40", "--scheme", "explicit", "--out", str(tmp_path), "--png", ""])
    c = result["columns"]
    bare, iterated, plain = c["bare-table drive"], c["drive iterated with the specimen"], c["target as drive"]
    # The specimen changes the table: the drive iterated with it on beats the bare-table drive ...
    assert iterated["NRMSE"] < bare["NRMSE"] and iterated["E"] < bare["E"], c
    # ... and the error falls every iteration with the specimen on.
    nrmse = [r["NRMSE"] for r in result["rows"]]
    assert all(b < a for a, b in zip(nrmse, nrmse[1:])), nrmse
    assert iterated["NRMSE"] < 0.7 * plain["NRMSE"], c
    # ... by about (1 - g) = 0.2 per iteration, as on the bare table: the specimen's mode is
    # resolved, nothing is left uncorrected (the 0.25 Hz identification stalled at 19 % here).
    assert all(b < 0.3 * a for a, b in zip(nrmse, nrmse[1:])), nrmse
    assert iterated["NRMSE"] < 0.03, c
