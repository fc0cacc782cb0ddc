"""FMI 2.0 conformance of DLST.fmu as a file: three independent checkers, the zip layout, and the
public interface of docs/INTERFACE.md (names, causalities, units), plus the packager's `--motion` and
`--set` baking.

Independent tools catch different mistakes: fmpy checks the description's semantics, fmutool its
own rule set, and the XSD the raw XML that both of them parse leniently. The FMU Compliance
Checker and Reference-FMUs' fmusim then run the FMU as third-party masters, and fmutool's
fmucontainer wraps it in a container FMU whose own binary sets its start values and steps it (the
nonlinear model too; fmuCheck sets no parameters, so it runs FMUs with start values baked in).
"""

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
from lxml import etree

from conftest import (BAKED_CASES, REPO, TAFT, LogRecorder, at2_header, default_compression, is_ci, packager_args,
                      run_packager)
from project import fmi_checkers_dir

# SI exponents (kg, m, s) of the units docs/INTERFACE.md / docs/MODEL.md §7 state; "1" = dimensionless.
ONE, KG, M, S, HZ = {}, {"kg": 1}, {"m": 1}, {"s": 1}, {"s": -1}
MPS, MPS2, N, PA = {"m": 1, "s": -1}, {"m": 1, "s": -2}, {"kg": 1, "m": 1, "s": -2}, {"kg": 1, "m": -1, "s": -2}
SERVO = {"A": {"m": 2}, "Vt": {"m": 3}, "Kce": {"kg": -1, "m": 4, "s": 1}, "Kq": {"m": 3, "s": -1},
         "Kv": ONE, "fv": HZ, "zeta_v": ONE, "stroke": M, "Ps": PA}
DESIGN = ["omega_h", "zeta_h", "omega_b", "omega_c", "Kafb", "Kvfb", "Kdfb", "Kaff", "Kvff", "Kdff"]

# name → (causality, FMI type, SI exponents or None where docs/INTERFACE.md states no unit)
INTERFACE = {
    "layout": ("parameter", "Enumeration", None),
    "strategy": ("parameter", "Enumeration", None),
    "baseCompensation": ("parameter", "Boolean", None),
    "m1": ("parameter", "Real", KG), "m2": ("parameter", "Real", KG),
    "isolation.k": ("parameter", "Real", {"kg": 1, "s": -2}), "isolation.zeta": ("parameter", "Real", ONE),
    "beta_e": ("parameter", "Real", PA),
    **{f"{side}.{p}": ("parameter", "Real", dim) for side in ("lower", "upper") for p, dim in SERVO.items()},
    **{f"tvc.{p}": ("parameter", "Real", None) for p in ("omega_a", "zeta_a", "zeta_b", "f0", "zeta0")},
    "signal.source": ("parameter", "Enumeration", None),
    "signal.file": ("parameter", "String", None),
    "signal.dt": ("parameter", "Real", S), "signal.pga": ("parameter", "Real", MPS2),
    "signal.compression": ("parameter", "Real", None), "signal.f_split": ("parameter", "Real", HZ),
    **{f"{side}.{p}": ("calculatedParameter", "Real", None) for side in ("lower", "upper") for p in DESIGN},
    "isolation.T": ("calculatedParameter", "Real", None),
    "signal.duration": ("calculatedParameter", "Real", S),
    "F_ext": ("input", "Real", N), "a_in": ("input", "Real", MPS2),
    "table.u": ("output", "Real", M), "table.v": ("output", "Real", MPS), "table.a": ("output", "Real", MPS2),
    "ref.a": ("output", "Real", MPS2), "ref.a_low": ("output", "Real", MPS2), "ref.a_high": ("output", "Real", MPS2),
    **{f"{side}.{q}": ("output", "Real", dim) for side in ("lower", "upper")
       for q, dim in {"u": M, "v": MPS, "a": MPS2, "F": N, "xv": ONE, "PL": PA, "I": ONE,
                      "Q": {"m": 3, "s": -1}}.items()},
    "relative.u": ("output", "Real", M),
}


def fmutool() -> str:
    """The venv's `fmutool` console script (next to the interpreter, else the repo's .venv, else PATH)."""
    for candidate in (Path(sys.executable).parent / "fmutool", REPO / ".venv" / "bin" / "fmutool"):
        if candidate.is_file():
            return str(candidate)
    found = shutil.which("fmutool")
    assert found, "fmutool (fmu-manipulation-toolbox, scripts/requirements.txt) is not installed"
    return found


def test_fmpy_validate_fmu_finds_no_problem(fmu):
    assert validate_fmu(str(fmu)) == []


def test_fmutool_check_reports_no_error_or_warning(fmu):
    """`fmutool -check` logs `LEVEL | text` lines; it must have run both of its check groups."""
    p = subprocess.run([fmutool(), "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=300)
    lines = (p.stdout + p.stderr).splitlines()
    assert p.returncode == 0, lines
    levels = [line.split("|", 1)[0].strip() for line in lines if "|" in line]
    assert levels and set(levels) <= {"INFO", "DEBUG"}, "\n".join(lines)
    text = "\n".join(lines)
    assert "This FMU seems to be compliant with FMI-2.0." in text, text
    assert "No semantic error against the FMI-2 standard." in text, text


def test_model_description_validates_against_the_fmi2_xsd(fmu):
    schema_file = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    schema = etree.XMLSchema(etree.parse(str(schema_file)))
    with zipfile.ZipFile(fmu) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    assert schema.validate(doc), schema.error_log


def test_zip_layout(fmu, md):
    with zipfile.ZipFile(fmu) as z:
        infos = z.infolist()
    names = [i.orig_filename for i in infos]
    for required in ("modelDescription.xml", f"binaries/linux64/{md.coSimulation.modelIdentifier}.so",
                     "documentation/index.html", "documentation/figures/schematic.png"):
        assert required in names
    assert all("\\" not in n and not n.startswith("/") for n in names), names
    stored = [i.orig_filename for i in infos if not i.is_dir() and i.compress_type != zipfile.ZIP_DEFLATED]
    assert stored == [], "not deflated"


def test_interface_variables_have_the_stated_causality_type_and_unit(md):
    variables = {v.name: v for v in md.modelVariables}
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    for name, (causality, ty, dim) in INTERFACE.items():
        assert name in variables, f"{name} (docs/INTERFACE.md) is missing"
        v = variables[name]
        assert (v.causality, v.type) == (causality, ty), name
        if dim is not None:
            base = units[v.unit]
            exps = {k: getattr(base, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")}
            assert exps == {**dict.fromkeys(exps, 0), **dim}, f"{name}: unit {v.unit} {base}"
            assert (base.factor, base.offset) == (1.0, 0.0), name


def test_every_real_has_a_declared_unit(md):
    declared = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        if v.type == "Real":
            unit = v.unit or (v.declaredType.unit if v.declaredType else None)
            assert unit in declared, f"{v.name}: unit {unit!r} not in UnitDefinitions"


def test_motion_baking(fmu, taft, tmp_path):
    """`--motion` puts the record into resources/ and makes it the default experiment: a default
    run of the baked FMU is the run of the plain FMU on that file."""
    baked = tmp_path / "baked.fmu"
    run_packager("--out", str(baked), "--motion", str(taft))
    with zipfile.ZipFile(baked) as z:
        assert z.read(f"resources/{TAFT}") == taft.read_bytes()
    assert validate_fmu(str(baked)) == []

    md = fmpy.read_model_description(str(baked))
    npts, dt = at2_header(taft)
    c = default_compression(md)
    duration = npts * dt / c
    assert float(md.defaultExperiment.stopTime) == pytest.approx(duration, rel=1e-12)

    out = ["ref.a", "table.a", "signal.duration"]
    r = fmpy.simulate_fmu(str(baked), output=out, output_interval=dt / c)
    assert r["time"][-1] == pytest.approx(duration, rel=1e-12)
    assert np.all(r["signal.duration"] == pytest.approx(duration, rel=1e-12))
    plain = fmpy.simulate_fmu(str(fmu), start_values={"signal.file": str(taft)}, output=out,
                              output_interval=dt / c, stop_time=duration)
    for name in ("ref.a", "table.a"):
        np.testing.assert_array_equal(r[name], plain[name], err_msg=name)


def fmi_get(slave: FMU2Slave, v):
    """A variable's value, with the FMI getter of its type."""
    get = {"Real": slave.getReal, "Integer": slave.getInteger, "Enumeration": slave.getInteger,
           "Boolean": slave.getBoolean, "String": slave.getString}[v.type]
    value = get([v.valueReference])[0]
    return value.decode() if isinstance(value, bytes) else value


def start_of(v):
    """fmpy's start value of `v`, as the type of its FMI getter."""
    return {"Real": float, "Integer": int, "Enumeration": int, "String": str}.get(
        v.type, lambda s: s in (True, "true", "1"))(v.start)


@pytest.mark.parametrize("case", BAKED_CASES)
def test_set_baking(fmu, md, baked_fmus, tmp_path, case):
    """`--set` bakes start values: for every parameter, the description's `start` is what the FMU
    returns when nothing was set (in Initialization Mode, the first state its getters are allowed in); the GUID is another than the plain FMU's; and a default run of
    the baked FMU is the plain FMU's run with those start values, to the bit."""
    baked = baked_fmus[case]
    assert validate_fmu(str(baked)) == []
    bmd = fmpy.read_model_description(str(baked))
    assert bmd.guid != md.guid
    plain_start = {v.name: v.start for v in md.modelVariables}
    unzipped = fmpy.extract(str(baked), unzipdir=str(tmp_path / "unzipped"))
    slave = FMU2Slave(guid=bmd.guid, unzipDirectory=unzipped, modelIdentifier="DLST", instanceName="baked")
    slave.instantiate()
    try:
        # The getters are allowed from Initialization Mode on; nothing is set before it.
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        for v in bmd.modelVariables:
            if v.name in BAKED_CASES[case]:
                assert v.start != plain_start[v.name], v.name
            if v.causality == "parameter":
                assert fmi_get(slave, v) == start_of(v), v.name
    finally:
        slave.freeInstance()
    out = ["table.a", "lower.u", "upper.u", "ref.a"]
    r = fmpy.simulate_fmu(str(baked), output=out, stop_time=STOP, output_interval=H)
    plain = fmpy.simulate_fmu(str(fmu), start_values=BAKED_CASES[case], output=out, stop_time=STOP, output_interval=H)
    for name in out:
        np.testing.assert_array_equal(r[name], plain[name], err_msg=name)


@pytest.mark.parametrize("values, needles", [
    ({"lower.strok": 0.5}, ["unknown parameter \"lower.strok\"", "did you mean lower.stroke"]),
    ({"table.a": 1}, ["table.a is an output, not a settable parameter"]),
    ({"signal.duration": 1}, ["signal.duration is a calculated parameter"]),
    ({"hydraulics.code": 2}, ["set hydraulics=2"]),
    ({"layout": "tripod"}, ["\"tripod\" is not one of 1 (EHST), 2 (DLST)"]),
    ({"m2": -5}, ["m2 = -5.000 kg must be positive"]),
    ({"m2": 1, "m2 ": 2}, ["given twice"]),
    ({"tvc.omega_a": 1e6}, ["could not initialise", "TVC design of the lower table is infeasible"]),
], ids=["unknown", "output", "calculated", "mirror", "item", "range", "twice", "design"])
def test_set_baking_refuses_what_the_fmu_would_refuse(tmp_path, values, needles):
    """The packager checks baked values as fmi2Set* does, and designs the controllers for them as
    initialisation would, before building anything: an exit code other than 0, no FMU, and the
    reason."""
    out = tmp_path / "refused.fmu"
    cmd = ["cargo", "run", "--release", "-q", "-p", "dlst-fmu", "--", "--out", str(out), *packager_args(values)]
    p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=3600)
    assert p.returncode != 0 and not out.exists(), p.stderr
    for needle in needles:
        assert needle in p.stderr, p.stderr


@pytest.mark.parametrize("text, needle", [
    ("layout=EHST\nnonsense\n", "line 2 \"nonsense\" is not NAME=VALUE"),
    ("m2=-5\n", "m2"),
    ("\x00\xff\xfe binary", "default_parameters.txt"),
], ids=["malformed", "out of range", "foreign"])
def test_a_broken_baked_parameters_file_refuses_instantiation(baked_fmus, tmp_path, text, needle):
    """A malformed or foreign resources/default_parameters.txt: fmi2Instantiate returns NULL and logs
    why (never a crash)."""
    unzipped = Path(fmpy.extract(str(baked_fmus["EHST"]), unzipdir=str(tmp_path / "unzipped")))
    (unzipped / "resources" / "default_parameters.txt").write_bytes(text.encode("latin-1"))
    bmd = fmpy.read_model_description(str(unzipped / "modelDescription.xml"))
    log = LogRecorder()
    slave = FMU2Slave(guid=bmd.guid, unzipDirectory=str(unzipped), modelIdentifier="DLST", instanceName="broken")
    with pytest.raises(Exception):
        slave.instantiate(callbacks=log.callbacks)
    errors = log.with_status(3)
    assert any("fmi2Instantiate" in m and needle in m for m in errors), log.messages


# --------------------------------------------------------------------------- external importers
# The FMU Compliance Checker (fmuCheck) and Reference-FMUs' fmusim run the packaged FMU as
# third-party masters: no warning, no error, and at every output time the values fmpy computes.

STOP, H = 2.0, 1e-3
# F_ext ramps linearly, so a tool that interpolates inputs and one that holds them at the
# communication points apply the same value there; a_in is listed because fmusim asks for every
# input.
RAMP = [(0.0, 0.0, 0.0), (STOP, 4000.0, 0.0)]


def checker(name: str) -> Path:
    """A tool of the FMI checkers folder; skipped when missing, except under CI=true."""
    path = fmi_checkers_dir() / name
    if not path.is_file():
        reason = f"{path} not found (set DLST_FMI_CHECKERS)"
        if is_ci():
            pytest.fail(f"{reason}; CI=true requires the FMI checkers")
        pytest.skip(reason)
    return path


def write_input(path: Path) -> Path:
    path.write_text('"time","F_ext","a_in"\n' + "".join(f"{t!r},{f!r},{a!r}\n" for t, f, a in RAMP))
    return path


def fmpy_run(fmu, start_values: dict, with_input: bool):
    inputs = np.array(RAMP, dtype=[("time", float), ("F_ext", float), ("a_in", float)]) if with_input else None
    return fmpy.simulate_fmu(str(fmu), start_values=start_values, stop_time=STOP, step_size=H, output_interval=H,
                             input=inputs)


def assert_same_values_as_fmpy(csv: Path, reference, what: str):
    """Every column of the tool's CSV that fmpy also recorded equals fmpy's value at the same
    communication point (tools accumulate t += h, so times match the grid only to round-off)."""
    rows = np.genfromtxt(csv, delimiter=",", names=True, deletechars="")
    assert len(rows) > STOP / H / 10, f"{what}: {len(rows)} rows"
    k = np.rint(rows["time"] / H).astype(int)
    np.testing.assert_allclose(rows["time"], k * H, atol=1e-9, err_msg=what)
    assert k[-1] == round(STOP / H), f"{what}: ends at {rows['time'][-1]}"
    names = [n for n in rows.dtype.names if n != "time" and n in reference.dtype.names]
    assert "table.a" in names and "lower.u" in names, names
    for name in names:
        ref = reference[name][k]
        scale = max(np.max(np.abs(ref)), 1e-300)
        np.testing.assert_allclose(rows[name], ref, rtol=1e-9, atol=1e-9 * scale, err_msg=f"{what}: {name}")


@pytest.mark.parametrize("with_input", [False, True], ids=["", "input F_ext"])
@pytest.mark.parametrize("case", ["default", "EHST", "strategy 2", "nonlinear"])
def test_fmu_compliance_checker_simulates_without_warnings_like_fmpy(request, tmp_path, case, with_input):
    """fmuCheck cannot set parameters (it applies no start values, and sets its `-i` columns at
    every step, where a parameter is refused after initialisation): the default configuration,
    and the others baked into the FMU as start values (`--set`), each with and without an input
    file for F_ext (which it sets already in Instantiated, before fmi2SetupExperiment)."""
    fmu = request.getfixturevalue("fmu") if case == "default" else request.getfixturevalue("baked_fmus")[case]
    out, log = tmp_path / "out.csv", tmp_path / "log.txt"
    cmd = [str(checker("fmuCheck.linux64")), "-h", repr(H), "-s", repr(STOP), "-o", str(out), "-e", str(log),
           "-l", "3"]
    if with_input:
        cmd += ["-i", str(write_input(tmp_path / "in.csv"))]
    p = subprocess.run([*cmd, str(fmu)], capture_output=True, text=True, timeout=600)
    report = p.stdout + p.stderr + log.read_text()
    assert p.returncode == 0, report
    for line in ("0 warning(s) and error(s)", "0 Warning(s)", "0 Error(s)"):
        assert line in report, report
    assert_same_values_as_fmpy(out, fmpy_run(fmu, {}, with_input), " ".join(cmd[-2:]))


FMUSIM_CASES = {
    "default": ({}, False),
    "EHST": ({"layout": 1}, False),
    "strategy 2": ({"strategy": 2}, False),
    "start value F_ext": ({"F_ext": 1500.0}, False),
    "input file F_ext": ({}, True),
    "nonlinear": ({"hydraulics": 2}, False),
    "nonlinear EHST": ({"hydraulics": 2, "layout": 1}, False),
    "nonlinear strategy 2 input file F_ext": ({"hydraulics": 2, "strategy": 2}, True),
    "nonlinear through hydraulics.code": ({"hydraulics.code": 2}, False),
}


@pytest.mark.parametrize("case", FMUSIM_CASES)
def test_fmusim_simulates_without_warnings_like_fmpy(fmu, tmp_path, case):
    """Reference-FMUs' fmusim stops at the first fmi2Warning, so a complete run is a run without
    one; `--start-value` sets parameters and inputs in Instantiated."""
    start_values, with_input = FMUSIM_CASES[case]
    out, log = tmp_path / "out.csv", tmp_path / "log.txt"
    cmd = [str(checker("fmusim")), "--interface-type", "cs", "--stop-time", repr(STOP), "--output-interval", repr(H),
           "--output-file", str(out), "--log-file", str(log)]
    for name, value in start_values.items():
        cmd += ["--start-value", name, str(value)]
    if with_input:
        cmd += ["--input-file", str(write_input(tmp_path / "in.csv"))]
    p = subprocess.run([*cmd, str(fmu)], capture_output=True, text=True, timeout=600)
    report = p.stdout + p.stderr + log.read_text()
    assert p.returncode == 0, report
    assert not re.search(r"warning|error|discard|fatal", report, re.IGNORECASE), report
    assert_same_values_as_fmpy(out, fmpy_run(fmu, start_values, with_input), f"fmusim {case}")


@pytest.mark.parametrize("start", [{}, {"hydraulics": 2}, {"hydraulics": 2, "layout": 1}],
                         ids=["default", "nonlinear", "nonlinear EHST"])
def test_fmutool_container_runs_the_fmu_like_fmpy(fmu, tmp_path, start):
    """fmutool's FMU Manipulation Toolbox wraps DLST.fmu in a container FMU (`fmucontainer`): its
    own binary loads ours, sets the START values (an Enumeration as an Integer) and steps it. Run by
    fmpy, the container's outputs equal the FMU's own run with the same start values."""
    shutil.copyfile(fmu, tmp_path / "DLST.fmu")
    rows = ["rule;from_fmu;from_port;to_fmu;to_port", "FMU;DLST.fmu;;;"]
    rows += [f"START;DLST.fmu;{name};{value};" for name, value in start.items()]
    (tmp_path / "wrapped.csv").write_text("\n".join(rows) + "\n")
    tool = Path(fmutool()).with_name("fmucontainer")
    p = subprocess.run([str(tool), "-container", f"wrapped.csv:{H!r}", "-fmu-directory", str(tmp_path)],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    container = tmp_path / "wrapped.fmu"
    assert p.returncode == 0 and container.is_file(), p.stdout + p.stderr
    assert not re.search(r"^(WARNING|ERROR)", p.stdout + p.stderr, re.MULTILINE), p.stdout + p.stderr
    names = [v.name for v in fmpy.read_model_description(str(container)).modelVariables if v.causality == "output"]
    assert "table.a" in names and "lower.Pa" in names, names
    got = fmpy.simulate_fmu(str(container), stop_time=STOP, step_size=H, output_interval=H, output=names)
    want = fmpy_run(fmu, start, False)
    np.testing.assert_allclose(got["time"], want["time"], rtol=0, atol=1e-9)
    for name in names:
        scale = max(np.max(np.abs(want[name])), 1e-300)
        np.testing.assert_allclose(got[name], want[name], rtol=1e-9, atol=1e-9 * scale, err_msg=name)
    if start:  # the start values were applied: the default run differs
        default = fmpy_run(fmu, {}, False)
        assert np.abs(want["table.a"] - default["table.a"]).max() > 1e-3 * np.abs(default["table.a"]).max()
