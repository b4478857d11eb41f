"""ridectl quickstart: identify → design → simulate → plot.

1. Identify an ARX model of the HMMWV quarter car from a simulated experiment: random
   actuator force while driving the Perryman 3 surrogate road at 40 km/h (report §6).
2. Design a preview GPC from it.
3. Run it in closed loop on the (nonlinear) plant over the sine road, beside the passive
   car.
4. Plot body acceleration (matplotlib if installed, else print a table).

    pip install ./crates/py        # once
    python examples/quickstart.py  # [--out quickstart.png]
"""

from __future__ import annotations

import argparse

import numpy as np

import ridectl


def main() -> None:
    ap = argparse.ArgumentParser(description="ridectl quickstart")
    ap.add_argument("--out", default="quickstart.png", help="plot file (needs matplotlib)")
    args = ap.parse_args()

    # 1. Identification experiment: 400 samples at 0.01 s (the report's L = 400).
    rng = np.random.default_rng(0)
    car = ridectl.QuarterCar()  # HMMWV modified, front corner
    force = rng.normal(0.0, 1500.0, (400, 1))
    exp = car.simulate(ridectl.Road.perryman3_surrogate(), 40.0, forces=force)
    model = ridectl.identify(force, exp["y"], exp["road_height_m"], order=8,
                             output_names=exp["sensor_names"], sample_time_s=0.01)
    print(model, model.fit, sep="\n")

    # 2. A preview GPC: weight body acceleration (m/s²) and suspension travel (m).
    hd = 8
    ctl = ridectl.Gpc(model, "preview", hp=8, hc=8, hd=hd, q=[1.0, 1e3], r=1e-7)

    # 3. Closed loop on the sine road at 40 km/h, preview from the road ahead of the tire.
    road, speed = ridectl.Road.sine(amplitude_m=0.05), 40.0
    v, dt, steps = speed / 3.6, car.control_period_s, 600
    car.reset()
    y_prev, d_prev = np.zeros(2), np.zeros(1)
    rows = []
    for k in range(steps):
        # Step k holds u(k) over [k·dt, (k+1)·dt); y(k), d(k) are read at its end (the
        # identification data's convention), so d(k … k+hd−1) is the road under the tire
        # at times (k+1)·dt … (k+hd)·dt.
        x_ahead = v * dt * np.arange(k + 1, k + 1 + hd)
        u = ctl.step(y_prev, d_prev, road.heights(x_ahead)[:, None])
        y_prev = car.step(u, road, speed)
        d_prev = np.array([car.quantity("road_height[0]")])
        rows.append((car.time_s, y_prev[0], u[0]))
    t, accel, f = map(np.array, zip(*rows))
    passive = ridectl.QuarterCar().simulate(road, speed, duration_s=steps * dt)

    rms = lambda a: float(np.sqrt(np.mean(a**2)))  # noqa: E731
    print(f"RMS body acceleration: passive {rms(passive['y'][:, 0]):.3f} m/s², "
          f"GPC {rms(accel):.3f} m/s² (peak force {np.abs(f).max():.0f} N)")

    # 4. Plot, or a table without matplotlib.
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"{'t [s]':>6} {'passive':>10} {'GPC':>10} {'force [N]':>10}")
        for k in range(0, steps, 25):
            print(f"{t[k]:6.2f} {passive['y'][k, 0]:10.3f} {accel[k]:10.3f} {f[k]:10.0f}")
        return
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    a1.plot(passive["time_s"], passive["y"][:, 0], label="passive")
    a1.plot(t, accel, label="preview GPC")
    a1.set_ylabel("body accel [m/s²]")
    a1.legend()
    a2.plot(t, f)
    a2.set_ylabel("actuator force [N]")
    a2.set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
