"""The FMU reproduces the Taft table of docs/MODEL.md §8 when driven by a generic importer (fmpy).

The Rust tests check the same numbers on the library; this checks them through the C API, the
parameter plumbing (layout / strategy / baseCompensation / signal.file) and the output variables,
so a wrong value reference or a lost start value shows up as a wrong metric.
"""

import sys

import fmpy
import numpy as np
import pytest

from conftest import REPO, at2_header, default_compression

sys.path.insert(0, str(REPO / "scripts"))
from dlst_metrics import frequency_error  # noqa: E402

# run → (start values, E upper/table %, E lower %, max|relative.u| mm, max|lower.u| mm); None = n/a.
CASES = {
    "EHST": ({"layout": 1}, 3.38, None, None, 12.65),
    "strategy1": ({"layout": 2, "strategy": 1, "baseCompensation": True}, 1.21, 9.44, 0.97, 12.68),
    "strategy1-noBaseCompensation": ({"layout": 2, "strategy": 1, "baseCompensation": False},
                                     17.5, 9.19, 3.49, 12.63),
    "strategy2": ({"layout": 2, "strategy": 2}, 6.79, 6.62, 0.66, 12.64),
}


@pytest.mark.parametrize("case", CASES)
def test_taft_table(fmu, md, taft, case):
    values, e_up, e_low, rel_mm, low_mm = CASES[case]
    npts, dt_record = at2_header(taft)
    dt = dt_record / default_compression(md)  # dt_table = 0.002 s
    duration = npts * dt
    assert duration == pytest.approx(10.87, rel=1e-12)

    # fmpy's Co-Simulation loop steps at output_interval (2 ms); step_size matters only for ME.
    r = fmpy.simulate_fmu(
        str(fmu), start_values={"signal.file": str(taft), **values}, step_size=1e-3, output_interval=dt,
        stop_time=duration, output=["table.a", "ref.a", "lower.a", "ref.a_low", "relative.u", "lower.u",
                                    "signal.duration"])
    assert r["signal.duration"][0] == pytest.approx(duration, rel=1e-12)

    # The metric needs the N samples at t_k = k·dt exactly; fmpy may add the end point.
    k = np.arange(npts)
    assert len(r) >= npts
    np.testing.assert_allclose(r["time"][:npts], k * dt, rtol=0, atol=1e-12)
    r = r[:npts]

    assert 100 * frequency_error(r["table.a"], r["ref.a"]) == pytest.approx(e_up, abs=0.3)
    if e_low is not None:
        assert 100 * frequency_error(r["lower.a"], r["ref.a_low"]) == pytest.approx(e_low, abs=0.3)
        assert 1e3 * np.abs(r["relative.u"]).max() == pytest.approx(rel_mm, abs=0.1)
    else:  # EHST: no upper table, so no relative motion
        assert np.all(r["relative.u"] == 0)
    assert 1e3 * np.abs(r["lower.u"]).max() == pytest.approx(low_mm, abs=0.1)
