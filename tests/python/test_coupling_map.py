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
from coupling import TableFMU, comm_times, couple, run_table_alone  # noqa: E402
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


def jacobian_run(fmu, values: dict, storey, t: np.ndarray, integrator: str = "exact") -> tuple:
    """The jacobian scheme coupling `storey` on the grid t: (F_ext, table.a, table steps taken)."""
    table = TableFMU(str(fmu), values)
    steps = [0]
    do_step = table.slave.doStep

    def counted(*args):
        steps[0] += 1
        return do_step(*args)

    table.slave.doStep = counted
    spec = storey.model(integrator)
    force = np.zeros(len(t))

    def observe(k):
        force[k] = spec.base_force()

    try:
        motion, _ = couple(table, spec, t, "jacobian", tol=1e-9 * storey.mass * cm.G, observe=observe)
    finally:
        table.close()
    return force, motion[:, 2], steps[0]


def test_jacobian_scheme_holds_a_heavy_stiff_storey_at_1_ms(fmu, taft_values):
    """20 t at 300 Hz on the 10 t upper table, 1 ms, the first 3 s. The table–specimen mode,
    √(1 + M/m2)·300 = 520 Hz, lies beyond the step's Nyquist frequency (500 Hz), and Newmark's rule
    (OpenSees) puts it at (2/h)·atan(ωh/2) = 326 Hz without numerical dissipation: a table step with
    the force extrapolated over the step removed more than the mode's 2 % damping and the run grew.
    The jacobian scheme passes F_ext as the ramp from F_n to F_{n+1} (fmi2SetRealInputDerivatives) and
    solves F_{n+1} with the slope of table.a(t_{n+1}) in F_{n+1} over that ramp, so every step is the
    monolithic coupled step: within 1 % of the exact coupled system for both specimen integrators,
    with exactly two table steps per communication step (predictor, corrector) and one probe."""
    duration = 3.0
    storey = cm.Storey(2 * M2, 300.0)
    reference = cm.run(str(fmu), taft_values, storey, comm_times(duration, 6.25e-5), "iterative")
    t = comm_times(duration, 1e-3)
    for integrator in ("newmark", "exact"):
        force, table_a, steps = jacobian_run(fmu, taft_values, storey, t, integrator)
        e_force, e_table = nrmse(force, reference.force[::16]), nrmse(table_a, reference.table_a[::16])
        print(f"\n{integrator}: jacobian at 1 ms, NRMSE {100 * e_force:.3g} % (F_ext), {100 * e_table:.3g} % "
              f"(table.a); {steps} table steps for {len(t) - 1} communication steps")
        assert max(e_force, e_table) < 0.01
        assert steps == 2 * (len(t) - 1) + 1


def test_jacobian_scheme_probes_every_step_with_the_nonlinear_hydraulics(fmu, taft_values):
    """With `hydraulics` = 2 the table is not time-invariant, so the jacobian scheme measures the
    slope of table.a in the ramp's end force at every step (three table steps per step): the 20 t,
    300 Hz storey at 1 ms then stays within 1 % of the iterative scheme at 0.25 ms on the same
    nonlinear table."""
    values = {**taft_values, "hydraulics": 2}
    storey = cm.Storey(2 * M2, 300.0)
    reference = cm.run(str(fmu), values, storey, comm_times(DURATION, 2.5e-4), "iterative")
    t = comm_times(DURATION, 1e-3)
    force, table_a, steps = jacobian_run(fmu, values, storey, t)
    e = max(nrmse(force, reference.force[::4]), nrmse(table_a, reference.table_a[::4]))
    print(f"\nnonlinear hydraulics: jacobian at 1 ms, NRMSE {100 * e:.3g} %, {steps} table steps")
    assert e < 0.01
    assert steps == 3 * (len(t) - 1)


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
