"""A second, independent importer (libcosim, via libcosimpy) runs the FMU like fmpy does.

libcosim has its own FMI loader (FMI Library), its own unpacking and its own call sequence
(nanosecond time points, its own setup/initialisation order); equal outputs show that the
results do not depend on such importer details.
"""

import numpy as np
from libcosimpy.CosimEnums import CosimErrorCode, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from conftest import initialize

OBSERVED = ["table.a", "lower.u", "relative.u", "ref.a"]
STEP_NS = 1_000_000  # 1 ms


def test_libcosim_run_equals_fmpy_run(fmu, md, vr, slaves):
    log_output_level(CosimLogLevel.WARNING)  # libcosim traces every FMI call at its default level
    stop_ns = round(float(md.defaultExperiment.stopTime) * 1e9)
    n = stop_ns // STEP_NS

    execution = CosimExecution.from_step_size(step_size=STEP_NS)
    slave = CosimLocalSlave(fmu_path=str(fmu), instance_name="dlst")
    index = execution.add_local_slave(local_slave=slave)
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer=observer)
    for name in OBSERVED:
        assert observer.start_time_series(index, value_reference=refs[name], variable_type=CosimVariableType.REAL)
    assert execution.simulate_until(target_time=stop_ns)
    status = execution.status()
    assert (status.current_time, CosimErrorCode(status.error_code)) == (stop_ns, CosimErrorCode.SUCCESS)

    # The same steps as libcosim's, to the bit: it converts nanosecond time points to seconds
    # and passes h = t(k+1) − t(k), which varies in the last bits (the FMU is sensitive to that
    # at ~3e-11 of the peak of table.a, which is why a plain k·h loop is not used here).
    s = slaves("fmpy")
    initialize(s, md)
    vrs, expected = [vr[name] for name in OBSERVED], []
    for k in range(n):
        t, t_next = k * STEP_NS / 1e9, (k + 1) * STEP_NS / 1e9
        s.doStep(t, t_next - t)
        expected.append(s.getReal(vrs))
    expected = np.array(expected)
    for j, name in enumerate(OBSERVED):
        # From step 1: libcosimpy 0.0.6 trims its sample arrays by counting zero step numbers,
        # which drops a sample whenever step 0 is among them.
        times, steps, values = observer.time_series_real_samples(index, refs[name], from_step=1, sample_count=n)
        assert list(steps) == list(range(1, n + 1)), name
        assert list(times) == [k * STEP_NS for k in range(1, n + 1)], name
        np.testing.assert_array_equal(np.array(values), expected[:, j], err_msg=name)
    assert np.abs(expected[:, OBSERVED.index("table.a")]).max() > 1  # it really moved
    assert np.abs(expected[:, OBSERVED.index("relative.u")]).max() > 1e-5
