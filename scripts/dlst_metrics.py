"""The NRMSE and E of docs/MODEL.md §6 on sampled signals, for the scripts and tests that compare
arbitrary arrays with one another (cosim_opensees.py, cosim_libcosim.py, reproduce_paper.py,
test_cosim.py, test_taft.py).

Every metric of a run is the `dlst` CLI's (`dlst metrics`, `dlst drive-update --report`); these
copies exist for those comparisons and are tied to the CLI's by
tests/python/test_run_default.py::test_python_metrics_are_the_clis.
"""
import numpy as np


def nrmse(a, a_ref):
    """Normalised time-domain RMS error sqrt(sum (a - a_r)^2 / sum a_r^2)."""
    a, a_ref = np.asarray(a), np.asarray(a_ref)
    return float(np.sqrt(np.sum((a - a_ref) ** 2) / np.sum(a_ref ** 2)))


def frequency_error(a, a_ref):
    """E: sqrt(mean_k (|A_k| − |A_rk|)²) / max_k |A_rk| over single-sided DFT magnitudes."""
    A, Ar = np.abs(np.fft.rfft(np.asarray(a))), np.abs(np.fft.rfft(np.asarray(a_ref)))
    return float(np.sqrt(np.mean((A - Ar) ** 2)) / Ar.max())
