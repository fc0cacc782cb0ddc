"""Wrong use of the FMU through the C API: each mistake must (1) return the right status,
(2) log a message that names the problem, and (3) leave the process healthy, so that a fresh
instance still works. An FMU that crashes, hangs or fails silently on a bad call takes the
whole co-simulation (and the user's diagnosis) down with it.
"""

import ctypes
import math
import pathlib

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2CallbackFunctions

from conftest import FMI2_DISCARD, FMI2_ERROR, FMI2_WARNING, initialize, set_values

FMI2_LAST_SUCCESSFUL_TIME = 2  # fmi2StatusKind

H = 1e-3


def expect_error(log, call, status=FMI2_ERROR, *words):
    """`call()` fails with `status`, and a message with that status contains every item of
    `words` (a str, or a tuple of alternatives), case-insensitively."""
    log.clear()
    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == status
    assert_logged(log, status, *words)


def assert_logged(log, status, *words):
    messages = log.with_status(status)
    assert any(all(any(w.lower() in m.lower() for w in ((x,) if isinstance(x, str) else x)) for x in words)
               for m in messages), f"no message with {words} in {log.messages}"


def assert_fresh_instance_works(slaves, md, vr):
    s = slaves("fresh")
    initialize(s, md)
    for k in range(10):
        s.doStep(k * H, H)
    assert s.getReal([vr["ref.a"]])[0] != 0.0


@pytest.fixture
def ready(slaves, md):
    """An instance after initialisation (state StepComplete at t = 0)."""
    s = slaves("ready")
    initialize(s, md)
    return s


def instantiate_raw(s, md, unzipdir, name=b"raw", guid=None, callbacks=None):
    """`fmi2Instantiate` with exactly these arguments (None = NULL); returns the pointer or None."""
    location = pathlib.Path(unzipdir, "resources").as_uri().encode()
    return s.fmi2Instantiate(name, 1, md.guid.encode() if guid is None else guid, location, callbacks, 0, 0)


def test_do_step_before_initialisation(slaves, md, vr):
    s = slaves()
    expect_error(slaves.log, lambda: s.fmi2DoStep(s.component, 0.0, H, 1), FMI2_ERROR, "fmi2DoStep",
                 ("illegal call sequence", "not allowed"))
    assert_fresh_instance_works(slaves, md, vr)


@pytest.mark.parametrize("initialised", [False, True])
def test_set_real_on_an_output(slaves, md, vr, initialised):
    s = slaves()
    if initialised:
        initialize(s, md)
    expect_error(slaves.log, lambda: s.setReal([vr["table.a"]], [1.0]), FMI2_ERROR, "fmi2SetReal",
                 (str(vr["table.a"]), "table.a"), "set")
    assert_fresh_instance_works(slaves, md, vr)


def test_set_real_on_an_unknown_value_reference(slaves, md, vr):
    s = slaves()
    unknown = max(vr.values()) + 1000
    expect_error(slaves.log, lambda: s.setReal([unknown], [1.0]), FMI2_ERROR, str(unknown), "unknown")
    assert_fresh_instance_works(slaves, md, vr)


def test_wrong_guid_is_refused_at_instantiate(slaves, md, vr, unzipdir):
    s = slaves()
    slaves.log.clear()
    callbacks = ctypes.byref(slaves.log.callbacks)
    assert instantiate_raw(s, md, unzipdir, guid=b"{not-the-guid}", callbacks=callbacks) is None
    assert_logged(slaves.log, FMI2_ERROR, "guid", "{not-the-guid}")
    assert_fresh_instance_works(slaves, md, vr)


def test_null_pointers(slaves, md, vr, unzipdir):
    """NULL arrays, a NULL instance, NULL instanceName / callbacks / logger must not crash.
    Where there is no instance or no logger, nothing can be logged: the status is all there is."""
    s = slaves()
    expect_error(slaves.log, lambda: s.fmi2SetReal(s.component, None, 1, None), FMI2_ERROR, "fmi2SetReal", "NULL")
    with pytest.raises(FMICallException) as e:
        s.fmi2DoStep(None, 0.0, H, 1)
    assert e.value.status == FMI2_ERROR

    slaves.log.clear()
    assert instantiate_raw(s, md, unzipdir, name=None, callbacks=ctypes.byref(slaves.log.callbacks)) is None
    assert_logged(slaves.log, FMI2_ERROR, "instanceName")
    assert instantiate_raw(s, md, unzipdir, callbacks=None) is None

    # No logger: refusing is fine; an instance it hands out must work and never call NULL.
    silent = fmi2CallbackFunctions()
    silent.allocateMemory, silent.freeMemory = slaves.log.callbacks.allocateMemory, slaves.log.callbacks.freeMemory
    c = instantiate_raw(s, md, unzipdir, callbacks=ctypes.byref(silent))
    if c is not None:
        with pytest.raises(FMICallException) as e:
            s.fmi2DoStep(c, 0.0, H, 1)  # an error that would be logged
        assert e.value.status == FMI2_ERROR
        s.fmi2FreeInstance(c)
    assert_fresh_instance_works(slaves, md, vr)


@pytest.mark.parametrize("h", [0.0, -H])
def test_step_size_zero_or_negative(slaves, md, vr, ready, h):
    expect_error(slaves.log, lambda: ready.doStep(0.0, h), FMI2_ERROR, "communicationStepSize", format(h, "g"))
    assert_fresh_instance_works(slaves, md, vr)


@pytest.mark.parametrize("t", [0.0, 2 * H, 0.5], ids=["repeated", "skipped", "far"])
def test_communication_point_that_does_not_match(slaves, md, vr, ready, t):
    ready.doStep(0.0, H)  # the FMU is now at t = H
    expect_error(slaves.log, lambda: ready.doStep(t, H), FMI2_ERROR, f"currentCommunicationPoint {t:g} ")
    assert_fresh_instance_works(slaves, md, vr)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name", ["F_ext", "m1"])
def test_non_finite_value(slaves, md, vr, name, value):
    """An input is set after initialisation, a parameter before; a refused value is not stored."""
    s = slaves()
    if name == "F_ext":
        initialize(s, md)
    expect_error(slaves.log, lambda: s.setReal([vr[name]], [value]), FMI2_ERROR, (str(vr[name]), name),
                 ("finite", "nan", "inf"))
    if name == "F_ext":
        assert s.getReal([vr[name]]) == [0.0]
    assert_fresh_instance_works(slaves, md, vr)


def fail_during_setup(s, md, values):
    """Set `values` and initialise; returns the FMICallException of the first call that fails."""
    with pytest.raises(FMICallException) as e:
        initialize(s, md, values)
    return e.value


def test_negative_mass(slaves, md, vr):
    """Refused when set or at the latest when initialisation ends, never simulated."""
    s = slaves()
    slaves.log.clear()
    e = fail_during_setup(s, md, {"m1": -1.0})
    assert (e.function, e.status) in {("fmi2SetReal", FMI2_ERROR), ("fmi2ExitInitializationMode", FMI2_ERROR)}
    assert_logged(slaves.log, FMI2_ERROR, "m1", "-1")
    assert_fresh_instance_works(slaves, md, vr)


def test_infeasible_tvc_design(slaves, md, vr):
    """docs/MODEL.md §3: no positive ωb, ωc → an error at the end of initialisation, never a silent design."""
    s = slaves()
    slaves.log.clear()
    e = fail_during_setup(s, md, {"tvc.omega_a": 3000.0})
    assert (e.function, e.status) == ("fmi2ExitInitializationMode", FMI2_ERROR)
    assert_logged(slaves.log, FMI2_ERROR, "infeasible", "design")
    assert_fresh_instance_works(slaves, md, vr)


BAD_RECORDS = {
    "missing": None,
    "empty": "",
    "no-header": "not\na\nrecord\n",
    "non-numeric": "PEER\nx\ny\nNPTS=  4, DT= .0100 SEC\n0.1 0.2 x 0.4\n",
    "too-few-values": "PEER\nx\ny\nNPTS=  10, DT= .0100 SEC\n0.1 0.2\n",
}


@pytest.mark.parametrize("case", BAD_RECORDS)
def test_bad_signal_file(slaves, md, vr, tmp_path, case):
    """A missing or corrupt record fails initialisation, and the message says which file."""
    content = BAD_RECORDS[case]
    path = tmp_path / "record.AT2"
    if content is not None:
        path.write_text(content)
    s = slaves()
    slaves.log.clear()
    e = fail_during_setup(s, md, {"signal.file": str(path)})
    assert (e.function, e.status) == ("fmi2ExitInitializationMode", FMI2_ERROR)
    assert_logged(slaves.log, FMI2_ERROR, str(path))
    assert_fresh_instance_works(slaves, md, vr)


def test_unstable_parameter_set_warns_then_discards_the_diverging_step(slaves, md, vr, outputs):
    """docs/MODEL.md §3: an unstable set is reported (warning at initialisation) and the divergence
    stops the run with fmi2Discard naming the quantity, instead of returning huge numbers: the
    instance stays at the step's start with physical outputs, and can still be terminated."""
    s = slaves()
    set_values(s, md, {"strategy": 2, "m2": 40000.0})
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    slaves.log.clear()
    assert s.fmi2ExitInitializationMode(s.component) == FMI2_WARNING
    assert_logged(slaves.log, FMI2_WARNING, "unstable")

    slaves.log.clear()
    n = round(float(md.defaultExperiment.stopTime) / H)
    k = 0
    with pytest.raises(FMICallException) as e:
        for k in range(n):
            s.doStep(k * H, H)
            before = s.getReal([vr["lower.u"], vr["relative.u"]])
    assert e.value.status == FMI2_DISCARD
    assert_logged(slaves.log, FMI2_DISCARD, "fmi2DoStep", tuple(outputs), "exceeds")
    last = ctypes.c_double()
    assert s.fmi2GetRealStatus(s.component, FMI2_LAST_SUCCESSFUL_TIME, ctypes.byref(last)) == 0
    assert last.value == pytest.approx(k * H, abs=1e-12)
    assert s.getReal([vr["lower.u"], vr["relative.u"]]) == before
    assert all(math.isfinite(x) for x in s.getReal([vr[o] for o in outputs]))
    s.terminate()
    assert_fresh_instance_works(slaves, md, vr)


def test_an_enumeration_and_its_integer_mirror_cannot_disagree_silently(slaves, md, vr):
    """`layout` and `layout.code` are one parameter: a refused code through the mirror names the
    mirror and sets nothing; both set to different codes is an fmi2Error at
    fmi2ExitInitializationMode naming both; after fmi2Reset the mirror alone configures the run."""
    s = slaves("mirror")
    expect_error(slaves.log, lambda: s.setInteger([vr["hydraulics.code"]], [3]),
                 FMI2_ERROR, "hydraulics.code = 3 is not one of 1 (linear), 2 (nonlinear)")
    s.reset()
    set_values(s, md, {"layout": 1, "layout.code": 2})
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert s.getInteger([vr["layout"], vr["layout.code"]]) == [2, 2]  # one value, the one set last
    expect_error(slaves.log, s.exitInitializationMode, FMI2_ERROR,
                 "layout = 1 (EHST) and layout.code = 2 (DLST) were both set", "set only one of them")
    s.reset()
    initialize(s, md, {"layout.code": 1, "hydraulics.code": 2})
    assert s.getInteger([vr["layout"], vr["hydraulics"]]) == [1, 2]
    assert s.getReal([vr["upper.omega_h"]]) == [0.0]  # the EHST has no upper loop
