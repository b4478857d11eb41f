#!/usr/bin/env python3
"""Offline test of bilinear model terms for bGPC on the MR damper (docs/semi-active.md §5).

Fits ARX models with different product terms to the bGPC identification data of one seed
by least squares (p = 8, with a constant) and prints the one-step fit, 1 − NRMSE, of each
output on the data of the next seed (held out). The data come from

    cargo run --release -p ridectl-sim --example bgpc_data -- DIR

and this script is run as `python3 scripts/bgpc_terms.py DIR` (needs numpy).
"""
import csv
import sys
from pathlib import Path

import numpy as np

P = 8


def load(path):
    with open(path) as f:
        rows = csv.reader(f)
        header = next(rows)
        data = np.array([[float(x) for x in r] for r in rows])
    pick = lambda pred: data[:, [i for i, h in enumerate(header) if pred(h)]]
    u = pick(lambda h: h.startswith("force_n"))  # coil currents, A
    d = pick(lambda h: h.startswith("road_m"))
    y = pick(lambda h: not (h.startswith("force_n") or h.startswith("road_m")))
    names = [h for h in header if not (h.startswith("force_n") or h.startswith("road_m"))]
    return u, d, y, names


def regressors(u, d, y, n_corners, term, road):
    """Rows [u(k), w(k) if direct, lags 1..P of u, y, w, road lags 0..P, 1]."""
    length, m = y.shape
    v = y[:, m - n_corners:]
    v_prev = np.vstack([np.zeros((1, n_corners)), v[:-1]])
    coupling, direct = {
        "none": (None, False),
        "same-sample": (v, False),  # docs/design.md §5.4: u(k-i) ⊗ v(k-i), i ≥ 1
        "eta0": (v_prev, True),  # u(k-i) ⊗ v(k-1-i), i ≥ 0
        "eta0-tanh": (np.tanh(v_prev / 0.02), True),
        "instant-sign": (np.sign(v), True),  # implicit: u(k) ⊗ sign v(k)
        "instant-tanh": (np.tanh(v / 0.02), True),
    }[term]
    w = (np.zeros((length, 0)) if coupling is None
         else np.einsum("ki,kj->kij", u, coupling).reshape(length, -1))
    rows = []
    for k in range(P, length):
        r = [u[k]] + ([w[k]] if direct else [])
        for i in range(1, P + 1):
            r += [u[k - i], y[k - i], w[k - i]]
        if road:
            r += [d[k - i] for i in range(P + 1)]
        r.append([1.0])
        rows.append(np.concatenate(r))
    return np.array(rows), y[P:]


def fit(target, predicted):
    err = np.linalg.norm(target - predicted, axis=0)
    return 1.0 - err / np.linalg.norm(target - target.mean(axis=0), axis=0)


def main():
    directory = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    for vehicle, n_corners in [("quarter", 1), ("full", 4)]:
        train = load(directory / f"bgpc_{vehicle}_fit.csv")
        held = load(directory / f"bgpc_{vehicle}_held.csv")
        print(f"\n{vehicle} car, held-out one-step fit per output: {', '.join(train[3])}")
        for road in [False, True]:
            for term in ["none", "same-sample", "eta0", "eta0-tanh", "instant-sign", "instant-tanh"]:
                va, ta = regressors(*train[:3], n_corners, term, road)
                vb, tb = regressors(*held[:3], n_corners, term, road)
                theta, *_ = np.linalg.lstsq(va, ta, rcond=None)
                label = term + (" + road" if road else "")
                print(f"  {label:22s} n = {va.shape[1]:3d}  " + "  ".join(f"{x:.3f}" for x in fit(tb, vb @ theta)))


if __name__ == "__main__":
    main()
