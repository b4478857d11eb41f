#!/usr/bin/env python3
"""The ride preset against the passive vehicle and the clairvoyant bound, at the driver.

Runs `ridectl sweep` (passive, gpc-preview, gpc-ride) and `ridectl bound` on Sine (5 … 80
km/h) and the Perryman 3 surrogate (20 … 80 km/h) and prints one markdown table per road:
absorbed power at the driver (W), peak travel (m) and stop-contact fraction, and the ride
preset's power as a multiple of the bound's. Usage:

    cargo build --release -p ridectl-cli
    python3 scripts/ride_vs_bound.py [path/to/ridectl]
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

BIN = sys.argv[1] if len(sys.argv) > 1 else str(
    Path(__file__).resolve().parent.parent / "target" / "release" / "ridectl")
ROADS = {
    "sine": ",".join(str(v) for v in range(5, 85, 5)),
    "perryman3": ",".join(str(v) for v in range(20, 85, 5)),
}


def run(args: list[str]) -> None:
    subprocess.run([BIN, *args], check=True, stdout=subprocess.DEVNULL)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for road, speeds in ROADS.items():
            sw, bd = Path(tmp, f"sweep-{road}"), Path(tmp, f"bound-{road}")
            run(["sweep", "-q", "--out", str(sw), "--roads", road, "--speeds", speeds,
                 "--controllers", "gpc-preview,gpc-ride"])
            run(["bound", "--out", str(bd), "--roads", road, "--speeds", speeds])
            rows = json.loads((sw / "summary.json").read_text())["rows"]
            brows = json.loads((bd / "bound.json").read_text())["bound"]["summary"]
            by = {(r["controller"], r["speed_kmh"]): r for r in rows}
            bound = {r["speed_kmh"]: r for r in brows if r["controller"] == "bound"}
            print(f"\n### {road}\n")
            print("| km/h | passive W | gpc-preview W | gpc-ride W | bound W | ride/passive |"
                  " ride/bound | ride travel m | ride stop | passive stop |")
            print("|---|---|---|---|---|---|---|---|---|---|")
            for v in sorted({k[1] for k in by}):
                p, g, r, b = by[("passive", v)], by[("gpc-preview", v)], by[("gpc-ride", v)], \
                    bound[v]
                print(f"| {v:g} | {p['absorbed_power_w']:.3f} | {g['absorbed_power_w']:.3f} | "
                      f"{r['absorbed_power_w']:.3f} | {b['absorbed_power_w']:.3f} | "
                      f"{r['absorbed_power_w'] / p['absorbed_power_w']:.3f} | "
                      f"{r['absorbed_power_w'] / max(b['absorbed_power_w'], 1e-12):.1f} | "
                      f"{r['peak_travel_m']:.3f} | {r['stop_contact_fraction']:.3f} | "
                      f"{p['stop_contact_fraction']:.3f} |")


if __name__ == "__main__":
    main()
