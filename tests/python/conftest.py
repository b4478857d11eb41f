"""Shared fixtures of the ridectl Python tests (run by scripts/test-python)."""

from __future__ import annotations

import numpy as np
import pytest

import ridectl


def regressors(u, y, d, p, direct_control=True, direct_disturbance=True, coupling=()):
    """The documented regressor layout (docs/identification.md), built independently.

    Window k gives [u(k); d(k); then for lag 1..p: u(k-lag); d(k-lag); y(k-lag); w(k-lag)]
    with w = u ⊗ y_c (numpy.kron order), and the target y(k). Returns (V^T, Y) with one
    row per window.
    """
    n = y.shape[0]
    rows, targets = [], []
    for k in range(p, n):
        v = []
        if direct_control:
            v.extend(u[k])
        if direct_disturbance and d is not None:
            v.extend(d[k])
        for lag in range(1, p + 1):
            t = k - lag
            v.extend(u[t])
            if d is not None:
                v.extend(d[t])
            v.extend(y[t])
            if coupling:
                v.extend(np.kron(u[t], y[t, list(coupling)]))
        rows.append(v)
        targets.append(y[k])
    return np.array(rows), np.array(targets)


def unpack(theta, p, m, rc, rd, direct_control=True, direct_disturbance=True, nw=0):
    """Coefficient arrays (alpha, beta, gamma, eta) from the stacked solution theta."""
    alpha = np.zeros((p, m, m))
    beta = np.zeros((p + 1, m, rc))
    gamma = np.zeros((p + 1, m, rd))
    eta = np.zeros((p, m, nw))
    j = 0
    if direct_control:
        beta[0] = theta[j : j + rc].T
        j += rc
    if direct_disturbance and rd:
        gamma[0] = theta[j : j + rd].T
        j += rd
    for lag in range(1, p + 1):
        beta[lag] = theta[j : j + rc].T
        j += rc
        gamma[lag] = theta[j : j + rd].T
        j += rd
        alpha[lag - 1] = theta[j : j + m].T
        j += m
        eta[lag - 1] = theta[j : j + nw].T
        j += nw
    assert j == theta.shape[0]
    return alpha, beta, gamma, eta


@pytest.fixture(scope="session")
def quarter_car_data():
    """A passive-plus-random-force quarter-car experiment on the Perryman 3 surrogate."""
    rng = np.random.default_rng(7)
    qc = ridectl.QuarterCar()
    n = 600
    u = rng.normal(0.0, 1500.0, (n, 1))
    res = qc.simulate(ridectl.Road.perryman3_surrogate(), 40.0, forces=u)
    return u, res["y"], res["road_height_m"]


@pytest.fixture(scope="session")
def report_model():
    """A report-size model (m = 3, r_c = 4, r_d = 4, p = 8) identified on the full car."""
    rng = np.random.default_rng(11)
    car = ridectl.FullCar()
    n = 800
    u = rng.normal(0.0, 3000.0, (n, 4))
    res = car.simulate(ridectl.Road.perryman3_surrogate(), 40.0, forces=u)
    model = ridectl.identify(u, res["y"], res["road_height_m"], order=8)
    return model, u, res
