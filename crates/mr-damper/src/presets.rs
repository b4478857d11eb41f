//! Ready-made dampers, every number with its source or marked \[A\] (assumed).
//!
//! Tags as in ridectl's `docs/design.md` §1.1: \[S\] read in a public source, \[M\] recalled
//! from the named publication, \[calc\] derived here, \[A\] assumed.

use crate::bidirectional_pm::{BidirectionalPmDamper, BidirectionalPmParams, Hysteresis};
use crate::bouc_wen::{SpencerBoucWen, SpencerParams};
use crate::coil::{CoilDriver, CoilParams};
use crate::error::DamperError;
use crate::fluid::FluidCurve;
use crate::tanh::{TanhDamper, TanhParams};

/// A preset damper that cannot be built by name ([`by_name`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PresetError {
    /// No preset has this name.
    #[error("unknown MR damper preset {name:?} (known: {})", NAMES.join(", "))]
    Unknown {
        /// The name given.
        name: String,
    },
    /// The force scale of the Spencer model is not finite and > 0.
    #[error("force_scale must be finite and > 0, got {value}")]
    ForceScale {
        /// The ratio given.
        value: f64,
    },
    /// An option given for a preset it does not apply to.
    #[error("{option} applies to the {preset} preset only")]
    NotApplicable {
        /// The option, e.g. `pre_yield_stroke_m`.
        option: &'static str,
        /// The preset it applies to.
        preset: &'static str,
    },
    /// The model rejected the resulting parameters.
    #[error(transparent)]
    Damper(#[from] DamperError),
}

/// Reference stroke velocity in m/s at which the HMMWV damper is sized \[A\]: a typical
/// peak strut velocity in off-road ride (the damper stroke is ≈ ±54 mm at mid-stroke,
/// `docs/design.md` §9.2; 0.5 m/s is that amplitude at ≈ 1.5 Hz, near the body modes).
///
/// # Example
///
/// ```
/// assert_eq!(mr_damper::presets::HMMWV_SIZING_VELOCITY_MPS, 0.5);
/// ```
pub const HMMWV_SIZING_VELOCITY_MPS: f64 = 0.5;

/// The passive strut damping in N·s/m the fail-safe force reproduces at
/// [`HMMWV_SIZING_VELOCITY_MPS`]: the modified HMMWV's front strut damper, 15 kN·s/m
/// (seed Table 1 \[S\], `docs/design.md` §9.2, which makes the modified vehicle the default).
///
/// # Example
///
/// ```
/// assert_eq!(mr_damper::presets::HMMWV_FAIL_SAFE_DAMPING_NSPM, 15_000.0);
/// ```
pub const HMMWV_FAIL_SAFE_DAMPING_NSPM: f64 = 15_000.0;

/// The HMMWV-size bidirectional permanent-magnet damper's parameters.
///
/// Sizing (see `docs/mr-damper.md`):
///
/// - magnetic circuit: B_pm = 0.30 T, k_i = 0.30 T/A, B_s = 0.8 T, i ∈ [−1, +1.5] A
///   (`docs/design.md` §10.7 \[A\]); the field cancels at −1 A and is 0.287 T at 0 A and 0.587 T
///   at 1.5 A \[calc\];
/// - fluid: MRF-132DG (`docs/design.md` §10.5);
/// - field-off viscous coefficient c_visc = 2 kN·s/m \[A\]: soft enough that the cancelled
///   damper (1 kN at 0.5 m/s) is well below every passive strut setting of seed Table 1
///   (15–30 kN·s/m);
/// - yield area K_y = 0.5161 m² \[calc\]: chosen so that the fail-safe force at 0.5 m/s equals
///   the modified front strut's passive force, 15 kN·s/m × 0.5 m/s = 7.5 kN, i.e.
///   K_y = (7.5 kN − c_visc·0.5 m/s)/τ_y(0.287 T) = 6.5 kN/12.595 kPa. The maximum force is
///   then ≈ 17.2 kN at 0.5 m/s, above the basic HMMWV's 30 kN·s/m × 0.5 m/s = 15 kN and
///   inside the 10–20 kN of `docs/design.md` §10.3; far below the seed's 150 kN *active*
///   actuator limit (Table 2), which an MR damper cannot reach. An equivalent geometry is
///   flow coefficient 2.5, piston area 2.0e-3 m², active length 0.103 m, gap 1 mm \[A\];
/// - smooth-sign velocity scale v_s = 0.02 m/s \[A\], the ratio of yield force to pre-yield
///   damping of the Spencer device at 1.5 V (f_c/(c_0 + c_1) ≈ 698 N / 31.4 kN·s/m ≈
///   0.022 m/s \[calc from `docs/design.md` §10.3\]); the yield part reaches 99.5 % of F_y at
///   0.2 m/s. The steepest slope dF/dv is then c_visc + F_y,max/v_s ≈ 0.81 MN·s/m
///   ([`BidirectionalPmDamper::max_damping_slope_nspm`]): a plant integrator must keep its
///   explicit substeps below ≈ 2.8·m_u/0.81e6 ≈ 0.35 ms for m_u = 100 kg;
/// - no hysteresis (use [`BidirectionalPmDamper::with_hysteresis`] for a Dahl loop).
///
/// # Example
///
/// ```
/// let p = mr_damper::presets::hmmwv_bidirectional_params();
/// assert_eq!(p.viscous_coefficient_nspm, 2000.0);
/// ```
pub fn hmmwv_bidirectional_params() -> BidirectionalPmParams {
    BidirectionalPmParams {
        viscous_coefficient_nspm: 2000.0,
        yield_area_m2: 0.5161,
        magnet_field_t: 0.30,
        coil_gain_tpa: 0.30,
        saturation_field_t: 0.8,
        current_min_a: -1.0,
        current_max_a: 1.5,
        smoothing_velocity_mps: 0.02,
        hysteresis: Hysteresis::None,
        fluid: FluidCurve::mrf_132dg(),
    }
}

/// The HMMWV-size bidirectional permanent-magnet damper ([`hmmwv_bidirectional_params`]).
///
/// # Example
///
/// ```
/// use mr_damper::{presets, DamperModel};
/// let d = presets::hmmwv_bidirectional();
/// let f0 = d.force(&d.initial_state(), 0.0, 0.5, 0.0);
/// assert!((f0 + 7500.0).abs() < 10.0); // fail-safe = passive modified front strut
/// ```
pub fn hmmwv_bidirectional() -> BidirectionalPmDamper {
    BidirectionalPmDamper::new(hmmwv_bidirectional_params()).expect("preset parameters are valid")
}

/// Spencer et al. (1997) modified Bouc–Wen device ([`SpencerParams::spencer_1997`]): a
/// ≈ 3 kN prototype; the input is the filtered command voltage u in V (0–2.25 V).
///
/// # Example
///
/// ```
/// use mr_damper::{presets, DamperModel};
/// assert_eq!(presets::spencer_1997().current_limits(), (0.0, 2.25));
/// ```
pub fn spencer_1997() -> SpencerBoucWen {
    SpencerBoucWen::new(SpencerParams::spencer_1997()).expect("preset parameters are valid")
}

/// The hyperbolic-tangent model with the assumed RD-8040-1 set ([`TanhParams::rd_8040_1`]).
///
/// # Example
///
/// ```
/// use mr_damper::{presets, DamperModel};
/// assert_eq!(presets::rd_8040_1_tanh().current_limits(), (0.0, 1.0));
/// ```
pub fn rd_8040_1_tanh() -> TanhDamper {
    TanhDamper::new(TanhParams::rd_8040_1()).expect("preset parameters are valid")
}

/// The default coil and current driver ([`CoilParams::default_driver`]: L/R = 10 ms,
/// τ_d = 3 ms, 24 V).
///
/// # Example
///
/// ```
/// let c = mr_damper::presets::default_coil();
/// assert!((c.coil_time_constant_s() - 0.01).abs() < 1e-15);
/// ```
pub fn default_coil() -> CoilDriver {
    CoilDriver::new(CoilParams::default_driver()).expect("preset parameters are valid")
}

/// Names of the damper presets [`by_name`] builds, the default first.
pub const NAMES: [&str; 3] = ["hmmwv-bidirectional", "spencer-1997", "rd-8040-1-tanh"];

/// A preset damper: each model type its own variant, so that its state type stays static.
#[derive(Debug, Clone)]
pub enum PresetDamper {
    /// [`hmmwv_bidirectional`], with Dahl hysteresis if a pre-yield stroke was given.
    Bidirectional(BidirectionalPmDamper),
    /// [`spencer_1997`], its forces scaled if a force scale was given.
    Spencer(SpencerBoucWen),
    /// [`rd_8040_1_tanh`].
    Tanh(TanhDamper),
}

/// The preset damper called `name` (one of [`NAMES`]) with its options:
/// `pre_yield_stroke_m` (the bidirectional damper only: Dahl hysteresis with this pre-yield
/// stroke, m, instead of the memoryless smooth sign) and `force_scale` (the Spencer model
/// only: its forces α, c_0, c_1 scaled by this ratio).
///
/// # Example
///
/// ```
/// use mr_damper::presets::{self, PresetDamper};
/// assert!(matches!(presets::by_name("spencer-1997", None, Some(2.0)), Ok(PresetDamper::Spencer(_))));
/// assert!(presets::by_name("spencer-1997", Some(1e-3), None).is_err());
/// ```
///
/// # Errors
/// [`PresetError::Unknown`] for another name; [`PresetError::ForceScale`] for a force
/// scale that is not finite and > 0; [`PresetError::Damper`] when the model rejects the
/// pre-yield stroke; then [`PresetError::NotApplicable`] for an option the preset does not
/// take.
pub fn by_name(
    name: &str,
    pre_yield_stroke_m: Option<f64>,
    force_scale: Option<f64>,
) -> Result<PresetDamper, PresetError> {
    let model = match name {
        "hmmwv-bidirectional" => {
            let d = hmmwv_bidirectional();
            PresetDamper::Bidirectional(match pre_yield_stroke_m {
                Some(x) => d.with_hysteresis(Hysteresis::Dahl {
                    pre_yield_stroke_m: x,
                })?,
                None => d,
            })
        }
        "spencer-1997" => PresetDamper::Spencer(match force_scale {
            Some(s) => {
                if !(s.is_finite() && s > 0.0) {
                    return Err(PresetError::ForceScale { value: s });
                }
                SpencerBoucWen::new(SpencerParams::spencer_1997().scaled_forces(s))?
            }
            None => spencer_1997(),
        }),
        "rd-8040-1-tanh" => PresetDamper::Tanh(rd_8040_1_tanh()),
        other => {
            return Err(PresetError::Unknown {
                name: other.to_owned(),
            });
        }
    };
    if pre_yield_stroke_m.is_some() && !matches!(model, PresetDamper::Bidirectional(_)) {
        return Err(PresetError::NotApplicable {
            option: "pre_yield_stroke_m",
            preset: NAMES[0],
        });
    }
    if force_scale.is_some() && !matches!(model, PresetDamper::Spencer(_)) {
        return Err(PresetError::NotApplicable {
            option: "force_scale",
            preset: NAMES[1],
        });
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DamperModel;

    #[test]
    fn every_name_builds_its_model() {
        assert!(matches!(
            by_name(NAMES[0], None, None),
            Ok(PresetDamper::Bidirectional(d)) if d == hmmwv_bidirectional()
        ));
        assert!(matches!(
            by_name(NAMES[1], None, None),
            Ok(PresetDamper::Spencer(d)) if d.current_limits() == spencer_1997().current_limits()
        ));
        assert!(matches!(
            by_name(NAMES[2], None, None),
            Ok(PresetDamper::Tanh(_))
        ));
    }

    #[test]
    fn options_reach_the_model() {
        let Ok(PresetDamper::Bidirectional(d)) = by_name(NAMES[0], Some(2e-3), None) else {
            panic!("not the bidirectional damper");
        };
        assert_eq!(
            d.params().hysteresis,
            Hysteresis::Dahl {
                pre_yield_stroke_m: 2e-3
            }
        );
        let Ok(PresetDamper::Spencer(d)) = by_name(NAMES[1], None, Some(2.0)) else {
            panic!("not the Spencer model");
        };
        assert_eq!(
            d.params().c0a_nspm,
            2.0 * SpencerParams::spencer_1997().c0a_nspm
        );
    }

    #[test]
    fn errors_name_the_preset_or_option() {
        let msg = |r: Result<PresetDamper, PresetError>| r.unwrap_err().to_string();
        assert_eq!(
            msg(by_name("hmmwv_bidirectional", None, None)),
            "unknown MR damper preset \"hmmwv_bidirectional\" (known: hmmwv-bidirectional, \
             spencer-1997, rd-8040-1-tanh)"
        );
        assert_eq!(
            msg(by_name(NAMES[1], None, Some(0.0))),
            "force_scale must be finite and > 0, got 0"
        );
        assert!(matches!(
            by_name(NAMES[0], Some(-1.0), None),
            Err(PresetError::Damper(_))
        ));
        assert_eq!(
            msg(by_name(NAMES[2], Some(1e-3), None)),
            "pre_yield_stroke_m applies to the hmmwv-bidirectional preset only"
        );
        assert_eq!(
            msg(by_name(NAMES[2], None, Some(-1.0))),
            "force_scale applies to the spencer-1997 preset only"
        );
    }
}
