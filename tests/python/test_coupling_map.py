"""The coupling stability map (scripts/coupling_map.py): a few of its cells, with physics.

Runs use the first second (table time) of Taft at c = 5 (2 ms samples); the map itself uses 1.5 s.
"""
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from conftest import REPO

sys.path.insert(0, str(REPO / "scripts"))
import coupling_map as cm  # noqa: E402
from coupling import comm_times, run_table_alone  # noqa: E402
from dlst_metrics import nrmse  # noqa: E402

DURATION = 1.0
M2 = 10000.0


@pytest.fixture(scope="module")
def taft_values(taft) -> dict:
    return {"signal.file": str(taft)}


def test_exact_storey_is_exact_for_a_base_acceleration_linear_between_points():
    """ExactStorey against scipy's first-order-hold solution of z'' + 2ζωz' + ω²z = −a_b, at a
    step where ωh = 1.9 (300 Hz, 1 ms), where Newmark's rule is 20 % off in frequency."""
    storey = cm.Storey(2000.0, 300.0, 0.02)
    t = comm_times(0.2, 1e-3)
    a_b = np.sin(2 * np.pi * 40 * t) + 0.5 * np.sign(np.sin(2 * np.pi * 7 * t))
    w = 2 * np.pi * storey.frequency
    system = signal.StateSpace([[0.0, 1.0], [-w ** 2, -2 * storey.zeta * w]], [[0.0], [-1.0]], np.eye(2),
                               np.zeros((2, 1)))
    _, _, x = signal.lsim(system, a_b, t, interp=True)
    want = storey.stiffness * x[:, 0] + storey.dashpot * x[:, 1]
    exact, newmark = storey.model("exact"), storey.model("newmark")
    got, got_newmark = [0.0], [0.0]
    for k in range(len(t) - 1):
        for spec, out in ((exact, got), (newmark, got_newmark)):
            spec.step(1e-3, a_b[k + 1])
            out.append(spec.base_force())
    assert nrmse(got, want) < 1e-9
    assert nrmse(got_newmark, want) > 0.05  # the specimen's own integration error the map keeps out


def test_the_reference_is_the_exact_rigid_limit(fmu, taft_values):
    """The map's reference (iterative at 62.5 µs) for a rigid 12 t specimen equals the exact coupled
    system, the FMU alone carrying m2 + 12 t under the controller of m2, far below the errors the
    map reports (≥ 0.1 % at 1 ms)."""
    mass = 12000.0
    ref = cm.run(str(fmu), taft_values, cm.Storey(mass, math.inf), comm_times(DURATION, 6.25e-5), "iterative")
    exact = run_table_alone(str(fmu), cm.same_controller(str(fmu), taft_values, mass), ref.t)["table.a"]
    err = nrmse(ref.table_a, exact)
    print(f"\nreference vs the FMU alone with m2 + M: NRMSE {err:.2e}")
    assert err < 1e-4
    np.testing.assert_allclose(ref.force, -mass * ref.table_a, rtol=1e-12, atol=1e-9 * mass)


def test_a_heavy_rigid_specimen_cell(fmu, taft_values):
    """12 t rigid on the 10 t upper table at 1 ms: explicit is stopped by the watchdog (named as the
    coupling's instability), jacobian and iterative are stable and within 1 % of the exact coupled
    system; iterative converges in a few iterations."""
    mass = 12000.0
    rows = cm.cell(str(fmu), taft_values, cm.Storey(mass, math.inf), DURATION, (1e-3,))
    explicit, jacobian, iterative = (rows[(s, 1e-3)] for s in cm.SCHEMES)
    assert explicit["status"] == "discard" and 0.0 < explicit["t_end"] < 0.5, explicit
    assert "the coupling with the specimen is unstable at this step" in explicit["message"]
    t = comm_times(DURATION, 1e-3)
    exact = run_table_alone(str(fmu), cm.same_controller(str(fmu), taft_values, mass), t)["table.a"]
    for row, scheme in ((jacobian, "jacobian"), (iterative, "iterative")):
        got = cm.run(str(fmu), taft_values, cm.Storey(mass, math.inf), t, scheme)
        err = nrmse(got.table_a, exact)
        print(f"\n{scheme}: NRMSE {err:.2e} vs the FMU alone with m2 + M (map cell {cm.label(row)})")
        assert row["status"] == "ok" and err < 0.01
        assert row["e_table"] == pytest.approx(err, rel=0.05, abs=1e-5)  # the map's reference is that system
    assert iterative["iterations"] <= 4


def test_a_light_resonant_specimen_cell_converges_at_the_schemes_orders(fmu, taft_values):
    """1 t at 20 Hz: every scheme is stable; from 1 ms to 0.25 ms the explicit error falls 4× (first
    order: the force lags one step) and the jacobian and iterative errors 16× (second order)."""
    rows = cm.cell(str(fmu), taft_values, cm.Storey(0.1 * M2, 20.0), DURATION, (1e-3, 2.5e-4))
    for scheme, order in (("explicit", 1), ("jacobian", 2), ("iterative", 2)):
        coarse, fine = rows[(scheme, 1e-3)], rows[(scheme, 2.5e-4)]
        assert coarse["status"] == fine["status"] == "ok"
        ratio = coarse["e_force"] / fine["e_force"]
        print(f"\n{scheme}: {cm.label(coarse)} at 1 ms, {cm.label(fine)} at 0.25 ms, ratio {ratio:.1f}")
        assert 0.7 * 4 ** order < ratio < 1.3 * 4 ** order
    assert rows[("iterative", 1e-3)]["e_force"] < rows[("explicit", 1e-3)]["e_force"] / 10


@pytest.mark.slow
def test_the_jacobian_limit_is_the_coupled_mode_with_a_newmark_specimen(fmu, taft_values):
    """20 t at 300 Hz on the 10 t upper table, 1 ms, the first 3 s: the coupled mode is at
    √(1 + M/m2)·300 = 520 Hz, beyond the step's Nyquist frequency (500 Hz). Integrated exactly, the
    specimen keeps the jacobian scheme within 2 % of the iterative one; integrated by Newmark's rule
    (OpenSees), which puts that mode at (2/h)·atan(ωh/2) = 326 Hz without dissipation, the jacobian
    scheme's explicit table step (the force extrapolated to the middle of the step) removes more than
    the mode's 2 % damping and the difference grows at 326 Hz; 5 % damping or a 0.5 ms step hold it."""
    duration = 3.0

    def gap(storey, h, integrator):
        t = comm_times(duration, h)
        j, i = (cm.run(str(fmu), taft_values, storey, t, s, integrator) for s in ("jacobian", "iterative"))
        assert j.failure is None and i.failure is None
        return j.force - i.force, i.force

    d, ref = gap(cm.Storey(2 * M2, 300.0), 1e-3, "newmark")
    half = len(d) // 2
    late, early = np.abs(d[-200:]).max(), np.abs(d[half - 200:half]).max()
    spectrum = np.abs(np.fft.rfft(d[half:] * np.hanning(len(d) - half)))
    peak = np.fft.rfftfreq(len(d) - half, 1e-3)[np.argmax(spectrum)]
    print(f"\nNewmark, 1 ms: jacobian − iterative grows {late / early:.0f}× over 1.5 s, at {peak:.0f} Hz")
    assert nrmse(d + ref, ref) > 1.0 and late > 100 * early
    assert peak == pytest.approx(2e3 * math.atan(math.pi * 1e-3 * 300 * math.sqrt(3)) / (2 * math.pi), rel=0.02)
    for storey, h, integrator in ((cm.Storey(2 * M2, 300.0), 1e-3, "exact"),
                                  (cm.Storey(2 * M2, 300.0, 0.05), 1e-3, "newmark"),
                                  (cm.Storey(2 * M2, 300.0), 5e-4, "newmark")):
        d, ref = gap(storey, h, integrator)
        print(f"{integrator}, ζ = {storey.zeta}, {h * 1e3:g} ms: jacobian vs iterative "
              f"NRMSE {nrmse(d + ref, ref):.2e}")
        assert nrmse(d + ref, ref) < 0.02


def test_the_map_command(fmu, taft, tmp_path):
    out = tmp_path / "map"
    doc = tmp_path / "MAP.md"
    p = subprocess.run([sys.executable, "scripts/coupling_map.py", "--fmu", str(fmu), "--record", str(taft),
                        "--duration", "0.3", "--ratios", "1.2", "--frequencies", "100,inf", "--steps", "1e-3",
                        "--ref-step", "2.5e-4", "--out", str(out), "--doc", str(doc)],
                       cwd=REPO, capture_output=True, text=True, timeout=300, env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "| 1.2 | ✗ " in p.stdout and "| rigid |" in p.stdout, p.stdout
    assert out.with_suffix(".png").stat().st_size > 10_000
    assert len(out.with_suffix(".csv").read_text().splitlines()) == 1 + 2 * 3
    text = doc.read_text()
    assert "![coupling map](map.png)" in text and "scripts/coupling_map.py --duration 0.3" in text
