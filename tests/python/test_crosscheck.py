"""The FMI cross-check package written by scripts/crosscheck.py, checked as fmi-cross-check checks it.

fmpy's `validate_vendor_repo.validate_repo` is the validator of the fmi-cross-check repository. For
an exported FMU it checks the layout, modelDescription.xml against the schema, the FMI version and
type, the four keys of `_ref.opt`, and the CSVs (time first and increasing, every name a variable of
the FMU, at most 1 MB); for an importer's `passed` result it checks that the result stays in the
epsilon band of the reference. It does not simulate, so the tests also import the package the way
an importing tool does (fmpy, from `_ref.opt` and `_in.csv`), file that result under `results/` for
the validator, and compare it with the reference exactly.
"""

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.cross_check.validate_vendor_repo import validate_repo
from fmpy.util import read_csv, read_ref_opt_file

from conftest import REPO

sys.path.insert(0, str(REPO / "scripts"))
from crosscheck import write_csv  # noqa: E402

# fmpy's epsilon-band check imports from scipy.ndimage.filters, deprecated in SciPy 1.x.
pytestmark = pytest.mark.filterwarnings(
    "ignore:Please import `.*` from the `scipy.ndimage` namespace:DeprecationWarning")

MODEL = "DLST"


@pytest.fixture(scope="module")
def vendor(fmu, tmp_path_factory) -> Path:
    """A vendor tree with the package of the FMU under test, written by the script."""
    out = tmp_path_factory.mktemp("xc")
    p = subprocess.run([sys.executable, "scripts/crosscheck.py", "--fmu", str(fmu), "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return out


@pytest.fixture(scope="module")
def package(vendor, md) -> Path:
    """The model directory; its version segment is the FMU's `version`, which is the crate's."""
    crate = tomllib.loads((REPO / "Cargo.toml").read_text())["package"]["version"]
    assert md.version == crate
    d = vendor / "fmus" / "2.0" / "cs" / "linux64" / "dlst" / md.version / MODEL
    assert d.is_dir()
    return d


def import_package(d: Path, with_input: bool = True) -> np.ndarray:
    """Simulate the package's FMU as an importer does: the .opt settings, _in.csv, the _ref.csv names."""
    opt = read_ref_opt_file(d / f"{MODEL}_ref.opt")
    names = read_csv(d / f"{MODEL}_ref.csv").dtype.names[1:]
    signal = read_csv(d / f"{MODEL}_in.csv") if with_input else None
    return fmpy.simulate_fmu(str(d / f"{MODEL}.fmu"), start_time=opt["StartTime"], stop_time=opt["StopTime"],
                             output_interval=opt["StepSize"], relative_tolerance=opt["RelTol"], input=signal,
                             output=names)


def file_result(vendor: Path, d: Path, result: np.ndarray) -> None:
    """results/<fmi>/<type>/<platform>/fmpy/<fmpy version>/<tool>/<tool version>/<model>/: _out.csv, passed."""
    fmi, kind, platform, tool, version, model = d.relative_to(vendor / "fmus").parts
    r = vendor / "results" / fmi / kind / platform / "fmpy" / fmpy.__version__ / tool / version / model
    r.mkdir(parents=True, exist_ok=True)
    write_csv(r / f"{model}_out.csv", result)
    (r / "passed").touch()


@pytest.fixture(scope="module")
def imported(package) -> np.ndarray:
    """The package imported by fmpy, once per module."""
    return import_package(package)


def test_package_files(package, fmu, md):
    """The files of the rules, the FMU byte for byte, quoted headers, all inputs, ≤ 10 outputs, and
    the variable names that fmpy's cross-check report checks on top of the validator."""
    assert sorted(p.name for p in package.iterdir()) == sorted(
        [f"{MODEL}.fmu", f"{MODEL}_in.csv", f"{MODEL}_ref.csv", f"{MODEL}_ref.opt", "ReadMe.md"])
    assert (package / f"{MODEL}.fmu").read_bytes() == fmu.read_bytes()
    fmpy.read_model_description(str(package / f"{MODEL}.fmu"), validate=True, validate_variable_names=True)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    header_in = (package / f"{MODEL}_in.csv").read_text().splitlines()[0]
    header_ref = (package / f"{MODEL}_ref.csv").read_text().splitlines()[0]
    assert header_in == ",".join(f'"{n}"' for n in ["time", *inputs])
    ref_names = [n.strip('"') for n in header_ref.split(",")]
    assert header_ref == ",".join(f'"{n}"' for n in ref_names) and ref_names[0] == "time"
    assert 1 <= len(ref_names) - 1 <= 10 and set(ref_names[1:]) <= outputs
    readme = (package / "ReadMe.md").read_text()
    assert md.version in readme and md.license in readme


def test_validator_accepts_package_and_result(vendor, package, imported):
    """One FMU and one result (fmpy importing it), no problem."""
    file_result(vendor, package, imported)
    assert validate_repo(str(vendor)) == (1, 1, [])


def test_import_reproduces_reference(package, imported):
    """The .opt and _in.csv reproduce _ref.csv to round-off, and the input is part of it."""
    ref = read_csv(package / f"{MODEL}_ref.csv")
    np.testing.assert_array_equal(imported["time"], ref["time"])
    for name in ref.dtype.names[1:]:
        scale = np.abs(ref[name]).max()
        np.testing.assert_allclose(imported[name], ref[name], rtol=0, atol=1e-12 * scale, err_msg=name)
    without = import_package(package, with_input=False)
    assert np.abs(without["upper.F"] - ref["upper.F"]).max() > 1e4  # the 20 kN pulse


# Breakages of a copied package: (vendor root, model directory, imported result) → None.
def _drop_opt(root, d, result):
    (d / f"{MODEL}_ref.opt").unlink()


def _rename_column(root, d, result):
    f = d / f"{MODEL}_ref.csv"
    f.write_text(f.read_text().replace('"upper.a"', '"upper.acc"', 1))


def _reverse_time(root, d, result):
    f = d / f"{MODEL}_in.csv"
    header, *rows = f.read_text().splitlines()
    f.write_text("\n".join([header, *reversed(rows)]) + "\n")


def _empty_interval(root, d, result):
    (d / f"{MODEL}_ref.opt").write_text("StartTime, 0.0\nStopTime, 0.0\nStepSize, 0.0\nRelTol, 1e-6\n")


def _wrong_result(root, d, result):
    wrong = result.copy()
    wrong["upper.u"] = -wrong["upper.u"]
    file_result(root, d, wrong)


@pytest.mark.parametrize("breakage, message", [
    (_drop_opt, "No such file"),
    (_rename_column, "Variable 'upper.acc' does not exist in the FMU"),
    (_reverse_time, "not monotonically increasing"),
    (_empty_interval, "StartTime must be < StopTime"),
    (_wrong_result, 'outside epsilon band for variable "upper.u"'),
])
def test_validator_flags_broken_package(vendor, package, imported, tmp_path, breakage, message):
    """The validator, called as above, does reject a broken package or a wrong result."""
    shutil.copytree(vendor / "fmus", tmp_path / "fmus")
    breakage(tmp_path, tmp_path / package.relative_to(vendor), imported)
    problems = validate_repo(str(tmp_path))[2]
    assert len(problems) == 1 and message in problems[0], problems
