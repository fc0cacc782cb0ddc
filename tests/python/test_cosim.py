"""Coupling DLST.fmu with a structural specimen: scripts/cosim_opensees.py and cosim_libcosim.py.

The specimen is an OpenSeesPy shear frame (fmpy master) or a pythonfmu shear-frame FMU (libcosim
master). Runs use the first 3 s (table time) of Taft at c = 5: the strong shaking starts at
about 1 s, and 3 s keep the suite's run time short.

What "the FMU alone with m2 + M" means here. A rigid specimen of mass M on the table must give the
table the motion of a table carrying m2 + M under the *same* controller: the coupled FMU keeps the
TVC designed for m2, the lab's situation when a specimen is mounted. So the FMU alone runs with
`m2 = m2 + M` and the design mass pinned to the original one (`upper.designMass = m2`, EHST
`lower.designMass = m1 + m2`); the run with the TVC redesigned for m2 + M (docs/MODEL.md §3) is a
different closed loop, ≈ 7 % NRMSE away on Taft, and the test checks that it is far enough away for
the comparison to tell the two controllers apart.
"""
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from conftest import REPO
from fmpy.fmi1 import FMICallException

sys.path.insert(0, str(REPO / "scripts"))
import cosim_libcosim  # noqa: E402
import cosim_opensees as co  # noqa: E402
import coupling_map  # noqa: E402
from dlst_metrics import nrmse  # noqa: E402
from specimen.frame import NewmarkFrame, ShearFrame  # noqa: E402

DURATION = 3.0
M2 = 10000.0
M1 = 10000.0


def default_frame() -> ShearFrame:
    return ShearFrame.with_damping_ratio((2000.0,) * 3, (2.5e7,) * 3, 0.02)


def rigid_frame(mass: float, f_spring: float = 1000.0) -> ShearFrame:
    """A 'rigid' specimen: one storey, spring at f_spring ≫ the table's band, critically damped.

    Critical damping: Newmark's average acceleration maps the spring mode of a lightly damped
    storey into the band below its Nyquist frequency with a resonance peak there; fed back through
    the table's direct force-to-acceleration path with a one-step lag, that peak makes the explicit
    coupling unstable. A rigid body has no resonance, so none is modelled.
    """
    k = mass * (2 * np.pi * f_spring) ** 2
    return ShearFrame((mass,), (k,), (2.0 * np.sqrt(k * mass),))


def on_grid(x: np.ndarray, h: float, h_ref: float) -> np.ndarray:
    """Samples of a series of step h at the points of step h_ref (a multiple of h)."""
    return x[::int(round(h_ref / h))]


@pytest.fixture(scope="module")
def taft_values(taft) -> dict:
    return {"signal.file": str(taft)}


# --------------------------------------------------------------------------- rigid specimen

@pytest.mark.parametrize("layout", ["dlst", "ehst"])
def test_rigid_specimen_equals_added_mass(fmu, taft_values, layout):
    mass = 0.25 * M2
    values = {**taft_values, "layout": co.LAYOUTS[layout]}
    pinned = {"upper.designMass": M2} if layout == "dlst" else {"lower.designMass": M1 + M2}
    heavy_same_controller = {**values, "m2": M2 + mass, **pinned}
    want = {h: co.run_table_alone(str(fmu), heavy_same_controller, co.comm_times(DURATION, h))["table.a"]
            for h in (2e-3, 1e-3, 5e-4)}

    # Iterative, 1 ms, OpenSees: within 1 % (and F_ext = −M·table.a: the sign convention).
    run = co.cosimulate(str(fmu), rigid_frame(mass), values, co.comm_times(DURATION, 1e-3), scheme="iterative")
    err_iterative = nrmse(run.base_a, want[1e-3])
    print(f"\n{layout}: iterative h = 1 ms: NRMSE {err_iterative:.2e} vs the same controller on m2 + M; "
          f"iterations per step mean {run.iterations.mean():.2f}, max {run.iterations.max()}")
    assert err_iterative < 0.01
    assert nrmse(run.base_force, -mass * run.base_a) < 0.01
    assert nrmse(run.base_a, co.run_table_alone(str(fmu), values, run.t)["table.a"]) > 0.05  # the mass matters

    # The FMU alone with m2 + M and the TVC redesigned for it: another closed loop.
    heavy = co.run_table_alone(str(fmu), {**values, "m2": M2 + mass}, run.t)["table.a"]
    gap = nrmse(heavy, want[1e-3])
    print(f"{layout}: FMU alone with m2 + M (TVC redesigned for it): NRMSE {gap:.2e} vs the same controller; "
          f"{nrmse(run.base_a, heavy):.2e} vs the coupled run")
    assert err_iterative < gap / 5, "the reference cannot tell the two controllers apart"

    # Explicit: the error is reported, bounded as derived in tests/external_force.rs
    # (≈ r·h·ω̄, r = M / moving mass, ω̄ = rms(jerk)/rms(a)), and falls in proportion to h.
    moving = M2 + mass + (M1 if layout == "ehst" else 0.0)
    a_ref = want[1e-3]
    omega = np.sqrt(np.mean(np.diff(a_ref / 1e-3) ** 2) / np.mean(a_ref ** 2))
    errors = []
    for h in (2e-3, 1e-3, 5e-4):
        explicit = co.cosimulate(str(fmu), rigid_frame(mass), values, co.comm_times(DURATION, h), scheme="explicit")
        err = nrmse(explicit.base_a, want[h])
        tol = 2.0 * mass / moving * h * omega
        print(f"{layout}: explicit h = {h * 1e3:g} ms: NRMSE {err:.2e} (derived bound {tol:.2e})")
        assert err < tol
        errors.append(err)
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(1.6 < r < 2.5 for r in ratios), f"halving h changed the explicit error by {ratios}"


def test_jacobian_scheme_holds_a_heavy_rigid_specimen(fmu, taft_values):
    """A 12 t rigid mass on the 10 t upper table at 1 ms: the explicit scheme diverges (the lagged
    force through table.a's direct dependence on F_ext, ratio M/m2 > 1) and the watchdog ends the
    run; the jacobian scheme, which passes F_ext as a ramp over the step and solves that algebraic
    loop with the slope of table.a in the end force, gives the motion of the same controller
    carrying m2 + M within 1 % (0.17 % at 1 ms), second order in the step. The reference keeps the isolation dashpot, which the FMU sizes
    from m2 (c = 2·ζ·sqrt(k·m2)), by scaling isolation.zeta."""
    mass = 12000.0
    same_controller = coupling_map.same_controller(str(fmu), taft_values, mass)
    t = co.comm_times(DURATION, 1e-3)
    with pytest.raises(FMICallException):
        co.cosimulate(str(fmu), rigid_frame(mass), taft_values, t, scheme="explicit")
    errors = []
    for h in (2e-3, 1e-3, 5e-4):
        t = co.comm_times(DURATION, h)
        want = co.run_table_alone(str(fmu), same_controller, t)["table.a"]
        run = co.cosimulate(str(fmu), rigid_frame(mass), taft_values, t, scheme="jacobian",
                            specimen=coupling_map.RigidMass(mass))
        errors.append(nrmse(run.base_a, want))
        print(f"\njacobian h = {h * 1e3:g} ms: NRMSE {errors[-1]:.2e} vs the same controller on m2 + M; "
              f"specimen steps per step {run.iterations.mean():.2f}")
        np.testing.assert_allclose(run.base_force, -mass * run.base_a, rtol=1e-9, atol=1e-9 * mass)
    assert errors[1] < 0.01
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(3.2 < r < 5.0 for r in ratios), f"halving h changed the jacobian error by {ratios} (second order: 4)"


# --------------------------------------------------------------------------- schemes

def test_explicit_and_iterative_agree_as_the_step_shrinks(fmu, taft_values):
    frame = default_frame()
    runs = {}
    for h in (2e-3, 1e-3, 5e-4):
        t = co.comm_times(DURATION, h)
        runs[h] = {s: co.cosimulate(str(fmu), frame, taft_values, t, scheme=s) for s in ("explicit", "iterative")}
    diffs = []
    for h, r in runs.items():
        d = nrmse(on_grid(r["explicit"].roof_drift, h, 2e-3), on_grid(r["iterative"].roof_drift, h, 2e-3))
        d_table = nrmse(r["explicit"].base_a, r["iterative"].base_a)
        it = r["iterative"].iterations
        print(f"\nh = {h * 1e3:g} ms: explicit vs iterative NRMSE roof drift {d:.2e}, table.a {d_table:.2e}; "
              f"iterations mean {it.mean():.2f} max {it.max()}")
        assert it.max() <= 5 and it.mean() <= 3.5, "the iteration count is not bounded as expected"
        diffs.append(d)
    ratios = [diffs[0] / diffs[1], diffs[1] / diffs[2]]
    assert all(1.6 < r < 2.6 for r in ratios), f"halving h changed the difference by {ratios} (first order: 2)"

    # Sign convention: F_ext is the storey-1 shear, the force on the table, = −Σ m_i·a_i.
    r = runs[1e-3]["iterative"]
    inertia = -(r.acc * np.asarray(frame.masses)).sum(axis=1)
    assert nrmse(r.base_force, inertia) < 1e-9
    assert np.allclose(r.shear[:, 0], r.base_force)


@pytest.mark.slow
def test_readme_figures_of_the_schemes_on_the_frame(fmu, taft_values):
    """The README's roof-drift differences of the explicit and jacobian schemes from the iterative
    one (3-storey frame, the whole Taft record, 1 and 0.5 ms) are what the schemes give: it said
    8 % and 4 % for the explicit scheme where they gave 11.8 % and 5.5 %."""
    import re

    text = " ".join((REPO / "README.md").read_text().split())
    m = re.search(r"explicit scheme's roof drift is ([\d.]+) % \(NRMSE\) away from the iterative one at 1 ms "
                  r"\(([\d.]+) % at 0.5 ms\), the jacobian scheme's ([\d.]+) % at 1 ms \(([\d.]+) % at 0.5 ms", text)
    assert m, "the README's sentence on the schemes' roof drift is not where the test looks"
    said = {("explicit", 1e-3): m[1], ("explicit", 5e-4): m[2], ("jacobian", 1e-3): m[3], ("jacobian", 5e-4): m[4]}
    frame, stop = default_frame(), None
    for h in (1e-3, 5e-4):
        if stop is None:
            probe = co.TableFMU(str(fmu), taft_values, "probe")
            stop = probe.real("signal.duration")
            probe.close()
        t = co.comm_times(stop, h)
        runs = {s: co.cosimulate(str(fmu), frame, taft_values, t, scheme=s) for s in ("iterative", "explicit", "jacobian")}
        for scheme in ("explicit", "jacobian"):
            got = 100 * nrmse(runs[scheme].roof_drift, runs["iterative"].roof_drift)
            printed = said[(scheme, h)]
            digits = len(printed.split(".")[1]) if "." in printed else 0
            assert abs(got - float(printed)) <= 0.5 * 10 ** -digits + 0.02 * got, \
                f"{scheme} at {h * 1e3:g} ms: README {printed} %, the run {got:.3g} %"


@pytest.mark.slow
def test_a_heavy_stiff_storey_through_opensees(fmu, taft_values):
    """A 20 t, 300 Hz storey on the 10 t upper table, in OpenSees (Newmark) at 1 ms: the explicit
    scheme diverges (the watchdog stops it); the jacobian scheme holds it within 1 %
    of the iterative scheme at 0.25 ms (measured 0.18 %, the iterative one at 1 ms 0.39 %)."""
    frame = ShearFrame.with_damping_ratio((20000.0,), (20000.0 * (2 * np.pi * 300.0) ** 2,), 0.02)
    t = co.comm_times(DURATION, 1e-3)
    fine = co.cosimulate(str(fmu), frame, taft_values, co.comm_times(DURATION, 2.5e-4), scheme="iterative")
    jacobian = co.cosimulate(str(fmu), frame, taft_values, t, scheme="jacobian")
    for what in ("roof_drift", "base_a"):
        e = nrmse(getattr(jacobian, what), on_grid(getattr(fine, what), 2.5e-4, 1e-3))
        assert e < 0.01, f"jacobian at 1 ms: {what} {100 * e:.2f} % from the iterative scheme at 0.25 ms"
    with pytest.raises(FMICallException):
        co.cosimulate(str(fmu), frame, taft_values, t, scheme="explicit")


def test_relaxation(fmu, taft_values):
    """Plain Gauss–Seidel converges when the specimen's instantaneous mass is below m2, and
    diverges above it (contraction factor ≈ M/m2); Aitken relaxation converges in both cases."""
    t = co.comm_times(1.0, 1e-3)
    aitken = co.cosimulate(str(fmu), default_frame(), taft_values, t, scheme="iterative")
    plain = co.cosimulate(str(fmu), default_frame(), taft_values, t, scheme="iterative", relaxation="none")
    assert nrmse(plain.roof_drift, aitken.roof_drift) < 1e-6
    assert plain.iterations.max() <= 12
    heavy = rigid_frame(1.5 * M2)
    t = t[:51]
    assert co.cosimulate(str(fmu), heavy, taft_values, t, scheme="iterative").iterations.max() <= 4
    with pytest.raises(RuntimeError, match="did not converge"):
        co.cosimulate(str(fmu), heavy, taft_values, t, scheme="iterative", relaxation="none", max_iter=20)


def test_opensees_revert_restores_the_committed_state():
    frame = default_frame()
    direct = co.OpenSeesFrame(frame)
    for k in range(50):
        direct.step(1e-3, np.sin(0.2 * k))
    want = direct.response()
    rerun = co.OpenSeesFrame(frame)
    for k in range(50):
        rerun.checkpoint()
        rerun.step(1e-3, 10.0)  # a rejected iteration
        rerun.revert()
        rerun.step(1e-3, np.sin(0.2 * k))
    np.testing.assert_array_equal(np.array(rerun.response()), np.array(want))


def test_nonlinear_storeys_yield_and_refuse_the_iterative_scheme(fmu, taft_values):
    frame = default_frame()
    t = co.comm_times(DURATION, 1e-3)
    linear = co.cosimulate(str(fmu), frame, taft_values, t, scheme="explicit")
    fy = tuple(0.5 * np.abs(linear.shear).max(axis=0))
    steel = co.Steel01(fy, 0.02)
    yielding = co.cosimulate(str(fmu), frame, taft_values, t, scheme="explicit", nonlinear=steel)
    # Restoring force of storey 1 (shear minus its dashpot force) stays near the bilinear bound.
    dz = yielding.drift[:, 0]
    spring = yielding.shear[:, 0] - frame.dashpots[0] * np.gradient(dz, t)
    peak_dz = np.abs(dz).max()
    bound = fy[0] + 0.02 * frame.stiffnesses[0] * peak_dz
    print(f"\nSteel01: peak storey-1 spring force {np.abs(spring).max():.0f} N, bilinear bound {bound:.0f} N, "
          f"linear peak {np.abs(linear.shear[:, 0]).max():.0f} N, residual roof drift "
          f"{1e3 * yielding.roof_drift[-1]:.2f} mm")
    assert np.abs(spring).max() < 1.02 * bound
    assert peak_dz > 1.5 * fy[0] / frame.stiffnesses[0]  # it really yielded
    with pytest.raises(ValueError, match="revert"):
        co.cosimulate(str(fmu), frame, taft_values, t[:3], scheme="iterative", nonlinear=steel)


# --------------------------------------------------------------------------- ideal table

def test_sdof_on_the_ideal_table_matches_the_exact_solution(fmu, taft_values):
    """OpenSees on the ideal table vs the exact response: the target is piecewise linear between
    its samples (2 ms), so a first-order-hold solution on the 1 ms grid is exact (no quadrature)."""
    m, f, zeta = 1000.0, 5.0, 0.05
    w = 2 * np.pi * f
    sdof = ShearFrame((m,), (m * w ** 2,), (2 * zeta * w * m,))
    t = co.comm_times(10.0, 1e-3)
    target = co.run_table_alone(str(fmu), taft_values, t)["ref.a"]
    run = co.run_on_motion(sdof, t, target)
    system = signal.StateSpace([[0.0, 1.0], [-w ** 2, -2 * zeta * w]], [[0.0], [-1.0]], np.eye(2), np.zeros((2, 1)))
    _, _, x = signal.lsim(system, target, t, interp=True)
    exact_drift = x[:, 0]
    exact_shear = sdof.stiffnesses[0] * x[:, 0] + sdof.dashpots[0] * x[:, 1]
    e_drift, e_shear = nrmse(run.roof_drift, exact_drift), nrmse(run.base_force, exact_shear)
    e_acc = nrmse(run.acc[:, 0], -exact_shear / m)
    print(f"\nSDOF {f} Hz, ζ = {zeta}: NRMSE drift {e_drift:.2e}, base shear {e_shear:.2e}, absolute acc {e_acc:.2e}")
    assert max(e_drift, e_shear, e_acc) < 0.01

    # The numpy integrator inside the specimen FMU solves the same equations as OpenSees.
    frame = default_frame()
    opensees = co.run_on_motion(frame, t[:2001], target[:2001])
    numpy_frame = NewmarkFrame(frame, a_b0=target[0])
    drift = [numpy_frame.z.copy()]
    for k in range(2000):
        numpy_frame.step(t[k + 1] - t[k], target[k + 1])
        drift.append(numpy_frame.z.copy())
    assert nrmse(np.array(drift)[:, -1], opensees.roof_drift) < 1e-10


# --------------------------------------------------------------------------- libcosim

@pytest.mark.parametrize("choices", [{}, {"layout": 1, "hydraulics": 2}], ids=["DLST linear", "EHST nonlinear"])
def test_libcosim_run_equals_fmpy_run(fmu, taft_values, tmp_path, choices):
    """libcosim sets the Enumerations `layout` and `hydraulics` through their Integer mirrors
    (scripts/cosim_libcosim.py), fmpy through themselves: the coupled runs are equal."""
    frame = default_frame()
    t = co.comm_times(DURATION, 1e-3)
    values = {**taft_values, **choices}
    specimen_fmu = cosim_libcosim.build_specimen_fmu(str(tmp_path))
    lc = cosim_libcosim.run_libcosim(str(fmu), specimen_fmu, frame, values, t)
    run = co.cosimulate(str(fmu), frame, values, t, scheme="explicit", order="parallel")
    diffs = cosim_libcosim.compare_with_fmpy(lc, run)
    for name, (e, d) in diffs.items():
        print(f"{name}: NRMSE {e:.1e}, max |diff| {d:.1e}")
        assert e < 1e-9, name
    assert np.abs(lc["roof.drift"]).max() > 5e-3  # it really shook
    with pytest.raises(ValueError, match="integer code"):
        cosim_libcosim.run_libcosim(str(fmu), specimen_fmu, frame, {**values, "hydraulics": "nonlinear"}, t)


# --------------------------------------------------------------------------- the commands

def run_script(*args) -> str:
    p = subprocess.run([sys.executable, *args], cwd=REPO, capture_output=True, text=True, timeout=300,
                       env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return p.stdout


def test_commands(fmu, taft, tmp_path):
    png = tmp_path / "coupling.png"
    out = run_script("scripts/cosim_opensees.py", "--fmu", str(fmu), "--record", str(taft), "--duration", "0.5",
                     "--png", str(png))
    for label in ("ideal table", "DLST no CSI", "DLST coupled", "EHST no CSI", "EHST coupled", "max abs roof drift",
                  "max abs V1", "max abs a3", "iterations per step"):
        assert label in out, label
    assert png.stat().st_size > 10_000
    out = run_script("scripts/cosim_opensees.py", "--fmu", str(fmu), "--record", str(taft), "--duration", "0.2",
                     "--scheme", "jacobian", "--layouts", "dlst", "--png", "")
    assert "coupling: jacobian (F_ext ramped over the step" in out and "DLST coupled" in out, out
    out = run_script("scripts/cosim_libcosim.py", "--fmu", str(fmu), "--record", str(taft), "--duration", "0.5")
    assert "equal within tolerance" in out
