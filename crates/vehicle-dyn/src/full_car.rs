//! The 7-DOF full vehicle of docs/design.md §9.1 (ISO 8855 axes, small angles).

use crate::corner::{CornerModel, CornerModels4};
use crate::error::{ParamError, SensorError, StepError};
use crate::force_element::{ELEMENT_STATES, ElementState, ForceElement};
use crate::integrate::{Integrator, rk4_step_between, stage_times};
use crate::linear::LinearModel;
use crate::params::FullCarParams;
use crate::plant::{Plant, Quantity, check_inputs};
use crate::road::WheelRoad;
use crate::sensors::SensorModel;
use nalgebra::{DMatrix, SVector};

/// Number of vehicle states.
pub const FULL_CAR_STATES: usize = 14;
const NX: usize = FULL_CAR_STATES + 4 * ELEMENT_STATES;
/// Substeps whose road inputs the passive step looks up together (see `step_passive`).
const ROAD_BATCH: usize = 10;
type X = SVector<f64, NX>;

/// Quantities evaluated with a state derivative (end-of-step outputs).
#[derive(Debug, Clone, Copy, Default)]
struct Aux {
    accel: [f64; 7],
    tire: [f64; 4],
    susp: [f64; 4],
    element: [f64; 4],
    road: [f64; 4],
}

/// Body accelerations per axle force sum, the corners being at x = (a, a, −b, −b) and
/// y = (t_f/2, −t_f/2, t_r/2, −t_r/2): `θ̈ = (b/I_yy)(F_3 + F_4) − (a/I_yy)(F_1 + F_2)`,
/// `φ̈ = (t_f/2I_xx)(F_1 − F_2) + (t_r/2I_xx)(F_3 − F_4)`.
#[derive(Debug, Clone, Copy)]
struct BodyGain {
    /// 1/m, 1/kg.
    heave: f64,
    /// a/I_yy, 1/(kg·m).
    pitch_front: f64,
    /// b/I_yy, 1/(kg·m).
    pitch_rear: f64,
    /// t_f/(2 I_xx), 1/(kg·m).
    roll_front: f64,
    /// t_r/(2 I_xx), 1/(kg·m).
    roll_rear: f64,
}

/// The 7-DOF full vehicle: heave z, pitch θ (+ nose down), roll φ (+ left up) and four
/// wheel hops, corners FL, FR, RL, RR.
///
/// State layout (`state()`, 14 entries, deviations from static equilibrium, SI):
/// `[z, θ, φ, z_u1, z_u2, z_u3, z_u4, ż, θ̇, φ̇, ż_u1 … ż_u4]`.
/// Per corner i at (x_i, y_i): body point `z_si = z − x_i θ + y_i φ`, suspension force on
/// the body `F_i` (spring with bump stops, damper, actuator, force element, anti-roll bar),
/// tire force `F_ti = max(−W_i, k_t (z_ri − z_ui) + c_t (ż_ri − ż_ui))`, and
/// `m ż̈ = ΣF_i`, `I_yy θ̈ = −Σ x_i F_i`, `I_xx φ̈ = Σ y_i F_i`, `m_u z̈_ui = −F_i + F_ti`.
#[derive(Debug, Clone)]
pub struct FullCar {
    params: FullCarParams,
    corners: [CornerModel; 4],
    /// The same, transposed for the derivative.
    corner_models: CornerModels4,
    pos_x: [f64; 4],
    pos_y: [f64; 4],
    /// −k_arb/t² on the left corners, +k_arb/t² on the right, N/m.
    arb_signed: [f64; 4],
    body_gain: BodyGain,
    /// 1 / m_u1 … m_u4.
    inv_unsprung: [f64; 4],
    integrator: Integrator,
    steps: u64,
    x: X,
    aux: Aux,
}

impl FullCar {
    /// Build from validated parameters and integration settings, at static equilibrium.
    pub fn new(params: &FullCarParams, integrator: Integrator) -> Result<Self, ParamError> {
        params.validate()?;
        let w = params.static_wheel_loads_n();
        let (a, b) = (params.cg_to_front_axle_m, params.cg_to_rear_axle_m);
        let (tf, tr) = (params.track_front_m, params.track_rear_m);
        let corners = [
            CornerModel::from_corner(&params.front, w[0]),
            CornerModel::from_corner(&params.front, w[1]),
            CornerModel::from_corner(&params.rear, w[2]),
            CornerModel::from_corner(&params.rear, w[3]),
        ];
        let arb = [
            params.anti_roll_bar_front_nm_per_rad / (tf * tf),
            params.anti_roll_bar_rear_nm_per_rad / (tr * tr),
        ];
        Ok(Self {
            arb_signed: [-arb[0], arb[0], -arb[1], arb[1]],
            corner_models: CornerModels4::new(&corners),
            corners,
            pos_x: [a, a, -b, -b],
            pos_y: [0.5 * tf, -0.5 * tf, 0.5 * tr, -0.5 * tr],
            body_gain: BodyGain {
                heave: 1.0 / params.sprung_mass_kg,
                pitch_front: a / params.pitch_inertia_kgm2,
                pitch_rear: b / params.pitch_inertia_kgm2,
                roll_front: 0.5 * tf / params.roll_inertia_kgm2,
                roll_rear: 0.5 * tr / params.roll_inertia_kgm2,
            },
            inv_unsprung: [
                1.0 / params.front.unsprung_mass_kg,
                1.0 / params.front.unsprung_mass_kg,
                1.0 / params.rear.unsprung_mass_kg,
                1.0 / params.rear.unsprung_mass_kg,
            ],
            params: params.clone(),
            integrator,
            steps: 0,
            x: X::zeros(),
            aux: Aux::default(),
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &FullCarParams {
        &self.params
    }

    /// Corner positions (x_i, y_i) relative to the CG, m.
    pub fn corner_position_m(&self, corner: usize) -> Option<(f64, f64)> {
        Some((*self.pos_x.get(corner)?, self.pos_y[corner]))
    }

    /// State derivative; generic over the state length so that the passive case integrates
    /// only the 14 vehicle states (N = 14) and the element case the augmented 30 (N = NX).
    #[inline(always)]
    fn deriv<const N: usize, const AUX: bool>(
        &self,
        x: &SVector<f64, N>,
        zr: &[f64; 4],
        vzr: &[f64; 4],
        u: &[f64; 4],
        elements: &[Option<&mut dyn ForceElement>],
        linear: bool,
    ) -> (SVector<f64, N>, Aux) {
        let mut dx = SVector::<f64, N>::zeros();
        let mut aux = Aux::default();
        if AUX {
            aux.road = *zr;
        }
        // The sums are grouped into short chains of dependent operations: the velocity
        // terms (the last to come out of the previous RK4 stage) enter last, the corner
        // forces are summed per axle and the body gains are folded into the constants.
        // Summed left to right as in the type's doc, the passive step measured ~15 %
        // slower; the two orders differ by rounding only.
        let (z, th, ph) = (x[0], x[1], x[2]);
        let (vz, vth, vph) = (x[7], x[8], x[9]);
        let mut s = [0.0; 4];
        let mut v = [0.0; 4];
        for i in 0..4 {
            s[i] = (z - x[3 + i]) + (self.pos_y[i] * ph - self.pos_x[i] * th);
            v[i] = (vz - x[10 + i]) + (self.pos_y[i] * vph - self.pos_x[i] * vth);
        }
        let c = &self.corner_models;
        let spring = c.spring_force_n(&s, linear);
        let damper = c.damper_force_n(&v, linear);
        let tire = c.tire_force_n(
            &std::array::from_fn(|i| zr[i] - x[3 + i]),
            &std::array::from_fn(|i| vzr[i] - x[10 + i]),
            linear,
        );
        let mut f = [0.0; 4];
        for i in 0..4 {
            // Anti-roll bar: ∓ (k_arb / t²) (s_L − s_R) on the left / right corner.
            let axle = i / 2;
            let d = s[2 * axle] - s[2 * axle + 1];
            let mut fi = spring[i] + u[i] + self.arb_signed[i] * d;
            if N >= NX
                && let Some(Some(e)) = elements.get(i)
            {
                let off = FULL_CAR_STATES + i * ELEMENT_STATES;
                let mut st: ElementState = [0.0; ELEMENT_STATES];
                st.copy_from_slice(&x.as_slice()[off..off + ELEMENT_STATES]);
                let mut rate: ElementState = [0.0; ELEMENT_STATES];
                let fe = e.evaluate(s[i], v[i], &st, &mut rate);
                if AUX {
                    aux.element[i] = fe;
                }
                fi += fe;
                for k in 0..ELEMENT_STATES {
                    dx[off + k] = rate[k];
                }
            }
            fi += damper[i];
            let ft = tire[i];
            if AUX {
                aux.susp[i] = fi;
                aux.tire[i] = ft;
            }
            f[i] = fi;
            dx[10 + i] = (ft - fi) * self.inv_unsprung[i];
        }
        let g = &self.body_gain;
        let (front, rear) = (f[0] + f[1], f[2] + f[3]);
        dx[7] = (front + rear) * g.heave;
        dx[8] = rear * g.pitch_rear - front * g.pitch_front;
        dx[9] = (f[0] - f[1]) * g.roll_front + (f[2] - f[3]) * g.roll_rear;
        for k in 0..7 {
            dx[k] = x[7 + k];
        }
        if AUX {
            for k in 0..7 {
                aux.accel[k] = dx[7 + k];
            }
        }
        (dx, aux)
    }

    /// The passive step: RK4 over the 14 vehicle states only (no element states to carry).
    ///
    /// The road is looked up for a batch of substeps (all ten by default) in one call,
    /// before their stages: the lookups do not depend on the state, a dynamic call per
    /// lookup costs about as much as the lookup, and a call between stages makes every
    /// live vector register go through the stack. The end-time lookup of one substep serves
    /// the next one's start, the same number. The RK4 formula is `rk4_step_between`'s,
    /// written out because LLVM does not inline a closure over `deriv` into its four call
    /// sites there (not inlined, the step measured ~25 % slower).
    ///
    /// The body is compiled a second time with AVX (`crate::kernels`): the four corners'
    /// force laws and the state updates then run four lanes wide, with the same bits.
    fn step_passive(&mut self, road: &dyn WheelRoad, u: &[f64; 4]) -> Result<(), StepError> {
        crate::kernels::multiversioned(PassiveStep { car: self, road, u })
    }

    #[inline(always)]
    fn step_passive_body(&mut self, road: &dyn WheelRoad, u: &[f64; 4]) -> Result<(), StepError> {
        type Xp = SVector<f64, FULL_CAR_STATES>;
        let t0 = self.time_s();
        let h = self.integrator.substep_s();
        let n = self.integrator.substeps();
        let times = |k: usize| stage_times(t0 + k as f64 * h, t0 + (k + 1) as f64 * h);
        let mut x = Xp::from_column_slice(&self.x.as_slice()[..FULL_CAR_STATES]);
        // Road heights and velocities at the start of the batch, then at the midpoint and
        // end of each of its substeps.
        let mut zr = [[0.0; 4]; 2 * ROAD_BATCH + 1];
        let mut vzr = [[0.0; 4]; 2 * ROAD_BATCH + 1];
        road.sample(t0, &mut zr[0], &mut vzr[0]);
        let mut t_end = t0;
        let mut k0 = 0;
        while k0 < n {
            let m = (n - k0).min(ROAD_BATCH);
            let mut t = [0.0; 2 * ROAD_BATCH];
            for j in 0..m {
                let [_, tm, t1] = times(k0 + j);
                t[2 * j] = tm;
                t[2 * j + 1] = t1;
            }
            road.sample_times(
                &t[..2 * m],
                4,
                zr[1..].as_flattened_mut(),
                vzr[1..].as_flattened_mut(),
            );
            for j in 0..m {
                let [tk, _, tk1] = times(k0 + j);
                let f = |s: usize, xs: &Xp| {
                    let s = 2 * j + s;
                    self.deriv::<FULL_CAR_STATES, false>(xs, &zr[s], &vzr[s], u, &[], false)
                        .0
                };
                let hk = tk1 - tk;
                let k1 = f(0, &x);
                let k2 = f(1, &(x + k1 * (0.5 * hk)));
                let k3 = f(1, &(x + k2 * (0.5 * hk)));
                let k4 = f(2, &(x + k3 * hk));
                x += (k1 + (k2 + k3) * 2.0 + k4) * (hk / 6.0);
                t_end = tk1;
            }
            zr[0] = zr[2 * m];
            vzr[0] = vzr[2 * m];
            k0 += m;
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(StepError::Diverged { t_s: t0 });
        }
        self.steps += 1;
        let t1 = self.time_s();
        if t1 != t_end {
            road.sample(t1, &mut zr[0], &mut vzr[0]);
        }
        self.aux = self
            .deriv::<FULL_CAR_STATES, true>(&x, &zr[0], &vzr[0], u, &[], false)
            .1;
        self.x.as_mut_slice()[..FULL_CAR_STATES].copy_from_slice(x.as_slice());
        Ok(())
    }

    fn quantity_of(&self, x: &X, aux: &Aux, q: Quantity) -> Option<f64> {
        let corner = |i: usize| if i < 4 { Some(i) } else { None };
        Some(match q {
            Quantity::Heave => x[0],
            Quantity::HeaveVelocity => x[7],
            Quantity::HeaveAccel => aux.accel[0],
            Quantity::Pitch => x[1],
            Quantity::PitchRate => x[8],
            Quantity::PitchAccel => aux.accel[1],
            Quantity::Roll => x[2],
            Quantity::RollRate => x[9],
            Quantity::RollAccel => aux.accel[2],
            Quantity::Stroke(i) => {
                let i = corner(i)?;
                x[0] - self.pos_x[i] * x[1] + self.pos_y[i] * x[2] - x[3 + i]
            }
            Quantity::StrokeVelocity(i) => {
                let i = corner(i)?;
                x[7] - self.pos_x[i] * x[8] + self.pos_y[i] * x[9] - x[10 + i]
            }
            Quantity::BodyVelocityAtCorner(i) => {
                let i = corner(i)?;
                x[7] - self.pos_x[i] * x[8] + self.pos_y[i] * x[9]
            }
            Quantity::BodyAccelAtCorner(i) => {
                let i = corner(i)?;
                aux.accel[0] - self.pos_x[i] * aux.accel[1] + self.pos_y[i] * aux.accel[2]
            }
            Quantity::WheelVelocity(i) => x[10 + corner(i)?],
            Quantity::WheelHeave(i) => x[3 + corner(i)?],
            Quantity::WheelAccel(i) => aux.accel[3 + corner(i)?],
            Quantity::TireForce(i) => aux.tire[corner(i)?],
            Quantity::WheelLoad(i) => {
                let i = corner(i)?;
                (self.corners[i].static_load_n + aux.tire[i]).max(0.0)
            }
            Quantity::SuspensionForce(i) => aux.susp[corner(i)?],
            Quantity::ElementForce(i) => aux.element[corner(i)?],
            Quantity::StopForce(i) => {
                let i = corner(i)?;
                // The stroke as the derivative forms it (same grouping, same bits).
                let s = (x[0] - x[3 + i]) + (self.pos_y[i] * x[2] - self.pos_x[i] * x[1]);
                self.corners[i].stop_force_n(s)
            }
            Quantity::RoadHeight(i) => aux.road[corner(i)?],
        })
    }
}

impl Plant for FullCar {
    fn n_corners(&self) -> usize {
        4
    }

    fn state(&self) -> &[f64] {
        &self.x.as_slice()[..FULL_CAR_STATES]
    }

    fn set_state(&mut self, x: &[f64]) -> Result<(), StepError> {
        if x.len() != FULL_CAR_STATES {
            return Err(StepError::Length {
                what: "state",
                expected: FULL_CAR_STATES,
                got: x.len(),
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(StepError::Diverged { t_s: self.time_s() });
        }
        self.x.as_mut_slice()[..FULL_CAR_STATES].copy_from_slice(x);
        self.aux = self
            .deriv::<NX, true>(&self.x, &[0.0; 4], &[0.0; 4], &[0.0; 4], &[], false)
            .1;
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
        check_inputs(4, actuator_force_n, elements.len())?;
        // The length was checked just above.
        let u: [f64; 4] = std::array::from_fn(|i| actuator_force_n[i]);
        if elements.iter().all(|e| e.is_none()) {
            return self.step_passive(road, &u);
        }
        let t0 = self.time_s();
        let h = self.integrator.substep_s();
        let mut zr = [0.0; 4];
        let mut vzr = [0.0; 4];
        let mut cached_t = f64::NAN;
        let mut x = self.x;
        for (i, e) in elements.iter().enumerate() {
            let off = FULL_CAR_STATES + i * ELEMENT_STATES;
            let st = e.as_deref().map_or([0.0; ELEMENT_STATES], |e| e.state());
            x.as_mut_slice()[off..off + ELEMENT_STATES].copy_from_slice(&st);
        }
        let els: &[Option<&mut dyn ForceElement>] = elements;
        for k in 0..self.integrator.substeps() {
            let tk = t0 + k as f64 * h;
            let tk1 = t0 + (k + 1) as f64 * h;
            x = rk4_step_between(
                |t, xs: &X| {
                    if t != cached_t {
                        road.sample(t, &mut zr, &mut vzr);
                        cached_t = t;
                    }
                    self.deriv::<NX, false>(xs, &zr, &vzr, &u, els, false).0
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
        let t1 = self.time_s();
        road.sample(t1, &mut zr, &mut vzr);
        self.aux = self.deriv::<NX, true>(&x, &zr, &vzr, &u, els, false).1;
        self.x = x;
        for (i, e) in elements.iter_mut().enumerate() {
            if let Some(e) = e {
                let off = FULL_CAR_STATES + i * ELEMENT_STATES;
                let mut st = [0.0; ELEMENT_STATES];
                st.copy_from_slice(&x.as_slice()[off..off + ELEMENT_STATES]);
                e.set_state(&st);
            }
        }
        Ok(())
    }

    fn quantity(&self, q: Quantity) -> Option<f64> {
        self.quantity_of(&self.x, &self.aux, q)
    }

    fn static_wheel_load_n(&self, corner: usize) -> Option<f64> {
        self.corners.get(corner).map(|c| c.static_load_n)
    }

    fn linearize(&self, sensors: &SensorModel) -> Result<LinearModel, SensorError> {
        linearize_with(FULL_CAR_STATES, 4, sensors, |x, w, q| {
            let mut xs = X::zeros();
            xs.as_mut_slice()[..FULL_CAR_STATES].copy_from_slice(x);
            let zr = [w[4], w[5], w[6], w[7]];
            let vzr = [w[8], w[9], w[10], w[11]];
            let (dx, aux) =
                self.deriv::<NX, true>(&xs, &zr, &vzr, &[w[0], w[1], w[2], w[3]], &[], true);
            let y = match q {
                Some(Quantity::WheelLoad(i)) => self.quantity_of(&xs, &aux, Quantity::TireForce(i)),
                Some(q) => self.quantity_of(&xs, &aux, q),
                None => Some(0.0),
            };
            (dx.as_slice()[..FULL_CAR_STATES].to_vec(), y)
        })
    }
}

/// Build A, B, C, D column by column from a linear evaluation `f(x, w, q) -> (ẋ, y_q)`.
pub(crate) fn linearize_with(
    nx: usize,
    nc: usize,
    sensors: &SensorModel,
    f: impl Fn(&[f64], &[f64], Option<Quantity>) -> (Vec<f64>, Option<f64>),
) -> Result<LinearModel, SensorError> {
    let nw = 3 * nc;
    let ny = sensors.channels.len();
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, nw);
    let mut c = DMatrix::zeros(ny, nx);
    let mut d = DMatrix::zeros(ny, nw);
    let w0 = vec![0.0; nw];
    let x0 = vec![0.0; nx];
    for j in 0..nx + nw {
        let mut x = x0.clone();
        let mut w = w0.clone();
        if j < nx {
            x[j] = 1.0;
        } else {
            w[j - nx] = 1.0;
        }
        let (dx, _) = f(&x, &w, None);
        for i in 0..nx {
            if j < nx {
                a[(i, j)] = dx[i];
            } else {
                b[(i, j - nx)] = dx[i];
            }
        }
        for (r, ch) in sensors.channels.iter().enumerate() {
            let y = f(&x, &w, Some(ch.quantity))
                .1
                .ok_or(SensorError::Unsupported(ch.quantity))?;
            if j < nx {
                c[(r, j)] = y * ch.scale;
            } else {
                d[(r, j - nx)] = y * ch.scale;
            }
        }
    }
    Ok(LinearModel {
        a,
        b,
        c,
        d,
        n_corners: nc,
    })
}

/// [`FullCar::step_passive`]'s arguments, for the AVX build of its body.
struct PassiveStep<'a> {
    car: &'a mut FullCar,
    road: &'a dyn WheelRoad,
    u: &'a [f64; 4],
}

impl crate::kernels::Multiversioned for PassiveStep<'_> {
    type Output = Result<(), StepError>;
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.car.step_passive_body(self.road, self.u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::{CurbRoad, WheelInputs, perryman3_surrogate};

    /// Step one car through `step` (the AVX build where the processor has it) and one
    /// through the portable body, and return how many steps had a wheel in the air and a
    /// stroke past a stop; every state must agree bit for bit.
    fn compare_builds(road: &dyn WheelRoad, steps: usize) -> (usize, usize) {
        let p = FullCarParams::hmmwv_modified();
        let integ = Integrator::new(0.01, 10).unwrap();
        let (mut fast, mut portable) = (
            FullCar::new(&p, integ).unwrap(),
            FullCar::new(&p, integ).unwrap(),
        );
        let (mut airborne, mut on_stop) = (0, 0);
        for k in 0..steps {
            let u = [0.0; 4];
            fast.step(road, &u, &mut []).unwrap();
            portable.step_passive_body(road, &u).unwrap();
            for (a, b) in fast.state().iter().zip(portable.state()) {
                assert_eq!(a.to_bits(), b.to_bits(), "step {k}: {a} vs {b}");
            }
            for i in 0..4 {
                let (qa, qb) = (Quantity::WheelLoad(i), Quantity::SuspensionForce(i));
                for q in [qa, qb] {
                    let (a, b) = (fast.quantity(q).unwrap(), portable.quantity(q).unwrap());
                    assert_eq!(a.to_bits(), b.to_bits(), "step {k}: {q:?}");
                }
                airborne += usize::from(fast.quantity(qa).unwrap() == 0.0);
                let (s, c) = (
                    fast.quantity(Quantity::Stroke(i)).unwrap(),
                    &fast.corners[i],
                );
                let past = s > c.travel_rebound_m || s < -c.travel_compression_m;
                let stop = fast.quantity(Quantity::StopForce(i)).unwrap();
                assert_eq!(past, stop != 0.0, "step {k} corner {i}: stop force {stop}");
                // Compression (s < 0) pushes the body up, rebound pulls it down.
                assert!(stop * s <= 0.0, "step {k} corner {i}: {stop} at stroke {s}");
                on_stop += usize::from(past);
            }
        }
        (airborne, on_stop)
    }

    #[test]
    fn vector_build_equals_the_portable_build_bit_for_bit() {
        let p = FullCarParams::hmmwv_modified();
        let v = 20.0 / 3.6;
        let rough = WheelInputs::new(perryman3_surrogate(3), v, p.wheelbase_m())
            .starting_at(p.wheelbase_m());
        compare_builds(&rough, (150.0 / v / 0.01) as usize);
        // A 0.3 m curb at 60 km/h: wheels leave the ground and strokes reach the stops,
        // so every branch of the force laws runs in both builds.
        let v = 60.0 / 3.6;
        let curb = CurbRoad {
            height_m: 0.3,
            ..CurbRoad::report()
        };
        let curb = WheelInputs::new(curb, v, p.wheelbase_m());
        let (airborne, on_stop) = compare_builds(&curb, (60.0 / v / 0.01) as usize);
        assert!(airborne > 0 && on_stop > 0, "{airborne} {on_stop}");
    }
}
