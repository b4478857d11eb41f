"""ridectl.sweep equals the CLI sweep's summary.csv, value for value (issue 7)."""

from __future__ import annotations

import csv
import math
import subprocess

import numpy as np
import pytest

import ridectl
from test_mcap import ridectl_bin

EXPERIMENT = """
[sweep]
roads = ["sine", "curb"]
speeds_kmh = [20, 50]
controllers = ["gpc-implicit", "gpc-preview"]
log_speeds_kmh = []
"""


def test_python_sweep_equals_cli_summary(tmp_path):
    (tmp_path / "exp.toml").write_text(EXPERIMENT)
    subprocess.run([ridectl_bin(), "sweep", "-c", "exp.toml", "-o", "cli", "-q"], cwd=tmp_path,
                   check=True, capture_output=True)
    with open(tmp_path / "cli" / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    s = ridectl.sweep(tmp_path / "exp.toml", out=tmp_path / "py", threads=2)
    assert len(rows) == 12 and len(s["road"]) == 12
    for i, r in enumerate(rows):
        assert s["road"][i] == r["road"] and s["controller"][i] == r["controller"]
        for key, col in s.items():
            if key in ("road", "controller"):
                continue
            want = float(r[key]) if r[key] else math.nan
            got = float(col[i])
            assert (got == want) or (math.isnan(got) and math.isnan(want)), (key, i, got, want)
    # The files it writes are the CLI's, byte for byte.
    assert (tmp_path / "py" / "summary.csv").read_bytes() == (tmp_path / "cli" / "summary.csv").read_bytes()
    assert isinstance(s["j_y_hat"], np.ndarray) and s["j_y_hat"].dtype == np.float64


def test_sweep_overrides_and_errors(tmp_path):
    s = ridectl.sweep(speeds_kmh=[50], controllers=["gpc-preview"])
    assert list(s["controller"]) == ["passive", "gpc-preview"]
    assert s["j_y_hat"][0] == 1.0 and s["j_y_hat"][1] < 1.0
    # Issue 18: ride metrics at the driver with the CG beside, contact per run.
    for key in ("absorbed_power_cg_w", "iso_aw_cg_mps2", "vdv_cg_mps175", "peak_driver_accel_mps2",
                "stop_contact_fraction", "peak_stop_force_n", "lift_off_fraction"):
        assert key in s and s[key].shape == (2,), key
    assert (s["absorbed_power_w"] != s["absorbed_power_cg_w"]).all()
    assert ((s["stop_contact_fraction"] >= 0) & (s["stop_contact_fraction"] <= 1)).all()
    with pytest.raises(ridectl.SimulationError, match=r"sweep.speeds_kmh\[0\]"):
        ridectl.sweep(speeds_kmh=[-1.0])
    with pytest.raises(ridectl.SimulationError, match="unknown controller"):
        ridectl.sweep(controllers=["pid"])
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep]\nspeed = 1\n")
    with pytest.raises(ridectl.SimulationError, match="unknown field"):
        ridectl.sweep(bad)
    with pytest.raises(ValueError):
        ridectl.sweep(tmp_path / "missing.toml")


def test_sweep_as_pandas_frame_equals_the_dict():
    import pandas as pd

    d = ridectl.sweep(speeds_kmh=[30, 60], controllers=["gpc-explicit"])
    f = ridectl.sweep(speeds_kmh=[30, 60], controllers=["gpc-explicit"], frame=True)
    assert isinstance(f, pd.DataFrame) and list(f.columns) == list(d)
    assert list(f["controller"]) == ["passive", "gpc-explicit"] * 2
    for k, v in d.items():
        if k in ("road", "controller"):
            assert list(f[k]) == list(v)
        else:
            np.testing.assert_array_equal(f[k].to_numpy(), v)
    assert f.loc[f.controller == "gpc-explicit", "j_y_hat"].lt(1.0).all()


def test_reproduce_returns_the_claims_table(tmp_path):
    claims = ridectl.reproduce(tmp_path / "report", quick=True)
    assert (tmp_path / "report" / "README.md").exists()
    ids = [c["id"] for c in claims]
    assert "programme-goal" in ids and "sine-peak-cut-60" in ids
    assert {c["verdict"] for c in claims} <= {"agree", "disagree"}
    assert all(c["rule"] for c in claims)
    assert all(isinstance(c["counter_experiments"], list) for c in claims)
    assert any(c["counter_experiments"] for c in claims)
    # Same verdicts as the file it wrote.
    import json

    written = json.loads((tmp_path / "report" / "claims.json").read_text())["claims"]
    assert [c["verdict"] for c in written] == [c["verdict"] for c in claims]


def test_adaptive_sweep_with_payload_step(tmp_path):
    exp = tmp_path / "payload.toml"
    exp.write_text(
        '[sweep]\nroads = ["perryman3"]\ncontrollers = ["gpc-preview"]\n'
        "[payload]\nat_s = 4.0\nsprung_mass_kg = 5500.0\n"
    )
    fixed = ridectl.sweep(exp, speeds_kmh=[40])
    adapted = ridectl.sweep(exp, speeds_kmh=[40], adaptive=True)
    # Same open loop; with the default safeguards (issue 24) never more than 2 % worse.
    assert fixed["j_y"][0] == adapted["j_y"][0]
    assert adapted["j_y_hat"][1] <= 1.02 * fixed["j_y_hat"][1]
    # Issue 9's scheme (safeguards off) switches gains: it commands something else and
    # still controls.
    exp.write_text(exp.read_text() + "[adaptive]\nclosed_loop_margin = 0.0\nrevert_factor = 0.0\n")
    eager = ridectl.sweep(exp, speeds_kmh=[40], adaptive=True)
    assert eager["j_y_hat"][1] != fixed["j_y_hat"][1]
    assert 0.0 < eager["j_y_hat"][1] < 1.0


def test_ride_preset_and_future_disturbance_from_python(tmp_path):
    """gpc-ride and the explicit law's future-disturbance option are reachable from Python."""
    s = ridectl.sweep(speeds_kmh=[60], controllers=["gpc-ride"])
    assert list(s["controller"]) == ["passive", "gpc-ride"]
    # At 60 km/h on Sine the passive vehicle is far past 6 W at the driver and on the stops;
    # the ride preset is neither.
    assert s["absorbed_power_w"][0] > 6.0 and s["absorbed_power_w"][1] < 6.0
    assert s["stop_contact_fraction"][0] > 0 and s["stop_contact_fraction"][1] == 0
    zero = tmp_path / "zero.toml"
    zero.write_text('[sweep]\nspeeds_kmh = [50]\ncontrollers = ["gpc-explicit"]\n'
                    '[gpc]\nfuture_disturbance = "zero"\n')
    hold = ridectl.sweep(speeds_kmh=[50], controllers=["gpc-explicit"])
    z = ridectl.sweep(zero)
    assert z["j_y"][1] != hold["j_y"][1]
    bad = tmp_path / "bad.toml"
    bad.write_text("[ride]\ntravel_margin_m = -0.01\n")
    with pytest.raises(ridectl.SimulationError, match="ride.travel_margin_m"):
        ridectl.sweep(bad)


def test_semi_active_baselines_from_python(tmp_path):
    """The baselines' names pass through (issue 19 item 3) and their sections are validated."""
    exp = tmp_path / "sa.toml"
    exp.write_text('[actuator]\nkind = "mr-damper"\n[sweep]\nroads = ["perryman3"]\n'
                   "run_length_m = 40.0\n")
    names = ["mr-min", "mr-max", "groundhook", "sh-add"]
    s = ridectl.sweep(exp, speeds_kmh=[40], controllers=names)
    assert list(s["controller"]) == ["passive", *names]
    accel = dict(zip(s["controller"], s["rms_body_accel_mps2"]))
    # At -1 A the wheel hop is barely damped: the worst of the fixed settings here
    # (docs/results.md: +148 % against the stock vehicle at 40 km/h, 0 A +4 %).
    assert accel["mr-min"] > accel["passive"] and accel["mr-min"] > accel["sh-add"]
    bad = tmp_path / "bad.toml"
    bad.write_text("[sh_add]\nalpha_rad_per_s = -1.0\n")
    with pytest.raises(ridectl.SimulationError, match="sh_add.alpha_rad_per_s"):
        ridectl.sweep(bad)


def test_semi_active_ride_law_from_python(tmp_path):
    """The semi-active ride law and its settings from Python (issue 19 items 4 and 8): on
    the quarter car the driver's point is the body's, so the two RMS columns agree; the law
    beats the MR vehicle at 0 A; a bad semi-active weight is refused naming the field."""
    exp = tmp_path / "sa_ride.toml"
    exp.write_text('[vehicle]\nmodel = "quarter-car"\n[gpc]\nq1 = [1.0, 0.0]\n'
                   '[actuator]\nkind = "mr-damper"\n[sweep]\nroads = ["perryman3"]\n'
                   "run_length_m = 60.0\n[ride]\nsemi_active_q_driver = 1.0\n")
    s = ridectl.sweep(exp, speeds_kmh=[40], controllers=["gpc-ride"])
    assert list(s["controller"]) == ["passive", "gpc-ride"]
    np.testing.assert_allclose(s["rms_driver_accel_mps2"], s["rms_body_accel_mps2"], rtol=1e-12)
    accel = dict(zip(s["controller"], s["rms_driver_accel_mps2"]))
    assert accel["gpc-ride"] < 0.85 * accel["passive"]
    bad = tmp_path / "bad_sa.toml"
    bad.write_text("[ride]\nsemi_active_r1 = 0.0\n")
    with pytest.raises(ridectl.SimulationError, match="ride.semi_active_r1"):
        ridectl.sweep(bad)


def test_response_match_from_python(tmp_path):
    """The report's protocol (issue 20): implicit's R1 is chosen so that its J_y matches
    explicit's within 2 %, and the chosen weight comes back per row."""
    (tmp_path / "exp.toml").write_text(
        '[sweep]\nroads = ["sine"]\nspeeds_kmh = [30, 60]\nrun_length_m = 40\n'
        'controllers = ["gpc-implicit", "gpc-explicit"]\nlog_speeds_kmh = []\n')
    s = ridectl.sweep(tmp_path / "exp.toml", match_response_to="gpc-explicit", threads=1)
    ctrl = np.array(s["controller"])
    for v in (30.0, 60.0):
        at = s["speed_kmh"] == v
        ji = s["j_y"][at & (ctrl == "gpc-implicit")][0]
        je = s["j_y"][at & (ctrl == "gpc-explicit")][0]
        assert abs(ji / je - 1.0) <= 0.02
        r1 = s["r1_matched"][at & (ctrl == "gpc-implicit")][0]
        assert 0.0 < r1 < 1.0
        assert math.isnan(s["r1_matched"][at & (ctrl == "gpc-explicit")][0])
        ratio = s["match_j_y_ratio"][at & (ctrl == "gpc-implicit")][0]
        assert ratio == pytest.approx(ji / je, rel=1e-12)
    with pytest.raises(ridectl.SimulationError, match="match_response_to"):
        ridectl.sweep(tmp_path / "exp.toml", match_response_to="pid")
    with pytest.raises(ridectl.SimulationError, match="response_match.to"):
        ridectl.sweep(tmp_path / "exp.toml", match_response_to="skyhook")


def test_bgpc_coefficient_form_beats_the_stock_vehicle(tmp_path):
    """bGPC in damping coefficients on the MR damper (issue 19): from Python, through the
    experiment's [bgpc] section, below the stock vehicle's driver acceleration on Perryman 3;
    a bad [bgpc] setting names its field."""
    exp = tmp_path / "bgpc.toml"
    exp.write_text(
        '[sweep]\nroads = ["perryman3"]\nspeeds_kmh = [40]\nrun_length_m = 100.0\n'
        'controllers = ["bgpc"]\nlog_speeds_kmh = []\n[bgpc]\nvariant = "preview"\npasses = 1\n'
    )
    s = ridectl.sweep(exp)
    assert list(s["controller"]) == ["passive", "bgpc"]
    stock, bgpc = s["rms_driver_accel_mps2"]
    assert bgpc < 0.85 * stock, (bgpc, stock)
    bad = tmp_path / "bad_bgpc.toml"
    bad.write_text('[sweep]\ncontrollers = ["bgpc"]\n[bgpc]\npasses = 0\n')
    with pytest.raises(ridectl.SimulationError, match=r"bgpc\.passes"):
        ridectl.sweep(bad)
    bad.write_text('[sweep]\ncontrollers = ["bgpc"]\n[bgpc]\nform = "force"\n')
    with pytest.raises(ridectl.SimulationError, match="form"):
        ridectl.sweep(bad)
