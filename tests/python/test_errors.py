"""Every error path raises a ridectl exception (or TypeError/OSError), never a panic."""

from __future__ import annotations

import numpy as np
import pytest

import ridectl
from ridectl import (ControlError, DamperError, IdentificationError, RidectlError,
                     RoadError, VehicleError)


def test_hierarchy():
    for cls in (IdentificationError, ControlError, VehicleError, RoadError, DamperError):
        assert issubclass(cls, RidectlError) and issubclass(cls, ValueError)
        assert cls.__module__ == "ridectl"
    assert issubclass(RidectlError, Exception) and not issubclass(RidectlError, ValueError)


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    return rng.normal(size=(200, 1)), rng.normal(size=(200, 2)), rng.normal(size=(200, 1))


@pytest.fixture(scope="module")
def model(data):
    u, y, d = data
    return ridectl.identify(u, y, d, order=2)


# --- identification -------------------------------------------------------------------

@pytest.mark.parametrize(
    "kwargs, cls, words",
    [
        (dict(u=np.ones((200, 1), complex)), TypeError, ["u", "real numbers"]),
        (dict(u=[["a"]] * 200), TypeError, ["u", "real numbers"]),
        (dict(u=[[1.0, 2.0], [3.0]]), TypeError, ["u"]),
        (dict(u=np.zeros((200, 1, 1))), IdentificationError, ["u", "1-D or 2-D"]),
        (dict(u=np.zeros((150, 1))), IdentificationError, ["u", "150", "rows"]),
        (dict(order=0), IdentificationError, ["order"]),
        (dict(method="svd"), IdentificationError, ["method", "svd"]),
        (dict(ridge=-1.0), IdentificationError, ["ridge"]),
        (dict(bilinear=[5]), IdentificationError, ["bilinear_outputs"]),
        (dict(segments=np.zeros(10)), IdentificationError, ["segments", "10"]),
        (dict(order=60), IdentificationError, ["too few samples"]),
        (dict(u=np.zeros((200, 1))), IdentificationError, ["persistently exciting", "u[0]"]),
    ],
)
def test_identify_errors(data, kwargs, cls, words):
    u, y, d = data
    args = dict(u=u, y=y, d=d, order=2)
    args.update(kwargs)
    with pytest.raises(cls) as e:
        ridectl.identify(**args)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


def test_identify_nan_names_array_row_and_column(data):
    u, y, d = data
    y = y.copy()
    y[17, 1] = np.nan
    with pytest.raises(IdentificationError, match=r"NaN in y .* row 17, column 1"):
        ridectl.identify(u, y, d, order=2)


def test_model_errors(model, tmp_path, data):
    u, y, d = data
    with pytest.raises(IdentificationError, match="invalid model JSON"):
        ridectl.ArxModel.from_json("{}")
    with pytest.raises(FileNotFoundError):
        ridectl.ArxModel.load(tmp_path / "missing.json")
    with pytest.raises(IdentificationError, match="d"):
        model.predict(u, y)  # the model has disturbances
    with pytest.raises(IdentificationError, match="y0"):
        model.simulate(u, np.zeros((2, 3)), d)
    with pytest.raises(IdentificationError, match="2 β matrices given, order 2 needs 3"):
        ridectl.ArxModel.from_coefficients(np.zeros((2, 1, 1)), np.zeros((2, 1, 1)))
    with pytest.raises(IdentificationError, match="alpha"):
        ridectl.ArxModel.from_coefficients(np.zeros((2, 1)), np.zeros((3, 1, 1)))


# --- control ----------------------------------------------------------------------------

@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(variant="magic"), ["variant", "magic"]),
        (dict(hc=9), ["hc"]),
        (dict(hd=9), ["hd"]),
        (dict(q=[1.0, 2.0, 3.0]), ["q1", "3 diagonal entries"]),
        (dict(q=[[1.0, 2.0], [0.0, 1.0]]), ["q1", "symmetric"]),
        (dict(r=0.0), ["r1", "positive"]),
        (dict(q=None), ["q=None", "diag(50, 10, 1)"]),
        (dict(beyond_control="later"), ["beyond_control"]),
        (dict(warm_up="never"), ["warm_up"]),
    ],
)
def test_gpc_design_errors(model, kwargs, words):
    args = dict(q=[1.0, 1.0])
    args.update(kwargs)
    with pytest.raises(ControlError) as e:
        ridectl.Gpc(model, **args)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


def test_gpc_step_errors(data, model):
    u, y, d = data
    implicit = ridectl.identify(u, y, order=2)
    with pytest.raises(ControlError, match="needs a model with measured disturbances"):
        ridectl.Gpc(implicit, "preview", q=1.0)
    ctl = ridectl.Gpc(model, q=1.0, hp=4, hc=4, hd=3)
    with pytest.raises(ControlError, match="y_prev has 3 entries, expected 2"):
        ctl.step([1.0, 2.0, 3.0], [0.0], np.zeros(3))
    with pytest.raises(ControlError, match=r"y_prev\[1\] is not finite"):
        ctl.step([1.0, np.inf], [0.0], np.zeros(3))
    with pytest.raises(ControlError, match="d_prev is required"):
        ctl.step([1.0, 2.0])
    with pytest.raises(ControlError, match="d_preview has 2 entries, expected 3"):
        ctl.step([1.0, 2.0], [0.0], [0.0, 0.0])
    with pytest.raises(TypeError, match="y_prev"):
        ctl.step("ab", [0.0], np.zeros(3))
    with pytest.raises(ControlError, match="d_prev_rows has 5 rows"):
        ctl.run(np.zeros((4, 2)), np.zeros((5, 1)), np.zeros((4, 3)))
    with pytest.raises(ControlError, match="row 2: y_prev.*not finite"):
        bad = np.zeros((4, 2))
        bad[2, 0] = np.nan
        ctl.run(bad, np.zeros((4, 1)), np.zeros((4, 3)))
    with pytest.raises(ControlError, match="hp: at most 1000"):
        ridectl.Gpc(model, q=1.0, hp=10**6, hc=1, hd=0)
    with pytest.raises(IdentificationError, match="count must be at most"):
        model.markov(10**9)
    with pytest.raises(ControlError, match="applied command"):
        ctl.set_applied([1.0, 2.0])
    ctl.reset()
    assert ctl.step([0.0, 0.0], [0.0], np.zeros(3)).shape == (1,)


def test_constrained_and_bilinear_errors(data, model):
    u, y, d = data
    with pytest.raises(ControlError, match="u_min/u_max"):
        ridectl.ConstrainedGpc(model, 1.0, -1.0, q=1.0)
    with pytest.raises(ControlError, match="u_min must be a scalar or hold 1"):
        ridectl.ConstrainedGpc(model, [-1.0, -1.0], 1.0, q=1.0)
    with pytest.raises(ControlError, match="unknown key"):
        ridectl.ConstrainedGpc(model, -1.0, 1.0, q=1.0, passivity={"c_of": 1.0})
    with pytest.raises(ControlError, match="handling"):
        ridectl.ConstrainedGpc(model, -1.0, 1.0, q=1.0, handling="ignore")
    passive = ridectl.ConstrainedGpc(
        model, -1e4, 1e4, "explicit", q=1.0,
        passivity={"c_off": 100.0, "f_controllable": 1000.0})
    with pytest.raises(ControlError, match="stroke_velocity is required"):
        passive.step([0.0, 0.0], [0.0])
    with pytest.raises(ControlError, match="implicit-disturbance law"):
        ridectl.BilinearGpc(model, q=1.0)
    bil = ridectl.identify(u, y, order=2, bilinear=[0])
    with pytest.raises(ControlError, match="method"):
        ridectl.BilinearGpc(bil, q=1.0, method="newton")
    with pytest.raises(ControlError, match="tolerance"):
        ridectl.BilinearGpc(bil, q=1.0, tolerance=0.0)


# --- vehicle, road, damper --------------------------------------------------------------

def test_vehicle_errors(tmp_path):
    with pytest.raises(VehicleError, match="unknown quarter-car preset"):
        ridectl.QuarterCar("hmmwv")
    with pytest.raises(VehicleError, match="unknown full-car preset"):
        ridectl.FullCar("tank")
    with pytest.raises(VehicleError, match="unknown vehicle parameter \"sprung_mass\""):
        ridectl.QuarterCar(sprung_mass=1.0)
    with pytest.raises(VehicleError, match="unknown vehicle parameter \"suspension.spring\""):
        ridectl.QuarterCar(suspension={"spring": 1.0})
    with pytest.raises(VehicleError, match="sprung_mass_kg"):
        ridectl.QuarterCar(sprung_mass_kg=-5.0)
    with pytest.raises(VehicleError, match="control_period_s"):
        ridectl.QuarterCar(control_period_s=0.0)
    with pytest.raises(VehicleError, match="unknown quantity"):
        ridectl.QuarterCar(sensors=["pitch_angle"])
    with pytest.raises(VehicleError, match="sensors"):
        ridectl.QuarterCar(sensors=["pitch"])  # a quarter car has no pitch
    with pytest.raises(VehicleError, match="cannot open parameter file"):
        ridectl.FullCar(toml=tmp_path / "none.toml")
    qc = ridectl.QuarterCar()
    with pytest.raises(VehicleError, match="force has 2 entries"):
        qc.step([1.0, 2.0])
    with pytest.raises(VehicleError, match="not finite"):
        qc.step([np.nan])
    with pytest.raises(VehicleError, match="speed_kmh"):
        qc.step([0.0], ridectl.Road.sine())
    with pytest.raises(VehicleError, match="give duration_s or forces"):
        qc.simulate()
    with pytest.raises(VehicleError, match="forces has 2 columns"):
        qc.simulate(forces=np.zeros((10, 2)))
    with pytest.raises(VehicleError, match=r"forces\[3, 0\] is not finite"):
        f = np.zeros((10, 1))
        f[3] = np.inf
        qc.simulate(forces=f)
    with pytest.raises(VehicleError, match="disagree|duration_s gives"):
        qc.simulate(duration_s=1.0, forces=np.zeros((10, 1)))
    with pytest.raises(VehicleError, match="more than 2000000 in one call"):
        qc.simulate(duration_s=1e5)
    with pytest.raises(VehicleError, match="state has 3 entries"):
        qc.state = [0.0, 0.0, 0.0]
    with pytest.raises(VehicleError, match="speed_kmh must be finite"):
        qc.simulate(ridectl.Road.sine(), -1.0, duration_s=1.0)
    wild = ridectl.QuarterCar()
    wild.state = [1e308, -1e308, 0.0, 0.0]
    with pytest.raises(VehicleError, match="step 0: state diverged"):
        wild.simulate(duration_s=0.1, reset=False)
    assert wild.state[0] == 1e308  # the plant keeps its last finite state


def test_road_errors(tmp_path):
    with pytest.raises(RoadError, match="wavelength_m"):
        ridectl.Road.sine(wavelength_m=0.0)
    with pytest.raises(RoadError, match="end_m"):
        ridectl.Road.curb(start_m=40.0, end_m=30.0)
    with pytest.raises(RoadError, match="ISO 8608 class"):
        ridectl.Road.iso8608("Z")
    with pytest.raises(RoadError, match="length_m"):
        ridectl.Road.iso8608("C", length_m=-1.0)
    with pytest.raises(RoadError, match="cannot read"):
        ridectl.Road.load(tmp_path / "missing.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("distance_m,left_m\n0,0\n0,1\n")
    with pytest.raises(RoadError, match="bad.csv:3:"):
        ridectl.Road.load(bad)
    with pytest.raises(RoadError, match="track"):
        ridectl.Road.sine().heights([1.0], track="middle")
    with pytest.raises(RoadError, match="length_m is needed"):
        ridectl.Road.sine().to_csv(tmp_path / "s.csv")
    with pytest.raises(RoadError, match="at least two"):
        ridectl.Road.from_arrays([0.0], [0.0])


def test_damper_errors():
    with pytest.raises(DamperError, match="unknown MR damper preset"):
        ridectl.MrDamper("lord")
    with pytest.raises(DamperError, match="pre_yield_stroke_m"):
        ridectl.MrDamper(pre_yield_stroke_m=-1.0)
    with pytest.raises(DamperError, match="spencer_1997 preset only"):
        ridectl.MrDamper(force_scale=2.0)
    d = ridectl.MrDamper()
    with pytest.raises(DamperError, match=r"v\[1\] \(flat index\) is not finite"):
        d.force(0.0, [0.1, np.nan], 0.0)
    with pytest.raises(DamperError, match="current is not finite"):
        d.force(0.0, 0.1, np.inf)
    with pytest.raises(TypeError, match="broadcast"):
        d.force([0.0, 1.0], [0.1, 0.2, 0.3], 0.0)
    with pytest.raises(DamperError, match="amplitude"):
        d.characterize(0.0, 1.0, 0.0)
    with pytest.raises(DamperError, match="samples_per_cycle"):
        d.characterize(0.01, 1.0, 0.0, samples_per_cycle=10**9)
    with pytest.raises(DamperError, match="yield_force"):
        ridectl.MrDamper("rd_8040_1_tanh").yield_force(0.5)
