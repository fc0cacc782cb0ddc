"""DLST.fmu under an fmpy loop against scipy on the same equations, with ratios measured side by side.

    .venv/bin/python scripts/bench.py [--fmu PATH] [--repeat N] [--no-rust] [--nonlinear-only]

What it does (docs/PERFORMANCE.md has the figures):

1. Builds the FMU with the packager (``cargo run --release -p dlst-fmu``, honouring
   ``CARGO_TARGET_DIR``) unless ``--fmu`` is given.
2. Reconstructs the closed loop of docs/MODEL.md (strategy 1 DLST with base compensation, default
   parameters) independently in Python: the TVC design of §3 (checked against the FMU's
   calculated parameters), the FFT split of §4, the state space of §1, §2, §5 (the equations of
   ``src/plant.rs`` ``ClosedLoop::eval``), and checks that ``scipy.signal.lsim`` and
   ``scipy.integrate.solve_ivp`` on it reproduce the FMU's outputs on Taft (relative L2 error
   below 1e-6, or the script stops) before timing anything.
3. Times, as medians of ``--repeat`` runs: the fmpy loop (``FMU2Slave``, 1 ms ``doStep``,
   ``getReal`` of four outputs each step), the same loop with the ctypes calls timed (the FMU's
   share of the loop), ``lsim`` on the 1 ms grid and on the record's grid, and ``solve_ivp``.
4. Runs the criterion benchmarks ``taft/`` and ``step/`` of ``benches/dlst.rs`` in the same run
   (skip with ``--no-rust``) and prints the ratios; the ratios to lsim are also timed in rounds
   that alternate the Rust runs and lsim within a second (``DLST_BENCH_TIME``), the figures the
   targets are judged by: on a shared VM the speed drifts by up to 2x between the criterion runs
   and the scipy timings minutes later.

5. The nonlinear model (``hydraulics = 2``, docs/MODEL.md §10): scipy's LSODA (rtol 1e-8) on the
   independent rewrite of its equations in ``scripts/hydraulics_ref.py``, checked against the FMU,
   timed in rounds alternating with the whole Taft run through the C API and through the Rust API
   (``DLST_BENCH_TIME=nonlinear:<runs>``). ``--nonlinear-only`` runs this part alone.

numpy/scipy run single-threaded (``OPENBLAS_NUM_THREADS=1``, like the FMU; on 2 cores threaded
BLAS only slows the small products of lsim down).
"""

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import re  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy import integrate, signal  # noqa: E402

import fmpy  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from project import REPO, TAFT, motions_dir  # noqa: E402
G = 9.80665
H = 1e-3  # communication step (s)
READ = ["table.a", "table.u", "lower.a", "relative.u"]  # read after every step (as benches/dlst.rs)
CHECKED = READ + ["lower.u", "upper.a", "lower.F", "upper.F", "lower.Q", "upper.Q", "lower.I", "upper.I"]
TOLERANCE = 1e-6

# ----------------------------------------------------------------------------------------------
# The FMU's defaults (its parameters' start values, the one source); filled by `load_defaults`.

SERVO_KEYS = ("A", "Vt", "Kce", "Kq", "Kv", "fv", "zeta_v")
LOWER, UPPER, TVC = {}, {}, {}
M1 = M2 = BETA_E = K_ISO = ZETA_ISO = PGA = COMPRESSION = F_SPLIT = None


def load_defaults(md):
    """Take every parameter this reconstruction needs from the FMU's start values."""
    global M1, M2, BETA_E, K_ISO, ZETA_ISO, PGA, COMPRESSION, F_SPLIT
    v = {sv.name: float(sv.start) for sv in md.modelVariables
         if sv.causality == "parameter" and sv.type == "Real" and sv.start not in (None, "")}
    LOWER.update({k: v[f"lower.{k}"] for k in SERVO_KEYS})
    UPPER.update({k: v[f"upper.{k}"] for k in SERVO_KEYS})
    TVC.update({k: v[f"tvc.{k}"] for k in ("omega_a", "zeta_a", "zeta_b", "f0", "zeta0")})
    M1, M2, BETA_E = v["m1"], v["m2"], v["beta_e"]
    K_ISO, ZETA_ISO = v["isolation.k"], v["isolation.zeta"]
    PGA, COMPRESSION, F_SPLIT = v["signal.pga"], v["signal.compression"], v["signal.f_split"]


def design_loop(s, m):
    """TVC pole placement of docs/MODEL.md §3 for servo `s` driving a pure mass `m`."""
    wv = 2 * np.pi * s["fv"]
    wh = np.sqrt(4 * BETA_E * s["A"] ** 2 / (s["Vt"] * m))
    zh = s["Kce"] / s["A"] * np.sqrt(BETA_E * m / s["Vt"])
    kg = s["Kv"] * wv**2 * (s["Kq"] / s["A"]) * wh**2
    # s·(s² + a1 s + a0)(s² + b1 s + b0) = s⁵ + P4 s⁴ + P3 s³ + P2 s² + P1 s
    a1, a0, b1, b0 = 2 * s["zeta_v"] * wv, wv**2, 2 * zh * wh, wh**2
    p4, p3, p2, p1 = a1 + b1, a0 + b0 + a1 * b1, a1 * b0 + a0 * b1, a0 * b0
    wa, za, zb = TVC["omega_a"], TVC["zeta_a"], TVC["zeta_b"]
    alpha = 2 * za * wa
    # s⁴: α + 2ζb ωb + ωc = P4;  s³: ωa² + ωb² + 4ζaζb ωa ωb + ωc (α + 2ζb ωb) = P3, ωc eliminated.
    quad = [1 - 4 * zb**2, 4 * za * zb * wa + 2 * zb * (p4 - alpha) - 2 * zb * alpha, wa**2 + (p4 - alpha) * alpha - p3]
    roots = np.roots(quad) if abs(quad[0]) > 1e-12 else np.array([-quad[2] / quad[1]])
    ok = [r.real for r in roots if abs(r.imag) < 1e-9 and r.real > 0 and p4 - alpha - 2 * zb * r.real > 0]
    if len(ok) != 1:
        sys.exit(f"TVC design: {len(ok)} admissible roots for omega_b ({roots})")
    wb = ok[0]
    wc = p4 - alpha - 2 * zb * wb
    t = np.polymul(np.polymul([1, alpha, wa**2], [1, 2 * zb * wb, wb**2]), [1, wc])
    t2, t1, t0 = t[3], t[4], t[5]
    return dict(
        omega_h=wh, omega_b=wb, omega_c=wc,
        Kafb=(t2 - p2) / kg, Kvfb=(t1 - p1) / kg, Kdfb=t0 / kg,
        Kaff=t2 / kg, Kvff=t1 / kg, Kdff=t0 / kg,
    )


# States (src/plant.rs State, DLST, record mode) and inputs (Input: a_low, a_high, F_ext).
STATES = ["xv1", "xvd1", "pl1", "u1", "v1", "dr1", "vr1", "xv2", "xvd2", "pl2", "u2", "v2", "dr2", "vr2"]
NX, NW = len(STATES), 3


def closed_loop(g1, g2):
    """`eval(x, w) -> (dx, y)` of strategy 1 DLST with base compensation (docs/MODEL.md §1, §2, §3, §5)."""
    w0 = 2 * np.pi * TVC["f0"]
    dsg, vsg = w0**2, 2 * TVC["zeta0"] * w0
    c_iso = 2 * ZETA_ISO * np.sqrt(K_ISO * M2)

    def servo(s, xv, xvd, pl, i, y_rate):
        wv = 2 * np.pi * s["fv"]
        xvdd = wv**2 * (s["Kv"] * i - xv) - 2 * s["zeta_v"] * wv * xvd
        q = s["Kq"] * xv - s["Kce"] * pl
        return xvdd, 4 * BETA_E / s["Vt"] * (q - s["A"] * y_rate), q

    def tvc(g, r, y):
        return g["Kdff"] * r[0] + g["Kvff"] * r[1] + g["Kaff"] * r[2] - (g["Kdfb"] * y[0] + g["Kvfb"] * y[1] + g["Kafb"] * y[2])

    def ev(x, w):
        xv1, xvd1, pl1, u1, v1, dr1, vr1, xv2, xvd2, pl2, u2, v2, dr2, vr2 = x
        a_low, a_high, f_ext = w
        a_ref = a_low + a_high
        ar1 = a_low - vsg * vr1 - dsg * dr1
        ar2 = a_ref - vsg * vr2 - dsg * dr2
        f1, f2 = LOWER["A"] * pl1, UPPER["A"] * pl2
        f_iso = K_ISO * (u2 - u1) + c_iso * (v2 - v1)
        a1 = (f1 - f2 + f_iso) / M1
        a2 = (f2 - f_iso + f_ext) / M2
        i1 = tvc(g1, (dr1, vr1, ar1), (u1, v1, a1))
        g = g2
        i2 = (g["Kdfb"] * (dr2 - u2) + g["Kvfb"] * (vr2 - v2) + g["Kafb"] * (ar2 - a2)
              + (g["Kdff"] - g["Kdfb"]) * dr2 + (g["Kvff"] - g["Kvfb"]) * (vr2 - v1) + (g["Kaff"] - g["Kafb"]) * (ar2 - a1))
        xvdd1, pld1, q1 = servo(LOWER, xv1, xvd1, pl1, i1, v1)
        xvdd2, pld2, q2 = servo(UPPER, xv2, xvd2, pl2, i2, v2 - v1)
        dx = [xvd1, xvdd1, pld1, v1, a1, vr1, ar1, xvd2, xvdd2, pld2, v2, a2, vr2, ar2]
        y = {"table.u": u2, "table.a": a2, "lower.a": a1, "lower.u": u1, "relative.u": u2 - u1, "upper.a": a2,
             "lower.F": f1, "upper.F": f2, "lower.Q": q1, "upper.Q": q2, "lower.I": i1, "upper.I": i2}
        return np.array(dx), y

    return ev


def state_space(ev, outputs):
    """A, B, C, D by evaluating the (linear) equations on unit states and inputs."""
    a, b = np.zeros((NX, NX)), np.zeros((NX, NW))
    c, d = np.zeros((len(outputs), NX)), np.zeros((len(outputs), NW))
    for j in range(NX):
        dx, y = ev(np.eye(NX)[j], np.zeros(NW))
        a[:, j], c[:, j] = dx, [y[o] for o in outputs]
    for j in range(NW):
        dx, y = ev(np.zeros(NX), np.eye(NW)[j])
        b[:, j], d[:, j] = dx, [y[o] for o in outputs]
    return a, b, c, d


# ----------------------------------------------------------------------------------------------
# Record and reference (docs/MODEL.md §4).


def read_at2(path):
    lines = Path(path).read_text(errors="replace").splitlines()
    m = re.search(r"NPTS\s*=\s*(\d+)\s*,\s*DT\s*=\s*([0-9.Ee+-]+)", lines[3])
    npts, dt = int(m.group(1)), float(m.group(2))
    acc = np.array([float(v) for line in lines[4:] for v in line.split()])
    assert len(acc) == npts, (len(acc), npts)
    return acc * G, dt


def reference(acc, dt_record):
    a = acc * (PGA / np.abs(acc).max())
    dt = dt_record / COMPRESSION
    n = len(a)
    spectrum = np.fft.fft(a)
    k = np.arange(n)
    is_low = np.minimum(k, n - k) / (n * dt) <= F_SPLIT * (1 + 1e-12)
    low = np.fft.ifft(np.where(is_low, spectrum, 0)).real
    high = np.fft.ifft(np.where(is_low, 0, spectrum)).real
    return dt, a, low, high


def inputs_on(t, dt, low, high):
    """The piecewise-linear reference at times `t` (zero from N·dt on), F_ext = 0: shape (len(t), 3)."""
    ts = np.arange(len(low) + 1) * dt
    lo = np.interp(t, ts, np.append(low, 0.0), right=0.0)
    hi = np.interp(t, ts, np.append(high, 0.0), right=0.0)
    return np.column_stack([lo, hi, np.zeros_like(t)])


# ----------------------------------------------------------------------------------------------
# The FMU under fmpy.


class Timed:
    """A ctypes function of fmpy's table, timed: fmpy's `_call` looks functions up by name."""

    def __init__(self, f):
        self.f, self.ns, self.calls = f, 0, 0
        self.argnames, self.argtypes, self.restype = getattr(f, "argnames", None), f.argtypes, f.restype

    def __call__(self, *args):
        t0 = time.perf_counter_ns()
        r = self.f(*args)
        self.ns += time.perf_counter_ns() - t0
        self.calls += 1
        return r


class Fmu:
    def __init__(self, path, record):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.record = str(record)

    def slave(self):
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier=self.md.coSimulation.modelIdentifier,
                      instanceName="bench")
        return s

    def start(self, s):
        s.instantiate()
        s.setString([self.vr["signal.file"]], [self.record])
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()

    def stop(self, s):
        s.terminate()
        s.freeInstance()

    def loop(self, s, n, names=READ):
        """The timed part: n steps of H, reading `names` after each."""
        vrs = [self.vr[v] for v in names]
        rows = []
        t = 0.0
        t0 = time.perf_counter_ns()
        for _ in range(n):
            s.doStep(t, H)
            rows.append(s.getReal(vrs))
            t += H
        return time.perf_counter_ns() - t0, np.array(rows)

    def calculated(self, s, names):
        return dict(zip(names, s.getReal([self.vr[v] for v in names])))


def timer_overhead_ns():
    """The smallest interval two back-to-back perf_counter_ns calls measure (median)."""
    d = []
    for _ in range(20000):
        t0 = time.perf_counter_ns()
        d.append(time.perf_counter_ns() - t0)
    return float(np.median(d))


# ----------------------------------------------------------------------------------------------
# The Rust side (criterion, same run).


def target_dir():
    return Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))


def build_fmu():
    out = target_dir() / "bench" / "DLST.fmu"
    print(f"building {out} ...", flush=True)
    subprocess.run(["cargo", "run", "--release", "-q", "-p", "dlst-fmu", "--", "--out", str(out)], cwd=REPO, check=True)
    return out


def rust_medians(ids):
    """Runs the criterion benchmarks and returns {id: median ns} of this run."""
    since = time.time()
    filt = "^(" + "|".join(re.escape(i) for i in ids) + ")$"
    print(f"running cargo bench --bench dlst -- '{filt}' ...", flush=True)
    r = subprocess.run(["cargo", "bench", "-q", "--bench", "dlst", "--", filt], cwd=REPO, capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout[-3000:], r.stderr[-3000:])
        sys.exit("cargo bench failed")
    medians = {}
    for i in ids:
        f = target_dir() / "criterion" / i / "new" / "estimates.json"
        if f.exists() and f.stat().st_mtime >= since:
            medians[i] = json.loads(f.read_text())["median"]["point_estimate"]
    return medians


def interleaved(lsim_run, rounds, runs=15):
    """Ratios lsim / Rust of rounds that each time the Rust runs (``DLST_BENCH_TIME``: the whole
    Taft run through the C API and the Rust API, median of ``runs``) and right after them lsim
    (median of 3): both within about a second, so a drift of the machine's speed, which reaches
    2x over minutes on a shared VM, cancels. Returns ``[(c_api_ratio, rust_ratio, t_lsim, t_c)]``."""
    out = []
    env = {**os.environ, "DLST_BENCH_TIME": str(runs)}
    for _ in range(rounds):
        r = subprocess.run(["cargo", "bench", "-q", "--bench", "dlst"], cwd=REPO, env=env, capture_output=True,
                           text=True, check=True)
        t = {k: float(v) for k, v in re.findall(r"^time (\S+) (\S+)$", r.stdout, re.M)}
        t_lsim = median_time(lsim_run, 3)
        out.append((t_lsim / t["taft/fmu_c_api_1ms"], t_lsim / t["taft/simulation_1ms"], t_lsim,
                    t["taft/fmu_c_api_1ms"]))
    return out


def nonlinear(fmu_path, taft, rounds, runs=5):
    """The nonlinear Taft run: scipy's LSODA (rtol 1e-8) on ``hydraulics_ref.Loop``, checked
    against the FMU, then ``rounds`` rounds of the Rust runs (median of ``runs``) each followed by
    one LSODA run. Prints the agreement, the times and the per-round ratios."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import hydraulics_ref as ref

    p, rows, dt, _ = ref.run_fmu(fmu_path, {"hydraulics": 2, "signal.file": str(taft)}, None)
    loop = ref.Loop(p, rows[:, 0], rows[:, 1], dt)
    t = np.arange(len(rows)) * dt

    def lsoda():
        return integrate.solve_ivp(loop.rhs, (0.0, t[-1]), loop.rest(), method="LSODA", t_eval=t, rtol=1e-8,
                                   atol=1e-12, max_step=dt)

    sol = lsoda()
    if not sol.success:
        sys.exit(f"LSODA failed on the nonlinear model: {sol.message}")
    y = np.array([loop.outputs(tk, sol.y[:, k]) for k, tk in enumerate(t)])
    errs = {o: rel_l2(rows[:, 2 + j], y[:, j]) for j, o in enumerate(ref.OUTPUTS) if np.any(y[:, j])}
    print("\n== nonlinear model (hydraulics = 2), Taft ==")
    print("FMU vs LSODA (rtol 1e-8, relative L2): " + ", ".join(f"{o} {e:.1e}" for o, e in errs.items()))
    env = {**os.environ, "DLST_BENCH_TIME": f"nonlinear:{runs}"}
    out = []
    for _ in range(rounds):
        r = subprocess.run(["cargo", "bench", "-q", "--bench", "dlst"], cwd=REPO, env=env, capture_output=True,
                           text=True, check=True)
        tr = {k: float(v) for k, v in re.findall(r"^time (\S+) (\S+)$", r.stdout, re.M)}
        t_lsoda = median_time(lsoda, 1)
        out.append((tr["taft/fmu_c_api_1ms_nonlinear"], tr["taft/run_case_nonlinear"], t_lsoda, " ".join(uptime())))
    print(f"{rounds} rounds (load average after each: {'; '.join(o[3] for o in out)}), median [min, max]:")
    for label, i in (("FMU C API, whole run, 1 ms steps", 0), ("Rust API run_case (whole case)", 1)):
        v = [o[i] for o in out]
        print(f"  {label:<36} {ms(float(np.median(v)))}  [{ms(min(v)).strip()}, {ms(max(v)).strip()}]")
    print(f"  {'scipy LSODA rtol 1e-8':<36} {ms(float(np.median([o[2] for o in out])))}")
    for label, i in (("LSODA / FMU C API", 0), ("LSODA / Rust API run_case", 1)):
        v = [o[2] / o[i] for o in out]
        print(f"  {label:<36} {np.median(v):8.0f}x  [{min(v):.0f}, {max(v):.0f}]")


def median_time(f, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        f()
        ts.append(time.perf_counter_ns() - t0)
    return float(np.median(ts))


def ms(ns):
    return f"{ns / 1e6:9.3f} ms"


def rel_l2(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def uptime():
    try:
        return Path("/proc/loadavg").read_text().split()[:3]
    except OSError:
        return ["?"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", help="DLST.fmu to benchmark (default: build it with the packager)")
    ap.add_argument("--repeat", type=int, default=7, help="runs per timing (median)")
    ap.add_argument("--no-rust", action="store_true", help="skip the criterion benchmarks")
    ap.add_argument("--nonlinear-only", action="store_true", help="only the nonlinear model against LSODA")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of the nonlinear comparison")
    args = ap.parse_args()

    taft = motions_dir() / TAFT
    if not taft.is_file():
        sys.exit(f"{taft} not found (set DLST_MOTIONS): the comparison needs the Taft record")
    print(f"load average at start: {' '.join(uptime())}; python {platform.python_version()}, numpy {np.__version__}, "
          f"scipy {scipy.__version__}, fmpy {fmpy.__version__}")

    if args.nonlinear_only:
        nonlinear(Path(args.fmu) if args.fmu else build_fmu(), taft, args.rounds)
        return

    rust = {}
    rust_ids = ["taft/run_case", "taft/simulation", "taft/simulation_1ms", "taft/fmu_c_api_1ms",
                "step/advance_1ms", "step/fmi2DoStep_1ms", "step/fmi2DoStep_1ms+GetReal4"]
    if not args.no_rust:
        rust = rust_medians(rust_ids)

    fmu_path = Path(args.fmu) if args.fmu else build_fmu()
    fmu = Fmu(fmu_path, taft)
    load_defaults(fmu.md)

    # --- the reference and the state space, reconstructed from docs/MODEL.md --------------------------
    acc, dt_record = read_at2(taft)
    dt, a, low, high = reference(acc, dt_record)
    n_samples = len(a)
    duration = n_samples * dt
    n_steps = int(round(duration / H))
    g1, g2 = design_loop(LOWER, M1), design_loop(UPPER, M2)
    ev = closed_loop(g1, g2)
    A, B, C, D = state_space(ev, CHECKED)
    print(f"closed loop: {NX} states, max Re(eig) = {np.linalg.eigvals(A).real.max():.4g} 1/s; "
          f"Taft: {n_samples} samples, dt = {dt} s, {duration:.3f} s, {n_steps} steps of {H} s")

    # --- the FMU's run (all checked outputs) and its calculated parameters ----------------------
    s = fmu.slave()
    fmu.start(s)
    names = [f"{side}.{k}" for side in ("lower", "upper") for k in ("omega_h", "omega_b", "omega_c", "Kafb", "Kvfb", "Kdfb", "Kaff", "Kvff", "Kdff")]
    calc = fmu.calculated(s, names + ["signal.duration", "signal.sample_step"])
    _, y_fmu = fmu.loop(s, n_steps, CHECKED)
    fmu.stop(s)
    worst = max(abs(calc[f"{side}.{k}"] - g[k]) / abs(g[k]) for side, g in (("lower", g1), ("upper", g2)) for k in g)
    print(f"TVC design, Python vs FMU calculated parameters: max relative difference {worst:.2e}")
    if worst > 1e-9 or abs(calc["signal.duration"] - duration) > 1e-9 or abs(calc["signal.sample_step"] - dt) > 1e-15:
        sys.exit("the Python reconstruction does not match the FMU's design or record: fix it before timing")

    # --- lsim and solve_ivp on the same equations, checked against the FMU ----------------------
    t_grid = np.arange(n_steps + 1) * H
    u_grid = inputs_on(t_grid, dt, low, high)
    sys_all = signal.StateSpace(A, B, C, D)
    _, y_lsim, _ = signal.lsim(sys_all, u_grid, t_grid)
    errs = {o: rel_l2(y_fmu[:, i], y_lsim[1:, i]) for i, o in enumerate(CHECKED)}
    print("FMU vs lsim (relative L2 over Taft): " + ", ".join(f"{o} {e:.1e}" for o, e in errs.items()))
    if max(errs.values()) > TOLERANCE:
        sys.exit(f"lsim does not reproduce the FMU to {TOLERANCE}: the reconstruction is wrong, not timing it")

    t_rec = np.arange(n_samples + 1) * dt  # the record's grid and its end
    u_rec = inputs_on(t_rec, dt, low, high)

    scale = np.abs(signal.lsim(signal.StateSpace(A, B, np.eye(NX), np.zeros((NX, NW))), u_grid, t_grid)[1]).max(axis=0)

    def run_ivp():
        def f(t, x):
            lo = np.interp(t, t_rec, np.append(low, 0.0))
            hi = np.interp(t, t_rec, np.append(high, 0.0))
            return A @ x + B[:, 0] * lo + B[:, 1] * hi
        # LSODA (stiffness switching) is 6x faster here than Radau or BDF at the same accuracy;
        # rtol 1e-10 is what it takes to reach 1e-6 on relative.u (a small difference of states).
        return integrate.solve_ivp(f, (0.0, t_grid[-1]), np.zeros(NX), method="LSODA", jac=lambda t, x: A,
                                   t_eval=t_grid[1:], rtol=1e-10, atol=1e-10 * np.maximum(scale, 1e-30))

    ivp = run_ivp()
    if not ivp.success:
        sys.exit(f"solve_ivp failed: {ivp.message}")
    y_ivp = (C @ ivp.y).T + u_grid[1:] @ D.T
    ivp_errs = {o: rel_l2(y_ivp[:, i], y_fmu[:, i]) for i, o in enumerate(CHECKED)}
    ivp_err = max(ivp_errs.values())
    print(f"FMU vs solve_ivp (LSODA, rtol 1e-10, {ivp.nfev} evaluations): max relative L2 {ivp_err:.1e} "
          f"({max(ivp_errs, key=ivp_errs.get)})")
    if ivp_err > TOLERANCE:
        sys.exit(f"solve_ivp does not reproduce the FMU to {TOLERANCE}")

    # --- timings -------------------------------------------------------------------------------
    rep = args.repeat
    sys_read = signal.StateSpace(A, B, C[[CHECKED.index(o) for o in READ]], D[[CHECKED.index(o) for o in READ]])
    sys_every = signal.StateSpace(A, B, C, D)
    t_lsim_1ms = median_time(lambda: signal.lsim(sys_read, u_grid, t_grid), rep)
    t_lsim_rec = median_time(lambda: signal.lsim(sys_every, u_rec, t_rec), rep)
    t_ivp = median_time(run_ivp, max(1, min(rep, 3)))
    pairs = [] if args.no_rust else interleaved(lambda: signal.lsim(sys_read, u_grid, t_grid), max(rep, 3))

    loops, inits = [], []
    for _ in range(rep):
        s = fmu.slave()
        t0 = time.perf_counter_ns()
        fmu.start(s)
        inits.append(time.perf_counter_ns() - t0)
        loops.append(fmu.loop(s, n_steps)[0])
        fmu.stop(s)
    t_loop, t_init = float(np.median(loops)), float(np.median(inits))

    # The same loop with fmi2DoStep and fmi2GetReal timed around the ctypes call. That time
    # includes ctypes' conversion of the arguments and the result, an upper bound of the time
    # in the FMU; the same calls on a NULL instance (which the FMU refuses in a few
    # nanoseconds, before any work) measure that conversion and the timer, and what is left is
    # the FMU's own time.
    overhead = timer_overhead_ns()
    inside, fmu_own, null_cost = [], [], {}
    for _ in range(rep):
        s = fmu.slave()
        fmu.start(s)
        raw = {f: s._functions[f] for f in ("fmi2DoStep", "fmi2GetReal")}
        vr_array, values = (fmi2ValueReference * len(READ))(*[fmu.vr[v] for v in READ]), (fmi2Real * len(READ))()
        for f, args in (("fmi2DoStep", (None, 0.0, H, 1)), ("fmi2GetReal", (None, vr_array, len(READ), values))):
            probe = Timed(raw[f])
            for _ in range(n_steps):
                probe(*args)
            null_cost.setdefault(f, []).append(probe.ns / probe.calls)
        timed = {f: Timed(raw[f]) for f in raw}
        s._functions.update(timed)
        fmu.loop(s, n_steps)
        inside.append(sum(t.ns - t.calls * overhead for t in timed.values()))
        fmu_own.append(sum(t.ns - t.calls * null_cost[f][-1] for f, t in timed.items()))
        fmu.stop(s)
    t_inside, t_own = float(np.median(inside)), float(np.median(fmu_own))
    null = {f: float(np.median(v)) for f, v in null_cost.items()}

    print(f"\nload average at the end: {' '.join(uptime())}")
    print(f"\n== Taft, strategy 1 DLST, {duration:.2f} s of table time (medians of {rep}) ==")
    rows = [
        ("fmpy loop: 1 ms doStep + getReal(4)", t_loop),
        ("  of which inside the ctypes calls (upper bound of the FMU's time)", t_inside),
        ("  of which in the FMU (ctypes calls minus the same calls on NULL)", t_own),
        ("fmpy: instantiate + signal.file + initialise", t_init),
        ("scipy lsim, 1 ms grid, 4 outputs", t_lsim_1ms),
        ("scipy lsim, record grid (2 ms), 12 outputs", t_lsim_rec),
        ("scipy solve_ivp (LSODA, rtol 1e-10), 1 ms output", t_ivp),
    ]
    for i in rust_ids:
        if i in rust:
            rows.append((f"Rust criterion {i}" + (f" × {n_steps} steps" if i.startswith("step/") else ""),
                         rust[i] * (n_steps if i.startswith("step/") else 1)))
    for name, t in rows:
        print(f"{name:<68} {ms(t)}   {duration * 1e9 / t:8.0f}× real time")
    print(f"\nFMU share of the fmpy loop: {100 * t_own / t_loop:.1f} % (ctypes calls timed, minus "
          f"{null['fmi2DoStep']:.0f} / {null['fmi2GetReal']:.0f} ns per DoStep / GetReal call of ctypes and timer); "
          f"upper bound with ctypes' conversions: {100 * t_inside / t_loop:.1f} % (timer {overhead:.0f} ns/call subtracted)")
    if "taft/fmu_c_api_1ms" in rust:
        print(f"FMU share from the C-API benchmark (instantiate … 1 ms steps + GetReal, whole run): "
              f"{100 * rust['taft/fmu_c_api_1ms'] / (t_loop + t_init):.1f} % of the fmpy run")
    print("\nratios (same run):")
    print(f"  fmpy loop / lsim (1 ms)                    {t_loop / t_lsim_1ms:8.2f}")
    print(f"  solve_ivp / lsim (1 ms)                    {t_ivp / t_lsim_1ms:8.2f}")
    for rid, base, label in [
        ("taft/simulation", t_lsim_rec, "lsim (record grid) / Rust taft/simulation"),
        ("taft/run_case", t_lsim_rec, "lsim (record grid) / Rust taft/run_case"),
        ("taft/simulation_1ms", t_lsim_1ms, "lsim (1 ms) / Rust taft/simulation_1ms"),
        ("taft/fmu_c_api_1ms", t_lsim_1ms, "lsim (1 ms) / FMU C API taft/fmu_c_api_1ms"),
        ("taft/fmu_c_api_1ms", t_ivp, "solve_ivp / FMU C API taft/fmu_c_api_1ms"),
    ]:
        if rid in rust:
            print(f"  {label:<42} {base / rust[rid]:8.1f}")
    if pairs:
        print(f"\nratios to lsim (1 ms) timed side by side ({len(pairs)} rounds, median [min, max]; "
              f"FMU run {ms(float(np.median([p[3] for p in pairs])))}, lsim {ms(float(np.median([p[2] for p in pairs])))}):")
        for i, label in ((0, "lsim / FMU C API (whole Taft run)"), (1, "lsim / Rust API simulation_1ms")):
            v = [p[i] for p in pairs]
            print(f"  {label:<42} {np.median(v):8.1f}  [{min(v):.1f}, {max(v):.1f}]")
    if "step/fmi2DoStep_1ms" in rust and "step/advance_1ms" in rust:
        print(f"  DoStep overhead beyond advance(1 ms)       {rust['step/fmi2DoStep_1ms'] - rust['step/advance_1ms']:8.1f} ns")
    if not args.no_rust:
        nonlinear(fmu_path, taft, args.rounds)


if __name__ == "__main__":
    main()
