"""A second, independent importer (libcosim, via libcosimpy) runs the FMU like fmpy does.

libcosim has its own FMI loader (FMI Library), its own unpacking and its own call sequence
(nanosecond time points, its own setup/initialisation order); equal outputs show that the
results do not depend on such importer details.

libcosim drops Enumeration variables from its model description (its system-structure files
included), so its users choose `layout`, `strategy`, `signal.source`, `signal.units` and
`hydraulics` through their Integer mirrors `NAME.code`; the EHST and the nonlinear runs set that
way equal fmpy's runs set through the Enumerations.
"""

import shutil

import numpy as np
import pytest
from libcosimpy.CosimEnums import CosimErrorCode, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from conftest import initialize

OBSERVED = ["table.a", "lower.u", "relative.u", "ref.a", "lower.Pa"]
STEP_NS = 1_000_000  # 1 ms

# case → (Integer start values set in libcosim, the same choice through the Enumerations in fmpy)
CASES = {
    "default": ({}, {}),
    "EHST": ({"layout.code": 1}, {"layout": 1}),
    "nonlinear": ({"hydraulics.code": 2}, {"hydraulics": 2}),
    "nonlinear EHST strategy 2": ({"hydraulics.code": 2, "layout.code": 1, "strategy.code": 2},
                                  {"hydraulics": 2, "layout": 1, "strategy": 2}),
}


def libcosim_run(fmu, integers: dict, n: int) -> dict:
    """OBSERVED after steps 1 … n of STEP_NS in libcosim, with `integers` as start values."""
    log_output_level(CosimLogLevel.ERROR)  # libcosim traces every FMI call, and warns of each Enumeration
    execution = CosimExecution.from_step_size(step_size=STEP_NS)
    index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu), instance_name="dlst"))
    variables = {v.name.decode(): (v.reference, CosimVariableType(v.type)) for v in execution.slave_variables(index)}
    assert "layout" not in variables and "hydraulics" not in variables  # why the mirrors exist
    for name, value in integers.items():
        ref, kind = variables[name]
        assert kind == CosimVariableType.INTEGER, name
        assert execution.integer_initial_value(index, ref, value), name
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer=observer)
    for name in OBSERVED:
        assert observer.start_time_series(index, value_reference=variables[name][0],
                                          variable_type=CosimVariableType.REAL)
    assert execution.simulate_until(target_time=n * STEP_NS)
    status = execution.status()
    assert (status.current_time, CosimErrorCode(status.error_code)) == (n * STEP_NS, CosimErrorCode.SUCCESS)
    out = {}
    for name in OBSERVED:
        # From step 1: libcosimpy 0.0.6 trims its sample arrays by counting zero step numbers,
        # which drops a sample whenever step 0 is among them.
        times, steps, values = observer.time_series_real_samples(index, variables[name][0], from_step=1,
                                                                 sample_count=n)
        assert list(steps) == list(range(1, n + 1)), name
        assert list(times) == [k * STEP_NS for k in range(1, n + 1)], name
        out[name] = np.array(values)
    return out


def fmpy_run(slaves, md, vr, values: dict, n: int) -> dict:
    """The same steps as libcosim's, to the bit: it converts nanosecond time points to seconds and
    passes h = t(k+1) − t(k), which varies in the last bits (the FMU is sensitive to that at
    ~3e-11 of the peak of table.a, which is why a plain k·h loop is not used here)."""
    s = slaves("fmpy")
    initialize(s, md, values)
    vrs, rows = [vr[name] for name in OBSERVED], []
    for k in range(n):
        t, t_next = k * STEP_NS / 1e9, (k + 1) * STEP_NS / 1e9
        s.doStep(t, t_next - t)
        rows.append(s.getReal(vrs))
    rows = np.array(rows)
    return {name: rows[:, j] for j, name in enumerate(OBSERVED)}


@pytest.mark.parametrize("case", CASES)
def test_libcosim_run_equals_fmpy_run(fmu, md, vr, slaves, case):
    integers, enumerations = CASES[case]
    n = round(float(md.defaultExperiment.stopTime) * 1e9) // STEP_NS
    lc = libcosim_run(fmu, integers, n)
    want = fmpy_run(slaves, md, vr, enumerations, n)
    for name in OBSERVED:
        np.testing.assert_array_equal(lc[name], want[name], err_msg=f"{case}: {name}")
    assert np.abs(want["table.a"]).max() > 1  # it really moved
    if case != "default":  # and the choice was really made (the default run differs)
        default = fmpy_run(slaves, md, vr, {}, n)
        assert np.abs(want["table.a"] - default["table.a"]).max() > 1e-3 * np.abs(default["table.a"]).max(), case
    if integers.get("layout.code") == 1:
        assert np.all(want["relative.u"] == 0), "the EHST has no upper table"
    else:
        assert np.abs(want["relative.u"]).max() > 1e-5


def test_an_osp_system_structure_sets_the_mirrors(fmu, md, vr, slaves, tmp_path):
    """The mirrors are plain Integers to libcosim's OspSystemStructure.xml too (README: an
    `<Enumeration>` initial value there fails its schema): the nonlinear EHST set in the file ends
    where fmpy's run set through the Enumerations ends."""
    shutil.copyfile(fmu, tmp_path / "DLST.fmu")
    (tmp_path / "OspSystemStructure.xml").write_text(f"""<?xml version="1.0" encoding="utf-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>{STEP_NS / 1e9!r}</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="dlst" source="DLST.fmu">
      <InitialValues>
        <InitialValue variable="layout.code"><Integer value="1"/></InitialValue>
        <InitialValue variable="hydraulics.code"><Integer value="2"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
</OspSystemStructure>
""")
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_osp_config_file(osp_path=str(tmp_path))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(0)}
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    n = 2000
    assert execution.simulate_until(target_time=n * STEP_NS)
    assert observer.last_integer_values(0, [refs["layout.code"], refs["hydraulics.code"]]) == [1, 2]
    got = observer.last_real_values(0, [refs[name] for name in OBSERVED])
    want = fmpy_run(slaves, md, vr, {"layout": 1, "hydraulics": 2}, n)
    assert got == [want[name][-1] for name in OBSERVED]
    assert want["lower.Pa"][-1] != fmpy_run(slaves, md, vr, {"layout": 1}, n)["lower.Pa"][-1]
