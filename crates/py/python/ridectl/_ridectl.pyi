# Hand-kept stubs of the extension module ridectl._ridectl (crates/py/src/*.rs).
# Keep in step with the Rust signatures; tests/python/test_stubs.py checks the names.
from __future__ import annotations

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
F64Array = npt.NDArray[np.float64]
StrPath = Union[str, "PathLike[str]"]

__version__: str

class RidectlError(Exception): ...
class IdentificationError(RidectlError, ValueError): ...
class ControlError(RidectlError, ValueError): ...
class VehicleError(RidectlError, ValueError): ...
class RoadError(RidectlError, ValueError): ...
class DamperError(RidectlError, ValueError): ...
class SimulationError(RidectlError, ValueError): ...

class FitReport:
    @property
    def windows(self) -> int: ...
    @property
    def n_regressors(self) -> int: ...
    @property
    def rank(self) -> int: ...
    @property
    def rank_deficient(self) -> bool: ...
    @property
    def condition_estimate(self) -> float: ...
    @property
    def solver(self) -> str: ...
    @property
    def residual_rms(self) -> F64Array: ...
    @property
    def fit(self) -> F64Array: ...
    @property
    def ridge(self) -> float: ...
    def to_dict(self) -> Dict[str, Any]: ...

class ArxModel:
    @staticmethod
    def from_coefficients(
        alpha: ArrayLike,
        beta: ArrayLike,
        gamma: Optional[ArrayLike] = None,
        eta: Optional[ArrayLike] = None,
        coupling: Optional[Sequence[int]] = None,
        offset: Optional[ArrayLike] = None,
    ) -> ArxModel: ...
    @property
    def order(self) -> int: ...
    @property
    def n_outputs(self) -> int: ...
    @property
    def n_controls(self) -> int: ...
    @property
    def n_disturbances(self) -> int: ...
    @property
    def coupling(self) -> List[int]: ...
    @property
    def is_bilinear(self) -> bool: ...
    @property
    def alpha(self) -> F64Array: ...
    @property
    def beta(self) -> F64Array: ...
    @property
    def gamma(self) -> Optional[F64Array]: ...
    @property
    def eta(self) -> Optional[F64Array]: ...
    @property
    def offset(self) -> F64Array: ...
    @property
    def fit(self) -> Optional[FitReport]: ...
    @property
    def metadata(self) -> Dict[str, Any]: ...
    def predict(self, u: ArrayLike, y: ArrayLike, d: Optional[ArrayLike] = None) -> F64Array: ...
    def simulate(
        self, u: ArrayLike, y0: Optional[ArrayLike] = None, d: Optional[ArrayLike] = None
    ) -> F64Array: ...
    def markov(self, count: int) -> F64Array: ...
    def disturbance_markov(self, count: int) -> Optional[F64Array]: ...
    def coefficients(self) -> Dict[str, Optional[F64Array]]: ...
    def to_json(self) -> str: ...
    @staticmethod
    def from_json(text: str) -> ArxModel: ...
    def save(self, path: StrPath) -> None: ...
    @classmethod
    def load(cls, path: StrPath) -> ArxModel: ...

def identify(
    u: ArrayLike,
    y: ArrayLike,
    d: Optional[ArrayLike] = None,
    order: int = 8,
    *,
    direct_control: bool = True,
    direct_disturbance: bool = True,
    bilinear: Optional[Sequence[int]] = None,
    ridge: Optional[float] = None,
    remove_mean: bool = False,
    method: str = "auto",
    segments: Optional[ArrayLike] = None,
    sample_time_s: Optional[float] = None,
    output_names: Optional[Sequence[str]] = None,
    control_names: Optional[Sequence[str]] = None,
    disturbance_names: Optional[Sequence[str]] = None,
) -> ArxModel: ...

Weight = Union[float, ArrayLike]

class Gpc:
    def __init__(
        self,
        model: ArxModel,
        variant: str = "preview",
        hp: int = 8,
        hc: int = 8,
        hd: int = 8,
        q: Optional[Weight] = None,
        r: Optional[Weight] = None,
        *,
        beyond_control: str = "zero",
        warm_up: str = "zero-command",
        future_disturbance: str = "hold",
    ) -> None: ...
    def step(
        self,
        y_prev: ArrayLike,
        d_prev: Optional[ArrayLike] = None,
        d_preview: Optional[ArrayLike] = None,
    ) -> F64Array: ...
    def run(
        self,
        y_prev_rows: ArrayLike,
        d_prev_rows: Optional[ArrayLike] = None,
        d_preview_rows: Optional[ArrayLike] = None,
    ) -> F64Array: ...
    def set_applied(self, u: ArrayLike) -> None: ...
    def reset(self) -> None: ...
    def gains(self) -> Dict[str, F64Array]: ...
    def export_json(self) -> str: ...
    def export(self, path: StrPath) -> List[str]: ...
    @property
    def settings(self) -> Dict[str, Any]: ...
    @property
    def variant(self) -> str: ...
    @property
    def order(self) -> int: ...
    @property
    def n_outputs(self) -> int: ...
    @property
    def n_controls(self) -> int: ...
    @property
    def n_disturbances(self) -> int: ...
    @property
    def preview(self) -> int: ...
    @property
    def status(self) -> str: ...

class BilinearGpc:
    def __init__(
        self,
        model: ArxModel,
        hp: int = 8,
        hc: int = 8,
        q: Optional[Weight] = None,
        r: Optional[Weight] = None,
        *,
        method: str = "gauss-newton",
        fixed_point_iterations: int = 0,
        max_iterations: int = 5,
        tolerance: float = 1e-4,
        beyond_control: str = "zero",
        warm_up: str = "zero-command",
    ) -> None: ...
    def step(self, y_prev: ArrayLike) -> F64Array: ...
    def run(self, y_prev_rows: ArrayLike) -> F64Array: ...
    def set_applied(self, u: ArrayLike) -> None: ...
    def reset(self) -> None: ...
    def prediction(self) -> Dict[str, F64Array]: ...
    @property
    def status(self) -> str: ...
    @property
    def iterations(self) -> Optional[int]: ...
    @property
    def predicted_outputs(self) -> F64Array: ...
    @property
    def future_commands(self) -> F64Array: ...

class ConstrainedGpc:
    def __init__(
        self,
        model: ArxModel,
        u_min: ArrayLike,
        u_max: ArrayLike,
        variant: str = "preview",
        hp: int = 8,
        hc: int = 8,
        hd: int = 8,
        q: Optional[Weight] = None,
        r: Optional[Weight] = None,
        *,
        rate_max: Optional[ArrayLike] = None,
        passivity: Optional[Dict[str, Any]] = None,
        handling: str = "qp",
        qp_solver: str = "dual-active-set",
        qp_max_iter: int = 50,
        qp_tolerance: float = 1e-8,
        qp_check_tolerance: float = 1e-6,
        beyond_control: str = "zero",
        warm_up: str = "zero-command",
        future_disturbance: str = "hold",
        move_blocks: Optional[List[int]] = None,
        output_bounds: Optional[Dict[int, float]] = None,
        slack_penalty: float = 1e4,
        constraint_stride: int = 1,
        constraint_horizon: Optional[int] = None,
    ) -> None: ...
    def step(
        self,
        y_prev: ArrayLike,
        d_prev: Optional[ArrayLike] = None,
        d_preview: Optional[ArrayLike] = None,
        stroke_velocity: Optional[ArrayLike] = None,
    ) -> F64Array: ...
    def run(
        self,
        y_prev_rows: ArrayLike,
        d_prev_rows: Optional[ArrayLike] = None,
        d_preview_rows: Optional[ArrayLike] = None,
        stroke_velocity_rows: Optional[ArrayLike] = None,
    ) -> F64Array: ...
    def set_applied(self, u: ArrayLike) -> None: ...
    def reset(self) -> None: ...
    def gains(self) -> Dict[str, F64Array]: ...
    @property
    def status(self) -> str: ...
    @property
    def output_slack(self) -> F64Array: ...
    @property
    def iterations(self) -> Optional[int]: ...
    @property
    def solver_status(self) -> Optional[str]: ...
    @property
    def future_commands(self) -> F64Array: ...

class Road:
    @staticmethod
    def flat() -> Road: ...
    @staticmethod
    def sine(amplitude_m: float = 0.10, wavelength_m: float = 10.0, lead_in_m: float = 30.0) -> Road: ...
    @staticmethod
    def curb(
        height_m: float = 0.10,
        start_m: float = 30.0,
        end_m: float = 40.0,
        envelope_length_m: Optional[float] = None,
    ) -> Road: ...
    @staticmethod
    def iso8608(
        cls: str = "C",
        length_m: float = 250.0,
        seed: int = 0,
        *,
        dx_m: Optional[float] = None,
        n_min_cycles_per_m: Optional[float] = None,
        n_max_cycles_per_m: Optional[float] = None,
        track_width_m: Optional[float] = None,
        fade_in_m: Optional[float] = None,
        waviness: Optional[float] = None,
    ) -> Road: ...
    @staticmethod
    def perryman3_surrogate(seed: int = 3) -> Road: ...
    @staticmethod
    def load(path: StrPath) -> Road: ...
    @staticmethod
    def from_arrays(
        distance_m: ArrayLike, left_m: ArrayLike, right_m: Optional[ArrayLike] = None
    ) -> Road: ...
    def heights(self, x_m: ArrayLike, track: str = "left") -> Any: ...
    def slopes(self, x_m: ArrayLike, track: str = "left") -> Any: ...
    @property
    def tabulated(self) -> bool: ...
    def table(self) -> Optional[Tuple[F64Array, F64Array, F64Array]]: ...
    def to_csv(self, path: StrPath, *, length_m: Optional[float] = None, dx_m: float = 0.05) -> None: ...

Sensors = Union[None, str, Sequence[Union[str, Tuple[str, str], Tuple[str, str, float]]]]

class Plant:
    def step(
        self,
        force: ArrayLike,
        road: Optional[Road] = None,
        speed_kmh: Optional[float] = None,
        *,
        start_m: float = 0.0,
    ) -> F64Array: ...
    def simulate(
        self,
        road: Optional[Road] = None,
        speed_kmh: float = 40.0,
        duration_s: Optional[float] = None,
        forces: Optional[ArrayLike] = None,
        *,
        reset: bool = True,
        start_m: float = 0.0,
    ) -> Dict[str, Any]: ...
    def reset(self) -> None: ...
    @property
    def state(self) -> F64Array: ...
    @state.setter
    def state(self, x: ArrayLike) -> None: ...
    @property
    def time_s(self) -> float: ...
    @property
    def control_period_s(self) -> float: ...
    @property
    def substeps(self) -> int: ...
    @property
    def n_corners(self) -> int: ...
    @property
    def n_states(self) -> int: ...
    @property
    def sensor_names(self) -> List[str]: ...
    @property
    def params(self) -> Dict[str, Any]: ...
    @property
    def static_wheel_loads_n(self) -> List[float]: ...
    def outputs(self) -> F64Array: ...
    def quantity(self, name: str) -> float: ...
    def linearize(self) -> Dict[str, Any]: ...

class QuarterCar(Plant):
    def __init__(
        self,
        preset: str = "hmmwv_modified_front",
        *,
        toml: Optional[StrPath] = None,
        control_period_s: float = 0.01,
        substeps: int = 10,
        sensors: Sensors = None,
        **overrides: Any,
    ) -> None: ...

class FullCar(Plant):
    def __init__(
        self,
        preset: str = "hmmwv_modified",
        *,
        toml: Optional[StrPath] = None,
        control_period_s: float = 0.01,
        substeps: int = 10,
        sensors: Sensors = None,
        **overrides: Any,
    ) -> None: ...
    @property
    def wheelbase_m(self) -> float: ...

def presets() -> Dict[str, List[str]]: ...

class MrDamper:
    def __init__(
        self,
        preset: str = "hmmwv_bidirectional",
        *,
        pre_yield_stroke_m: Optional[float] = None,
        force_scale: Optional[float] = None,
    ) -> None: ...
    def force(self, x: ArrayLike, v: ArrayLike, current: ArrayLike) -> Any: ...
    def inverse(self, force: ArrayLike, v: ArrayLike, x: Optional[ArrayLike] = None) -> Any: ...
    def force_bounds(self, v: ArrayLike, x: Optional[ArrayLike] = None) -> Tuple[Any, Any]: ...
    @property
    def current_limits(self) -> Tuple[float, float]: ...
    @property
    def cancelling_current_a(self) -> Optional[float]: ...
    @property
    def preset(self) -> str: ...
    def yield_force(self, current: ArrayLike) -> Any: ...
    @property
    def params(self) -> Dict[str, Any]: ...
    def characterize(
        self,
        amplitude_m: float,
        frequency_hz: float,
        current_a: float,
        *,
        warmup_cycles: int = 2,
        samples_per_cycle: int = 400,
        max_step_s: float = 2e-5,
    ) -> Dict[str, Any]: ...
    def force_ratios(
        self, v: float, current_max: Optional[float] = None, current_cancel: Optional[float] = None
    ) -> Dict[str, float]: ...


def sweep(
    config: str | PathLike[str] | None = None,
    *,
    out: str | PathLike[str] | None = None,
    speeds_kmh: Sequence[float] | None = None,
    roads: Sequence[str] | None = None,
    controllers: Sequence[str] | None = None,
    log_speeds_kmh: Sequence[float] | None = None,
    threads: int = 0,
    adaptive: bool = False,
    match_response_to: str | None = None,
) -> dict[str, Any]:
    """Run a speed sweep (``ridectl sweep``): the summary as a dict of column -> numpy array
    (``road`` and ``controller`` as lists of str); with ``out``, write every output file.

    ``controllers`` takes the names of ``ridectl presets``: ``passive``, ``skyhook``,
    ``gpc-implicit``, ``gpc-explicit``, ``gpc-preview``, ``gpc-constrained``, ``bgpc``,
    ``gpc-ride`` and the semi-active baselines ``mr-min``, ``mr-max`` (the MR damper at
    -1 / +1.5 A), ``groundhook`` and ``sh-add`` (mixed skyhook-ADD); their gains are the
    experiment's ``[skyhook]``, ``[groundhook]`` and ``[sh_add]`` sections.

    The keys are the ``summary.csv`` columns. Ride metrics at the driver's floor point
    (``[metrics] driver_x_m`` / ``driver_y_m``, default 0.8 m ahead, 0.5 m left of the CG):
    ``absorbed_power_w`` (W), ``iso_aw_mps2`` (m/s²), ``vdv_mps175`` (m/s^1.75),
    ``peak_driver_accel_mps2`` (m/s², NRMM obstacle limit 2.5 g), ``rms_driver_accel_mps2``
    (m/s²); at the CG: ``rms_body_accel_mps2``, ``absorbed_power_cg_w``, ``iso_aw_cg_mps2``,
    ``vdv_cg_mps175``. On the MR damper (``[actuator] kind = "mr-damper"``) ``gpc-ride`` is
    the semi-active ride law (``[ride] semi_active_*``, ``docs/semi-active.md``); ``bgpc`` always
    drives the MR damper and by default commands each damper's coefficient on a model of the MR
    vehicle (``[bgpc] form``, ``variant``, ``passes``, ``r1``; ``docs/semi-active.md`` §7). Contact, the largest over
    the corners: ``stop_contact_fraction`` and ``lift_off_fraction`` (0 … 1),
    ``peak_stop_force_n`` (N).

    ``match_response_to`` (e.g. ``"gpc-explicit"``, as ``[response_match] to``) runs the
    report's response-matched protocol (§6.2): every other linear GPC controller gets, per
    road and speed, the control weight ``r1_matched`` (1/N²) whose J_y matches that
    controller's within ``[response_match] tolerance`` (default 2 %); ``match_j_y_ratio`` is
    J_y / target. Both are NaN on rows that were not matched."""
    ...

def reproduce(
    out: str | PathLike[str] = "report", *, quick: bool = False, threads: int = 0
) -> list[dict[str, Any]]:
    """Reproduce the report (``ridectl reproduce``) into ``out``; return the claims table as
    dicts with ``id``, ``claim``, ``measured``, ``rule`` (the pass rule), ``verdict``
    ("agree" | "disagree"), ``reason`` and ``counter_experiments`` (a list of str: each
    a suspected cause removed and the verdict the rule gives then)."""
    ...
