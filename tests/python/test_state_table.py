"""The FMI 2.0 table of allowed function calls (FMI 2.0.5 §4.2.4), walked on the real DLST.fmu.

For every state an instance can be in (instantiated, Initialization Mode, stepComplete,
stepFailed, terminated, error) and every function that takes an instance, a fresh instance is
brought into that state through the C API and the function is called once:

- allowed: it does what it is for (the status below, and its effect where it has one);
- forbidden: fmi2Error, an error message naming the function, and the instance is left in its
  state and usable there (a probe call that only that state allows still works).

The table is typed in here from the standard, independently of the FMU's own table
(src/fmi/state.rs), so a slip in either shows. The Rust tests walk the same table with a mock
model (src/fmi/export_tests.rs); this one checks the shipped binary and the DLST model behind it.
"""

import ctypes

import pytest
from fmpy.fmi1 import FMICallException

from conftest import FMI2_DISCARD, FMI2_ERROR, FMI2_WARNING, initialize, set_values

OK = 0
H = 1e-3
STATES = ["instantiated", "initialization", "stepComplete", "stepFailed", "terminated", "error"]

# One row per function: the cell for each state of STATES, 'x' allowed, '.' forbidden (a
# numbered footnote of the standard counts as allowed; the variables used below satisfy it).
TABLE = {
    "fmi2SetDebugLogging":          "xxxxxx",
    "fmi2SetupExperiment":          "x.....",
    "fmi2EnterInitializationMode":  "x.....",
    "fmi2ExitInitializationMode":   ".x....",
    "fmi2Terminate":                "..xx..",
    "fmi2Reset":                    "xxxxxx",
    "fmi2GetReal":                  ".xxxxx",
    "fmi2GetInteger":               ".xxxxx",
    "fmi2GetBoolean":               ".xxxxx",
    "fmi2GetString":                ".xxxxx",
    "fmi2SetReal":                  "xxx...",
    "fmi2SetInteger":               "xxx...",
    "fmi2SetBoolean":               "xxx...",
    "fmi2SetString":                "xxx...",
    "fmi2GetFMUstate":              "xxxxxx",
    "fmi2SetFMUstate":              "xxxxxx",
    "fmi2FreeFMUstate":             "xxxxxx",
    "fmi2SerializedFMUstateSize":   "xxxxxx",
    "fmi2SerializeFMUstate":        "xxxxxx",
    "fmi2DeSerializeFMUstate":      "xxxxxx",
    "fmi2GetDirectionalDerivative": ".xxxxx",
    "fmi2SetRealInputDerivatives":  "xxx...",
    "fmi2GetRealOutputDerivatives": "..xxxx",
    "fmi2DoStep":                   "..x...",
    "fmi2CancelStep":               "......",  # only in stepInProgress: DoStep is synchronous
    "fmi2GetStatus":                "..xxx.",
    "fmi2GetRealStatus":            "..xxx.",
    "fmi2GetIntegerStatus":         "..xxx.",
    "fmi2GetBooleanStatus":         "..xxx.",
    "fmi2GetStringStatus":          "..xxx.",
}

# Allowed calls whose status is not fmi2OK, and why.
NOT_OK = {
    # fmi2DoStepStatus and fmi2PendingStatus exist only for asynchronous steps (standard §4.2.3).
    # fmi2GetIntegerStatus has no status kind at all in FMI 2.0.
    "fmi2GetStatus": FMI2_DISCARD,
    "fmi2GetIntegerStatus": FMI2_DISCARD,
    "fmi2GetStringStatus": FMI2_DISCARD,
    # In the error state (a record that cannot be read) there is no loop to differentiate.
    ("fmi2GetDirectionalDerivative", "error"): FMI2_ERROR,
    ("fmi2GetRealOutputDerivatives", "error"): FMI2_ERROR,
}

# fmi2StatusKind
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = range(4)


def status_of(call) -> int:
    """The fmi2Status of `call()` (fmpy raises on statuses above fmi2Warning; some of its
    wrappers return nothing when they do not raise)."""
    try:
        status = call()
    except FMICallException as e:
        return e.status
    return OK if status is None else status


@pytest.fixture(params=[1, 2], ids=["linear", "nonlinear"])
def hydraulics(request):
    """Every walk is made with both servo-hydraulics models (docs/MODEL.md §2, §10)."""
    return request.param


class Probe:
    """An instance in a given state, and what the calls need to be harmless there."""

    def __init__(self, slaves, md, vr, state, hydraulics=1):
        self.s, self.md, self.vr, self.state = slaves(state), md, vr, state
        self.model = {"hydraulics": hydraulics}
        s = self.s
        if state == "initialization":
            set_values(s, md, self.model)
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
        elif state in ("stepComplete", "terminated"):
            initialize(s, md, self.model)
            s.doStep(0.0, H)
            if state == "terminated":
                s.terminate()
        elif state == "stepFailed" and hydraulics == 1:
            # docs/MODEL.md §3's unstable set diverges; the watchdog discards the step that leaves
            # physical bounds. Large steps get there in a few calls (the discretisation is exact).
            initialize(s, md, {"strategy": 2, "m2": 40000.0})
            t = 0.0
            while status_of(lambda: s.doStep(t, 1.0)) == OK:
                t += 1.0
                assert t < 60.0, "the unstable set did not diverge"
        elif state == "stepFailed":
            # The nonlinear table saturates instead of diverging; a force far beyond the upper
            # actuator's with (almost) no end cushion drives its piston out of the cylinder: the
            # chamber fault discards the step (docs/MODEL.md §10).
            initialize(s, md, {**self.model, "upper.stop.k": 1.0})
            s.setReal([vr["F_ext"]], [1e7])
            assert status_of(lambda: s.doStep(0.0, 1.0)) == FMI2_DISCARD
        elif state == "error":
            # A record file that does not exist fails initialisation: state error.
            set_values(s, md, {"signal.file": "/nonexistent/record.AT2"})
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            assert status_of(lambda: s.exitInitializationMode()) == FMI2_ERROR
        self.time = self.real_status(LAST_SUCCESSFUL_TIME) if state in ("stepComplete", "stepFailed") else 0.0
        # A state of this instance, taken before the call under test, for the FMU-state calls.
        self.fmu_state = s.getFMUstate()
        slaves.log.clear()

    def real_status(self, kind):
        v = ctypes.c_double()
        assert self.s.fmi2GetRealStatus(self.s.component, kind, ctypes.byref(v)) == OK
        return v.value

    def settable(self, kind):
        """A variable of `kind` that footnotes 1/3/6 of the table allow setting in this state."""
        if self.state == "stepComplete":
            return {"Real": "F_ext"}.get(kind)  # only inputs and tunable parameters (none here)
        return {"Real": "m1", "Integer": "strategy", "Boolean": "baseCompensation", "String": "signal.file"}[kind]

    def call(self, func):
        """Call `func` with valid arguments; returns its status."""
        s, c, vr = self.s, self.s.component, self.vr
        n = ctypes.c_size_t()
        real, integer, string = ctypes.c_double(), ctypes.c_int(), ctypes.c_char_p()
        vrs = lambda *names: (ctypes.c_uint * len(names))(*[vr[x] for x in names])  # noqa: E731
        # In the error state (a record that cannot be read) outputs have no value: read a parameter.
        getters = {
            "fmi2GetReal": (vrs("m1" if self.state == "error" else "table.a"), ctypes.c_double),
            "fmi2GetInteger": (vrs("strategy"), ctypes.c_int),
            "fmi2GetBoolean": (vrs("baseCompensation" if self.state == "error" else "closedLoop.stable"), ctypes.c_int),
            "fmi2GetString": (vrs("signal.file"), ctypes.c_char_p),
        }
        if func in getters:
            refs, ty = getters[func]
            return status_of(lambda: getattr(s, func)(c, refs, 1, (ty * 1)()))
        if func.startswith("fmi2Set") and func[7:] in ("Real", "Integer", "Boolean", "String"):
            kind = func[7:]
            name = self.settable(kind) or "F_ext"
            value = {"Real": {"F_ext": 10.0, "m1": 10_000.0}.get(name, 0.0), "Integer": 1, "Boolean": 1,
                     "String": b""}[kind]
            ty = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int,
                  "String": ctypes.c_char_p}[kind]
            if self.settable(kind) is None and self.state == "stepComplete":
                # No variable of this type may be set now: an empty call still obeys the table.
                return status_of(lambda: getattr(s, func)(c, vrs(), 0, (ty * 0)()))
            return status_of(lambda: getattr(s, func)(c, vrs(name), 1, (ty * 1)(value)))
        state = ctypes.c_void_p()
        calls = {
            "fmi2SetDebugLogging": lambda: s.fmi2SetDebugLogging(c, 1, 0, None),
            "fmi2SetupExperiment": lambda: s.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode": lambda: self.enter_initialization(),
            "fmi2ExitInitializationMode": lambda: s.fmi2ExitInitializationMode(c),
            "fmi2Terminate": lambda: s.fmi2Terminate(c),
            "fmi2Reset": lambda: s.fmi2Reset(c),
            "fmi2GetFMUstate": lambda: s.fmi2GetFMUstate(c, ctypes.byref(state)),
            "fmi2SetFMUstate": lambda: s.fmi2SetFMUstate(c, self.fmu_state),
            "fmi2FreeFMUstate": lambda: s.fmi2FreeFMUstate(c, ctypes.byref(self.fmu_state)),
            "fmi2SerializedFMUstateSize": lambda: s.fmi2SerializedFMUstateSize(c, self.fmu_state, ctypes.byref(n)),
            "fmi2SerializeFMUstate": lambda: self.serialize_round_trip(),
            "fmi2DeSerializeFMUstate": lambda: self.serialize_round_trip(),
            "fmi2GetDirectionalDerivative": lambda: s.fmi2GetDirectionalDerivative(
                c, vrs("table.a"), 1, vrs("F_ext"), 1, (ctypes.c_double * 1)(1.0), (ctypes.c_double * 1)()),
            "fmi2SetRealInputDerivatives": lambda: s.fmi2SetRealInputDerivatives(
                c, vrs("F_ext"), 1, (ctypes.c_int * 1)(1), (ctypes.c_double * 1)(0.0)),
            "fmi2GetRealOutputDerivatives": lambda: s.fmi2GetRealOutputDerivatives(
                c, vrs("table.v"), 1, (ctypes.c_int * 1)(1), (ctypes.c_double * 1)()),
            "fmi2DoStep": lambda: s.fmi2DoStep(c, self.time, H, 1),
            "fmi2CancelStep": lambda: s.fmi2CancelStep(c),
            "fmi2GetStatus": lambda: s.fmi2GetStatus(c, DO_STEP_STATUS, ctypes.byref(integer)),
            "fmi2GetRealStatus": lambda: s.fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, ctypes.byref(real)),
            "fmi2GetIntegerStatus": lambda: s.fmi2GetIntegerStatus(c, DO_STEP_STATUS, ctypes.byref(integer)),
            "fmi2GetBooleanStatus": lambda: s.fmi2GetBooleanStatus(c, TERMINATED, ctypes.byref(integer)),
            "fmi2GetStringStatus": lambda: s.fmi2GetStringStatus(c, PENDING_STATUS, ctypes.byref(string)),
        }
        status = status_of(calls[func])
        if func == "fmi2GetFMUstate" and status == OK:
            s.freeFMUstate(state)
        if func == "fmi2FreeFMUstate" and status == OK:
            self.fmu_state = None  # freed by the call under test
        return status

    def enter_initialization(self):
        """fmi2EnterInitializationMode; in instantiated after fmi2SetupExperiment, which the
        standard (§4.2.1) requires first and which only that state allows."""
        s, c = self.s, self.s.component
        setup = s.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) if self.state == "instantiated" else OK
        return max(setup, s.fmi2EnterInitializationMode(c))

    def serialize_round_trip(self):
        """Serialise the instance's FMU state and read it back: both calls must work."""
        s, c = self.s, self.s.component
        n = ctypes.c_size_t()
        status = s.fmi2SerializedFMUstateSize(c, self.fmu_state, ctypes.byref(n))
        buf = ctypes.create_string_buffer(n.value)
        status = max(status, s.fmi2SerializeFMUstate(c, self.fmu_state, buf, n))
        copy = ctypes.c_void_p()
        status = max(status, s.fmi2DeSerializeFMUstate(c, buf, n, ctypes.byref(copy)))
        s.freeFMUstate(copy)
        return status

    def still_in_state(self, state=None):
        """Calls that only `state` (default: the probe's) allows still work, and others are
        still refused: a refused call changed nothing."""
        s, state = self.s, state or self.state
        if state == "instantiated":
            return status_of(lambda: s.setupExperiment(startTime=0.0)) == OK
        if state == "initialization":
            return status_of(lambda: s.exitInitializationMode()) == OK
        if state == "stepComplete":
            return status_of(lambda: s.doStep(self.time, H)) == OK
        if state == "stepFailed":
            return (status_of(lambda: s.doStep(self.time, H)) == FMI2_ERROR
                    and self.real_status(LAST_SUCCESSFUL_TIME) == self.time
                    and status_of(lambda: s.terminate()) == OK)
        if state == "terminated":
            flag = ctypes.c_int()
            return (s.fmi2GetBooleanStatus(s.component, TERMINATED, ctypes.byref(flag)) == OK
                    and status_of(lambda: s.terminate()) == FMI2_ERROR)
        # error: nothing but reading, resetting and freeing; a reset brings it back to life
        if status_of(lambda: s.doStep(0.0, H)) != FMI2_ERROR or status_of(lambda: s.reset()) != OK:
            return False
        initialize(s, self.md, self.model)  # raises if the reset instance cannot run
        return status_of(lambda: s.doStep(0.0, H)) == OK


@pytest.mark.parametrize("state", STATES)
@pytest.mark.parametrize("func", list(TABLE))
def test_every_function_in_every_state(slaves, md, vr, state, func, hydraulics):
    probe = Probe(slaves, md, vr, state, hydraulics)
    status = probe.call(func)
    if TABLE[func][STATES.index(state)] == "x":
        expected = NOT_OK.get((func, state), NOT_OK.get(func, OK))
        assert status in (expected, FMI2_WARNING if expected == OK else expected), \
            f"{func} in {state}: {status}, log {slaves.log.messages}"
        if expected != OK:
            assert slaves.log.with_status(expected), f"{func} in {state} says nothing"
    else:
        assert status == FMI2_ERROR, f"{func} in {state} returned {status}"
        assert any(func in m and "illegal call sequence" in m for m in slaves.log.with_status(FMI2_ERROR)), \
            f"{func} in {state}: {slaves.log.messages}"
        assert probe.still_in_state(), f"{func} refused in {state} changed the state"
    if probe.fmu_state is not None:
        probe.s.freeFMUstate(probe.fmu_state)


@pytest.mark.parametrize("state", STATES)
def test_effects_of_allowed_transitions(slaves, md, vr, state, hydraulics):
    """The calls that change state lead where the standard says."""
    probe = Probe(slaves, md, vr, state, hydraulics)
    assert probe.call("fmi2Reset") == OK
    assert probe.still_in_state("instantiated"), "fmi2Reset leads to instantiated"
    probe.s.freeFMUstate(probe.fmu_state)
    if state in ("stepComplete", "stepFailed"):
        probe = Probe(slaves, md, vr, state, hydraulics)
        assert probe.call("fmi2Terminate") == OK
        assert probe.still_in_state("terminated"), "fmi2Terminate leads to terminated"
        probe.s.freeFMUstate(probe.fmu_state)
    if state == "initialization":
        probe = Probe(slaves, md, vr, state, hydraulics)
        assert probe.call("fmi2ExitInitializationMode") == OK
        assert probe.still_in_state("stepComplete"), "fmi2ExitInitializationMode leads to stepComplete"
        probe.s.freeFMUstate(probe.fmu_state)
    if state == "stepComplete":
        probe = Probe(slaves, md, vr, state, hydraulics)
        probe.s.doStep(probe.time, H)
        assert probe.call("fmi2SetFMUstate") == OK and probe.real_status(LAST_SUCCESSFUL_TIME) == probe.time, \
            "fmi2SetFMUstate rewinds the time"
        probe.s.freeFMUstate(probe.fmu_state)


@pytest.mark.parametrize("state", STATES)
def test_free_instance_in_every_state(slaves, md, vr, state):
    """fmi2FreeInstance is allowed everywhere (except fatal) and logs nothing."""
    probe = Probe(slaves, md, vr, state)
    probe.s.freeFMUstate(probe.fmu_state)
    probe.s.fmi2FreeInstance(probe.s.component)
    assert not slaves.log.messages
    probe.s.freeInstance = lambda: None  # already freed: the fixture must not free it again
