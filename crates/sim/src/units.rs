//! Unit conversions and formatting at the edges (km/h in file names, labels and tables).

/// A speed in km/h as it appears in file names, labels and tables (`50`, `52.5`).
#[must_use]
pub fn fmt_speed(kmh: f64) -> String {
    let r = (kmh * 1000.0).round() / 1000.0;
    if (r - r.round()).abs() < 1e-9 {
        format!("{}", r.round() as i64)
    } else {
        format!("{r}")
    }
}
