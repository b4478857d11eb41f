//! The 2-DOF quarter car of docs/design.md §9.3.

use crate::corner::CornerModel;
use crate::error::{ParamError, SensorError, StepError};
use crate::force_element::{ELEMENT_STATES, ElementState, ForceElement};
use crate::full_car::linearize_with;
use crate::integrate::{Integrator, rk4_step_between};
use crate::linear::LinearModel;
use crate::params::QuarterCarParams;
use crate::plant::{Plant, Quantity, check_inputs};
use crate::road::WheelRoad;
use crate::sensors::SensorModel;
use nalgebra::SVector;

/// Number of vehicle states.
pub const QUARTER_CAR_STATES: usize = 4;
const NX: usize = QUARTER_CAR_STATES + ELEMENT_STATES;
type X = SVector<f64, NX>;

#[derive(Debug, Clone, Copy, Default)]
struct Aux {
    accel: [f64; 2],
    tire: f64,
    susp: f64,
    element: f64,
    road: f64,
}

/// The quarter car: sprung mass m_s on a suspension (spring with travel limits and bump
/// stops, passive damper, actuator and optional force element in parallel) over an
/// unsprung mass m_u on a tire spring and damper that lifts off.
///
/// State layout (`state()`, deviations from static equilibrium, SI): `[z_s, z_u, ż_s, ż_u]`.
/// `m_s z̈_s = F`, `m_u z̈_u = −F + F_t`, with `F` the suspension force on the body and
/// `F_t = max(−W, k_t (z_r − z_u) + c_t (ż_r − ż_u))`. It is the front-left corner of a
/// [`WheelRoad`] (road index 0).
///
/// ```
/// use vehicle_dyn::{Plant, QuarterCar, QuarterCarParams, road::FlatRoad};
/// let mut qc = QuarterCar::new(&QuarterCarParams::hmmwv_modified_front(), Default::default()).unwrap();
/// qc.step(&FlatRoad, &[1000.0], &mut []).unwrap();
/// assert!(qc.stroke_m(0).unwrap() > 0.0); // an upward force on the body extends the strut
/// ```
#[derive(Debug, Clone)]
pub struct QuarterCar {
    params: QuarterCarParams,
    corner: CornerModel,
    integrator: Integrator,
    steps: u64,
    x: X,
    aux: Aux,
}

impl QuarterCar {
    /// Build from validated parameters and integration settings, at static equilibrium.
    pub fn new(params: &QuarterCarParams, integrator: Integrator) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            corner: CornerModel::new(
                &params.suspension,
                &params.tire,
                params.unsprung_mass_kg,
                params.static_wheel_load_n(),
            ),
            params: params.clone(),
            integrator,
            steps: 0,
            x: X::zeros(),
            aux: Aux::default(),
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &QuarterCarParams {
        &self.params
    }

    #[inline]
    fn deriv(
        &self,
        x: &X,
        zr: f64,
        vzr: f64,
        u: f64,
        element: Option<&dyn ForceElement>,
        linear: bool,
    ) -> (X, Aux) {
        let mut dx = X::zeros();
        let s = x[0] - x[1];
        let v = x[2] - x[3];
        let mut f = self.corner.suspension_force_n(s, v, linear) + u;
        let mut fe = 0.0;
        if let Some(e) = element {
            let mut st: ElementState = [0.0; ELEMENT_STATES];
            st.copy_from_slice(&x.as_slice()[QUARTER_CAR_STATES..]);
            let mut rate: ElementState = [0.0; ELEMENT_STATES];
            fe = e.evaluate(s, v, &st, &mut rate);
            for k in 0..ELEMENT_STATES {
                dx[QUARTER_CAR_STATES + k] = rate[k];
            }
        }
        f += fe;
        let ft = self.corner.tire_force_n(zr - x[1], vzr - x[3], linear);
        dx[0] = x[2];
        dx[1] = x[3];
        dx[2] = f / self.params.sprung_mass_kg;
        dx[3] = (ft - f) / self.params.unsprung_mass_kg;
        (
            dx,
            Aux {
                accel: [dx[2], dx[3]],
                tire: ft,
                susp: f,
                element: fe,
                road: zr,
            },
        )
    }

    fn quantity_of(&self, x: &X, aux: &Aux, q: Quantity) -> Option<f64> {
        Some(match q {
            Quantity::Heave => x[0],
            Quantity::HeaveVelocity => x[2],
            Quantity::HeaveAccel => aux.accel[0],
            Quantity::Stroke(0) => x[0] - x[1],
            Quantity::StrokeVelocity(0) => x[2] - x[3],
            Quantity::BodyVelocityAtCorner(0) => x[2],
            Quantity::BodyAccelAtCorner(0) => aux.accel[0],
            Quantity::WheelVelocity(0) => x[3],
            Quantity::WheelHeave(0) => x[1],
            Quantity::WheelAccel(0) => aux.accel[1],
            Quantity::TireForce(0) => aux.tire,
            Quantity::WheelLoad(0) => (self.corner.static_load_n + aux.tire).max(0.0),
            Quantity::SuspensionForce(0) => aux.susp,
            Quantity::ElementForce(0) => aux.element,
            Quantity::StopForce(0) => self.corner.stop_force_n(x[0] - x[1]),
            Quantity::RoadHeight(0) => aux.road,
            _ => return None,
        })
    }
}

impl Plant for QuarterCar {
    fn n_corners(&self) -> usize {
        1
    }

    fn state(&self) -> &[f64] {
        &self.x.as_slice()[..QUARTER_CAR_STATES]
    }

    fn set_state(&mut self, x: &[f64]) -> Result<(), StepError> {
        if x.len() != QUARTER_CAR_STATES {
            return Err(StepError::Length {
                what: "state",
                expected: QUARTER_CAR_STATES,
                got: x.len(),
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(StepError::Diverged { t_s: self.time_s() });
        }
        self.x.as_mut_slice()[..QUARTER_CAR_STATES].copy_from_slice(x);
        self.aux = self.deriv(&self.x, 0.0, 0.0, 0.0, None, false).1;
        Ok(())
    }

    fn reset(&mut self) {
        self.x = X::zeros();
        self.steps = 0;
        self.aux = Aux::default();
    }

    fn time_s(&self) -> f64 {
        self.steps as f64 * self.integrator.control_period_s()
    }

    fn integrator(&self) -> Integrator {
        self.integrator
    }

    fn step(
        &mut self,
        road: &dyn WheelRoad,
        actuator_force_n: &[f64],
        elements: &mut [Option<&mut dyn ForceElement>],
    ) -> Result<(), StepError> {
        check_inputs(1, actuator_force_n, elements.len())?;
        let u = actuator_force_n[0];
        let t0 = self.time_s();
        let h = self.integrator.substep_s();
        let mut x = self.x;
        let st = elements
            .first()
            .and_then(|e| e.as_deref())
            .map_or([0.0; ELEMENT_STATES], |e| e.state());
        x.as_mut_slice()[QUARTER_CAR_STATES..].copy_from_slice(&st);
        let el: Option<&dyn ForceElement> = elements.first().and_then(|e| e.as_deref());
        let mut zr = [0.0; 1];
        let mut vzr = [0.0; 1];
        let mut cached_t = f64::NAN;
        for k in 0..self.integrator.substeps() {
            let tk = t0 + k as f64 * h;
            let tk1 = t0 + (k + 1) as f64 * h;
            x = rk4_step_between(
                |t, xs: &X| {
                    if t != cached_t {
                        road.sample(t, &mut zr, &mut vzr);
                        cached_t = t;
                    }
                    self.deriv(xs, zr[0], vzr[0], u, el, false).0
                },
                tk,
                tk1,
                &x,
            );
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(StepError::Diverged { t_s: t0 });
        }
        self.steps += 1;
        road.sample(self.time_s(), &mut zr, &mut vzr);
        self.aux = self.deriv(&x, zr[0], vzr[0], u, el, false).1;
        self.x = x;
        if let Some(Some(e)) = elements.first_mut() {
            let mut st = [0.0; ELEMENT_STATES];
            st.copy_from_slice(&x.as_slice()[QUARTER_CAR_STATES..]);
            e.set_state(&st);
        }
        Ok(())
    }

    fn quantity(&self, q: Quantity) -> Option<f64> {
        self.quantity_of(&self.x, &self.aux, q)
    }

    fn static_wheel_load_n(&self, corner: usize) -> Option<f64> {
        (corner == 0).then_some(self.corner.static_load_n)
    }

    fn linearize(&self, sensors: &SensorModel) -> Result<LinearModel, SensorError> {
        linearize_with(QUARTER_CAR_STATES, 1, sensors, |x, w, q| {
            let mut xs = X::zeros();
            xs.as_mut_slice()[..QUARTER_CAR_STATES].copy_from_slice(x);
            let (dx, aux) = self.deriv(&xs, w[1], w[2], w[0], None, true);
            let y = match q {
                Some(Quantity::WheelLoad(0)) => self.quantity_of(&xs, &aux, Quantity::TireForce(0)),
                Some(q) => self.quantity_of(&xs, &aux, q),
                None => Some(0.0),
            };
            (dx.as_slice()[..QUARTER_CAR_STATES].to_vec(), y)
        })
    }
}
