//! The Perryman 3 surrogate road (docs/design.md §11.4). Perryman 3 (Aberdeen Proving Ground)
//! has no public profile; this is a seeded two-track ISO 8608 road standing in for it.

use super::{Iso8608Params, TabulatedRoad};

/// Settings of the Perryman 3 **surrogate**: w = 2, Gd(n0) = 4096e-6 m³ (ISO class E
/// geometric mean), wavelengths above 20 m removed (n ≥ 0.05 cycle/m) and content up to
/// 4.5 cycles/m (50 Hz at 40 km/h, the report's "broadband out to 50 Hz"), which gives an
/// RMS of √(Gd(n0) n0² (1/0.05 − 1/4.5)) = 28.5 mm, inside the 25–38 mm of docs/design.md
/// §11.4. 250 m long at 0.05 m with a 5 m fade-in from flat, HMMWV track 1.82 m.
pub fn perryman3_surrogate_params(seed: u64) -> Iso8608Params {
    Iso8608Params {
        gd_n0_m3: 4096e-6,
        waviness: 2.0,
        n_min_cycles_per_m: 0.05,
        n_max_cycles_per_m: 4.5,
        length_m: 250.0,
        dx_m: 0.05,
        track_width_m: 1.82,
        fade_in_m: 5.0,
        seed,
    }
}

/// Seed of the shipped `roads/perryman3_surrogate.csv`.
pub const PERRYMAN3_SURROGATE_SEED: u64 = 3;

/// The Perryman 3 surrogate road generated with `seed` (the shipped file uses
/// [`PERRYMAN3_SURROGATE_SEED`]).
///
/// ```
/// use vehicle_dyn::road::{perryman3_surrogate, Track};
/// let r = perryman3_surrogate(3);
/// let z = r.heights_m(Track::Left);
/// let rms = (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt();
/// assert!(rms > 0.020 && rms < 0.038, "{rms}");
/// ```
pub fn perryman3_surrogate(seed: u64) -> TabulatedRoad {
    perryman3_surrogate_params(seed)
        .generate()
        .expect("the surrogate settings are valid")
}
