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
        // −k s − c v, then the stops (as `−k s + (−c v)`, the same bits).
        let f = -self.spring_n_per_m * s
            + damper_law(
                [
                    self.damping_compression_ns_per_m,
                    self.damping_rebound_ns_per_m,
                ],
                v,
                linear,
            );
        if linear {
            return f;
        }
        f - self.bump_stop_n_per_m
            * stop_excursion_m(s, self.travel_rebound_m, self.travel_compression_m)
    }

    /// The bump-stop part of [`Self::suspension_force_n`] at stroke `s` (m, + extension):
    /// N, + up on the body, 0 within the travel.
    #[inline]
    pub fn stop_force_n(&self, s: f64) -> f64 {
        -self.bump_stop_n_per_m
            * stop_excursion_m(s, self.travel_rebound_m, self.travel_compression_m)
    }

    /// Dynamic tire force on the wheel (N, + up, relative to the static load) for tire
    /// deflection `road − wheel` (m) and its rate (m/s). With `linear == false` the tire
    /// lifts off: the force never goes below `−static_load_n`, so the total load
    /// `static_load_n + force` is never negative.
    #[inline]
    pub fn tire_force_n(&self, deflection_m: f64, deflection_rate_mps: f64, linear: bool) -> f64 {
        tire_law(
            [
                self.tire_stiffness_n_per_m,
                self.tire_damping_ns_per_m,
                self.static_load_n,
            ],
            deflection_m,
            deflection_rate_mps,
            linear,
        )
    }
}

/// The four corners of a full car, [`CornerModel`]'s rates transposed into one array of
/// four per rate: the same force laws for all corners at once, from contiguous arrays, so
/// that they compile to vector instructions without shuffling the rates into place. The
/// suspension force comes as its spring and damper parts, for the full car to add the
/// stroke-velocity term last.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CornerModels4 {
    /// Spring rate, rebound travel, compression travel, bump-stop rate.
    spring: [[f64; 4]; 4],
    /// Compression and rebound damping.
    damping: [[f64; 4]; 2],
    /// Tire stiffness, tire damping, static load.
    tire: [[f64; 4]; 3],
}

impl CornerModels4 {
    /// Transpose four corners.
    pub(crate) fn new(c: &[CornerModel; 4]) -> Self {
        let col = |f: fn(&CornerModel) -> f64| [f(&c[0]), f(&c[1]), f(&c[2]), f(&c[3])];
        Self {
            spring: [
                col(|c| c.spring_n_per_m),
                col(|c| c.travel_rebound_m),
                col(|c| c.travel_compression_m),
                col(|c| c.bump_stop_n_per_m),
            ],
            damping: [
                col(|c| c.damping_compression_ns_per_m),
                col(|c| c.damping_rebound_ns_per_m),
            ],
            tire: [
                col(|c| c.tire_stiffness_n_per_m),
                col(|c| c.tire_damping_ns_per_m),
                col(|c| c.static_load_n),
            ],
        }
    }

    /// The spring part of [`CornerModel::suspension_force_n`] (N) at strokes `s` (m): the
    /// wheel rate and, unless `linear`, the stops.
    #[inline]
    pub(crate) fn spring_force_n(&self, s: &[f64; 4], linear: bool) -> [f64; 4] {
        let [k, rebound, compression, k_stop] = &self.spring;
        std::array::from_fn(|i| {
            let f = -k[i] * s[i];
            if linear {
                f
            } else {
                f - k_stop[i] * stop_excursion_m(s[i], rebound[i], compression[i])
            }
        })
    }

    /// The damper part of [`CornerModel::suspension_force_n`] (N) at stroke velocities
    /// `v` (m/s).
    #[inline]
    pub(crate) fn damper_force_n(&self, v: &[f64; 4], linear: bool) -> [f64; 4] {
        let [compression, rebound] = &self.damping;
        std::array::from_fn(|i| damper_law([compression[i], rebound[i]], v[i], linear))
    }

    /// [`CornerModel::tire_force_n`] of each corner.
    #[inline]
    pub(crate) fn tire_force_n(
        &self,
        deflection_m: &[f64; 4],
        deflection_rate_mps: &[f64; 4],
        linear: bool,
    ) -> [f64; 4] {
        let [k, c, static_load] = &self.tire;
        std::array::from_fn(|i| {
            tire_law(
                [k[i], c[i], static_load[i]],
                deflection_m[i],
                deflection_rate_mps[i],
                linear,
            )
        })
    }
}

/// How far stroke `s` (m) is past a stop: `s − rebound` beyond the rebound travel, `s +
/// compression` (negative) beyond the compression travel, else 0.
///
/// Branch-free, so that four corners vectorise, and bit for bit the branching form `if s >
/// rebound { s − rebound } else if s < −compression { s + compression } else { 0 }`: the
/// comparisons are equivalent (a difference of distinct numbers never rounds to 0), at
/// most one term is nonzero (both travels are positive), adding +0 changes nothing, and a
/// stop rate times +0 subtracted from a force leaves it unchanged.
#[inline(always)]
fn stop_excursion_m(s: f64, rebound: f64, compression: f64) -> f64 {
    let over = s - rebound;
    let under = s + compression;
    (if over > 0.0 { over } else { 0.0 }) + (if under < 0.0 { under } else { 0.0 })
}

/// Damper force `−c v` with the compression or rebound rate `[compression, rebound]` by the
/// sign of `v`, or with `linear` their mean.
#[inline(always)]
fn damper_law([compression, rebound]: [f64; 2], v: f64, linear: bool) -> f64 {
    let c = if linear {
        0.5 * (compression + rebound)
    } else if v < 0.0 {
        compression
    } else {
        rebound
    };
    -c * v
}

/// Tire spring and damper `[stiffness, damping, static load]` with lift-off unless
/// `linear`.
#[inline(always)]
fn tire_law([k, c, static_load]: [f64; 3], deflection: f64, rate: f64, linear: bool) -> f64 {
    let f = k * deflection + c * rate;
    // `f.max(w)` spelled as a comparison (the same value, NaN included): one `maxsd`.
    let w = -static_load;
    if linear || f > w { f } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FullCarParams;

    /// The branching stop law that `stop_excursion_m` replaces.
    fn stop_branching(s: f64, rebound: f64, compression: f64) -> f64 {
        if s > rebound {
            s - rebound
        } else if s < -compression {
            s + compression
        } else {
            0.0
        }
    }

    #[test]
    fn transposed_corners_give_the_corner_forces() {
        let p = FullCarParams::hmmwv_modified();
        let c = [
            CornerModel::from_corner(&p.front, 9000.0),
            CornerModel::from_corner(&p.front, 9100.0),
            CornerModel::from_corner(&p.rear, 7000.0),
            CornerModel::from_corner(&p.rear, 7100.0),
        ];
        let four = CornerModels4::new(&c);
        let travel = c[0].travel_rebound_m.max(c[0].travel_compression_m);
        for k in -400..=400 {
            // Strokes over both stops and exactly on them, velocities of both signs.
            let mut s = [k as f64 / 200.0 * travel; 4];
            s[1] = c[1].travel_rebound_m;
            s[2] = -c[2].travel_compression_m;
            let v = [k as f64 * 1e-3, -(k as f64) * 1e-3, 0.0, -0.0];
            let (d, r) = (s.map(|x| -0.5 * x), v.map(|x| 3.0 * x));
            for linear in [false, true] {
                let (spring, damper) = (
                    four.spring_force_n(&s, linear),
                    four.damper_force_n(&v, linear),
                );
                let tire = four.tire_force_n(&d, &r, linear);
                for i in 0..4 {
                    let one = c[i].suspension_force_n(s[i], v[i], linear);
                    let split = spring[i] + damper[i];
                    assert!(
                        (split - one).abs() <= 1e-12 * one.abs().max(1.0),
                        "{i} {s:?} {v:?}"
                    );
                    let t = c[i].tire_force_n(d[i], r[i], linear);
                    assert_eq!(tire[i].to_bits(), t.to_bits());
                    let (rb, cp) = (c[i].travel_rebound_m, c[i].travel_compression_m);
                    let e = stop_excursion_m(s[i], rb, cp);
                    assert_eq!(e.to_bits(), stop_branching(s[i], rb, cp).to_bits());
                }
            }
        }
    }
}
