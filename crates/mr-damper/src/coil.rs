//! Coil and current-driver dynamics, with a power-loss mode.

use crate::error::{DamperError, finite_input, non_negative, positive};

/// Parameters of [`CoilDriver`].
///
/// # Example
///
/// ```
/// let p = mr_damper::CoilParams::default_driver();
/// assert!((p.inductance_h / p.resistance_ohm - 0.01).abs() < 1e-15); // L/R = 10 ms
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoilParams {
    /// Coil inductance L in H (> 0).
    pub inductance_h: f64,
    /// Coil resistance R in Ω (> 0).
    pub resistance_ohm: f64,
    /// Closed-loop time constant τ_d in s of the current driver (> 0).
    pub driver_time_constant_s: f64,
    /// Driver supply voltage V_s in V (> 0; `f64::INFINITY` for no limit). The terminal
    /// voltage is clamped to ±V_s.
    pub supply_voltage_v: f64,
    /// Resistance R_fw in Ω (≥ 0) the coil current freewheels through after a power loss
    /// (0 for an ideal freewheeling diode).
    pub freewheel_resistance_ohm: f64,
}

impl CoilParams {
    /// The default coil and driver: L = 50 mH and R = 5 Ω, so L/R = 10 ms (`docs/design.md` §10.6
    /// \[A\]; the LORD RD-8040-1 coil is 5 Ω \[M\]); a current-controlled driver with τ_d = 3 ms
    /// (`docs/design.md` §10.6: 2–5 ms \[A\]); a 24 V supply (military vehicles' 24 V electrical
    /// system \[A\]); an ideal freewheeling diode, R_fw = 0 \[A\].
    ///
    /// # Example
    ///
    /// ```
    /// assert_eq!(mr_damper::CoilParams::default_driver().supply_voltage_v, 24.0);
    /// ```
    pub fn default_driver() -> Self {
        Self {
            inductance_h: 0.050,
            resistance_ohm: 5.0,
            driver_time_constant_s: 0.003,
            supply_voltage_v: 24.0,
            freewheel_resistance_ohm: 0.0,
        }
    }
}

/// What the driver is told to do.
///
/// # Example
///
/// ```
/// use mr_damper::CoilCommand;
/// let c = CoilCommand::CurrentSetPoint(1.0);
/// assert_ne!(c, CoilCommand::PowerLoss);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CoilCommand {
    /// Current set-point in A (the normal mode: the controller commands a current).
    CurrentSetPoint(f64),
    /// Open-loop terminal voltage in V (clamped to ±V_s): the bare coil, L di/dt = V − R i.
    Voltage(f64),
    /// The driver has lost power: the coil freewheels, L di/dt = −(R + R_fw)·i, and the
    /// current decays to zero, leaving the permanent magnet's fail-safe field.
    PowerLoss,
}

/// A damper coil behind a current driver: L di/dt = V − R i, with the terminal voltage V set
/// by the driver.
///
/// In [`CoilCommand::CurrentSetPoint`] mode the driver applies
/// V = R·i + (L/τ_d)·(i_set − i), clamped to ±V_s (resistive-drop feed-forward plus a
/// proportional current loop), so that while the voltage is within the supply
/// di/dt = (i_set − i)/τ_d exactly; a large step saturates the voltage and then slews at
/// (±V_s − R i)/L. The state is the coil current i in A.
///
/// # Example
///
/// ```
/// use mr_damper::{CoilCommand, CoilDriver, CoilParams};
///
/// let coil = CoilDriver::new(CoilParams::default_driver()).unwrap();
/// let i = coil.advance(0.0, CoilCommand::CurrentSetPoint(0.5), 0.05).unwrap();
/// assert!((i - 0.5).abs() < 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoilDriver {
    p: CoilParams,
}

impl CoilDriver {
    /// Validates the parameters and builds the driver.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{CoilDriver, CoilParams};
    /// let mut p = CoilParams::default_driver();
    /// p.resistance_ohm = 0.0;
    /// assert!(CoilDriver::new(p).is_err());
    /// ```
    pub fn new(p: CoilParams) -> Result<Self, DamperError> {
        positive("inductance_h", p.inductance_h)?;
        positive("resistance_ohm", p.resistance_ohm)?;
        positive("driver_time_constant_s", p.driver_time_constant_s)?;
        if p.supply_voltage_v.is_nan() || p.supply_voltage_v <= 0.0 {
            return Err(DamperError::InvalidParameter {
                name: "supply_voltage_v",
                value: p.supply_voltage_v,
                reason: "must be > 0 (infinity allowed)",
            });
        }
        non_negative("freewheel_resistance_ohm", p.freewheel_resistance_ohm)?;
        Ok(Self { p })
    }

    /// An ideal first-order lag di/dt = (i_set − i)/τ (unlimited supply; L = 1 H, R = 1 Ω
    /// nominal, which matter only for the voltage and power-loss modes).
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{CoilCommand, CoilDriver};
    /// let f = CoilDriver::ideal_first_order(0.01).unwrap();
    /// assert!((f.current_derivative_aps(0.0, CoilCommand::CurrentSetPoint(1.0)) - 100.0).abs() < 1e-12);
    /// ```
    pub fn ideal_first_order(time_constant_s: f64) -> Result<Self, DamperError> {
        positive("driver_time_constant_s", time_constant_s)?;
        Ok(Self::first_order_unchecked(time_constant_s))
    }

    pub(crate) fn first_order_unchecked(time_constant_s: f64) -> Self {
        Self {
            p: CoilParams {
                inductance_h: 1.0,
                resistance_ohm: 1.0,
                driver_time_constant_s: time_constant_s,
                supply_voltage_v: f64::INFINITY,
                freewheel_resistance_ohm: 0.0,
            },
        }
    }

    /// The parameters.
    ///
    /// # Example
    ///
    /// ```
    /// let c = mr_damper::CoilDriver::new(mr_damper::CoilParams::default_driver()).unwrap();
    /// assert_eq!(c.params().inductance_h, 0.05);
    /// ```
    pub fn params(&self) -> &CoilParams {
        &self.p
    }

    /// The bare coil's time constant L/R in s.
    ///
    /// # Example
    ///
    /// ```
    /// let c = mr_damper::CoilDriver::new(mr_damper::CoilParams::default_driver()).unwrap();
    /// assert!((c.coil_time_constant_s() - 0.01).abs() < 1e-15);
    /// ```
    pub fn coil_time_constant_s(&self) -> f64 {
        self.p.inductance_h / self.p.resistance_ohm
    }

    /// The time constant L/(R + R_fw) in s of the current decay after a power loss.
    ///
    /// # Example
    ///
    /// ```
    /// let c = mr_damper::CoilDriver::new(mr_damper::CoilParams::default_driver()).unwrap();
    /// assert_eq!(c.power_loss_time_constant_s(), c.coil_time_constant_s());
    /// ```
    pub fn power_loss_time_constant_s(&self) -> f64 {
        self.p.inductance_h / (self.p.resistance_ohm + self.p.freewheel_resistance_ohm)
    }

    /// The coil terminal voltage in V the driver applies at coil current `current_a`.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{CoilCommand, CoilDriver, CoilParams};
    /// let c = CoilDriver::new(CoilParams::default_driver()).unwrap();
    /// // steady state at 1 A: V = R·i = 5 V
    /// assert!((c.terminal_voltage_v(1.0, CoilCommand::CurrentSetPoint(1.0)) - 5.0).abs() < 1e-12);
    /// ```
    #[inline]
    pub fn terminal_voltage_v(&self, current_a: f64, command: CoilCommand) -> f64 {
        let p = &self.p;
        let v = match command {
            CoilCommand::CurrentSetPoint(i_set) => {
                p.resistance_ohm * current_a
                    + p.inductance_h / p.driver_time_constant_s * (i_set - current_a)
            }
            CoilCommand::Voltage(v) => v,
            CoilCommand::PowerLoss => return -p.freewheel_resistance_ohm * current_a,
        };
        v.max(-p.supply_voltage_v).min(p.supply_voltage_v)
    }

    /// di/dt in A/s at coil current `current_a` under `command`: (V − R i)/L.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{CoilCommand, CoilDriver, CoilParams};
    /// let c = CoilDriver::new(CoilParams::default_driver()).unwrap();
    /// // power loss at 1 A: di/dt = −R i / L = −100 A/s
    /// assert!((c.current_derivative_aps(1.0, CoilCommand::PowerLoss) + 100.0).abs() < 1e-12);
    /// ```
    #[inline]
    pub fn current_derivative_aps(&self, current_a: f64, command: CoilCommand) -> f64 {
        (self.terminal_voltage_v(current_a, command) - self.p.resistance_ohm * current_a)
            / self.p.inductance_h
    }

    /// Advances the coil current over `dt_s` seconds with the command held, by RK4 substeps
    /// of at most a tenth of the fastest time constant. Returns the new current in A.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{CoilCommand, CoilDriver, CoilParams};
    /// let c = CoilDriver::new(CoilParams::default_driver()).unwrap();
    /// let i = c.advance(1.0, CoilCommand::PowerLoss, 0.01).unwrap();
    /// assert!((i - (-1.0_f64).exp()).abs() < 1e-6); // e^{-t/τ}, τ = L/R = 10 ms
    /// ```
    pub fn advance(
        &self,
        current_a: f64,
        command: CoilCommand,
        dt_s: f64,
    ) -> Result<f64, DamperError> {
        finite_input("current_a", current_a)?;
        finite_input("dt_s", dt_s)?;
        match command {
            CoilCommand::CurrentSetPoint(x) => {
                finite_input("set-point", x)?;
            }
            CoilCommand::Voltage(x) => {
                finite_input("voltage", x)?;
            }
            CoilCommand::PowerLoss => {}
        }
        if dt_s < 0.0 {
            return Err(DamperError::NonFiniteInput {
                name: "dt_s (must be >= 0)",
                value: dt_s,
            });
        }
        let tau_min = self
            .p
            .driver_time_constant_s
            .min(self.coil_time_constant_s())
            .min(self.power_loss_time_constant_s());
        let n = (dt_s / (0.1 * tau_min)).ceil().clamp(1.0, 1e7) as usize;
        let h = dt_s / n as f64;
        let mut i = current_a;
        for _ in 0..n {
            let k1 = self.current_derivative_aps(i, command);
            let k2 = self.current_derivative_aps(i + 0.5 * h * k1, command);
            let k3 = self.current_derivative_aps(i + 0.5 * h * k2, command);
            let k4 = self.current_derivative_aps(i + h * k3, command);
            i += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        Ok(i)
    }
}
