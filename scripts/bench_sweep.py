"""Throughput of scripts/sweep.py (docs/PERFORMANCE.md, "Sweeps"), printed as Markdown.

    .venv/bin/python scripts/bench_sweep.py [--runs 200] [--rounds 5] [--big 10000] [--fmu PATH] [--dlst PATH]

1. Runs/s with 1 and 2 local workers on a synthetic sweep: --runs realisations of the built-in
   record (signal.seed), whole records (40 s at 0.01 s compressed 5 times: 4000 samples, 8 s of
   table time), defaults (DLST, strategy 1), in --rounds interleaved rounds (1 worker, then 2):
   the ratio of each round and their median (one worker's rate alone varies by ±8 % from round to round on this VM).
2. The time of one such run: in this process without Dask (FMU stepped by sweep_worker, then
   `dlst metrics`, each part timed), in the 1-worker sweep (1 / throughput), and as `dlst run` of
   the same case (a process per run, as a script would call it).
3. A --big run synthetic sweep end to end (process start to exit, cluster start included): seeds
   0 … big−1, each run the first 1 s of table time (501 samples), 2 workers.

The machine's load (/proc/loadavg) is printed before and after: other processes take cores from
the workers, and on a 2-core machine any load shows in the scaling.
"""

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sweep  # noqa: E402
import sweep_worker  # noqa: E402
from bench import uptime  # noqa: E402
from project import build_cli  # noqa: E402

SUMMARY = re.compile(r"sweep: (\d+) runs in ([\d.]+) s, ([\d.]+) runs/s \(setup ([\d.]+) s, ([\d.]+) s with the "
                     r"cluster, client and scheduler ([\d.]+) ms CPU per run\)")


def spec(d: Path, name: str, seeds: int, stop_time: float = None) -> Path:
    p = d / f"{name}.toml"
    stop = f"stop_time = {stop_time}\n" if stop_time else ""
    p.write_text(f"{stop}[records]\nseeds = {{ first = 0, count = {seeds} }}\n")
    return p


def run_sweep(spec_path: Path, out: Path, fmu: Path, dlst: Path, workers: int) -> dict:
    """One sweep as a user runs it; its summary line and the wall time of the whole process."""
    cmd = [sys.executable, str(Path(__file__).with_name("sweep.py")), str(spec_path), "--out", str(out),
           "--fmu", str(fmu), "--dlst", str(dlst), "--workers", str(workers), "--no-progress"]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    m = SUMMARY.search(p.stderr)
    if p.returncode != 0 or not m:
        sys.exit(f"sweep failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return {"runs": int(m.group(1)), "seconds": float(m.group(2)), "rate": float(m.group(3)),
            "setup": float(m.group(4)), "with_cluster": float(m.group(5)), "central_ms": float(m.group(6)),
            "wall": wall}


def in_process(fmu: Path, dlst: Path, d: Path, n: int) -> tuple:
    """(ms per whole run, ms of it in `dlst metrics`) of runs in this process, no Dask."""
    sweep_worker.install(fmu.read_bytes(), dlst.read_bytes(), d / "worker")
    f = sweep_worker.files()

    def task(seed):
        return {"base": {"run": str(seed), "record": f"builtin:{seed}", "sweep_variant": "base"}, "set": [],
                "seed": seed, "record_digest": None, "record_name": None, "stop_time": None}

    sweep_worker.run(task(0))  # warm up: instance, page cache
    t = time.perf_counter()
    for s in range(n):
        sweep_worker.run(task(s))
    whole = (time.perf_counter() - t) / n
    inst = sweep_worker._instance()
    inst.set("signal.seed", 1)
    inst.initialize()
    dt, duration = inst.real(["signal.sample_step", "signal.duration"])
    data = inst.sample(f.outputs, int(round(duration / dt)), dt)
    t = time.perf_counter()
    for _ in range(n):
        sweep_worker.metrics(f.outputs, data, "builtin:1", [])
    return 1e3 * whole, 1e3 * (time.perf_counter() - t) / n


def cli_run(dlst: Path, d: Path, n: int) -> float:
    """ms per `dlst run` of the same case (a new process each, CSV and metrics row written)."""
    t = time.perf_counter()
    for s in range(n):
        subprocess.run([str(dlst), "run", "--set", f"signal.seed={s}", "--out", str(d / "run.csv"),
                        "--metrics-csv", str(d / "row.csv")], check=True, capture_output=True)
    return 1e3 * (time.perf_counter() - t) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=200, help="runs of the 1- and 2-worker sweeps")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds of the 1- and 2-worker sweeps")
    ap.add_argument("--big", type=int, default=10_000, help="runs of the end-to-end sweep (0: skip)")
    ap.add_argument("--fmu", type=Path, default=sweep.default_fmu())
    ap.add_argument("--dlst", type=Path)
    args = ap.parse_args()
    dlst = args.dlst or build_cli()
    load = [uptime()]
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        s = spec(d, "whole", args.runs)
        rounds = {1: [], 2: []}
        for _ in range(args.rounds):
            for w in (1, 2):
                rounds[w].append(run_sweep(s, d / f"w{w}.parquet", args.fmu, dlst, w))
        whole, metrics = in_process(args.fmu, dlst, d, 20)
        cli = cli_run(dlst, d, 20)
        big = run_sweep(spec(d, "big", args.big, 1.0), d / "big.parquet", args.fmu, dlst, 2) if args.big else None
    load.append(uptime())

    print(f"load average before / after: {' '.join(load[0])} / {' '.join(load[1])}\n")
    print(f"| {args.runs} whole synthetic runs (4000 samples) | " + " | ".join(f"round {i + 1}" for i in range(args.rounds))
          + " | median |")
    print("|---|" + "---|" * (args.rounds + 1))
    for w in (1, 2):
        rates = [r["rate"] for r in rounds[w]]
        print(f"| {w} worker{'s' if w > 1 else ''}: runs/s | " + " | ".join(f"{x:.2f}" for x in rates)
              + f" | {statistics.median(rates):.2f} |")
    ratios = [b["rate"] / a["rate"] for a, b in zip(rounds[1], rounds[2])]
    print("| 2 workers / 1 worker | " + " | ".join(f"{x:.2f}×" for x in ratios) + f" | {statistics.median(ratios):.2f}× |")
    for w in (1, 2):
        cpu = [r["central_ms"] for r in rounds[w]]
        print(f"| client and scheduler CPU per run, {w} worker{'s' if w > 1 else ''} (ms) | "
              + " | ".join(f"{x:.1f}" for x in cpu) + f" | {statistics.median(cpu):.1f} |")
    one = 1e3 / max(r["rate"] for r in rounds[1])
    print("\n| one whole synthetic run | ms |\n|---|---|")
    print(f"| in the 1-worker sweep (1 / best runs/s) | {one:.1f} |")
    print(f"| in process, no Dask: FMU through fmpy + `dlst metrics` | {whole:.1f} |")
    print(f"| of which `dlst metrics` (process, .npy of the outputs, metrics) | {metrics:.1f} |")
    print(f"| `dlst run` of the same case (process, CSV of the outputs, metrics) | {cli:.1f} |")
    if big:
        print(f"\n{big['runs']} runs of 1 s (501 samples), 2 workers: {big['wall']:.1f} s end to end "
              f"({big['with_cluster']:.1f} s from the cluster's start, {big['setup']:.1f} s of setup, {big['seconds']:.1f} s "
              f"running: "
              f"{big['rate']:.1f} runs/s; client and scheduler {big['central_ms']:.1f} ms CPU per run)")


if __name__ == "__main__":
    main()
