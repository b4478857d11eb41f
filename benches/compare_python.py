#!/usr/bin/env python3
"""vehicle-dyn's passive 7-DOF HMMWV against numpy RK4 and scipy solve_ivp, in the same run.

The model is the linear 7-DOF ride model of docs/design.md §9.1 with the modified
HMMWV preset (crates/vehicle-dyn/presets/hmmwv_modified.toml, read here with tomllib:
strut rates × motion ratio², docs/design.md §9.2), driven at 20 km/h over 150 m of the Perryman 3
surrogate (roads/perryman3_surrogate.csv), front axle starting at x = wheelbase, rear axle
delayed by wheelbase / V, road heights linearly interpolated and road velocities V × the
segment slope. Times:

1. numpy: fixed-step classical RK4 at 1 ms (27 000 steps), x' = A x + B w(t), with the road
   inputs w at all stage times precomputed vectorised (inside the timing);
2. scipy.integrate.solve_ivp (RK45, default tolerances rtol 1e-3 / atol 1e-6, and a tighter
   rtol 1e-6 / atol 1e-9 run), the road interpolated inside the right-hand side;
3. Rust: `cargo run --release -p vehicle-dyn --example full_car_timing` (built first, outside
   the timing), the nonlinear plant (tire lift-off, bump stops) with 10 RK4 substeps per
   0.01 s step. The tires do lift off on this road at 20 km/h, so the final states differ
   from the linear numpy model's; a second, linear-regime run (road scaled by 0.1) checks
   that the two agree to rounding.

It prints the wall times, the real-time factors and the ratios, and the largest difference
between the numpy RK4 and Rust final states (the same algorithm and step: they should agree
closely). Usage: python3 benches/compare_python.py [--reps N]
"""

import argparse
import pathlib
import subprocess
import sys
import time
import tomllib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
G = 9.80665


def model(p):
    """A (14x14), B (14x8: road heights FL FR RL RR, road velocities) of the linear 7-DOF."""
    a, b = p["cg_to_front_axle_m"], p["cg_to_rear_axle_m"]
    tf, tr = p["track_front_m"], p["track_rear_m"]
    xs = [a, a, -b, -b]
    ys = [tf / 2, -tf / 2, tr / 2, -tr / 2]
    m = np.array([p["sprung_mass_kg"], p["pitch_inertia_kgm2"], p["roll_inertia_kgm2"]]
                 + [p["front"]["unsprung_mass_kg"]] * 2 + [p["rear"]["unsprung_mass_kg"]] * 2)
    K = np.zeros((7, 7))
    C = np.zeros((7, 7))
    Kr = np.zeros((7, 4))
    Cr = np.zeros((7, 4))
    for i in range(4):
        c = p["front"] if i < 2 else p["rear"]
        s = c["suspension"]
        mr2 = s["motion_ratio"] ** 2
        ks = s["spring_strut_n_per_m"] * mr2
        cs = 0.5 * (s["damper_compression_strut_ns_per_m"] + s["damper_rebound_strut_ns_per_m"]) * mr2
        kt, ct = c["tire"]["stiffness_n_per_m"], c["tire"]["damping_ns_per_m"]
        j = np.zeros(7)
        j[0], j[1], j[2], j[3 + i] = 1.0, -xs[i], ys[i], -1.0
        K += ks * np.outer(j, j)
        C += cs * np.outer(j, j)
        K[3 + i, 3 + i] += kt
        C[3 + i, 3 + i] += ct
        Kr[3 + i, i] = kt
        Cr[3 + i, i] = ct
    for axle, (t, k_arb) in enumerate([(tf, p["anti_roll_bar_front_nm_per_rad"]),
                                       (tr, p["anti_roll_bar_rear_nm_per_rad"])]):
        d = np.zeros(7)
        for side, sign in [(0, 1.0), (1, -1.0)]:
            i = 2 * axle + side
            d[0] += sign
            d[1] += -sign * xs[i]
            d[2] += sign * ys[i]
            d[3 + i] = -sign
        K += k_arb / t**2 * np.outer(d, d)
    Minv = np.diag(1.0 / m)
    A = np.block([[np.zeros((7, 7)), np.eye(7)], [-Minv @ K, -Minv @ C]])
    B = np.block([[np.zeros((7, 8))], [Minv @ Kr, Minv @ Cr]])
    return A, B


def road_inputs(road_x, zl, zr, v, wheelbase, t):
    """Heights (4, n) and velocities (4, n) under FL FR RL RR at times t."""
    slope_l = np.diff(zl) / np.diff(road_x)
    slope_r = np.diff(zr) / np.diff(road_x)
    h = np.empty((4, t.size))
    dz = np.empty((4, t.size))
    for i, (z, sl) in enumerate([(zl, slope_l), (zr, slope_r), (zl, slope_l), (zr, slope_r)]):
        pos = wheelbase + v * t - (wheelbase if i >= 2 else 0.0)
        h[i] = np.interp(pos, road_x, z)
        idx = np.searchsorted(road_x, pos, side="right") - 1
        inside = (idx >= 0) & (idx < road_x.size - 1)
        dz[i] = np.where(inside, v * sl[np.clip(idx, 0, sl.size - 1)], 0.0)
    return np.vstack([h, dz])


def numpy_rk4(A, B, road, v, L, n, h):
    t_nodes = np.arange(n + 1) * h
    t_mid = t_nodes[:-1] + 0.5 * h
    w_nodes = road_inputs(*road, v, L, t_nodes)
    w_mid = road_inputs(*road, v, L, t_mid)
    bw_nodes = (B @ w_nodes).T.copy()
    bw_mid = (B @ w_mid).T.copy()
    x = np.zeros(14)
    for k in range(n):
        k1 = A @ x + bw_nodes[k]
        k2 = A @ (x + 0.5 * h * k1) + bw_mid[k]
        k3 = A @ (x + 0.5 * h * k2) + bw_mid[k]
        k4 = A @ (x + h * k3) + bw_nodes[k + 1]
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def scipy_ivp(A, B, road, v, L, t_end, rtol, atol):
    from scipy.integrate import solve_ivp

    def f(t, x):
        return A @ x + B @ road_inputs(*road, v, L, np.array([t]))[:, 0]

    sol = solve_ivp(f, (0.0, t_end), np.zeros(14), method="RK45", rtol=rtol, atol=atol)
    return sol.y[:, -1], sol.nfev


def median_time(fn, reps):
    times, out = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    p = tomllib.loads((ROOT / "crates/vehicle-dyn/presets/hmmwv_modified.toml").read_text())
    data = np.loadtxt(ROOT / "roads/perryman3_surrogate.csv", delimiter=",", skiprows=1)
    road = (data[:, 0], data[:, 1], data[:, 2])
    A, B = model(p)
    L = p["cg_to_front_axle_m"] + p["cg_to_rear_axle_m"]
    kmh, dist, h = 20.0, 150.0, 1e-3
    v = kmh / 3.6
    n_ctrl = round(dist / v / 0.01)
    n = n_ctrl * 10
    t_end = n * h

    subprocess.run(["cargo", "build", "--release", "-q", "-p", "vehicle-dyn", "--example", "full_car_timing"],
                   cwd=ROOT, check=True)
    out = subprocess.run(["cargo", "run", "--release", "-q", "-p", "vehicle-dyn", "--example", "full_car_timing",
                          "--", str(ROOT / "roads/perryman3_surrogate.csv"), str(kmh), str(dist), "50"],
                         cwd=ROOT, check=True, capture_output=True, text=True).stdout
    kv = dict(line.split("=", 1) for line in out.split() if "=" in line)
    rust_s = float(kv["median_wall_s"])
    rust_x = np.array([float(s) for s in kv["final_state"].split(",")])

    np_s, np_x = median_time(lambda: numpy_rk4(A, B, road, v, L, n, h), args.reps)
    sp_s, (sp_x, sp_nfev) = median_time(lambda: scipy_ivp(A, B, road, v, L, t_end, 1e-3, 1e-6), args.reps)
    sp2_s, (sp2_x, sp2_nfev) = median_time(lambda: scipy_ivp(A, B, road, v, L, t_end, 1e-6, 1e-9), 1)

    scale = np.abs(np_x).max()
    print(f"passive 7-DOF HMMWV (modified), {dist:.0f} m at {kmh:.0f} km/h = {t_end:.2f} s simulated")
    print(f"{'tool':38s} {'wall s':>10s} {'x real time':>12s} {'Rust is x faster':>17s}")
    rows = [("Rust vehicle-dyn RK4 1 ms", rust_s),
            ("numpy RK4 1 ms", np_s),
            (f"scipy solve_ivp RK45 default ({sp_nfev} f)", sp_s),
            (f"scipy solve_ivp RK45 1e-6 ({sp2_nfev} f)", sp2_s)]
    for name, s in rows:
        print(f"{name:38s} {s:10.5f} {t_end / s:12.1f} {s / rust_s:17.1f}")
    print(f"final state, max |x_numpy - x_rust| / max|x| = {np.abs(np_x - rust_x).max() / scale:.2e}"
          " (expected to differ: the Rust plant is nonlinear and the tires lift off on this road at 20 km/h,"
          " and at exactly 20 km/h substep nodes land on table points where the road velocity jumps)")
    print(f"final state, max |x_scipy(1e-6) - x_numpy| / max|x| = {np.abs(sp2_x - np_x).max() / scale:.2e}")
    # Cross-check in the linear regime: the same road scaled by 0.1 (no lift-off, no bump
    # stop), at 19.7 km/h: at exactly 20 km/h every 9th substep node lands on a 0.05 m table
    # point, where the road velocity (V x slope) jumps and rounding decides which side's
    # slope a stage sees, so the two codes may legitimately differ there.
    kmh_x = 19.7
    v_x = kmh_x / 3.6
    n_x = round(dist / v_x / 0.01) * 10
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        small = pathlib.Path(tmp) / "small.csv"
        np.savetxt(small, np.column_stack([data[:, 0], 0.1 * data[:, 1], 0.1 * data[:, 2]]), delimiter=",",
                   header="distance_m,left_m,right_m", comments="", fmt="%.9g")
        out = subprocess.run(["cargo", "run", "--release", "-q", "-p", "vehicle-dyn", "--example",
                              "full_car_timing", "--", str(small), str(kmh_x), str(dist), "1"],
                             cwd=ROOT, check=True, capture_output=True, text=True).stdout
        kv2 = dict(line.split("=", 1) for line in out.split() if "=" in line)
        small_data = np.loadtxt(small, delimiter=",", skiprows=1)
    rust_small = np.array([float(s) for s in kv2["final_state"].split(",")])
    np_small = numpy_rk4(A, B, (small_data[:, 0], small_data[:, 1], small_data[:, 2]), v_x, L, n_x, h)
    print(f"linear regime (road x 0.1, {kmh_x} km/h): max |x_numpy - x_rust| / max|x| = "
          f"{np.abs(np_small - rust_small).max() / np.abs(np_small).max():.2e}")
    ok = t_end / rust_s >= 10_000
    print(f"target >= 10000x real time: {'met' if ok else 'NOT met'} ({t_end / rust_s:.0f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
