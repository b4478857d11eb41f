//! The time history of one run at the control rate: the input of the metrics, the MCAP
//! log and the time-history plots. Row k is the state at the end of control period k.

/// Per-step signals of one run, stored row-major (`n_steps × width`), SI unless named.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// `road speed controller`.
    pub label: String,
    /// Control period, s.
    pub dt_s: f64,
    /// Sensor channels (controller outputs, in sensor units).
    pub n_outputs: usize,
    /// Corners (actuators).
    pub n_corners: usize,
    /// Time at the end of each step, s.
    pub t_s: Vec<f64>,
    /// Controller outputs (sensor units), `n × n_outputs`.
    pub outputs: Vec<f64>,
    /// Body vertical acceleration at the CG, m/s².
    pub body_accel_mps2: Vec<f64>,
    /// Floor vertical acceleration at the driver's point (`[metrics]`), m/s²: the CG
    /// acceleration on a quarter car.
    pub driver_accel_mps2: Vec<f64>,
    /// Body heave from static, m.
    pub heave_m: Vec<f64>,
    /// Pitch, rad.
    pub pitch_rad: Vec<f64>,
    /// Roll, rad.
    pub roll_rad: Vec<f64>,
    /// Force the controller asked for, N, `n × n_corners`.
    pub wanted_n: Vec<f64>,
    /// Actuator (or MR damper) force applied, N, + up on the body.
    pub force_n: Vec<f64>,
    /// Actuator stroke velocity, m/s (+ extension).
    pub stroke_velocity_mps: Vec<f64>,
    /// Suspension stroke from static, m (+ extension).
    pub stroke_m: Vec<f64>,
    /// Dynamic tire force, N.
    pub tire_force_n: Vec<f64>,
    /// Road height under each tire, m.
    pub road_m: Vec<f64>,
    /// Bump-/rebound-stop force per corner, N, + up on the body (0 off the stops).
    pub stop_force_n: Vec<f64>,
    /// MR coil current, A (0 without an MR damper).
    pub current_a: Vec<f64>,
    /// Static wheel load per corner, N.
    pub static_wheel_load_n: Vec<f64>,
    /// What a constrained law did over the run (zeros for the other laws).
    pub law: crate::laws::LawStats,
    /// Per step, what the constrained law did ([`crate::laws::QpStep`]; `None` for the other
    /// laws, stored only for them, so empty otherwise).
    pub qp: Vec<crate::laws::QpStep>,
}

/// Mutable view of one step being recorded.
#[derive(Debug)]
pub struct StepMut<'a> {
    /// Controller outputs.
    pub outputs: &'a mut [f64],
    /// Body acceleration, m/s².
    pub body_accel_mps2: &'a mut f64,
    /// Driver-point acceleration, m/s².
    pub driver_accel_mps2: &'a mut f64,
    /// Heave, m.
    pub heave_m: &'a mut f64,
    /// Pitch, rad.
    pub pitch_rad: &'a mut f64,
    /// Roll, rad.
    pub roll_rad: &'a mut f64,
    /// Wanted force, N.
    pub wanted_n: &'a mut [f64],
    /// Applied force, N.
    pub force_n: &'a mut [f64],
    /// Stroke velocity, m/s.
    pub stroke_velocity_mps: &'a mut [f64],
    /// Stroke, m.
    pub stroke_m: &'a mut [f64],
    /// Dynamic tire force, N.
    pub tire_force_n: &'a mut [f64],
    /// Road height, m.
    pub road_m: &'a mut [f64],
    /// Stop force, N.
    pub stop_force_n: &'a mut [f64],
    /// Coil current, A.
    pub current_a: &'a mut [f64],
}

impl Trace {
    /// An empty trace with room for `capacity` steps (recording then allocates nothing).
    #[must_use]
    pub fn new(
        label: &str,
        dt_s: f64,
        capacity: usize,
        n_outputs: usize,
        n_corners: usize,
    ) -> Self {
        let v = |w: usize| Vec::with_capacity(capacity * w);
        Self {
            label: label.to_owned(),
            dt_s,
            n_outputs,
            n_corners,
            t_s: v(1),
            outputs: v(n_outputs),
            body_accel_mps2: v(1),
            driver_accel_mps2: v(1),
            heave_m: v(1),
            pitch_rad: v(1),
            roll_rad: v(1),
            wanted_n: v(n_corners),
            force_n: v(n_corners),
            stroke_velocity_mps: v(n_corners),
            stroke_m: v(n_corners),
            tire_force_n: v(n_corners),
            road_m: v(n_corners),
            stop_force_n: v(n_corners),
            current_a: v(n_corners),
            static_wheel_load_n: vec![0.0; n_corners],
            law: crate::laws::LawStats::default(),
            qp: Vec::new(),
        }
    }

    /// Number of recorded steps.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether nothing was recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Records a step ending at `t_s` (zero-filled) and returns it to be filled in.
    pub fn push_step(&mut self, t_s: f64) -> StepMut<'_> {
        self.t_s.push(t_s);
        for v in [
            &mut self.body_accel_mps2,
            &mut self.driver_accel_mps2,
            &mut self.heave_m,
            &mut self.pitch_rad,
            &mut self.roll_rad,
        ] {
            v.push(0.0);
        }
        let (m, nc) = (self.n_outputs, self.n_corners);
        let grow = |v: &mut Vec<f64>, w: usize| {
            let at = v.len();
            v.resize(at + w, 0.0);
            at
        };
        let o = grow(&mut self.outputs, m);
        let c = grow(&mut self.wanted_n, nc);
        grow(&mut self.force_n, nc);
        grow(&mut self.stroke_velocity_mps, nc);
        grow(&mut self.stroke_m, nc);
        grow(&mut self.tire_force_n, nc);
        grow(&mut self.road_m, nc);
        grow(&mut self.stop_force_n, nc);
        grow(&mut self.current_a, nc);
        StepMut {
            outputs: &mut self.outputs[o..o + m],
            body_accel_mps2: self.body_accel_mps2.last_mut().expect("just pushed"),
            driver_accel_mps2: self.driver_accel_mps2.last_mut().expect("just pushed"),
            heave_m: self.heave_m.last_mut().expect("just pushed"),
            pitch_rad: self.pitch_rad.last_mut().expect("just pushed"),
            roll_rad: self.roll_rad.last_mut().expect("just pushed"),
            wanted_n: &mut self.wanted_n[c..c + nc],
            force_n: &mut self.force_n[c..c + nc],
            stroke_velocity_mps: &mut self.stroke_velocity_mps[c..c + nc],
            stroke_m: &mut self.stroke_m[c..c + nc],
            tire_force_n: &mut self.tire_force_n[c..c + nc],
            road_m: &mut self.road_m[c..c + nc],
            stop_force_n: &mut self.stop_force_n[c..c + nc],
            current_a: &mut self.current_a[c..c + nc],
        }
    }
}

/// The metrics of a trace (J_y weighted with the experiment's Q1).
///
/// # Errors
/// The metrics reject the signals (non-finite samples).
pub fn trace_metrics(
    setup: &crate::setup::Setup,
    t: &Trace,
) -> Result<crate::metrics::RunMetrics, crate::error::SimError> {
    let q1 = &setup.experiment.gpc.q1;
    crate::metrics::run_metrics(&crate::metrics::RunSignals {
        dt_s: t.dt_s,
        outputs: &t.outputs,
        n_outputs: t.n_outputs,
        q1_diag: q1,
        forces_n: &t.force_n,
        stroke_velocity_mps: &t.stroke_velocity_mps,
        n_corners: t.n_corners,
        body_accel_mps2: &t.body_accel_mps2,
        driver_accel_mps2: &t.driver_accel_mps2,
        stop_force_n: &t.stop_force_n,
        travel_m: &t.stroke_m,
        tire_force_n: &t.tire_force_n,
        static_wheel_load_n: &t.static_wheel_load_n,
    })
    .map_err(|e| crate::error::SimError::Metrics {
        run: t.label.clone(),
        message: e.to_string(),
    })
}
