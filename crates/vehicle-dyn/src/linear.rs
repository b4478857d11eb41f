//! The linear state-space model about static equilibrium and its modes.

use nalgebra::{Complex, DMatrix};

/// `ẋ = A x + B w`, `y = C x + D w`, SI, with the input vector
/// `w = [u_1 … u_n (actuator forces, N), z_r1 … z_rn (road heights, m), ż_r1 … ż_rn (road
/// vertical velocities, m/s)]` for `n` corners and the outputs of the sensor model it was
/// built with (scaled as that model scales them).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feed-through matrix.
    pub d: DMatrix<f64>,
    /// Number of corners n (the input vector has 3n entries).
    pub n_corners: usize,
}

/// One mode of the linear model: an eigenvalue λ of A (only those with Im λ ≥ 0 are listed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The eigenvalue, 1/s.
    pub eigenvalue: Complex<f64>,
    /// Undamped natural frequency |λ| / 2π, Hz.
    pub natural_frequency_hz: f64,
    /// Damped frequency Im λ / 2π, Hz.
    pub damped_frequency_hz: f64,
    /// Damping ratio −Re λ / |λ| (1 for a real negative eigenvalue).
    pub damping_ratio: f64,
}

impl LinearModel {
    /// Column of `B`/`D` for the actuator force of `corner`.
    pub fn force_input(&self, corner: usize) -> usize {
        corner
    }
    /// Column of `B`/`D` for the road height under `corner`.
    pub fn road_input(&self, corner: usize) -> usize {
        self.n_corners + corner
    }
    /// Column of `B`/`D` for the road vertical velocity under `corner`.
    pub fn road_rate_input(&self, corner: usize) -> usize {
        2 * self.n_corners + corner
    }

    /// Names of the inputs in column order: `force_n[i]`, then `road_height_m[i]`, then
    /// `road_velocity_mps[i]` for each corner i.
    ///
    /// ```
    /// use vehicle_dyn::{Plant, QuarterCar, SensorModel};
    /// let car = QuarterCar::new(&Default::default(), Default::default()).unwrap();
    /// let lin = car.linearize(&SensorModel::quarter_car()).unwrap();
    /// assert_eq!(lin.input_names(), ["force_n[0]", "road_height_m[0]", "road_velocity_mps[0]"]);
    /// ```
    pub fn input_names(&self) -> Vec<String> {
        let nc = self.n_corners;
        let mut inputs = Vec::new();
        for prefix in ["force_n", "road_height_m", "road_velocity_mps"] {
            for c in 0..nc {
                inputs.push(format!("{prefix}[{c}]"));
            }
        }
        inputs
    }

    /// The modes (eigenvalues of A with Im λ ≥ 0), sorted by natural frequency.
    pub fn modes(&self) -> Vec<Mode> {
        let ev = self.a.complex_eigenvalues();
        let mut modes: Vec<Mode> = ev
            .iter()
            .filter(|l| l.im >= 0.0)
            .map(|&l| {
                let w = l.norm();
                Mode {
                    eigenvalue: l,
                    natural_frequency_hz: w / (2.0 * std::f64::consts::PI),
                    damped_frequency_hz: l.im / (2.0 * std::f64::consts::PI),
                    damping_ratio: if w > 0.0 { -l.re / w } else { 0.0 },
                }
            })
            .collect();
        modes.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
        modes
    }

    /// Frequency response `H(jω) = C (jωI − A)⁻¹ B + D` at `omega_rad_s`; `None` if jωI − A
    /// is singular.
    pub fn frequency_response(&self, omega_rad_s: f64) -> Option<DMatrix<Complex<f64>>> {
        let n = self.a.nrows();
        let jw = Complex::new(0.0, omega_rad_s);
        let m = DMatrix::from_fn(n, n, |i, j| {
            let d = if i == j { jw } else { Complex::new(0.0, 0.0) };
            d - Complex::new(self.a[(i, j)], 0.0)
        });
        let b = self.b.map(|v| Complex::new(v, 0.0));
        let x = m.lu().solve(&b)?;
        let c = self.c.map(|v| Complex::new(v, 0.0));
        Some(c * x + self.d.map(|v| Complex::new(v, 0.0)))
    }
}
