//! Roads of an experiment: the built-in report roads, CSV files and generated ISO 8608
//! roads behind one cheap-to-clone, thread-safe type.

use crate::config::{BUILTIN_ROADS, Experiment};
use crate::error::ConfigError;
use std::sync::Arc;
use vehicle_dyn::road::{
    CurbRoad, FlatRoad, Iso8608Params, PERRYMAN3_SURROGATE_SEED, RoadClass, RoadProfile, SineRoad,
    TabulatedRoad, Track, both_tracks_each, perryman3_surrogate,
};

/// A road profile of any kind (static dispatch; tables shared between threads).
#[derive(Debug, Clone)]
pub enum Road {
    /// The report's sine road.
    Sine(SineRoad),
    /// The report's curb.
    Curb(CurbRoad),
    /// A flat road.
    Flat,
    /// A tabulated road (CSV file, ISO 8608 or the Perryman 3 surrogate).
    Table(Arc<TabulatedRoad>),
    /// One road up to `at_m`, another from there on (a terrain change mid-run).
    Spliced(Arc<(Road, Road)>, f64),
}

/// Evaluates `$call` on the profile that covers `$x` (statically dispatched: this is the
/// innermost loop of every run), `$r` bound to it.
macro_rules! on_profile {
    ($road:expr, $x:expr, |$r:ident| $call:expr) => {
        match $road {
            Road::Sine($r) => $call,
            Road::Curb($r) => $call,
            Road::Flat => {
                let $r = &FlatRoad;
                $call
            }
            Road::Table($r) => $call,
            Road::Spliced(pair, at) => {
                let $r: &Road = if $x < *at { &pair.0 } else { &pair.1 };
                $call
            }
        }
    };
}

impl RoadProfile for Road {
    #[inline]
    fn height_m(&self, track: Track, x_m: f64) -> f64 {
        on_profile!(self, x_m, |r| r.height_m(track, x_m))
    }
    #[inline]
    fn slope(&self, track: Track, x_m: f64) -> f64 {
        on_profile!(self, x_m, |r| r.slope(track, x_m))
    }
    #[inline]
    fn height_and_slope(&self, track: Track, x_m: f64) -> (f64, f64) {
        on_profile!(self, x_m, |r| r.height_and_slope(track, x_m))
    }
    #[inline]
    fn both_tracks(&self, x_m: f64) -> ([f64; 2], [f64; 2]) {
        on_profile!(self, x_m, |r| r.both_tracks(x_m))
    }
    #[inline]
    fn both_tracks_at(&self, x_m: &[f64], height_m: &mut [[f64; 2]], slope: &mut [[f64; 2]]) {
        match self {
            Road::Table(r) => r.both_tracks_at(x_m, height_m, slope),
            _ => both_tracks_each(self, x_m, height_m, slope),
        }
    }
}

impl Road {
    /// Length covered by the profile, m (`None` for analytic roads, which go on forever).
    #[must_use]
    pub fn length_m(&self) -> Option<f64> {
        match self {
            Road::Table(t) => t.distances_m().last().copied(),
            Road::Spliced(r, _) => r.1.length_m(),
            _ => None,
        }
    }
}

/// A built-in road by name (`sine`, `curb`, `perryman3`, `flat`).
#[must_use]
pub fn builtin(name: &str) -> Option<Road> {
    Some(match name {
        "sine" => Road::Sine(SineRoad::report()),
        "curb" => Road::Curb(CurbRoad::report()),
        "flat" => Road::Flat,
        "perryman3" => Road::Table(Arc::new(perryman3_surrogate(PERRYMAN3_SURROGATE_SEED))),
        _ => return None,
    })
}

/// Builds the road called `name` in the experiment (a built-in or a `[[road]]` table) and
/// checks it covers `needed_m` of driving (a table road would otherwise hold its last
/// height and silently end the excitation).
///
/// # Errors
/// The file cannot be read or parsed (the message names file and line), a generator
/// parameter is invalid, or the road is too short.
pub fn build(e: &Experiment, name: &str, needed_m: f64) -> Result<Road, ConfigError> {
    let road = if let Some(r) = builtin(name) {
        r
    } else {
        let Some(t) = e.road.iter().find(|r| r.name == name) else {
            return Err(ConfigError::Invalid {
                file: e.source.clone(),
                field: "sweep.roads".into(),
                reason: format!("unknown road `{name}`"),
            });
        };
        let wrap = |source| ConfigError::Road {
            file: e.source.clone(),
            road: name.to_owned(),
            source,
        };
        if let Some(f) = &t.file {
            Road::Table(Arc::new(
                TabulatedRoad::from_csv_path(&e.resolve(f)).map_err(wrap)?,
            ))
        } else {
            let class = t
                .iso8608_class
                .as_deref()
                .and_then(RoadClass::from_letter)
                .ok_or_else(|| ConfigError::Invalid {
                    file: e.source.clone(),
                    field: format!("road `{name}`.iso8608_class"),
                    reason: "must be one of A … H".into(),
                })?;
            let p = Iso8608Params::class(class, t.length_m.unwrap_or(250.0), t.seed.unwrap_or(1));
            Road::Table(Arc::new(p.generate().map_err(wrap)?))
        }
    };
    if let Some(len) = road.length_m()
        && len < needed_m
    {
        return Err(ConfigError::Invalid {
            file: e.source.clone(),
            field: format!("road `{name}`"),
            reason: format!(
                "the profile is {len:.1} m long but the runs need {needed_m:.1} m (run length plus wheelbase and preview)"
            ),
        });
    }
    Ok(road)
}

/// RMS height per track (m) of a road over `[0, length_m]`, sampled every `dx_m`.
#[must_use]
pub fn rms_heights_m(road: &Road, length_m: f64, dx_m: f64) -> [f64; 2] {
    let n = (length_m / dx_m).floor() as usize + 1;
    let mut out = [0.0; 2];
    for (k, track) in [Track::Left, Track::Right].into_iter().enumerate() {
        let s: f64 = (0..n)
            .map(|i| road.height_m(track, i as f64 * dx_m).powi(2))
            .sum();
        out[k] = (s / n as f64).sqrt();
    }
    out
}

/// Built-in roads and what they are.
pub const BUILTIN_DESCRIPTIONS: [(&str, &str); 4] = [
    (
        "sine",
        "report §5: 0.10 m amplitude, 10 m wavelength, 30 m flat lead-in, both tracks",
    ),
    (
        "curb",
        "report §5: 0.10 m high from 30 m to 40 m, true steps (docs/design.md §11.1)",
    ),
    (
        "perryman3",
        "SURROGATE for Perryman 3 (no public profile): seeded two-track ISO 8608 class-E road, w = 2, 0.05–4.5 cycle/m, RMS ≈ 28 mm (docs/design.md §11.4)",
    ),
    ("flat", "zero height everywhere"),
];

/// A built-in road by name, or a road CSV file by path.
///
/// # Errors
/// Neither a built-in name nor a readable, valid road file (the message names file and
/// line).
pub fn load_any(name_or_file: &str) -> Result<Road, ConfigError> {
    if let Some(r) = builtin(name_or_file) {
        return Ok(r);
    }
    let path = std::path::Path::new(name_or_file);
    if !path.exists() {
        return Err(ConfigError::Invalid {
            file: name_or_file.to_owned(),
            field: "road".into(),
            reason: format!(
                "no such file, and not a built-in road ({})",
                BUILTIN_ROADS.join(", ")
            ),
        });
    }
    TabulatedRoad::from_csv_path(path)
        .map(|t| Road::Table(Arc::new(t)))
        .map_err(|source| ConfigError::Road {
            file: name_or_file.to_owned(),
            road: name_or_file.to_owned(),
            source,
        })
}

/// Estimated ISO 8608 class of a road track: the displacement variance in the band
/// `[n1, n2]` from a periodogram of the profile, divided by the variance a class road of
/// waviness 2 has there, `Gd(n0)·n0²·(1/n1 − 1/n2)`, gives Gd(n0); the class is the
/// nearest in ISO's ×4 steps. Returns `(Gd(n0) in m³, class letter)`. The periodogram is
/// an FFT, so a long road file costs `O(n log n)` with `n` samples every 0.05 m.
#[must_use]
pub fn estimate_iso8608(road: &Road, track: Track, length_m: f64) -> (f64, char) {
    let dx = 0.05;
    let n = (length_m / dx).floor() as usize;
    if n < 16 {
        return (0.0, '?');
    }
    let z: Vec<f64> = (0..n)
        .map(|i| road.height_m(track, i as f64 * dx))
        .collect();
    let mean = z.iter().sum::<f64>() / n as f64;
    let l = n as f64 * dx;
    let (n1, n2) = (0.05, 2.0);
    let k1 = (n1 * l).ceil() as usize;
    let k2 = ((n2 * l).floor() as usize).min(n / 2);
    // The periodogram by FFT (rustfft), O(n log n): the DFT it replaces took O(n²) and did
    // not finish on a long road file.
    let mut spectrum: Vec<rustfft::num_complex::Complex<f64>> = z
        .iter()
        .map(|zi| rustfft::num_complex::Complex::new(zi - mean, 0.0))
        .collect();
    rustfft::FftPlanner::new()
        .plan_fft_forward(n)
        .process(&mut spectrum);
    // One-sided power of bin k: 2|Z_k|²/N².
    let var: f64 = spectrum[k1.max(1)..=k2]
        .iter()
        .map(|c| 2.0 * c.norm_sqr() / (n as f64 * n as f64))
        .sum();
    let n0 = vehicle_dyn::road::iso8608::N0_CYCLES_PER_M;
    let gd = var / (n0 * n0 * (1.0 / n1 - 1.0 / n2));
    if gd <= 0.0 {
        return (0.0, '-');
    }
    let k = ((gd / 16e-6).ln() / 4f64.ln()).round().clamp(0.0, 7.0) as u8;
    (gd, char::from(b'A' + k))
}

/// A human-readable description: length, RMS per track, estimated ISO 8608 class.
#[must_use]
pub fn describe(road: &Road, name: &str) -> String {
    let length = road.length_m().unwrap_or(250.0);
    let rms = rms_heights_m(road, length, 0.01);
    let (gd_l, cl) = estimate_iso8608(road, Track::Left, length);
    let (gd_r, cr) = estimate_iso8608(road, Track::Right, length);
    let kind = if road.length_m().is_some() {
        "tabulated"
    } else {
        "analytic (evaluated over 250 m)"
    };
    format!(
        "road        {name}\nkind        {kind}\nlength      {length:.2} m\nRMS height  left {:.2} mm, right {:.2} mm\nISO 8608    left class {cl} (Gd(n0) ≈ {:.0}e-6 m³), right class {cr} (Gd(n0) ≈ {:.0}e-6 m³), estimated over 0.05–2 cycle/m assuming w = 2",
        rms[0] * 1e3,
        rms[1] * 1e3,
        gd_l * 1e6,
        gd_r * 1e6
    )
}

/// CSV text of a generated road: an ISO 8608 class (`iso8608 = "C"`, with `length_m` and
/// `seed`) or a built-in preset sampled every 0.05 m over `length_m`.
///
/// # Errors
/// Neither or both given, an unknown class or preset, or invalid generator parameters.
pub fn generate_csv(
    iso8608: Option<&str>,
    preset: Option<&str>,
    length_m: f64,
    seed: u64,
) -> Result<String, ConfigError> {
    let bad = |reason: String| ConfigError::Invalid {
        file: "<command line>".into(),
        field: "roads generate".into(),
        reason,
    };
    if !(length_m.is_finite() && length_m >= 10.0) {
        return Err(bad(format!("--length-m must be ≥ 10 m, got {length_m}")));
    }
    match (iso8608, preset) {
        (Some(c), None) => {
            let class = RoadClass::from_letter(c)
                .ok_or_else(|| bad(format!("unknown ISO 8608 class `{c}` (A … H)")))?;
            let t = Iso8608Params::class(class, length_m, seed)
                .generate()
                .map_err(|source| ConfigError::Road {
                    file: "<command line>".into(),
                    road: format!("iso8608 {c}"),
                    source,
                })?;
            Ok(t.to_csv_string())
        }
        (None, Some(p)) => {
            let r = builtin(p).ok_or_else(|| {
                bad(format!(
                    "unknown preset `{p}` ({})",
                    BUILTIN_ROADS.join(", ")
                ))
            })?;
            let n = (length_m / 0.05).round() as usize;
            let x: Vec<f64> = (0..=n).map(|i| i as f64 * 0.05).collect();
            let l: Vec<f64> = x.iter().map(|&x| r.height_m(Track::Left, x)).collect();
            let rr: Vec<f64> = x.iter().map(|&x| r.height_m(Track::Right, x)).collect();
            let t = TabulatedRoad::new(x, l, rr).map_err(|source| ConfigError::Road {
                file: "<command line>".into(),
                road: p.to_owned(),
                source,
            })?;
            Ok(t.to_csv_string())
        }
        _ => Err(bad(
            "give exactly one of --iso8608 CLASS and --preset NAME".into()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_estimate_recovers_generated_classes() {
        for (class, letter) in [(RoadClass::C, 'C'), (RoadClass::E, 'E')] {
            let t = Iso8608Params::class(class, 250.0, 5).generate().unwrap();
            let road = Road::Table(Arc::new(t));
            let (gd, c) = estimate_iso8608(&road, Track::Left, 250.0);
            assert_eq!(c, letter, "Gd {gd:e}");
            // Within a factor √2 of the class's geometric mean (the ISO class spans ×4).
            let ratio = gd / class.gd_n0_m3();
            assert!(ratio > 0.7 && ratio < 1.4, "{ratio}");
        }
    }

    /// The FFT periodogram gives the band variance of the direct DFT sum (the second
    /// method) within rounding, on an odd, non-power-of-two length.
    #[test]
    fn fft_estimate_equals_the_direct_dft() {
        let t = Iso8608Params::class(RoadClass::D, 60.05, 3)
            .generate()
            .unwrap();
        let road = Road::Table(Arc::new(t));
        let (dx, length): (f64, f64) = (0.05, 60.05);
        let n = (length / dx).floor() as usize;
        let z: Vec<f64> = (0..n)
            .map(|i| road.height_m(Track::Left, i as f64 * dx))
            .collect();
        let mean = z.iter().sum::<f64>() / n as f64;
        let l = n as f64 * dx;
        let (k1, k2) = (
            (0.05 * l).ceil() as usize,
            ((2.0 * l).floor() as usize).min(n / 2),
        );
        let mut var = 0.0;
        for k in k1.max(1)..=k2 {
            let w = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let (re, im) = z.iter().enumerate().fold((0.0, 0.0), |(re, im), (i, zi)| {
                let (s, c) = (w * i as f64).sin_cos();
                (re + (zi - mean) * c, im - (zi - mean) * s)
            });
            var += 2.0 * (re * re + im * im) / (n as f64 * n as f64);
        }
        let n0 = vehicle_dyn::road::iso8608::N0_CYCLES_PER_M;
        let direct = var / (n0 * n0 * (1.0 / 0.05 - 1.0 / 2.0));
        let (gd, _) = estimate_iso8608(&road, Track::Left, length);
        assert!((gd - direct).abs() <= 1e-9 * direct, "{gd} vs {direct}");
    }

    #[test]
    fn perryman_surrogate_is_class_e_with_documented_rms() {
        let r = builtin("perryman3").unwrap();
        let rms = rms_heights_m(&r, 250.0, 0.05);
        assert!(rms[0] > 0.025 && rms[0] < 0.038, "{rms:?}");
        assert_eq!(estimate_iso8608(&r, Track::Left, 250.0).1, 'E');
    }

    #[test]
    fn sine_rms_is_amplitude_over_root_two_after_lead_in() {
        let r = builtin("sine").unwrap();
        // 220 m of sine after 30 m flat over 250 m: RMS² = 0.1²/2 · 220/250.
        let rms = rms_heights_m(&r, 250.0, 0.001);
        let expect = (0.01 / 2.0 * 220.0 / 250.0f64).sqrt();
        assert!((rms[0] - expect).abs() < 1e-4, "{} vs {expect}", rms[0]);
    }

    #[test]
    fn spliced_road_switches_at_its_distance() {
        let c = Road::Table(Arc::new(
            Iso8608Params::class(RoadClass::C, 250.0, 1)
                .generate()
                .unwrap(),
        ));
        let e = Road::Table(Arc::new(
            Iso8608Params::class(RoadClass::E, 250.0, 2)
                .generate()
                .unwrap(),
        ));
        let s = Road::Spliced(Arc::new((c.clone(), e.clone())), 100.0);
        for x in [0.0, 50.0, 99.9] {
            assert_eq!(s.height_m(Track::Left, x), c.height_m(Track::Left, x));
        }
        for x in [100.0, 150.0, 240.0] {
            assert_eq!(
                s.height_and_slope(Track::Right, x),
                e.height_and_slope(Track::Right, x)
            );
        }
        // Class E is 16× the PSD of class C: 4× the RMS.
        let tail = |r: &Road, a: f64| {
            let n = 2000;
            ((0..n)
                .map(|i| r.height_m(Track::Left, a + i as f64 * 0.05).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt()
        };
        let ratio = tail(&s, 140.0) / tail(&s, 0.0);
        assert!(ratio > 2.5 && ratio < 6.0, "{ratio}");
    }

    #[test]
    fn generated_csv_reads_back() {
        let text = generate_csv(Some("d"), None, 50.0, 2).unwrap();
        let t = TabulatedRoad::from_csv_str(&text, "gen.csv").unwrap();
        assert!((t.distances_m().last().unwrap() - 50.0).abs() < 0.1);
        assert!(generate_csv(Some("Z"), None, 50.0, 2).is_err());
        assert!(generate_csv(None, None, 50.0, 2).is_err());
    }
}
