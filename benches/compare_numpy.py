#!/usr/bin/env python3
"""ridectl's identification against numpy, on identical arrays, in the same run.

For each size L (default: the report size 400 and 100 000) this script

1. simulates a seeded random stable MIMO plant with numpy (n = 8 states, m = 3 outputs,
   r_c = 4 controls, r_d = 4 measured disturbances, spectral norm 0.9) driven by Gaussian
   white u and d, and adds seeded white measurement noise of 1e-3 times each output's RMS
   to y (full rank: the realistic case);
2. times, in this process, "data in memory to coefficients" for
   (a) numpy.linalg.lstsq(V.T, Y.T, rcond=None) and
   (b) the normal equations V V.T, V Y.T with numpy.linalg.cholesky and triangular solves
       (scipy.linalg.cho_solve when scipy is installed, else two numpy.linalg.solve),
   both INCLUDING building the regressor V (docs/design.md §5.2: for each k = p..L-1 the column
   [u(k); d(k); u(k-1); d(k-1); y(k-1); ...; u(k-p); d(k-p); y(k-p)]) from the raw u, y,
   d arrays, and separately the solve alone on a prebuilt V;
3. writes u, d, y and numpy's lstsq coefficients to a binary file and runs
   `cargo run --release --example ident_timing -- FILE` (built first, outside the timing),
   which times gpc_core::identify on the same arrays (it also builds its regressor from
   the raw arrays) and checks its coefficients against numpy's (max relative difference
   <= 1e-8); this script checks them again from the coefficients the example prints;
   steps 2 and 3 alternate --rounds times (default 3) and each tool's figure is the median
   of its round medians, which keeps a burst of load on the machine from favouring
   either tool;
4. prints a table of medians and ratios and whether each target of the issue is met:
   report size <= 50 us, L = 100 000 <= 20 ms, and at both sizes >= 30x faster than
   numpy.linalg.lstsq and faster than numpy's normal equations.

numpy runs with its BLAS's default threading (both cores of this machine); ridectl runs
sequentially. The BLAS numpy uses (threadpoolctl if installed, else numpy.show_config)
and the OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE variables are printed, since those two slow
a current OpenBLAS down; see benches/README.md for running with them unset.

Works from any directory: the workspace is found from this file's location.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

try:
    import scipy.linalg as _sla
except ImportError:  # scipy is optional
    _sla = None

WORKSPACE = Path(__file__).resolve().parent.parent
N_STATES, M, RC, RD = 8, 3, 4, 4
NOISE = 1e-3
TOLERANCE = 1e-8
#: Absolute targets of the issue (median, microseconds) by L.
ABS_TARGET_US = {400: 50.0, 100_000: 20_000.0}
LSTSQ_RATIO_TARGET = 30.0


# --------------------------------------------------------------------------- data


def random_plant(rng: np.random.Generator, n: int, m: int, rc: int, rd: int, radius: float):
    """A random stable plant: A scaled to spectral norm `radius` (which bounds its radius)."""
    a = rng.standard_normal((n, n))
    a *= radius / np.linalg.norm(a, 2)
    return {
        "A": a,
        "B": rng.standard_normal((n, rc)),
        "E": rng.standard_normal((n, rd)),
        "C": rng.standard_normal((m, n)),
        "D": rng.standard_normal((m, rc)),
        "F": rng.standard_normal((m, rd)),
    }


def simulate(plant, u: np.ndarray, d: np.ndarray) -> np.ndarray:
    """x+ = A x + B u + E d, y = C x + D u + F d from x(0) = 0; samples in rows."""
    a, c = plant["A"], plant["C"]
    bu = u @ plant["B"].T + d @ plant["E"].T  # L x n: input to the state equation
    x = np.zeros(a.shape[0])
    states = np.empty_like(bu)
    for k in range(len(u)):
        states[k] = x
        x = a @ x + bu[k]
    return states @ c.T + u @ plant["D"].T + d @ plant["F"].T


def make_data(length: int, seed: int):
    rng = np.random.default_rng(seed)
    plant = random_plant(rng, N_STATES, M, RC, RD, 0.9)
    u = rng.standard_normal((length, RC))
    d = rng.standard_normal((length, RD))
    y = simulate(plant, u, d)
    rms = np.sqrt(np.mean(y * y, axis=0))
    y = y + NOISE * rms * rng.standard_normal((length, M))
    return np.ascontiguousarray(u), np.ascontiguousarray(d), np.ascontiguousarray(y)


def build_regressor(u: np.ndarray, d: np.ndarray, y: np.ndarray, p: int):
    """V.T (windows x n_V), Y.T (windows x m), rows k = p..L-1, columns as docs/design.md §5.2."""
    length = len(y)
    z = np.concatenate([u, d, y], axis=1)
    blocks = [u[p:], d[p:]] + [z[p - i : length - i] for i in range(1, p + 1)]
    return np.concatenate(blocks, axis=1), y[p:]


def solve_lstsq(vt: np.ndarray, yt: np.ndarray) -> np.ndarray:
    return np.linalg.lstsq(vt, yt, rcond=None)[0]


def solve_normal(vt: np.ndarray, yt: np.ndarray) -> np.ndarray:
    gram = vt.T @ vt
    rhs = vt.T @ yt
    chol = np.linalg.cholesky(gram)
    if _sla is not None:
        return _sla.cho_solve((chol, True), rhs, check_finite=False)
    return np.linalg.solve(chol.T, np.linalg.solve(chol, rhs))


def write_data(path: Path, u, d, y, p: int, theta_ref: np.ndarray) -> None:
    length = len(y)
    header = b"RIDEDAT1" + struct.pack("<6Q", length, M, RC, RD, p, 1)
    with open(path, "wb") as f:
        f.write(header)
        for arr in (u, d, y, theta_ref):
            f.write(np.ascontiguousarray(arr, dtype="<f8").tobytes())


# --------------------------------------------------------------------------- timing


def time_call(fn, min_reps: int, min_secs: float, max_secs: float):
    """Median, min and count in microseconds; the same stopping rule as ident_timing."""
    start = time.perf_counter()
    warm = 0
    while warm < 3 or time.perf_counter() - start < 0.2:
        fn()
        warm += 1
    times = []
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        start = time.perf_counter()
        while True:
            t0 = time.perf_counter_ns()
            fn()
            times.append((time.perf_counter_ns() - t0) / 1e3)
            elapsed = time.perf_counter() - start
            if (len(times) >= min_reps and elapsed >= min_secs) or (
                len(times) >= 10 and elapsed >= max_secs
            ):
                break
    finally:
        if gc_was_enabled:
            gc.enable()
    return {"median_us": float(np.median(times)), "min_us": float(np.min(times)), "reps": len(times)}


# --------------------------------------------------------------------------- BLAS info


def blas_info() -> str:
    try:
        from threadpoolctl import threadpool_info

        infos = [i for i in threadpool_info() if i.get("user_api") == "blas"]
        if infos:
            return "; ".join(
                f"{i.get('internal_api')} {i.get('version')} "
                f"(architecture {i.get('architecture')}, {i.get('num_threads')} threads, "
                f"{os.path.basename(i.get('filepath', ''))})"
                for i in infos
            )
    except ImportError:
        pass
    try:
        cfg = np.show_config(mode="dicts")
        blas = cfg.get("Build Dependencies", {}).get("blas", {})
        return f"{blas.get('name')} {blas.get('version')} (from numpy.show_config; " \
            "install threadpoolctl for the kernel in use)"
    except Exception as e:  # noqa: BLE001 - only informative
        return f"unknown ({e})"


# --------------------------------------------------------------------------- rust side


def cargo(*args: str, capture: bool = False) -> subprocess.CompletedProcess:
    cmd = ["cargo", *args]
    return subprocess.run(
        cmd, cwd=WORKSPACE, check=True, text=True, stdout=subprocess.PIPE if capture else None
    )


def run_ridectl(path: Path, opts) -> dict:
    proc = subprocess.run(
        [
            "cargo", "run", "--quiet", "--release", "--example", "ident_timing", "--",
            str(path),
            "--min-reps", str(opts.min_reps),
            "--min-secs", str(opts.min_secs),
            "--max-secs", str(opts.max_secs),
        ],
        cwd=WORKSPACE,
        text=True,
        stdout=subprocess.PIPE,
    )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        raise SystemExit(f"ident_timing printed no result (exit status {proc.returncode})")
    result = json.loads(lines[-1])
    result["exit_status"] = proc.returncode
    return result


# --------------------------------------------------------------------------- main


def fmt_us(v: float) -> str:
    return f"{v:,.1f}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="400,100000", help="comma-separated L values")
    ap.add_argument("--order", type=int, default=8, help="ARX order p")
    ap.add_argument("--seed", type=int, default=20240601)
    ap.add_argument("--min-reps", type=int, default=200)
    ap.add_argument("--min-secs", type=float, default=1.0)
    ap.add_argument("--max-secs", type=float, default=5.0)
    ap.add_argument("--rounds", type=int, default=3, help="alternate numpy and ridectl this often")
    ap.add_argument("--no-build", action="store_true", help="skip building the example")
    ap.add_argument("--json", type=Path, help="also write all results to this file")
    opts = ap.parse_args()
    sizes = [int(s) for s in opts.sizes.split(",") if s]
    p = opts.order

    env = {k: os.environ.get(k) for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    print(f"numpy {np.__version__}, BLAS: {blas_info()}")
    print("environment: " + ", ".join(f"{k}={'(unset)' if v is None else v}" for k, v in env.items()))
    print(f"normal equations solve: {'scipy.linalg.cho_solve' if _sla is not None else 'numpy.linalg.solve x2'}")
    print(f"ridectl: gpc_core::identify, ArxSpec::new({p}, {M}, {RC}).disturbances({RD}), sequential")
    if not opts.no_build:
        cargo("build", "--quiet", "--release", "--example", "ident_timing")

    rows = []
    failures = []
    with tempfile.TemporaryDirectory(prefix="ridectl-bench-") as tmp:
        for length in sizes:
            u, d, y = make_data(length, opts.seed)
            vt, yt = build_regressor(u, d, y, p)
            theta_ref = solve_lstsq(vt, yt)
            theta_ne = solve_normal(vt, yt)
            ne_diff = float(np.max(np.abs(theta_ne - theta_ref)) / np.max(np.abs(theta_ref)))
            timing = lambda fn: time_call(fn, opts.min_reps, opts.min_secs, opts.max_secs)  # noqa: E731
            path = Path(tmp) / f"ident_{length}.bin"
            write_data(path, u, d, y, p, theta_ref)
            rounds = []
            for _ in range(opts.rounds):
                rnd = {
                    "numpy_lstsq": timing(lambda: solve_lstsq(*build_regressor(u, d, y, p))),
                    "numpy_ne": timing(lambda: solve_normal(*build_regressor(u, d, y, p))),
                    "numpy_build_V": timing(lambda: build_regressor(u, d, y, p)),
                    "numpy_lstsq_solve_only": timing(lambda: solve_lstsq(vt, yt)),
                    "numpy_ne_solve_only": timing(lambda: solve_normal(vt, yt)),
                }
                rust = run_ridectl(path, opts)
                if rust["exit_status"] != 0:
                    failures.append(f"L={length}: ident_timing exited with status {rust['exit_status']}")
                rnd["ridectl"] = {k: rust[k] for k in ("median_us", "min_us", "reps")}
                rounds.append(rnd)
            theta_rust = np.asarray(rust["theta"]).reshape(theta_ref.shape)
            diff = float(np.max(np.abs(theta_rust - theta_ref)) / np.max(np.abs(theta_ref)))
            if diff > TOLERANCE:
                failures.append(f"L={length}: ridectl coefficients differ from lstsq by {diff:.2e}")
            row = {
                "L": length,
                "p": p,
                "n_v": vt.shape[1],
                "solver": rust["solver"],
                "condition_estimate": rust["condition_estimate"],
                "ridectl_max_rel_diff": diff,
                "ridectl_max_rel_diff_own": rust["max_rel_diff"],
                "numpy_ne_max_rel_diff": ne_diff,
                "rounds": rounds,
            }
            # Per tool: the median over rounds of each round's median; min over everything.
            for key in rounds[0]:
                meds = [r[key]["median_us"] for r in rounds]
                row[key] = {
                    "median_us": float(np.median(meds)),
                    "round_medians_us": meds,
                    "min_us": float(min(r[key]["min_us"] for r in rounds)),
                }
            rows.append(row)

    print()
    print(f"Medians in microseconds: per tool the median over {opts.rounds} alternating round(s) of each")
    print("round's median (ridectl: min in parentheses, range of round medians below); numpy columns")
    print("include building V from u, y, d unless marked 'solve'; ratio = numpy / ridectl.")
    head = (
        f"{'L':>8} {'n_V':>4} {'ridectl':>22} {'np lstsq':>12} {'np NE':>11} "
        f"{'lstsq/rc':>9} {'NE/rc':>7} {'build V':>10} {'lstsq solve':>12} {'NE solve':>10} {'max rel diff':>13}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        rc = r["ridectl"]["median_us"]
        ridectl = f"{fmt_us(rc)} ({fmt_us(r['ridectl']['min_us'])})"
        print(
            f"{r['L']:>8} {r['n_v']:>4} {ridectl:>22} {fmt_us(r['numpy_lstsq']['median_us']):>12} "
            f"{fmt_us(r['numpy_ne']['median_us']):>11} "
            f"{r['numpy_lstsq']['median_us'] / rc:>8.1f}x {r['numpy_ne']['median_us'] / rc:>6.2f}x "
            f"{fmt_us(r['numpy_build_V']['median_us']):>10} "
            f"{fmt_us(r['numpy_lstsq_solve_only']['median_us']):>12} "
            f"{fmt_us(r['numpy_ne_solve_only']['median_us']):>10} {r['ridectl_max_rel_diff']:>13.2e}"
        )
        meds = r["ridectl"]["round_medians_us"]
        print(f"{'':>14}ridectl round medians {fmt_us(min(meds))} .. {fmt_us(max(meds))}; "
              f"solver {r['solver']}, condition estimate {r['condition_estimate']:.2e}")
    print()
    print("Targets (medians, data in memory to coefficients):")
    for r in rows:
        rc = r["ridectl"]["median_us"]
        checks = []
        if r["L"] in ABS_TARGET_US:
            lim = ABS_TARGET_US[r["L"]]
            checks.append((f"ridectl <= {fmt_us(lim)} us", rc <= lim, f"{fmt_us(rc)} us, {rc / lim:.2f}x the limit"))
        ratio = r["numpy_lstsq"]["median_us"] / rc
        checks.append((f">= {LSTSQ_RATIO_TARGET:.0f}x faster than numpy lstsq", ratio >= LSTSQ_RATIO_TARGET, f"{ratio:.1f}x"))
        ne_ratio = r["numpy_ne"]["median_us"] / rc
        checks.append(("faster than numpy normal equations", ne_ratio > 1.0, f"{ne_ratio:.2f}x"))
        checks.append((f"coefficients within {TOLERANCE:.0e} of lstsq", r["ridectl_max_rel_diff"] <= TOLERANCE, f"{r['ridectl_max_rel_diff']:.2e}"))
        for name, ok, value in checks:
            print(f"  L = {r['L']:>7}: {name:<40} {'MET ' if ok else 'MISSED'} ({value})")
    print(
        "  (numpy normal equations differ from lstsq by "
        + ", ".join(f"{r['numpy_ne_max_rel_diff']:.1e} at L = {r['L']}" for r in rows)
        + ")"
    )
    if opts.json:
        opts.json.write_text(json.dumps({"numpy": np.__version__, "blas": blas_info(), "env": env, "rows": rows}, indent=2))
    for f in failures:
        print(f"ERROR: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
