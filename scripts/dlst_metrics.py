"""The NRMSE of docs/MODEL.md §6 on sampled signals, for the coupling scripts and tests that compare
runs with one another (cosim_opensees.py, cosim_libcosim.py, test_cosim.py).

Every metric of a run is the `dlst` CLI's (`dlst metrics`, `dlst drive-update --report`); this one
copy exists for those comparisons of arbitrary arrays and is tied to the CLI's by
tests/python/test_run_default.py::test_python_nrmse_is_the_clis.
"""
import numpy as np


def nrmse(a, a_ref):
    """Normalised time-domain RMS error sqrt(sum (a - a_r)^2 / sum a_r^2)."""
    a, a_ref = np.asarray(a), np.asarray(a_ref)
    return float(np.sqrt(np.sum((a - a_ref) ** 2) / np.sum(a_ref ** 2)))
