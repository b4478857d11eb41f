"""Eight Python threads at once give the serial results (the GIL is released)."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

import ridectl


def job(seed: int):
    rng = np.random.default_rng(seed)
    road = ridectl.Road.iso8608("D", length_m=120.0, seed=seed)
    car = ridectl.FullCar()
    forces = rng.normal(0.0, 2000.0, (300, 4))
    res = car.simulate(road, 30.0 + seed, forces=forces)
    model = ridectl.identify(forces, res["y"], res["road_height_m"], order=4)
    ctl = ridectl.Gpc(model, "explicit", hp=6, hc=6)
    u = ctl.run(res["y"], res["road_height_m"])
    loops = ridectl.MrDamper().characterize(0.02, 1.0 + 0.1 * seed, 0.5)
    return res["y"], res["tire_force_n"], model.alpha, u, loops["force_n"]


def test_eight_threads_match_serial():
    seeds = list(range(8))
    serial = [job(s) for s in seeds]
    with ThreadPoolExecutor(max_workers=8) as pool:
        threaded = list(pool.map(job, seeds))
    for a, b in zip(serial, threaded):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    # the jobs really differ from one another
    assert not np.array_equal(serial[0][0], serial[1][0])


def test_one_object_from_two_threads_is_safe():
    car = ridectl.QuarterCar()
    errors = []

    def run():
        try:
            car.simulate(duration_s=20.0)
        except RuntimeError as e:  # "Already borrowed": the other thread holds it
            errors.append(e)

    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda _: run(), range(2)))
    assert len(errors) <= 1
    assert car.time_s == 20.0
