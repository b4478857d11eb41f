//! Ride-limited speed (`docs/design.md` §13.4): the speed at which the driver's vertical absorbed
//! power reaches the Army's 6 W limit, read off a speed sweep. It makes the programme goal "10 %
//! more off-road speed" measurable per controller and road.

use super::{MetricsError, check_finite};

/// The NRMM ride limit, W of vertical absorbed power (`docs/design.md` §13.3): the level a driver
/// tolerates for a sustained run, hence the usual `limit_w`.
pub const ABSORBED_POWER_LIMIT_W: f64 = 6.0;

/// The NRMM obstacle limit: 2.5 g peak vertical acceleration at the driver, m/s²
/// (`docs/design.md` §13.3; g = 9.80665 m/s²).
pub const OBSTACLE_ACCEL_LIMIT_MPS2: f64 = 2.5 * 9.806_65;

/// Where a swept absorbed-power curve reaches the limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RideLimit {
    /// The power stays below the limit at every swept speed: the ride-limited speed is at
    /// least the highest speed swept (the sweep cannot say more).
    Below,
    /// The limit is first reached at this speed, km/h, linearly interpolated between the two
    /// bracketing sweep points.
    At(f64),
    /// The power is already above the limit at the lowest swept speed: the ride-limited speed
    /// is below the sweep.
    AboveAtLowest,
}

impl RideLimit {
    /// The ride-limited speed, km/h, when the sweep brackets it; `None` when it lies outside.
    #[must_use]
    pub fn as_kmh(&self) -> Option<f64> {
        match self {
            RideLimit::At(v) => Some(*v),
            RideLimit::Below | RideLimit::AboveAtLowest => None,
        }
    }
}

/// The first speed, km/h, at which `absorbed_power_w` (one value per speed, W) reaches
/// `limit_w` (normally [`ABSORBED_POWER_LIMIT_W`]), interpolated linearly between the bracketing
/// sweep points.
///
/// "First" matters because absorbed power need not rise monotonically with speed (a road's
/// wavelengths sweep through the body and wheel resonances); the lowest crossing is the speed
/// a driver would not exceed. A point exactly at the limit counts as reaching it.
///
/// # Errors
/// [`MetricsError::Empty`] for no speeds; [`MetricsError::LengthMismatch`]
/// (`absorbed_power_w`) when the two lengths differ; [`MetricsError::NonFinite`] for NaN or
/// infinite values; [`MetricsError::InvalidElement`] (`speeds_kmh`) for a negative speed or
/// speeds not strictly ascending; [`MetricsError::InvalidParameter`] (`limit_w`) unless the
/// limit is finite and > 0.
pub fn ride_limited_speed(
    speeds_kmh: &[f64],
    absorbed_power_w: &[f64],
    limit_w: f64,
) -> Result<RideLimit, MetricsError> {
    first_crossing(
        speeds_kmh,
        absorbed_power_w,
        limit_w,
        "absorbed_power_w",
        "limit_w",
    )
}

/// The obstacle-limited speed, km/h: the first speed at which the peak driver vertical
/// acceleration `peak_accel_mps2` (one value per speed, m/s²) reaches `limit_mps2`
/// (normally [`OBSTACLE_ACCEL_LIMIT_MPS2`], 2.5 g), interpolated like
/// [`ride_limited_speed`].
///
/// # Errors
/// As [`ride_limited_speed`], naming `peak_accel_mps2` and `limit_mps2`.
pub fn obstacle_limited_speed(
    speeds_kmh: &[f64],
    peak_accel_mps2: &[f64],
    limit_mps2: f64,
) -> Result<RideLimit, MetricsError> {
    first_crossing(
        speeds_kmh,
        peak_accel_mps2,
        limit_mps2,
        "peak_accel_mps2",
        "limit_mps2",
    )
}

/// The first linearly interpolated crossing of `limit` by `values` over ascending speeds.
fn first_crossing(
    speeds_kmh: &[f64],
    absorbed_power_w: &[f64],
    limit_w: f64,
    signal: &'static str,
    limit_name: &'static str,
) -> Result<RideLimit, MetricsError> {
    if speeds_kmh.is_empty() {
        return Err(MetricsError::Empty {
            signal: "speeds_kmh",
        });
    }
    if absorbed_power_w.len() != speeds_kmh.len() {
        return Err(MetricsError::LengthMismatch {
            signal,
            expected: speeds_kmh.len(),
            found: absorbed_power_w.len(),
        });
    }
    if !(limit_w.is_finite() && limit_w > 0.0) {
        return Err(MetricsError::InvalidParameter {
            name: limit_name,
            value: limit_w,
            reason: "must be finite and > 0",
        });
    }
    check_finite("speeds_kmh", speeds_kmh, 1)?;
    check_finite(signal, absorbed_power_w, 1)?;
    if speeds_kmh[0] < 0.0 {
        return Err(MetricsError::InvalidElement {
            name: "speeds_kmh",
            index: 0,
            value: speeds_kmh[0],
            reason: "speeds must be >= 0",
        });
    }
    if let Some(i) = speeds_kmh.windows(2).position(|w| w[1] <= w[0]) {
        return Err(MetricsError::InvalidElement {
            name: "speeds_kmh",
            index: i + 1,
            value: speeds_kmh[i + 1],
            reason: "speeds must be strictly ascending",
        });
    }
    if absorbed_power_w[0] > limit_w {
        return Ok(RideLimit::AboveAtLowest);
    }
    if absorbed_power_w[0] == limit_w {
        return Ok(RideLimit::At(speeds_kmh[0]));
    }
    let Some(i) = absorbed_power_w.iter().position(|&p| p >= limit_w) else {
        return Ok(RideLimit::Below);
    };
    // p[i−1] < limit ≤ p[i], so the denominator is positive.
    let (v0, v1) = (speeds_kmh[i - 1], speeds_kmh[i]);
    let (p0, p1) = (absorbed_power_w[i - 1], absorbed_power_w[i]);
    Ok(RideLimit::At(v0 + (limit_w - p0) / (p1 - p0) * (v1 - v0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEEDS: [f64; 5] = [10.0, 20.0, 30.0, 40.0, 50.0];

    #[test]
    fn interpolates_between_the_bracketing_points() {
        let p = [1.0, 3.0, 5.0, 9.0, 12.0];
        let r = ride_limited_speed(&SPEEDS, &p, ABSORBED_POWER_LIMIT_W).unwrap();
        assert_eq!(r, RideLimit::At(32.5));
        assert_eq!(r.as_kmh(), Some(32.5));
    }

    #[test]
    fn exact_hit_on_a_sweep_point() {
        let p = [1.0, 6.0, 7.0, 9.0, 12.0];
        assert_eq!(
            ride_limited_speed(&SPEEDS, &p, 6.0).unwrap(),
            RideLimit::At(20.0)
        );
        let p0 = [6.0, 7.0, 8.0, 9.0, 12.0];
        assert_eq!(
            ride_limited_speed(&SPEEDS, &p0, 6.0).unwrap(),
            RideLimit::At(10.0)
        );
    }

    #[test]
    fn first_crossing_of_a_non_monotonic_curve() {
        // Peaks above the limit near 20 km/h, dips below, rises again.
        let p = [2.0, 10.0, 4.0, 5.0, 20.0];
        assert_eq!(
            ride_limited_speed(&SPEEDS, &p, 6.0).unwrap(),
            RideLimit::At(15.0)
        );
    }

    #[test]
    fn outside_the_sweep() {
        let below = [1.0, 2.0, 3.0, 4.0, 5.9];
        let r = ride_limited_speed(&SPEEDS, &below, 6.0).unwrap();
        assert_eq!(r, RideLimit::Below);
        assert_eq!(r.as_kmh(), None);
        let above = [6.5, 7.0, 8.0, 9.0, 12.0];
        let r = ride_limited_speed(&SPEEDS, &above, 6.0).unwrap();
        assert_eq!(r, RideLimit::AboveAtLowest);
        assert_eq!(r.as_kmh(), None);
        assert_eq!(
            ride_limited_speed(&[40.0], &[2.0], 6.0).unwrap(),
            RideLimit::Below
        );
    }

    #[test]
    fn obstacle_limited_speed_by_hand() {
        // Peaks 10, 18, 22, 30, 26 m/s²: 2.5 g = 24.516625 m/s² is first crossed between
        // 30 km/h (22) and 40 km/h (30): 30 + (24.516625 − 22) / 8 · 10 = 33.14578125 km/h.
        let peaks = [10.0, 18.0, 22.0, 30.0, 26.0];
        let r = obstacle_limited_speed(&SPEEDS, &peaks, OBSTACLE_ACCEL_LIMIT_MPS2).unwrap();
        let RideLimit::At(v) = r else { panic!("{r:?}") };
        assert!((v - 33.145_781_25).abs() < 1e-12, "{v}");
        assert!((OBSTACLE_ACCEL_LIMIT_MPS2 - 24.516_625).abs() < 1e-12);
        assert_eq!(
            obstacle_limited_speed(&SPEEDS, &[1.0; 5], OBSTACLE_ACCEL_LIMIT_MPS2).unwrap(),
            RideLimit::Below
        );
        assert!(matches!(
            obstacle_limited_speed(&SPEEDS, &[1.0; 4], OBSTACLE_ACCEL_LIMIT_MPS2),
            Err(MetricsError::LengthMismatch {
                signal: "peak_accel_mps2",
                ..
            })
        ));
        assert!(matches!(
            obstacle_limited_speed(&SPEEDS, &[1.0; 5], 0.0),
            Err(MetricsError::InvalidParameter {
                name: "limit_mps2",
                ..
            })
        ));
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(
            ride_limited_speed(&[], &[], 6.0),
            Err(MetricsError::Empty {
                signal: "speeds_kmh"
            })
        );
        assert!(matches!(
            ride_limited_speed(&SPEEDS, &[1.0; 4], 6.0),
            Err(MetricsError::LengthMismatch {
                signal: "absorbed_power_w",
                expected: 5,
                found: 4
            })
        ));
        assert!(matches!(
            ride_limited_speed(&[10.0, 30.0, 20.0], &[1.0; 3], 6.0),
            Err(MetricsError::InvalidElement {
                name: "speeds_kmh",
                index: 2,
                ..
            })
        ));
        assert!(matches!(
            ride_limited_speed(&[10.0, 10.0], &[1.0; 2], 6.0),
            Err(MetricsError::InvalidElement { index: 1, .. })
        ));
        assert!(matches!(
            ride_limited_speed(&[-5.0, 10.0], &[1.0; 2], 6.0),
            Err(MetricsError::InvalidElement { index: 0, .. })
        ));
        assert!(matches!(
            ride_limited_speed(&SPEEDS, &[1.0, 2.0, f64::NAN, 4.0, 5.0], 6.0),
            Err(MetricsError::NonFinite {
                signal: "absorbed_power_w",
                sample: 2,
                ..
            })
        ));
        for limit in [0.0, -6.0, f64::NAN] {
            assert!(matches!(
                ride_limited_speed(&SPEEDS, &[1.0; 5], limit),
                Err(MetricsError::InvalidParameter {
                    name: "limit_w",
                    ..
                })
            ));
        }
    }
}
