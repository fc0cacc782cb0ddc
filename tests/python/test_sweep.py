"""scripts/sweep.py on a real Dask LocalCluster (2 worker processes), and `dlst metrics` on fmpy runs.

- `dlst metrics` on an fmpy result (saved with numpy.save and as fmpy's CSV) gives the row of
  `dlst run --metrics-csv` for the same case;
- a sweep gives one row per run, the same bytes with 1 or 2 workers and in any order;
- failing runs are rows (unstable, infeasible, unreadable record), never the end of the sweep;
- --resume skips the runs in the output or its journal and ends with the same bytes;
- a worker killed mid-sweep loses no run and duplicates none;
- a spec with an unknown parameter, a bad value or a missing record is refused before anything
  runs, with its line and the close matches.
"""

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import fmpy
import numpy as np
import pyarrow.parquet as pq
import pytest
from fmpy.util import write_csv

from conftest import REPO

sys.path.insert(0, str(REPO / "scripts"))
import sweep  # noqa: E402
import sweep_plugin  # noqa: E402

# The FMU keeps the reference's high part in single precision (12 bytes per sample), the CLI in
# double: the same case differs by ~2e-8 of a metric through the FMU (measured: ≤ 2.1e-8).
FMU_VS_CLI = 1e-7


@pytest.fixture(scope="session")
def dlst_cli(cli) -> Path:
    return cli


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 worker processes (one thread each): (address, client)."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40) as c, Client(c) as client:
        yield c.scheduler_address, client


def metrics_row(text: str) -> dict:
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == 1, text
    return rows[0]


def assert_same_metrics(got: dict, want: dict, rel: float, skip=("record",)) -> None:
    for name, w in want.items():
        if name in skip:
            continue
        g = got[name]
        try:
            wf, gf = float(w), float(g)
        except ValueError:
            assert g == w, name
            continue
        assert abs(gf - wf) <= rel * abs(wf), f"{name}: {gf} vs {wf}"


def run_cli(dlst_cli, *args, stdin=None) -> subprocess.CompletedProcess:
    p = subprocess.run([str(dlst_cli), *args], input=stdin, capture_output=True, timeout=300)
    assert p.returncode == 0, p.stderr.decode()
    return p


# --------------------------------------------------------------------------- dlst metrics on fmpy runs

CASES = {"builtin-ehst": ({"layout": 1}, ["--layout", "ehst"]),
         "taft-s1": ({"layout": 2, "strategy": 1}, ["--layout", "dlst", "--strategy", "1"])}


@pytest.mark.parametrize("case", CASES)
def test_metrics_of_an_fmpy_run_are_those_of_dlst_run(fmu, md, dlst_cli, tmp_path, request, case):
    start, flags = CASES[case]
    record_args = []
    if case.startswith("taft"):
        taft = str(request.getfixturevalue("taft"))
        start = {**start, "signal.file": taft}
        record_args = ["--record", taft]
    run_cli(dlst_cli, "run", *record_args, *flags, "--out", str(tmp_path / "run.csv"), "--metrics-csv",
            str(tmp_path / "row.csv"))
    want = metrics_row((tmp_path / "row.csv").read_text())

    # The run in fmpy, sampled on the reference grid: signal.sample_step, N = duration / step.
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    probe = fmpy.simulate_fmu(str(fmu), start_values=start, stop_time=1e-3, output_interval=1e-3,
                              output=["signal.sample_step", "signal.duration"])
    dt, duration = float(probe["signal.sample_step"][0]), float(probe["signal.duration"][0])
    n = int(round(duration / dt))
    result = fmpy.simulate_fmu(str(fmu), start_values=start, stop_time=duration, output_interval=dt,
                               output=outputs)[:n]
    np.save(tmp_path / "fmpy.npy", result)
    write_csv(tmp_path / "fmpy.csv", result)  # fmpy's own CSV: quoted names

    label = ["--label", want["record"]]
    from_npy = run_cli(dlst_cli, "metrics", "--input", str(tmp_path / "fmpy.npy"), *flags, *label).stdout.decode()
    from_csv = run_cli(dlst_cli, "metrics", "--input", str(tmp_path / "fmpy.csv"), *flags, *label).stdout.decode()
    assert from_npy == from_csv, "the .npy and CSV of one result give the same row"
    got = metrics_row(from_npy)
    assert got["status"] == "ok" and int(got["samples"]) == n
    assert_same_metrics(got, want, FMU_VS_CLI)


# --------------------------------------------------------------------------- sweeps

def burst_record(path: Path, seconds: float, f_high: float) -> None:
    """A two-column record (time s, acceleration m/s²): a decaying 2 Hz + f_high burst at 0.01 s."""
    t = np.arange(int(seconds / 0.01)) * 0.01
    a = np.exp(-(t - seconds / 2) ** 2) * (np.sin(2 * np.pi * 2 * t) + 0.3 * np.sin(2 * np.pi * f_high * t))
    path.write_text("time,acc\n" + "".join(f"{x!r},{y!r}\n" for x, y in zip(t.tolist(), a.tolist())))


SPEC = """\
stop_time = 0.5

[records]
seeds = [0, 1, 2]
files = ["rec/*.csv"]

[grid]
"signal.pga" = [2.0, 6.0]

[variants.ehst]
layout = "EHST"

[variants.s1]
layout = 2
"""


@pytest.fixture(scope="module")
def spec(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("spec")
    (d / "rec").mkdir()
    burst_record(d / "rec" / "burst-a.csv", 3.0, 12.0)
    burst_record(d / "rec" / "burst-b.csv", 4.0, 25.0)
    p = d / "sweep.toml"
    p.write_text(SPEC)
    return p


def run_sweep(fmu, dlst_cli, spec_path: Path, out: Path, *args, check=True) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(REPO / "scripts" / "sweep.py"), str(spec_path), "--out", str(out), "--fmu", str(fmu),
           "--dlst", str(dlst_cli), "--no-progress", *args]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if check:
        assert p.returncode == 0, p.stderr[-4000:]
    return p


def rows(out: Path) -> list:
    return pq.read_table(out).to_pylist()


@pytest.fixture(scope="module")
def reference(fmu, dlst_cli, spec, cluster, tmp_path_factory) -> Path:
    """The spec swept on the 2-worker cluster."""
    out = tmp_path_factory.mktemp("ref") / "ref.parquet"
    run_sweep(fmu, dlst_cli, spec, out, "--scheduler", cluster[0])
    return out


def test_one_row_per_run_with_parameters_and_metrics(reference):
    r = rows(reference)
    assert len(r) == 5 * 2 * 2
    assert len({x["run"] for x in r}) == len(r)
    assert {x["record"] for x in r} == {"builtin:0", "builtin:1", "builtin:2", "burst-a.csv", "burst-b.csv"}
    assert all(x["status"] == "ok" and x["message"] == "" for x in r), [x["message"] for x in r]
    # The spec's order: records, then the grid, then the variants.
    assert [(x["record"], x["signal.pga"], x["sweep_variant"]) for x in r[:4]] == [
        ("builtin:0", 2.0, "ehst"), ("builtin:0", 2.0, "s1"), ("builtin:0", 6.0, "ehst"), ("builtin:0", 6.0, "s1")]
    for x in r:
        assert x["layout"] == (1 if x["sweep_variant"] == "ehst" else 2)
        assert x["variant"] == ("ehst" if x["layout"] == 1 else "s1")  # the metrics CSV's own column
        assert x["pga"] == x["signal.pga"]
        assert x["samples"] == 0.5 / x["dt"] + 1, "stop_time = 0.5 s: the samples up to t = 0.5 s"
        assert (x["E_lower"] is None) == (x["layout"] == 1)
        assert 0 < x["E_table"] < 1 and x["lower_stroke_cap"] == 0.25
    # A record × variant at 3 times the PGA: the linear model's demands scale by 3 (to the FMU's
    # single-precision record), its relative errors stay.
    by = {(x["record"], x["sweep_variant"], x["signal.pga"]): x for x in r}
    for rec in ("builtin:1", "burst-b.csv"):
        lo, hi = by[(rec, "s1", 2.0)], by[(rec, "s1", 6.0)]
        assert hi["lower_stroke"] == pytest.approx(3 * lo["lower_stroke"], rel=FMU_VS_CLI)
        assert hi["E_table"] == pytest.approx(lo["E_table"], rel=FMU_VS_CLI)
    # Different seeds are different records.
    assert by[("builtin:0", "s1", 2.0)]["E_table"] != by[("builtin:1", "s1", 2.0)]["E_table"]


def test_same_bytes_with_one_worker_and_in_any_order(fmu, dlst_cli, spec, cluster, reference, tmp_path):
    one = tmp_path / "one.parquet"
    run_sweep(fmu, dlst_cli, spec, one, "--workers", "1")
    shuffled = tmp_path / "shuffled.parquet"
    run_sweep(fmu, dlst_cli, spec, shuffled, "--scheduler", cluster[0], "--shuffle", "3")
    for out in (one, shuffled):
        assert out.read_bytes() == reference.read_bytes(), out.name
        assert out.with_suffix(".csv").read_bytes() == reference.with_suffix(".csv").read_bytes(), out.name


def test_resume_skips_done_runs_and_ends_with_the_same_bytes(fmu, dlst_cli, spec, cluster, reference, tmp_path):
    out = tmp_path / "resumed.parquet"
    done = rows(reference)[:7]
    # A sweep stopped after 7 rows, the last line cut off while it was written.
    journal = sweep.journal_path(out)
    journal.write_text("".join(json.dumps(r) + "\n" for r in done) + json.dumps(rows(reference)[7])[:40])
    p = run_sweep(fmu, dlst_cli, spec, out, "--scheduler", cluster[0], "--resume")
    assert "20 runs, 7 already done, 13 to run" in p.stderr, p.stderr
    assert out.read_bytes() == reference.read_bytes()
    assert not journal.exists()
    p = run_sweep(fmu, dlst_cli, spec, out, "--scheduler", cluster[0], "--resume")
    assert "20 already done, 0 to run" in p.stderr, p.stderr
    assert out.read_bytes() == reference.read_bytes()

    other = spec.with_name("other.toml")
    other.write_text(SPEC.replace("[2.0, 6.0]", "[2.0]"))
    p = run_sweep(fmu, dlst_cli, other, out, "--scheduler", cluster[0], "--resume", check=False)
    assert p.returncode == 2 and "not in" in p.stderr, p.stderr


def test_failing_runs_are_rows(fmu, md, dlst_cli, cluster, tmp_path):
    (tmp_path / "bad.AT2").write_text("this is no PEER record\n")
    spec = tmp_path / "failing.toml"
    spec.write_text("""\
[records]
seeds = [0]
files = ["bad.AT2"]

[variants.s1]
layout = "DLST"
[variants.ehst]
layout = "EHST"
[variants.unstable]
strategy = 2
m2 = 40000.0
[variants.infeasible]
"tvc.omega_a" = 2000.0
""")
    out = tmp_path / "failing.parquet"
    run_sweep(fmu, dlst_cli, spec, out, "--scheduler", cluster[0])
    by = {(x["record"], x["sweep_variant"]): x for x in rows(out)}
    assert len(by) == 8
    assert by[("builtin:0", "unstable")]["status"] == "unstable"
    assert by[("builtin:0", "unstable")]["max_real_part"] >= 0
    assert by[("builtin:0", "infeasible")]["status"] == "infeasible"
    assert "infeasible" in by[("builtin:0", "infeasible")]["message"]
    for v in ("s1", "ehst", "unstable", "infeasible"):
        bad = by[("bad.AT2", v)]
        if v in ("s1", "ehst"):
            assert bad["status"] == "error" and "signal.file" in bad["message"], bad["message"]
            assert bad["E_table"] is None
    # Whole-record runs (no stop_time) give the numbers of `dlst run` of the same case.
    for v, flags in (("s1", ["--layout", "dlst"]), ("ehst", ["--layout", "ehst"])):
        run_cli(dlst_cli, "run", *flags, "--out", str(tmp_path / "r.csv"), "--metrics-csv", str(tmp_path / "r.row.csv"))
        want = metrics_row((tmp_path / "r.row.csv").read_text())
        got = {k: ("" if x is None else str(x).lower() if isinstance(x, bool) else str(x))
               for k, x in by[("builtin:0", v)].items()}
        assert_same_metrics(got, want, FMU_VS_CLI)


def test_batches_hold_each_run_once_and_one_record_each():
    records = [sweep.Record("a", Path("a.AT2")), sweep.Record("b", Path("b.AT2")), sweep.Record("builtin:0", None, 0)]
    todo = [sweep.Run(f"{r.label}-{i}", r, "base", ()) for i in range(45) for r in records]
    for workers in (1, 2, 7):
        got = sweep.batches(todo, workers)
        assert sorted(r.key for b in got for r in b) == sorted(r.key for r in todo), "every run once"
        assert all(len({r.record for r in b}) == 1 for b in got), "one record per batch"
        assert max(len(b) for b in got) <= sweep.MAX_BATCH
        assert len(got) >= min(len(todo), sweep.BATCHES_PER_WORKER * workers), "work for every worker"
        left = len(todo)
        for b in got:  # so that the workers finish together
            assert len(b) <= max(1, -(-left // (2 * workers))), "a batch holds ≤ 1/(2·workers) of the runs left"
            left -= len(b)
        assert all(len(b) == 1 for b in got[-workers:]), "each worker's last batch is one run"
    one = [sweep.Run(f"builtin:0-{i}", records[2], "base", ()) for i in range(400)]
    assert [len(b) for b in sweep.batches(one, 1)] == [16] * 24 + [8, 4, 2, 1, 1]
    assert [len(b) for b in sweep.batches(one, 2)] == [16] * 22 + [12, 9, 7, 5, 4, 3, 2, 2, 1, 1, 1, 1]


def test_a_run_whose_task_raises_is_a_row(fmu, cluster, tmp_path):
    spec = tmp_path / "raises.toml"
    spec.write_text("stop_time = 0.1\n[records]\nseeds = [0, 1]\n")
    out = tmp_path / "raises.parquet"
    # /bin/false as the dlst binary: `dlst metrics` gives no row, the worker's task raises.
    run_sweep(fmu, "/bin/false", spec, out, "--scheduler", cluster[0])
    r = rows(out)
    assert [x["record"] for x in r] == ["builtin:0", "builtin:1"]
    assert all(x["status"] == "error" and "dlst metrics failed" in x["message"] for x in r), r


def test_the_worker_plugin_unpickles_and_installs_with_nothing_on_the_worker(fmu, dlst_cli, tmp_path):
    """Dask adds a joining or restarted worker's plugins concurrently and writes an upload of 10 kB
    or more in a thread, so the plugin that installs a sweep must unpickle in a process that has
    none of the sweep's modules (its class was in an uploaded module: a restarted worker could
    unpickle it from the half-written file and failed to start). Registered again by a sweep of
    other sources, it runs the changed module and the ones after it; with another FMU, the
    thread's instance is made again (it stepped the old FMU)."""
    from distributed.protocol.pickle import dumps

    pickled = tmp_path / "plugin.pickle"
    pickled.write_bytes(dumps(sweep_plugin.SweepFiles(fmu.read_bytes(), dlst_cli.read_bytes())))
    worker_dir = tmp_path / "worker"
    worker_dir.mkdir()
    code = """
import pickle, sys, types
plugin = pickle.loads(open(sys.argv[1], "rb").read())
assert not {"sweep_worker", "fmpy_callbacks", "sweep_plugin"} & set(sys.modules)
worker = types.SimpleNamespace(local_directory=sys.argv[2])
plugin.setup(worker=worker)
import sweep_worker
print(sweep_worker.__file__, sweep_worker.files().dlst, len(sweep_worker.files().outputs))
first, inst = sweep_worker, sweep_worker._instance()
plugin.setup(worker=worker)
assert sys.modules["sweep_worker"] is first, "the same sources are not run again"
assert sweep_worker._instance() is inst, "nor is the instance made again"
plugin.dlst += b"\\0"
plugin.setup(worker=worker)
assert sweep_worker._instance() is not inst, "another FMU or binary: a new instance"
plugin.sources["fmpy_callbacks"] += b"\\nCHANGED = 1\\n"
plugin.setup(worker=worker)
assert sys.modules["fmpy_callbacks"].CHANGED == 1, "a changed module is run again"
assert sys.modules["sweep_worker"] is not first, "and so is every module after it"
print("ok")
"""
    # -I: neither scripts/ nor the current directory nor PYTHONPATH is on the path.
    done = subprocess.run([sys.executable, "-I", "-c", code, str(pickled), str(worker_dir)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    module, binary, outputs, ok = done.stdout.split()
    assert Path(module) == worker_dir / "sweep_worker.py" and ok == "ok"
    assert Path(binary).read_bytes() == dlst_cli.read_bytes()
    assert int(outputs) == len([v for v in fmpy.read_model_description(str(fmu)).modelVariables
                                if v.causality == "output" and v.type == "Real"])


@pytest.mark.slow
def test_a_cluster_of_its_own_processes_without_the_repository_runs_a_sweep(fmu, dlst_cli, tmp_path):
    """README's recipe for several machines: `dask scheduler` and `dask worker` started where the
    repository is not (python -I, another directory). The scheduler unpickles every task, so a
    task may not name a module of scripts/ (it named sweep_worker.run_batch: every task failed)."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    address_file = elsewhere / "scheduler.json"
    start = [sys.executable, "-I", "-m"]
    procs = [subprocess.Popen(start + ["distributed.cli.dask_scheduler", "--scheduler-file", str(address_file),
                                       "--port", "0", "--no-dashboard"], cwd=elsewhere,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 120
        while not address_file.is_file():
            assert time.monotonic() < deadline and procs[0].poll() is None, "the scheduler did not start"
            time.sleep(0.1)
        time.sleep(0.2)  # the file is written whole, but give it a moment
        address = json.loads(address_file.read_text())["address"]
        procs.append(subprocess.Popen(start + ["distributed.cli.dask_worker", address, "--nthreads", "1",
                                               "--nworkers", "2", "--no-dashboard"], cwd=elsewhere,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        spec = tmp_path / "remote.toml"
        spec.write_text('stop_time = 1.0\n[records]\nseeds = { first = 0, count = 6 }\n')
        out = tmp_path / "remote.parquet"
        from distributed import Client

        with Client(address, timeout=120) as c:
            c.wait_for_workers(2, timeout=120)
        run_sweep(fmu, dlst_cli, spec, out, "--scheduler", address)
        r = rows(out)
        assert len(r) == 6 and all(x["status"] == "ok" for x in r), [x["message"] for x in r]
    finally:
        for p in reversed(procs):
            p.terminate()
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.mark.slow
def test_a_killed_worker_loses_no_run(fmu, dlst_cli, cluster, tmp_path):
    address, client = cluster
    spec = tmp_path / "kill.toml"
    spec.write_text('stop_time = 2.0\n[records]\nseeds = { first = 0, count = 80 }\n')
    out = tmp_path / "kill.parquet"
    cmd = [sys.executable, str(REPO / "scripts" / "sweep.py"), str(spec), "--out", str(out), "--fmu", str(fmu),
           "--dlst", str(dlst_cli), "--no-progress", "--scheduler", address]
    journal = sweep.journal_path(out)
    with subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True) as p:
        deadline = time.monotonic() + 300
        while not (journal.is_file() and journal.read_text().count("\n") >= 5):
            assert p.poll() is None and time.monotonic() < deadline, "the sweep ended before the kill"
            time.sleep(0.05)
        busy = [w for w, keys in client.processing().items() if any(k.startswith("dlst-run-") for k in keys)]
        assert busy, "no worker is running a run"
        pids = client.run(os.getpid)
        victim = pids[busy[0]]
        os.kill(victim, signal.SIGKILL)
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    assert "sweep: 80 runs in" in err, f"the client received one result per run: {err}"
    r = rows(out)
    assert len(r) == 80 and len({x["run"] for x in r}) == 80, "every run once"
    assert all(x["status"] == "ok" for x in r), [x["message"] for x in r if x["status"] != "ok"]
    client.wait_for_workers(2, timeout=600)  # a restart under load takes a while
    assert victim not in client.run(os.getpid).values(), "the nanny replaced the killed worker"
    # The same rows as a sweep that lost nothing.
    again = tmp_path / "again.parquet"
    run_sweep(fmu, dlst_cli, spec, again, "--scheduler", address)
    assert again.read_bytes() == out.read_bytes()


# --------------------------------------------------------------------------- refused specs

BAD = [
    ('[records]\nseeds = [0]\n[grid]\n"signal.pgaa" = [1.0]\n', 4, ["unknown parameter 'signal.pgaa'", "signal.pga"]),
    ('[records]\nseeds = [0]\n\n[variants.a]\nKq = 0.01\n', 5, ["unknown parameter 'Kq'", "lower.Kq", "upper.Kq"]),
    ('[records]\nseeds = [0]\n[grid]\nsignal.pga = ["high"]\n', 4, ["'high' is not a number"]),
    ('[records]\nseeds = [0]\n[variants.x]\nlayout = "XYZ"\n', 4, ["'XYZ' is not one of 1 (ehst), 2 (dlst)"]),
    ('[records]\nseeds = [0]\n[grid]\nm1 = [10000.0, -1.0]\n', 4, ["the FMU refuses", "m1 = -1"]),
    ('[records]\nseeds = [0]\n[grid]\n"table.a" = [1.0]\n', 4, ["table.a is an output"]),
    ('[records]\nseeds = [0]\n[grid]\n"signal.file" = ["x.AT2"]\n', 4, ["signal.file cannot be swept"]),
    ('[records]\nnamed = ["tafft"]\n', 2, ["unknown record 'tafft'", "did you mean taft"]),
    ('[records]\n\nfiles = ["nothere.AT2"]\n', 3, ["nothere.AT2: not found"]),
    ('[records]\nfiles = ["*.none"]\n', 2, ["no file matches"]),
    ('[records]\nseeds = [0]\n[grdi]\n', 3, ["unknown key 'grdi'", "did you mean grid"]),
    ('[records]\nseeds = [0]\n[list]\nm1 = [1e4, 2e4]\nm2 = [1e4]\n', 3, ["different lengths"]),
    ('[records]\nseeds = [0]\n[grid]\nm2 = [1e4]\n[variants.v]\nm2 = 2e4\n', 6, ["set by variant v and swept"]),
    ('[records\n', 1, ["not valid TOML"]),
]


@pytest.mark.parametrize("text, line, needles", BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_specs_are_refused_with_line_and_close_matches(fmu, tmp_path, capsys, text, line, needles):
    spec = tmp_path / "bad.toml"
    spec.write_text(text)
    out = tmp_path / "never.parquet"
    assert sweep.main([str(spec), "--out", str(out), "--fmu", str(fmu), "--dlst", "/nonexistent"]) == 2
    err = capsys.readouterr().err
    assert f"bad.toml:{line}:" in err, err
    for n in needles:
        assert n.lower() in err.lower(), f"{n!r} not in {err}"
    assert not out.exists() and not sweep.journal_path(out).exists()


def test_the_example_spec_is_valid(fmu, motions_dir, capsys):
    assert sweep.main([str(REPO / "examples" / "sweep.toml"), "--out", "x.parquet", "--fmu", str(fmu),
                       "--motions", str(motions_dir), "--check"]) == 0
    assert "runs =" in capsys.readouterr().out


# --------------------------------------------------------------------------- the capacity map

def demand_row(variant, layout, pga, c, status="ok", **over):
    """A result row well within capacity, with `over` replacing demands."""
    row = {"sweep_variant": variant, "layout": layout, "pga": pga, "compression": c, "status": status,
           "E_table": 0.01 * pga, "NRMSE_table": 0.1}
    for side in ("lower", "upper"):
        on = side == "lower" or layout == 2
        for what, cap in (("stroke", 0.25), ("force", 4e5), ("flow", 0.018)):
            row[f"{side}_{what}"] = 0.1 * cap if on else None
            row[f"{side}_{what}_cap"] = cap if on else None
        row[f"{side}_spool"] = 0.1 if on else None
    row.update(over)
    return row


def test_capacity_cells_count_records_within_every_capacity():
    import capacity_map

    rows = [demand_row("ehst", 1, 2.0, 5.0), demand_row("ehst", 1, 2.0, 5.0, lower_stroke=0.3),
            demand_row("ehst", 1, 2.0, 5.0, status="unstable"),
            demand_row("dlst", 2, 2.0, 5.0, upper_spool=1.2), demand_row("dlst", 2, 2.0, 5.0, upper_flow=0.02),
            demand_row("dlst", 2, 2.0, 5.0, upper_flow=0.02), demand_row("dlst", 2, 2.0, 5.0)]
    cells = {c["variant"]: c for c in capacity_map.cells(rows)}
    assert (cells["ehst"]["within"], cells["ehst"]["records"]) == (1, 3)
    assert cells["ehst"]["E_table"] == pytest.approx(0.02)
    assert (cells["dlst"]["within"], cells["dlst"]["records"], cells["dlst"]["limit"]) == (1, 4, "upper flow")
    assert capacity_map.exceeded(rows[3]) == ["upper spool"]


def test_capacity_map_of_a_sweep(reference, tmp_path):
    import capacity_map

    prefix = tmp_path / "map"
    assert capacity_map.main([str(reference), "--out", str(prefix)]) == 0
    table = list(csv.DictReader(open(prefix.with_suffix(".csv"))))
    assert {(r["variant"], float(r["pga"])) for r in table} == {(v, p) for v in ("ehst", "s1") for p in (2.0, 6.0)}
    for r in table:  # 0.5 s of five records at c = 5: far from every capacity
        assert (r["records"], r["within"]) == ("5", "5")
    assert prefix.with_suffix(".png").stat().st_size > 10_000
    assert "**s1** (DLST)" in prefix.with_suffix(".md").read_text()
