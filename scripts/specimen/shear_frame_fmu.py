"""A three-storey shear-frame specimen as an FMI 2.0 Co-Simulation FMU, built with pythonfmu.

    .venv/bin/pythonfmu build -f scripts/specimen/shear_frame_fmu.py scripts/specimen/frame.py -d DIR

Why. scripts/cosim_libcosim.py couples DLST.fmu with a specimen model made by a different tool
than ours, through an importer that is not fmpy: libcosim (FMI Library inside). This FMU is that
specimen. Its numerics are `frame.NewmarkFrame` (Newmark average acceleration, the relative
formulation and the sign convention described in frame.py), i.e. the same discrete equations as the
OpenSees model of scripts/cosim_opensees.py, so the two masters can be compared to round-off.

Interface. Input `base.a`: the table's absolute acceleration (connect DLST.fmu `table.a`); it is
held over a step and used as the acceleration at the end of the step. Output `F_base`: the force of
the specimen on the table, +x (connect to DLST.fmu `F_ext`). The frame is built when
initialisation ends from the parameters `m1…m3` (kg), `k1…k3` (N/m), `c1…c3` (N·s/m, storey
dashpots). Also output: roof drift (roof relative to the table), absolute floor accelerations,
storey shears.
"""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

from frame import NewmarkFrame, ShearFrame

STOREYS = 3


class ShearFrameSpecimen(Fmi2Slave):
    author = "dlst developers"
    description = "Linear 3-storey shear frame on a shaking table (relative formulation, Newmark average acceleration)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m = [2000.0] * STOREYS
        self.k = [2.5e7] * STOREYS
        self.c = [2.0e4] * STOREYS
        self.base_a = 0.0
        self.model = None
        for i in range(STOREYS):
            self._parameter(f"m{i + 1}", self.m, i, "kg", f"mass of floor {i + 1}")
            self._parameter(f"k{i + 1}", self.k, i, "N/m", f"stiffness of storey {i + 1}")
            self._parameter(f"c{i + 1}", self.c, i, "N.s/m", f"dashpot of storey {i + 1}")
        self.register_variable(Real("base.a", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                                    description="absolute acceleration of the table (held over a step), m/s2",
                                    getter=lambda: self.base_a, setter=self._set_base_a), nested=False)
        self._output("F_base", lambda: self.model.base_force(), "force of the specimen on the table (+x), N")
        self._output("roof.drift", lambda: float(self.model.z[-1]), "roof displacement relative to the table, m")
        for i in range(STOREYS):
            self._output(f"floor{i + 1}.a", lambda i=i: float(self.model.floor_accelerations()[i]),
                         f"absolute acceleration of floor {i + 1}, m/s2")
            self._output(f"storey{i + 1}.V", lambda i=i: float(self.model.storey_shears()[i]),
                         f"shear of storey {i + 1}, N")

    def _parameter(self, name, values, i, unit, description):
        def set_value(v):
            values[i] = float(v)
        self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable,
                                    description=f"{description}, {unit}", getter=lambda: values[i],
                                    setter=set_value), nested=False)

    def _output(self, name, getter, description):
        def value():
            return 0.0 if self.model is None else getter()
        self.register_variable(Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    description=description, getter=value), nested=False)

    def _set_base_a(self, value):
        self.base_a = float(value)

    def exit_initialization_mode(self):
        self.model = NewmarkFrame(ShearFrame(tuple(self.m), tuple(self.k), tuple(self.c)), a_b0=self.base_a)

    def do_step(self, current_time, step_size):
        self.model.step(step_size, self.base_a)
        return True
