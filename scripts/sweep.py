"""Sweeps of DLST.fmu on a Dask cluster: records × parameter grid × variants → one row per run.

    .venv/bin/python scripts/sweep.py SPEC.toml --out results.parquet [--workers N | --scheduler tcp://HOST:8786]
                                    [--resume] [--fmu DLST.fmu] [--dlst target/release/dlst] [--motions DIR]

SPEC is a TOML file (examples/sweep.toml documents every key): the records (files and globs, the
named records taft, loma-prieta, el-centro and kobe, realisations of the built-in synthetic record
by seed), a grid of FMU parameters (every combination, and/or lists taken together) and variants
(named sets of parameter overrides). Any parameter of the FMU can be swept by name; the names,
types and enumeration items come from the FMU's modelDescription.xml. A spec with an unknown
parameter, a bad value or a missing record is refused (exit code 2) before anything runs, with its
line and, for names, the close matches.

Each run is DLST.fmu stepped by fmpy on a Dask worker (see sweep_worker.py) and its metrics row
computed by `dlst metrics` (the Rust library's metrics, the same as `dlst run --metrics-csv`).
Without --scheduler the sweep starts a LocalCluster of --workers processes on this machine; with
it, it runs on an existing cluster (`dask scheduler` and `dask worker` commands, see the README).

Output: --out PATH as Parquet (pyarrow) and PATH with the suffix .csv beside it: one row per run
in the spec's order — the run key, record, variant, every swept parameter, status, message and
every column of the metrics CSV. The rows are the same, bit for bit, whatever the number of
workers or the order the runs are done in. A run that fails is a row with its error; results are
written by this process only, as they arrive, to PATH.journal.jsonl, so a sweep that is stopped
(or loses a worker) loses nothing: --resume skips every run already in PATH or in the journal.
"""

import argparse
import csv
import difflib
import glob
import hashlib
import json
import math
import os
import random
import re
import shutil
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sweep_plugin  # noqa: E402
import sweep_worker  # noqa: E402
from project import RECORDS, REPO, build_cli, motions_dir  # noqa: E402

TOP_KEYS = ("records", "grid", "list", "variants", "stop_time")
RECORD_KEYS = ("named", "files", "seeds", "motions")
# Given by [records], so not parameters of a sweep; a sweep runs whole records, never streams.
RESERVED = {
    "signal.file": "records are given in [records] (files, named)",
    "signal.seed": "realisations of the built-in record are given in [records] (seeds)",
    "signal.source": "a sweep runs records; a streamed reference (signal.source = input) has no record",
}
BASE_COLUMNS = ("run", "record", "sweep_variant")
I32 = (-2**31, 2**31 - 1)
MAX_BATCH = 16
BATCHES_PER_WORKER = 8


class SpecError(Exception):
    """A spec that cannot run; `line` is its line in the file (None if unknown)."""

    def __init__(self, message: str, line: Optional[int] = None):
        super().__init__(message)
        self.line = line


# --------------------------------------------------------------------------- where keys are

_KEY_PART = r'(?:[A-Za-z0-9_-]+|"[^"]*"|\'[^\']*\')'
_KEY = re.compile(rf"^\s*({_KEY_PART}(?:\s*\.\s*{_KEY_PART})*)\s*=")
_TABLE = re.compile(rf"^\s*\[\[?\s*({_KEY_PART}(?:\s*\.\s*{_KEY_PART})*)\s*\]\]?")


def _dotted(text: str) -> str:
    parts = re.findall(_KEY_PART, text)
    return ".".join(p[1:-1] if p[0] in "\"'" else p for p in parts)


class Lines:
    """Line numbers of a TOML file's keys (tomllib gives none): the full dotted name of every
    key/value line and table header, so `[grid]` + `"signal.pga" = …` and `[grid.signal]` +
    `pga = …` both are `grid.signal.pga`."""

    def __init__(self, text: str):
        self.at = {}
        table = ""
        for i, line in enumerate(text.splitlines(), start=1):
            if line.lstrip().startswith("#"):
                continue
            m = _TABLE.match(line)
            if m:
                table = _dotted(m.group(1))
                self.at.setdefault(table, i)
                continue
            m = _KEY.match(line)
            if m:
                self.at.setdefault(f"{table}.{_dotted(m.group(1))}" if table else _dotted(m.group(1)), i)

    def of(self, *path: str) -> Optional[int]:
        """The line of the key `path` (or of the nearest enclosing key or table that has one)."""
        for n in range(len(path), 0, -1):
            line = self.at.get(".".join(path[:n]))
            if line is not None:
                return line
        return None


def flatten(table: dict, prefix: str = "") -> dict:
    """Nested TOML tables as dotted names (`signal.pga = 1` is {signal: {pga: 1}} to tomllib)."""
    out = {}
    for k, v in table.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def close(name: str, names) -> list:
    """Close matches: same last segment (Kq → lower.Kq, upper.Kq), then difflib's."""
    names = list(names)
    last = name.lower().rsplit(".", 1)[-1]
    same = [n for n in names if n.lower().rsplit(".", 1)[-1] == last]
    near = difflib.get_close_matches(name, names, n=5, cutoff=0.6)
    return list(dict.fromkeys(same + near))[:6]


def did_you_mean(name: str, names) -> str:
    c = close(name, names)
    return f"; did you mean {', '.join(c)}?" if c else ""


# --------------------------------------------------------------------------- the FMU's parameters

@dataclass(frozen=True)
class Param:
    """A settable FMU parameter as modelDescription.xml declares it."""

    name: str
    type: str  # Real, Integer, Enumeration, Boolean, String
    start: object
    items: dict = field(default_factory=dict)  # enumeration: item name → value

    def parse(self, value):
        """The value as the FMU takes it, or ValueError with what is wrong."""
        if self.type == "Real":
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{value!r} is not a number ({self.name} is a Real parameter)")
            return float(value)
        if self.type == "Integer":
            if isinstance(value, bool) or not isinstance(value, int) or not I32[0] <= value <= I32[1]:
                raise ValueError(f"{value!r} is not a 32-bit integer ({self.name} is an Integer parameter)")
            return value
        if self.type == "Enumeration":
            choices = ", ".join(f"{v} ({n})" for n, v in sorted(self.items.items(), key=lambda x: x[1]))
            by_name = {n.lower(): v for n, v in self.items.items()}
            if isinstance(value, str) and value.lower() in by_name:
                return by_name[value.lower()]
            if isinstance(value, int) and not isinstance(value, bool) and value in self.items.values():
                return value
            raise ValueError(f"{value!r} is not one of {choices}")
        if self.type == "Boolean":
            if not isinstance(value, bool):
                raise ValueError(f"{value!r} is not a Boolean (true or false)")
            return value
        if not isinstance(value, str):
            raise ValueError(f"{value!r} is not a string ({self.name} is a String parameter)")
        return value


def parameters(md) -> tuple:
    """(settable parameters by name, every variable name → causality) of a model description."""
    types = {t.name: t for t in md.typeDefinitions}
    params, causality = {}, {}
    for v in md.modelVariables:
        causality[v.name] = v.causality
        if v.causality != "parameter" or v.variability not in ("fixed", "tunable"):
            continue
        items = {}
        if v.type == "Enumeration":
            items = {i.name: int(i.value) for i in types[v.declaredType.name].items}
        start = {"Real": float, "Integer": int, "Enumeration": int, "Boolean": lambda s: str(s).lower() == "true",
                 "String": str}[v.type](v.start) if v.start is not None else None
        params[v.name] = Param(v.name, v.type, start, items)
    return params, causality


# --------------------------------------------------------------------------- the spec

@dataclass(frozen=True)
class Record:
    label: str
    path: Optional[Path] = None  # None: the built-in record, realisation `seed`
    seed: Optional[int] = None


@dataclass(frozen=True)
class Run:
    key: str
    record: Record
    variant: str
    values: tuple  # (name, typed value) set in this run, grid/list first, then the variant


@dataclass
class Spec:
    path: Path
    records: list
    points: list  # each a list of (name, value)
    variants: dict  # name → list of (name, value)
    stop_time: Optional[float]
    columns: list  # parameter names of the output, in the spec's order
    params: dict  # name → Param
    sections: dict  # swept name → "grid" or "list"
    lines: Lines

    def runs(self) -> list:
        """Every run, in the output's order: records × points × variants."""
        out = []
        for r in self.records:
            for point in self.points:
                for vname, overrides in self.variants.items():
                    values = tuple(point) + tuple(overrides)
                    out.append(Run(run_key(r, vname, values, self.stop_time), r, vname, values))
        return out

    def swept(self) -> dict:
        """The Param of every parameter column."""
        return {n: self.params[n] for n in self.columns}

    def base_row(self, run: Run) -> dict:
        """The columns a run's row has before it runs: key, record, variant, every swept parameter
        (the FMU's default where this run does not set it)."""
        row = {"run": run.key, "record": run.record.label, "sweep_variant": run.variant}
        values = dict(run.values)
        for name in self.columns:
            row[name] = values.get(name, self.params[name].start)
        return row


def canonical(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def run_key(record: Record, variant: str, values: tuple, stop_time: Optional[float]) -> str:
    """A run's identity: record, variant, every parameter it sets (sorted), the stop time."""
    assignments = ";".join(f"{n}={canonical(v)}" for n, v in sorted(values))
    key = f"{record.label}|{variant}|{assignments}"
    return key if stop_time is None else f"{key}|stop_time={canonical(stop_time)}"


def _strings(value, what: str, line) -> list:
    value = [value] if isinstance(value, str) else value
    if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
        raise SpecError(f"{what} must be a list of strings", line)
    return value


def _named(value, folder: Path, line) -> list:
    """The paper's records by name, in the ground-motion folder."""
    out = []
    for name in _strings(value, "records.named", line):
        if name not in RECORDS:
            raise SpecError(f"unknown record {name!r}; the named records are {', '.join(RECORDS)}"
                            f"{did_you_mean(name, RECORDS)}", line)
        path = folder / RECORDS[name]
        if not path.is_file():
            raise SpecError(f"record {name}: {path} not found (the folder of the named records is set by "
                            "--motions, records.motions or $DLST_MOTIONS)", line)
        out.append(Record(name, path))
    return out


def _files(value, base: Path, line) -> list:
    """Record files and globs (sorted matches), relative to the spec's folder; named by file name."""
    out = []
    for pattern in _strings(value, "records.files", line):
        full = pattern if os.path.isabs(pattern) else str(base / pattern)
        magic = glob.has_magic(pattern)
        matches = sorted(glob.glob(full)) if magic else ([full] if os.path.isfile(full) else [])
        if not matches:
            raise SpecError(f"record file {pattern}: {'no file matches' if magic else 'not found'} ({full})", line)
        out.extend(Record(Path(p).name, Path(p).resolve()) for p in matches)
    return out


def _seeds(value, line) -> list:
    """Realisations of the built-in record: a list of seeds or { first = N, count = M }."""
    bad = SpecError("records.seeds must be a list of integers or { first = N, count = M }", line)
    if isinstance(value, dict):
        if set(value) != {"first", "count"} or not all(isinstance(value[k], int) for k in value) or value["count"] < 1:
            raise bad
        value = list(range(value["first"], value["first"] + value["count"]))
    if not isinstance(value, list) or not all(isinstance(s, int) and not isinstance(s, bool) for s in value):
        raise bad
    for s in value:
        if not I32[0] <= s <= I32[1]:
            raise SpecError(f"seed {s} is not a 32-bit integer (signal.seed)", line)
    return [Record(f"builtin:{s}", None, s) for s in value]


def _records(table, lines: Lines, base: Path, motions: Optional[str]) -> list:
    """The records of [records], in the order of its keys."""
    if not isinstance(table, dict):
        raise SpecError("[records] must be a table with named, files and/or seeds", lines.of("records"))
    for k in table:
        if k not in RECORD_KEYS:
            raise SpecError(f"unknown key records.{k}{did_you_mean(k, RECORD_KEYS)}", lines.of("records", k))
    folder = motions_dir(motions or (str(base / table["motions"]) if "motions" in table else None))
    out = []
    for key, value in table.items():
        line = lines.of("records", key)
        if key == "named":
            out += _named(value, folder, line)
        elif key == "files":
            out += _files(value, base, line)
        elif key == "seeds":
            out += _seeds(value, line)
    labels = [r.label for r in out]
    twice = sorted({label for label in labels if labels.count(label) > 1})
    if twice:
        raise SpecError(f"records named twice: {', '.join(twice)} (file records are named by their file name)",
                        lines.of("records"))
    if not out:
        raise SpecError("the spec names no record ([records] named, files or seeds)", lines.of("records"))
    return out


def _param(name: str, params: dict, causality: dict, line: Optional[int]) -> "Param":
    if name in RESERVED:
        raise SpecError(f"{name} cannot be swept: {RESERVED[name]}", line)
    if name in params:
        return params[name]
    if name in causality:
        kind = {"output": "an output", "input": "an input", "calculatedParameter":
                "a calculated parameter (computed from the others)"}.get(causality[name], causality[name])
        raise SpecError(f"{name} is {kind} of the FMU, not a parameter a run can set", line)
    raise SpecError(f"unknown parameter {name!r}{did_you_mean(name, params)}", line)


def _values(section: str, table, lines: Lines, params, causality, lists: bool) -> dict:
    if not isinstance(table, dict):
        raise SpecError(f"[{section}] must be a table of parameter = values", lines.of(section))
    out = {}
    for name, raw in flatten(table).items():
        line = lines.of(section, name)
        p = _param(name, params, causality, line)
        values = raw if isinstance(raw, list) else ([raw] if not lists else None)
        if values is None:
            raise SpecError(f"{section}.{name}: a [list] parameter takes a list of values", line)
        if not values:
            raise SpecError(f"{section}.{name}: the list of values is empty", line)
        try:
            out[name] = [p.parse(v) for v in values]
        except ValueError as e:
            raise SpecError(f"{name}: {e}", line) from None
    return out


def _points(grid: dict, listed: dict, lines: Lines) -> list:
    """list points (the i-th values together) × every combination of the grid."""
    lengths = {len(v) for v in listed.values()}
    if len(lengths) > 1:
        sizes = ", ".join(f"{k}: {len(v)}" for k, v in listed.items())
        raise SpecError(f"the [list] parameters have different lengths ({sizes})", lines.of("list"))
    n = lengths.pop() if lengths else 1
    points = [[(k, v[i]) for k, v in listed.items()] for i in range(n)]
    for name, values in grid.items():
        points = [p + [(name, v)] for p in points for v in values]
    return points


def load(path: Path, md, motions: Optional[str] = None) -> Spec:
    """Reads and checks the spec against the model description `md` (SpecError if it cannot run)."""
    text = path.read_text()
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        raise SpecError(f"not valid TOML: {e}", int(m.group(1)) if m else None) from None
    lines = Lines(text)
    for k in doc:
        if k not in TOP_KEYS:
            raise SpecError(f"unknown key {k!r}{did_you_mean(k, TOP_KEYS)} (the keys are {', '.join(TOP_KEYS)})",
                            lines.of(k))
    params, causality = parameters(md)
    records = _records(doc.get("records"), lines, path.parent, motions)
    grid = _values("grid", doc.get("grid", {}), lines, params, causality, lists=False)
    listed = _values("list", doc.get("list", {}), lines, params, causality, lists=True)
    for name in set(grid) & set(listed):
        raise SpecError(f"{name} is in both [grid] and [list]", lines.of("list", name))
    variants = {}
    vtable = doc.get("variants", {})
    if not isinstance(vtable, dict) or not all(isinstance(v, dict) for v in vtable.values()):
        raise SpecError("variants are tables: [variants.NAME] with parameter = value", lines.of("variants"))
    for vname, table in vtable.items():
        values = _values(f"variants.{vname}", table, lines, params, causality, lists=False)
        for name, v in values.items():
            line = lines.of(f"variants.{vname}", name)
            if len(v) != 1:
                raise SpecError(f"variant {vname}: {name} takes one value (sweep it in [grid])", line)
            if name in grid or name in listed:
                raise SpecError(f"{name} is set by variant {vname} and swept in [grid]/[list]; set it in one place",
                                line)
        variants[vname] = [(name, v[0]) for name, v in values.items()]
    if not variants:
        variants = {"base": []}
    stop = doc.get("stop_time")
    if stop is not None and (isinstance(stop, bool) or not isinstance(stop, (int, float)) or not stop > 0):
        raise SpecError(f"stop_time = {stop!r} must be a positive number of seconds (table time)",
                        lines.of("stop_time"))
    columns = list(dict.fromkeys(list(listed) + list(grid) + [n for v in variants.values() for n, _ in v]))
    sections = {**{n: "grid" for n in grid}, **{n: "list" for n in listed}}
    return Spec(path, records, _points(grid, listed, lines), variants, None if stop is None else float(stop),
                columns, params, sections, lines)


def check_values(spec: Spec, inst) -> None:
    """The FMU's own checks of each parameter set (physical values, ranges) on a client instance."""
    seen = set()
    for point in spec.points:
        for vname, overrides in spec.variants.items():
            values = tuple(point) + tuple(overrides)
            if values in seen:
                continue
            seen.add(values)
            refused = sweep_worker.refusal(inst, list(values))
            if refused:
                name, message = refused
                section = f"variants.{vname}" if name in dict(overrides) else spec.sections[name]
                where = f" (variant {vname})" if overrides else ""
                raise SpecError(f"the FMU refuses {message}{where}", spec.lines.of(section, name))


# --------------------------------------------------------------------------- output

def column_types(rows: list, spec_params: dict) -> dict:
    """Arrow type of every column: the sweep's text columns, parameters by their FMU type, the
    metrics columns as numbers, Booleans or text, whatever they hold."""
    import pyarrow as pa

    names = list(dict.fromkeys(n for r in rows for n in r))
    types = {}
    by_fmu = {"Real": pa.float64(), "Integer": pa.int64(), "Enumeration": pa.int64(), "Boolean": pa.bool_(),
              "String": pa.string()}
    for n in names:
        if n in BASE_COLUMNS or n in ("status", "message"):
            types[n] = pa.string()
        elif n in spec_params:
            types[n] = by_fmu[spec_params[n].type]
        else:
            values = [r.get(n) for r in rows if r.get(n) is not None]
            if values and all(isinstance(v, bool) for v in values):
                types[n] = pa.bool_()
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                types[n] = pa.float64()
            else:
                types[n] = pa.string()
    return types


def text(value) -> str:
    """A value as CSV text: empty for missing, true/false, shortest round-trip numbers."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def write(rows: list, out: Path, spec_params: dict) -> None:
    """Parquet at `out`, CSV beside it, each written whole then renamed into place."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = column_types(rows, spec_params)
    names = list(types)

    def cell(v, t):
        if v is None:
            return None
        if t == pa.string():
            return text(v) if not isinstance(v, str) else v
        if t == pa.float64():
            return float(v)
        return v

    table = pa.table({n: pa.array([cell(r.get(n), types[n]) for r in rows], type=types[n]) for n in names})
    tmp = out.with_name(out.name + ".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, out)
    csv_path = out.with_suffix(".csv")
    tmp = csv_path.with_name(csv_path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for r in rows:
            w.writerow([text(cell(r.get(n), types[n])) for n in names])
    os.replace(tmp, csv_path)


def journal_path(out: Path) -> Path:
    return out.with_name(out.name + ".journal.jsonl")


def previous_rows(out: Path) -> dict:
    """Rows already done: those of `out` (Parquet) and of its journal, by run key."""
    import pyarrow.parquet as pq

    rows = {}
    if out.is_file():
        for r in pq.read_table(out).to_pylist():
            rows[r["run"]] = r
    j = journal_path(out)
    if j.is_file():
        lines = j.read_text().splitlines()
        for i, line in enumerate(lines):
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                if i == len(lines) - 1:
                    break  # cut off when the sweep was stopped
                raise
            rows[r["run"]] = r
    return rows


# --------------------------------------------------------------------------- the cluster

def record_data(runs: list) -> dict:
    """(bytes, digest) of every record file the runs need, read once."""
    data = {}
    for r in runs:
        p = r.record.path
        if p is not None and p not in data:
            b = p.read_bytes()
            data[p] = (b, hashlib.sha256(b).hexdigest()[:16])
    return data


def task(spec: Spec, run: Run, digest: Optional[str]) -> dict:
    return {
        "base": spec.base_row(run),
        "set": list(run.values),
        "seed": run.record.seed,
        "record_digest": digest,
        "record_name": run.record.path.name if run.record.path else None,
        "stop_time": spec.stop_time,
    }


def batches(todo: list, workers: int) -> list:
    """`todo` in batches of runs of one record each, a task per batch: the client and the scheduler
    spend a few ms of CPU per task, as much as a short run, so a task of one run would let them
    bound the speed-up of a machine's workers. Eight batches per worker or more keep the load
    balanced and the work a killed worker takes with it small. The batches shrink towards the end
    (each holds at most 1/(2·workers) of the runs from it on, down to one run), so the workers
    finish together: with equal batches the last one ran alone while the other workers idled
    (13 batches' time instead of 12.5 for 25 batches on 2 workers)."""
    w = max(1, workers)
    cap = max(1, min(MAX_BATCH, len(todo) // (BATCHES_PER_WORKER * w)))
    by_record = {}
    for run in todo:
        by_record.setdefault(run.record.path, []).append(run)
    out, left = [], len(todo)
    for runs in by_record.values():
        i = 0
        while i < len(runs):
            size = max(1, min(cap, -(-left // (2 * w)), len(runs) - i))
            out.append(runs[i:i + size])
            i += size
            left -= size
    return out


def execute(client, spec: Spec, todo: list, fmu: Path, dlst: Path, journal, progress: bool) -> tuple:
    """Runs `todo` on the cluster of `client`; each row is appended to `journal` as it arrives.
    Returns the rows and the seconds the setup took (files on the workers, records)."""
    from distributed import as_completed
    from tqdm import tqdm

    started = time.perf_counter()
    client.register_plugin(sweep_plugin.SweepFiles(fmu.read_bytes(), dlst.read_bytes()))
    call = sweep_plugin.task_function()
    data = record_data(todo)
    # Each record is a task that returns its bytes: a worker fetches them once, and if the worker
    # holding them dies the scheduler makes them again (scattered data would be lost with it).
    records = {p: client.submit(call, "record_bytes", b, key=f"dlst-record-{d}", pure=False)
               for p, (b, d) in data.items()}
    futures = {}
    for batch in batches(todo, len(client.scheduler_info()["workers"])):
        p = batch[0].record.path
        digest = data[p][1] if p is not None else None
        key = "dlst-run-" + hashlib.sha256("\n".join(r.key for r in batch).encode()).hexdigest()[:24]
        f = client.submit(call, "run_batch", [task(spec, r, digest) for r in batch], records.get(p), key=key,
                          pure=False)
        futures[f] = batch
    setup = time.perf_counter() - started
    rows = []
    with tqdm(total=len(todo), unit="run", disable=None if progress else True, file=sys.stderr) as bar:
        # Results are fetched in the background, in batches; an error arrives as the exception.
        for f, result in as_completed(futures, with_results=True, raise_errors=False):
            batch = futures.pop(f)
            # A run that fails is a row, never the end of the sweep: the worker makes its row, and a
            # batch whose task failed as a whole (a failed task's result is (type, exception,
            # traceback)) is a row per run.
            got = result if f.status == "finished" else [sweep_worker.error_row(spec.base_row(r), result[1])
                                                      for r in batch]
            for row in got:
                journal.write(json.dumps(row) + "\n")
                rows.append(row)
            journal.flush()
            bar.update(len(got))
            f.release()
    return rows, setup


def default_fmu() -> Path:
    return Path(os.environ.get("DLST_FMU") or REPO / "target" / "fmu" / "DLST.fmu")


def preflight_instance(fmu: Path):
    """A client-side instance of the FMU for the parameter checks, and its model description."""
    import tempfile

    import fmpy

    md = fmpy.read_model_description(str(fmu))
    unzipdir = Path(tempfile.mkdtemp(prefix="dlst-sweep-check-"))
    fmpy.extract(str(fmu), unzipdir=str(unzipdir))
    return md, unzipdir


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("spec", type=Path, help="the sweep spec (TOML; see examples/sweep.toml)")
    ap.add_argument("--out", type=Path, required=True, help="the Parquet file of results (a .csv is written beside it)")
    ap.add_argument("--workers", type=int, default=os.cpu_count(),
                    help="worker processes of the local cluster (default: one per CPU)")
    ap.add_argument("--scheduler", help="run on an existing Dask cluster, e.g. tcp://HOST:8786")
    ap.add_argument("--resume", action="store_true", help="skip the runs already in --out or its journal")
    ap.add_argument("--fmu", type=Path, default=None, help="DLST.fmu (default: $DLST_FMU, else target/fmu/DLST.fmu)")
    ap.add_argument("--dlst", type=Path, help="the dlst binary (default: built with cargo build --release)")
    ap.add_argument("--motions", help="folder of the named records (default: records.motions of the spec, "
                                      "$DLST_MOTIONS: the folder of your PEER records)")
    ap.add_argument("--shuffle", type=int, metavar="SEED", help="submit the runs in a random order (same output)")
    ap.add_argument("--check", action="store_true", help="check the spec and print the number of runs; run nothing")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)

    fmu = args.fmu or default_fmu()
    if not fmu.is_file():
        print(f"error: {fmu} not found; build it with: cargo run --release -p dlst-fmu -- --out {fmu}",
              file=sys.stderr)
        return 1
    if args.out.suffix.lower() == ".csv":
        print("error: --out is the Parquet file (the CSV is written beside it)", file=sys.stderr)
        return 2
    md, unzipdir = preflight_instance(fmu)
    inst = None
    try:
        spec = load(args.spec, md, args.motions)
        inst = sweep_worker.Instance(md, unzipdir, "dlst-sweep-check")
        check_values(spec, inst)
    except SpecError as e:
        where = f"{args.spec}:{e.line}" if e.line else str(args.spec)
        print(f"error: {where}: {e}", file=sys.stderr)
        return 2
    finally:
        if inst is not None:
            inst.free()
        shutil.rmtree(unzipdir, ignore_errors=True)
    runs = spec.runs()
    order = {r.key: i for i, r in enumerate(runs)}
    if len(order) != len(runs):
        print("error: the spec gives some runs twice (same record, variant and parameters)", file=sys.stderr)
        return 2
    if args.check:
        print(f"{args.spec}: {len(runs)} runs = {len(spec.records)} records × {len(spec.points)} parameter sets × "
              f"{len(spec.variants)} variants")
        return 0

    done = previous_rows(args.out) if args.resume else {}
    foreign = [k for k in done if k not in order]
    if foreign:
        print(f"error: {args.out} holds {len(foreign)} runs that are not in {args.spec} (e.g. {foreign[0]}); "
              "--resume continues the same sweep", file=sys.stderr)
        return 2
    todo = [r for r in runs if r.key not in done]
    if args.shuffle is not None:
        random.Random(args.shuffle).shuffle(todo)
    dlst = args.dlst or build_cli()

    from distributed import Client, LocalCluster

    started = time.perf_counter()
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    workers = len(client.scheduler_info()["workers"])
    print(f"sweep: {len(runs)} runs, {len(done)} already done, {len(todo)} to run on {workers} workers "
          f"({args.scheduler or 'local cluster'})", file=sys.stderr)
    journal = journal_path(args.out)
    ran_at, cpu_at, new, setup = time.perf_counter(), time.process_time(), [], 0.0
    try:
        with open(journal, "a" if args.resume else "w") as j:
            if todo:
                new, setup = execute(client, spec, todo, fmu, dlst, j, not args.no_progress)
    finally:
        ran = time.perf_counter() - ran_at - setup
        cpu = time.process_time() - cpu_at
        client.close()
        if cluster is not None:
            cluster.close()
    for r in new:
        done[r["run"]] = r
    rows = sorted(done.values(), key=lambda r: order[r["run"]])
    write(rows, args.out, spec.swept())
    journal.unlink()
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    rate = f", {len(new) / ran:.2f} runs/s" if new and ran > 0 else ""
    where = "client and scheduler" if cluster is not None else "client"
    central = f", {where} {1e3 * cpu / len(new):.1f} ms CPU per run" if new else ""
    print(f"sweep: {len(new)} runs in {ran:.1f} s{rate} (setup {setup:.1f} s, "
          f"{time.perf_counter() - started:.1f} s with the cluster{central}); "
          f"{', '.join(f'{n} {s}' for s, n in sorted(counts.items()))}; wrote {args.out} and "
          f"{args.out.with_suffix('.csv')}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
