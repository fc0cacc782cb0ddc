"""Input and output derivatives through a real importer (fmpy): `fmi2SetRealInputDerivatives`
makes an input a ramp over the step, integrated exactly by the linear model, and
`fmi2GetRealOutputDerivatives` gives the outputs' time derivatives (docs/INTERFACE.md, "Input and
output derivatives"). Bad calls are refused with `fmi2Error` and a message, and change nothing.
"""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import FMI2_ERROR, initialize

T0, H, RATE = 0.04, 0.05, 4.0e5
OUT = ["table.u", "table.v", "table.a", "lower.u", "upper.PL"]


def test_the_capabilities_are_declared(md):
    assert md.coSimulation.canInterpolateInputs and md.coSimulation.maxOutputDerivativeOrder == 1


def started(slaves, md, name, hydraulics=1):
    s = slaves(name)
    initialize(s, md, {"hydraulics": hydraulics})
    s.doStep(0.0, T0)
    return s


def ramp(slaves, md, vr, n, name, hydraulics=1):
    """F_ext from 2 kN at RATE from T0 over H, in n steps with value and derivative set at each."""
    s = started(slaves, md, name, hydraulics)
    for k in range(n):
        t = T0 + k * H / n
        s.setReal([vr["F_ext"]], [2e3 + RATE * (t - T0)])
        s.setRealInputDerivatives([vr["F_ext"]], [1], [RATE])
        s.doStep(t, H / n)
    return np.array(s.getReal([vr[o] for o in OUT]))


@pytest.mark.parametrize("hydraulics,tol", [(1, 1e-10), (2, 1e-6)])
def test_a_ramp_in_one_step_equals_many_steps_on_the_ramp(slaves, md, vr, hydraulics, tol):
    one = ramp(slaves, md, vr, 1, "one", hydraulics)
    many = ramp(slaves, md, vr, 50, "many", hydraulics)
    np.testing.assert_allclose(one, many, rtol=tol, atol=0)
    held = started(slaves, md, "held", hydraulics)
    held.setReal([vr["F_ext"]], [2e3])
    held.doStep(T0, H)
    assert np.max(np.abs(np.array(held.getReal([vr[o] for o in OUT])) / one - 1)) > 1e-3


def test_output_derivatives_are_the_kinematics(slaves, md, vr):
    """table.u' = table.v and table.v' = table.a, in both servo models (exact state equations)."""
    for hydraulics in (1, 2):
        s = started(slaves, md, f"kinematics{hydraulics}", hydraulics)
        s.setRealInputDerivatives([vr["F_ext"]], [1], [RATE])
        s.doStep(T0, 0.0123)
        du, dv = s.getRealOutputDerivatives([vr["table.u"], vr["table.v"]], [1, 1])
        v, a = s.getReal([vr["table.v"], vr["table.a"]])
        assert du == pytest.approx(v, rel=1e-12) and dv == pytest.approx(a, rel=1e-9)


def test_a_master_passing_input_slopes_does_not_depend_on_the_step(slaves, md, vr):
    """A master that passes the slope of a piecewise-linear F_ext with its value at every
    communication point: the table's motion is the same at 10 ms as at 1 ms steps (the slope's
    kinks fall on communication points), and with held inputs it is not. (fmpy 0.3's
    `simulate_fmu(set_input_derivatives=True)` cannot be used: its derivative buffer has room for
    exactly nine inputs.)"""
    times, forces = [0.0, 0.1, 0.2], [0.0, 2e4, -1e4]

    def run(step, derivatives):
        s = slaves(f"master{step}{derivatives}")
        initialize(s, md)
        rows, n = [], round(0.2 / step)
        for k in range(n):
            t = k * step
            s.setReal([vr["F_ext"]], [float(np.interp(t, times, forces))])
            if derivatives:
                slope = (forces[1] - forces[0]) / 0.1 if t < 0.1 - 1e-12 else (forces[2] - forces[1]) / 0.1
                s.setRealInputDerivatives([vr["F_ext"]], [1], [slope])
            s.doStep(t, step)
            if (k + 1) % round(0.01 / step) == 0:
                rows.append(s.getReal([vr["table.u"], vr["table.v"]]))
        return np.array(rows)

    fine, coarse = run(1e-3, True), run(1e-2, True)
    scale = np.max(np.abs(fine), axis=0)
    assert np.max(np.abs(coarse - fine) / scale) < 1e-9
    held = run(1e-2, False)
    assert np.max(np.abs(held - fine) / scale) > 1e-4


def expect_error(log, call, *words):
    log.clear()
    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == FMI2_ERROR
    messages = log.with_status(FMI2_ERROR)
    assert any(all(w.lower() in m.lower() for w in words) for m in messages), f"{words} not in {messages}"


def test_bad_derivative_calls_are_refused_and_change_nothing(slaves, md, vr):
    s = slaves("bad")
    log = slaves.log
    f, a = vr["F_ext"], vr["table.a"]
    expect_error(log, lambda: s.getRealOutputDerivatives([a], [1]), "fmi2GetRealOutputDerivatives",
                 "not allowed in state instantiated")
    s.setRealInputDerivatives([f], [1], [0.0])  # allowed before initialisation, as fmi2SetReal
    initialize(s, md)
    unknown = max(vr.values()) + 1000
    bad_inputs = [
        ([unknown], [1], [1.0], (str(unknown), "unknown")),
        ([a], [1], [1.0], ("table.a", "not a real input")),
        ([vr["m1"]], [1], [1.0], ("m1", "not a real input")),
        ([f], [2], [1.0], ("F_ext", "order 2", "first order")),
        ([f], [0], [1.0], ("F_ext", "order 0", "fmi2SetReal")),
        ([f], [1], [math.nan], ("F_ext", "nan", "not a finite")),
        ([f, f], [1, 3], [1.0, 1.0], ("order 3",)),
    ]
    for vrs, orders, values, words in bad_inputs:
        expect_error(log, lambda: s.setRealInputDerivatives(vrs, orders, values), "fmi2SetRealInputDerivatives",
                     *words)
    for vrs, orders, words in [([unknown], [1], (str(unknown),)), ([f], [1], ("F_ext", "not a real output")),
                               ([a], [2], ("table.a", "order 2", "maxOutputDerivativeOrder")),
                               ([vr["lower.F_peak"]], [1], ("lower.F_peak", "running peak"))]:
        expect_error(log, lambda: s.getRealOutputDerivatives(vrs, orders), "fmi2GetRealOutputDerivatives", *words)
    # Nothing was set: the instance steps as one that never saw the calls.
    s.doStep(0.0, 0.01)
    fresh = slaves("fresh")
    initialize(fresh, md)
    fresh.doStep(0.0, 0.01)
    assert s.getReal([a, f]) == fresh.getReal([a, f])
    s.terminate()
    expect_error(log, lambda: s.setRealInputDerivatives([f], [1], [1.0]), "fmi2SetRealInputDerivatives",
                 "not allowed in state terminated")


def test_the_nonlinear_model_names_outputs_without_a_derivative(slaves, md, vr):
    s = started(slaves, md, "nonlinear", hydraulics=2)
    expect_error(slaves.log, lambda: s.getRealOutputDerivatives([vr["table.a"]], [1]), "table.a",
                 "hydraulics = 2", "table.v")
    assert s.getRealOutputDerivatives([vr["upper.Pa"]], [1])[0] != 0.0


def test_a_ramp_is_part_of_the_fmu_state_and_reset_clears_it(slaves, md, vr):
    """A rollback (fmi2SetFMUstate) restores the ramp with the state: the repeated step equals the
    first; a serialised copy continues it; fmi2Reset holds the inputs again (derivative 0)."""
    out = [vr[o] for o in OUT]
    s = started(slaves, md, "rollback")
    s.setReal([vr["F_ext"]], [1e3])
    s.setRealInputDerivatives([vr["F_ext"]], [1], [RATE])
    state = s.getFMUstate()
    s.doStep(T0, 0.01)
    first = s.getReal(out)
    s.setFMUstate(state)
    s.doStep(T0, 0.01)
    assert s.getReal(out) == first
    copy = slaves("copy")
    initialize(copy, md)
    copy.setFMUstate(copy.deSerializeFMUstate(s.serializeFMUstate(state)))
    copy.doStep(T0, 0.01)
    assert copy.getReal(out) == first
    s.freeFMUstate(state)
    s.reset()
    fresh = slaves("fresh")
    for m in (s, fresh):
        initialize(m, md)
        m.setReal([vr["F_ext"]], [1e3])
        m.doStep(0.0, 0.01)
    assert s.getReal(out) == fresh.getReal(out)
