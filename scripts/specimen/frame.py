"""The specimen: a shear frame on the shaking table, and the conventions shared by both masters.

One definition of the specimen serves three places: the OpenSeesPy model of
``scripts/cosim_opensees.py``, the numpy integrator inside the pythonfmu specimen FMU
(``shear_frame_fmu.py``, used by ``scripts/cosim_libcosim.py``) and the tests. Only numpy is
imported here because this file is packed into that FMU.

Model. Floors 1…n (bottom to top) with masses ``m_i``, joined by storeys i (between floor i−1
and floor i; floor 0 is the table) with stiffness ``k_i`` and a viscous dashpot ``c_i``. All damping
is in the storeys (no mass-proportional damping to the ground): then every force between the
specimen and the table goes through storey 1, and the force on the table is exactly the storey-1
shear, which also equals −Σ m_i·a_i (absolute floor accelerations).

Relative formulation. Floor displacements ``z_i`` are measured relative to the table. The table's
absolute acceleration ``a_b`` loads the floors with −m_i·a_b (OpenSees' uniform-excitation form):

    M z'' + C z' + K z = −M·1·a_b

Storey forces depend only on relative motion, so the table's displacement and velocity are not
needed to load the specimen; they only shift the floors' absolute displacement (``u_b + z``).
The alternative, imposing the table displacement on a base node, would let a very stiff storey amplify
the difference between the table's exact integration and Newmark's integration of the floors.

Sign convention (shared by both masters and the FMU input ``F_ext``): +x is the table actuator's
push direction for every displacement, acceleration and force. ``F_ext`` = the force the specimen
exerts on the table = storey-1 shear ``V_1 = k_1·z_1 + c_1·z_1'`` (positive when floor 1 is
displaced towards +x relative to the table and pulls it along). A rigid specimen of mass M gives
``F_ext = −M·a_b``: it resists the table's acceleration.
"""
from dataclasses import dataclass
from typing import Sequence

import numpy as np

G = 9.81  # m/s², only as a force scale (the specimen's weight) for tolerances


@dataclass(frozen=True)
class ShearFrame:
    """Floor masses (kg), storey stiffnesses (N/m) and storey dashpots (N·s/m), bottom to top."""

    masses: tuple
    stiffnesses: tuple
    dashpots: tuple

    def __post_init__(self):
        n = len(self.masses)
        if n == 0 or len(self.stiffnesses) != n or len(self.dashpots) != n:
            raise ValueError("masses, stiffnesses and dashpots need one value per storey")
        if min(self.masses) <= 0 or min(self.stiffnesses) <= 0 or min(self.dashpots) < 0:
            raise ValueError("masses and stiffnesses must be > 0, dashpots >= 0")

    @classmethod
    def with_damping_ratio(cls, masses: Sequence[float], stiffnesses: Sequence[float], zeta: float):
        """Storey dashpots c_i = β·k_i (stiffness-proportional) giving damping ratio ζ in mode 1.

        Stiffness-proportional damping keeps all damping in the storeys (see the module doc);
        higher modes get ζ_j = ζ·ω_j/ω_1.
        """
        bare = cls(tuple(map(float, masses)), tuple(map(float, stiffnesses)), (0.0,) * len(masses))
        beta = 2.0 * zeta / (2.0 * np.pi * bare.frequencies()[0])
        return cls(bare.masses, bare.stiffnesses, tuple(beta * k for k in bare.stiffnesses))

    @property
    def n(self) -> int:
        return len(self.masses)

    @property
    def total_mass(self) -> float:
        return float(sum(self.masses))

    def matrices(self):
        """(M, C, K) of the relative formulation, floors bottom to top."""
        def chain(values):
            v = np.asarray(values, dtype=float)
            a = np.diag(v + np.append(v[1:], 0.0))
            a -= np.diag(v[1:], 1) + np.diag(v[1:], -1)
            return a
        return np.diag(np.asarray(self.masses, dtype=float)), chain(self.dashpots), chain(self.stiffnesses)

    def frequencies(self) -> np.ndarray:
        """Undamped natural frequencies (Hz), ascending."""
        m, _, k = self.matrices()
        w2 = np.linalg.eigvals(np.linalg.solve(m, k)).real
        return np.sqrt(np.sort(w2)) / (2.0 * np.pi)

    def damping_ratios(self) -> np.ndarray:
        """Modal damping ratios (classical damping assumed, exact for stiffness-proportional c)."""
        m, c, k = self.matrices()
        w2, phi = np.linalg.eig(np.linalg.solve(m, k))
        order = np.argsort(w2.real)
        w, phi = np.sqrt(w2.real[order]), phi.real[:, order]
        return np.array([(p @ c @ p) / (2.0 * wj * (p @ m @ p)) for wj, p in zip(w, phi.T)])


class NewmarkFrame:
    """The linear frame stepped by Newmark's average-acceleration rule (γ = 1/2, β = 1/4).

    The same discrete equations as OpenSees' ``integrator Newmark 0.5 0.25`` on the same model,
    so a run equals the OpenSees run to round-off; used inside the pythonfmu specimen FMU and as
    an independent check of the OpenSees model. ``step(h, a_b)`` advances to t + h with the
    table's acceleration ``a_b`` at t + h (equilibrium is enforced at the end of the step).
    """

    def __init__(self, frame: ShearFrame, a_b0: float = 0.0):
        self.frame = frame
        self.m, self.c, self.k = frame.matrices()
        self.mr = np.diag(self.m).copy()  # M·1
        n = frame.n
        self.z, self.v = np.zeros(n), np.zeros(n)
        self.acc = np.full(n, -float(a_b0))  # at rest: z'' = −a_b
        self.a_b = float(a_b0)
        self._h, self._keff_inv = None, None
        self._saved = None

    def step(self, h: float, a_b: float) -> None:
        if h != self._h:
            self._h = h
            self._keff_inv = np.linalg.inv(self.k + (2.0 / h) * self.c + (4.0 / h ** 2) * self.m)
        z, v, acc = self.z, self.v, self.acc
        p = (-self.mr * a_b + self.m @ ((4.0 / h ** 2) * z + (4.0 / h) * v + acc)
             + self.c @ ((2.0 / h) * z + v))
        z_new = self._keff_inv @ p
        v_new = (2.0 / h) * (z_new - z) - v
        acc_new = (4.0 / h ** 2) * (z_new - z) - (4.0 / h) * v - acc
        self.z, self.v, self.acc, self.a_b = z_new, v_new, acc_new, float(a_b)

    def storey_shears(self) -> np.ndarray:
        """V_i = k_i·(z_i − z_{i−1}) + c_i·(z_i' − z_{i−1}'), bottom to top."""
        dz = np.diff(np.concatenate(([0.0], self.z)))
        dv = np.diff(np.concatenate(([0.0], self.v)))
        return np.asarray(self.frame.stiffnesses) * dz + np.asarray(self.frame.dashpots) * dv

    def base_force(self) -> float:
        """F_ext: the force of the specimen on the table (+x) = storey-1 shear."""
        return float(self.storey_shears()[0])

    def floor_accelerations(self) -> np.ndarray:
        """Absolute floor accelerations z_i'' + a_b."""
        return self.acc + self.a_b

    def response(self) -> tuple:
        """(floor displacements relative to the table, absolute floor accelerations, storey shears),
        as OpenSeesFrame.response gives them (the masters record either specimen the same way)."""
        return list(self.z), list(self.floor_accelerations()), list(self.storey_shears())

    def checkpoint(self) -> None:
        """Remember the state, for the coupling schemes that step again (`revert`)."""
        self._saved = (self.z, self.v, self.acc, self.a_b)  # step() makes new arrays: no copies needed

    def revert(self) -> None:
        self.z, self.v, self.acc, self.a_b = self._saved
