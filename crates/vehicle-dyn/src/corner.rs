//! Force laws of one corner at the wheel: spring with travel limits and bump stops, passive
//! damper (separate compression and rebound rates), tire spring and damper with lift-off.

use crate::params::{CornerParams, SuspensionParams, TireParams};

/// Wheel-level rates of one corner, derived from [`CornerParams`] once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerModel {
    /// Unsprung mass, kg.
    pub unsprung_mass_kg: f64,
    /// Spring wheel rate, N/m.
    pub spring_n_per_m: f64,
    /// Damping at the wheel in compression, N·s/m.
    pub damping_compression_ns_per_m: f64,
    /// Damping at the wheel in rebound, N·s/m.
    pub damping_rebound_ns_per_m: f64,
    /// Travel before the bump stop in compression, m.
    pub travel_compression_m: f64,
    /// Travel before the rebound stop, m.
    pub travel_rebound_m: f64,
    /// Bump-stop stiffness at the wheel, N/m.
    pub bump_stop_n_per_m: f64,
    /// Tire stiffness, N/m.
    pub tire_stiffness_n_per_m: f64,
    /// Tire damping, N·s/m.
    pub tire_damping_ns_per_m: f64,
    /// Static tire load, N (the tire lifts off when its dynamic force reaches −this).
    pub static_load_n: f64,
}

impl CornerModel {
    /// Build from a suspension, tire, unsprung mass and static tire load (N).
    pub fn new(
        s: &SuspensionParams,
        t: &TireParams,
        unsprung_mass_kg: f64,
        static_load_n: f64,
    ) -> Self {
        Self {
            unsprung_mass_kg,
            spring_n_per_m: s.wheel_rate_n_per_m(),
            damping_compression_ns_per_m: s.wheel_damping_compression_ns_per_m(),
            damping_rebound_ns_per_m: s.wheel_damping_rebound_ns_per_m(),
            travel_compression_m: s.travel_compression_m,
            travel_rebound_m: s.travel_rebound_m,
            bump_stop_n_per_m: s.bump_stop_wheel_n_per_m,
            tire_stiffness_n_per_m: t.stiffness_n_per_m,
            tire_damping_ns_per_m: t.damping_ns_per_m,
            static_load_n,
        }
    }

    /// Build from full-car corner parameters.
    pub fn from_corner(c: &CornerParams, static_load_n: f64) -> Self {
        Self::new(&c.suspension, &c.tire, c.unsprung_mass_kg, static_load_n)
    }

    /// Linear damping rate used by the linear model: the mean of compression and rebound.
    pub fn linear_damping_ns_per_m(&self) -> f64 {
        0.5 * (self.damping_compression_ns_per_m + self.damping_rebound_ns_per_m)
    }

    /// Passive suspension force on the body (N, + up) at stroke `s` (m, + extension) and
    /// stroke velocity `v` (m/s), relative to static. `linear` drops the bump stops and uses
    /// the mean damping rate.
    #[inline]
    pub fn suspension_force_n(&self, s: f64, v: f64, linear: bool) -> f64 {
        if linear {
            return -self.spring_n_per_m * s - self.linear_damping_ns_per_m() * v;
        }
        let c = if v < 0.0 {
            self.damping_compression_ns_per_m
        } else {
            self.damping_rebound_ns_per_m
        };
        let mut f = -self.spring_n_per_m * s - c * v;
        if s > self.travel_rebound_m {
            f -= self.bump_stop_n_per_m * (s - self.travel_rebound_m);
        } else if s < -self.travel_compression_m {
            f -= self.bump_stop_n_per_m * (s + self.travel_compression_m);
        }
        f
    }

    /// Dynamic tire force on the wheel (N, + up, relative to the static load) for tire
    /// deflection `road − wheel` (m) and its rate (m/s). With `linear == false` the tire
    /// lifts off: the force never goes below `−static_load_n`, so the total load
    /// `static_load_n + force` is never negative.
    #[inline]
    pub fn tire_force_n(&self, deflection_m: f64, deflection_rate_mps: f64, linear: bool) -> f64 {
        let f = self.tire_stiffness_n_per_m * deflection_m
            + self.tire_damping_ns_per_m * deflection_rate_mps;
        if linear {
            f
        } else {
            f.max(-self.static_load_n)
        }
    }
}
