"""identify() against an independent numpy least-squares computation."""

from __future__ import annotations

import numpy as np
import pytest

import ridectl
from conftest import regressors, unpack


def random_data(n=300, m=2, rc=2, rd=1, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, rc)), rng.normal(size=(n, m)), rng.normal(size=(n, rd))


def assert_coefficients(model, theta, p, m, rc, rd, tol=1e-9, **layout):
    alpha, beta, gamma, eta = unpack(theta, p, m, rc, rd, **layout)
    scale = np.abs(theta).max()
    np.testing.assert_allclose(model.alpha, alpha, rtol=0, atol=tol * scale)
    np.testing.assert_allclose(model.beta, beta, rtol=0, atol=tol * scale)
    if rd:
        np.testing.assert_allclose(model.gamma, gamma, rtol=0, atol=tol * scale)
    else:
        assert model.gamma is None
    if eta.shape[2]:
        np.testing.assert_allclose(model.eta, eta, rtol=0, atol=tol * scale)


@pytest.mark.parametrize("method", ["auto", "qr"])
def test_identify_equals_numpy_lstsq(method):
    u, y, d = random_data()
    p = 3
    model = ridectl.identify(u, y, d, order=p, method=method)
    vt, targets = regressors(u, y, d, p)
    theta, *_ = np.linalg.lstsq(vt, targets, rcond=None)
    assert_coefficients(model, theta, p, 2, 2, 1)
    assert model.fit.rank == vt.shape[1] == model.fit.n_regressors
    assert model.fit.windows == 300 - p
    expected_solver = "gram-cholesky" if method == "auto" else "col-piv-qr"
    assert model.fit.solver == expected_solver
    # the fit report's residual RMS is that of the least-squares residual
    rms = np.sqrt(np.mean((targets - vt @ theta) ** 2, axis=0))
    np.testing.assert_allclose(model.fit.residual_rms, rms, rtol=1e-9)


def test_identify_without_feedthrough_and_disturbances():
    u, y, _ = random_data(seed=1)
    p = 2
    model = ridectl.identify(u, y, order=p, direct_control=False)
    vt, targets = regressors(u, y, None, p, direct_control=False)
    theta, *_ = np.linalg.lstsq(vt, targets, rcond=None)
    assert_coefficients(model, theta, p, 2, 2, 0, direct_control=False)
    assert np.all(model.beta[0] == 0.0)


def test_identify_bilinear_layout():
    u, y, _ = random_data(seed=2)
    p = 2
    model = ridectl.identify(u, y, order=p, bilinear=[1])
    vt, targets = regressors(u, y, None, p, coupling=(1,))
    theta, *_ = np.linalg.lstsq(vt, targets, rcond=None)
    assert_coefficients(model, theta, p, 2, 2, 0, nw=2)
    assert model.coupling == [1] and model.is_bilinear


def test_segments_keep_windows_inside_experiments():
    u, y, d = random_data(n=400, seed=3)
    p = 3
    seg = np.repeat([5, 5, 9, 2], 100)  # ids change at rows 200 and 300
    model = ridectl.identify(u, y, d, order=p, segments=seg)
    parts = [(0, 200), (200, 300), (300, 400)]
    blocks = [regressors(u[a:b], y[a:b], d[a:b], p) for a, b in parts]
    vt = np.vstack([b[0] for b in blocks])
    targets = np.vstack([b[1] for b in blocks])
    theta, *_ = np.linalg.lstsq(vt, targets, rcond=None)
    assert_coefficients(model, theta, p, 2, 2, 1)
    assert model.fit.windows == 400 - 3 * p


def test_non_contiguous_and_integer_inputs_are_read_as_given():
    u, y, d = random_data(n=600, seed=4)
    uf = np.asfortranarray(u[::2])
    yi = np.round(y[::2] * 1000).astype(np.int64)
    model = ridectl.identify(uf, yi, d[::2], order=2)
    reference = ridectl.identify(
        np.ascontiguousarray(u[::2]), yi.astype(float), np.ascontiguousarray(d[::2]), order=2
    )
    np.testing.assert_array_equal(model.alpha, reference.alpha)
    np.testing.assert_array_equal(model.beta, reference.beta)


def test_predict_and_simulate_follow_the_model_equation(quarter_car_data):
    u, y, d = quarter_car_data
    p = 4
    model = ridectl.identify(u, y, d, order=p)
    a, b, g = model.alpha, model.beta, model.gamma
    # one-step prediction by hand
    k = 50
    yhat = sum(b[i] @ u[k - i] + g[i] @ d[k - i] for i in range(p + 1)) + sum(
        a[i - 1] @ y[k - i] for i in range(1, p + 1)
    )
    np.testing.assert_allclose(model.predict(u, y, d)[k], yhat, rtol=1e-12, atol=1e-15)
    # free run: the model driven only by u and d from zero initial conditions
    sim = model.simulate(u, None, d)
    ys = np.zeros_like(y)
    for k in range(p, len(u)):
        ys[k] = sum(b[i] @ u[k - i] + g[i] @ d[k - i] for i in range(p + 1)) + sum(
            a[i - 1] @ ys[k - i] for i in range(1, p + 1)
        )
    np.testing.assert_allclose(sim, ys, rtol=1e-9, atol=1e-12 * np.abs(ys).max())
    # y0 given as the measured outputs uses their first p rows
    assert np.array_equal(model.simulate(u, y, d)[:p], y[:p])


def test_markov_parameters_are_the_impulse_response(quarter_car_data):
    u, y, d = quarter_car_data
    model = ridectl.identify(u, y, d, order=4)
    h = model.markov(6)
    impulse = np.zeros((6, 1))
    impulse[0, 0] = 1.0
    response = model.simulate(
        np.vstack([np.zeros((4, 1)), impulse]), None, np.zeros((10, 1))
    )[4:]
    np.testing.assert_allclose(h[:, :, 0], response, rtol=1e-12, atol=1e-18)
    assert model.disturbance_markov(3).shape == (3, 2, 1)


def test_json_save_load_and_pickle_round_trip(tmp_path, quarter_car_data):
    import pickle

    u, y, d = quarter_car_data
    model = ridectl.identify(u, y, d, order=3, sample_time_s=0.01, output_names=["a", "s"])
    again = ridectl.ArxModel.from_json(model.to_json())
    path = tmp_path / "model.json"
    model.save(path)
    loaded = ridectl.ArxModel.load(str(path))
    unpickled = pickle.loads(pickle.dumps(model))
    for m in (again, loaded, unpickled):
        np.testing.assert_array_equal(m.alpha, model.alpha)
        np.testing.assert_array_equal(m.gamma, model.gamma)
        assert m.fit.rank == model.fit.rank
        assert m.metadata["output_names"] == ["a", "s"]
        assert m.metadata["sample_time_s"] == 0.01


def test_rank_deficient_data_reports_the_rank():
    # y generated by a first-order model, identified at order 3 with noise-free data:
    # lagged outputs become dependent, the minimum-norm solution still predicts exactly.
    rng = np.random.default_rng(5)
    u = rng.normal(size=(300, 1))
    y = np.zeros((300, 1))
    for k in range(1, 300):
        y[k] = 0.8 * y[k - 1] + 0.5 * u[k - 1]
    model = ridectl.identify(u, y, order=3)
    assert model.fit.rank_deficient and model.fit.rank < model.fit.n_regressors
    assert model.fit.solver == "complete-orthogonal"
    np.testing.assert_allclose(model.predict(u, y)[3:], y[3:], atol=1e-10)
    np.testing.assert_allclose(model.markov(4)[:, 0, 0], [0.0, 0.5, 0.4, 0.32], atol=1e-10)
