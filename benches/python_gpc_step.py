"""Micro-benchmark (not a test): Gpc.step called from a Python loop at the report size.

m = 3 outputs, r_c = 4 actuators, r_d = 4 road inputs, p = 8, preview variant with
hp = hc = hd = 8 (report Table 2). Prints µs per call for the step alone and for the
batch ``run`` for comparison. Build the module in release mode first (scripts/test-python
installs it with pip, which builds release):

    python benches/python_gpc_step.py [--calls N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import ridectl


def report_size_controller() -> tuple[ridectl.Gpc, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    car = ridectl.FullCar()
    forces = rng.normal(0.0, 3000.0, (800, 4))
    res = car.simulate(ridectl.Road.perryman3_surrogate(), 40.0, forces=forces)
    model = ridectl.identify(forces, res["y"], res["road_height_m"], order=8)
    assert (model.order, model.n_outputs, model.n_controls, model.n_disturbances) == (8, 3, 4, 4)
    n = 2000
    y = rng.normal(size=(n, 3)) * 0.01
    d = rng.normal(size=(n, 4)) * 0.01
    pre = rng.normal(size=(n, 8, 4)) * 0.01
    return ridectl.Gpc(model), y, d, pre


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    ctl, y, d, pre = report_size_controller()
    n = len(y)
    rows_y = [y[k] for k in range(n)]
    rows_d = [d[k] for k in range(n)]
    rows_p = [pre[k] for k in range(n)]
    step = ctl.step
    best = float("inf")
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        for k in range(args.calls):
            j = k % n
            step(rows_y[j], rows_d[j], rows_p[j])
        best = min(best, (time.perf_counter() - t0) / args.calls)
    # the loop overhead alone (indexing the prepared rows), to subtract
    t0 = time.perf_counter()
    for k in range(args.calls):
        j = k % n
        rows_y[j], rows_d[j], rows_p[j]
    loop = (time.perf_counter() - t0) / args.calls
    t0 = time.perf_counter()
    reps = max(1, args.calls // n)
    for _ in range(reps):
        ctl.run(y, d, pre)
    batch = (time.perf_counter() - t0) / (reps * n)
    print(f"Gpc.step from a Python loop (m=3, r_c=4, r_d=4, p=8, hd=8): {best * 1e6:.2f} µs/call "
          f"(best of {args.repeats} × {args.calls}; the bare loop is {loop * 1e6:.2f} µs)")
    print(f"Gpc.run batch, per row: {batch * 1e6:.3f} µs")


if __name__ == "__main__":
    main()
