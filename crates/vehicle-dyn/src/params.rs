//! Vehicle parameter sets (serde / TOML) and the embedded presets.
//!
//! Spring and damper rates are given at the strut with a motion ratio (docs/design.md §9.2:
//! wheel rate = strut rate × motion ratio²); travel limits and bump stops are given at the wheel.
//! Every preset file in `presets/` names the source of each value in a comment.

use crate::GRAVITY_MPS2;
use crate::error::ParamError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Suspension of one corner: spring, passive damper, travel limits and bump stops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspensionParams {
    /// Spring rate at the strut, N/m.
    pub spring_strut_n_per_m: f64,
    /// Damper rate at the strut in compression (stroke velocity < 0), N·s/m.
    pub damper_compression_strut_ns_per_m: f64,
    /// Damper rate at the strut in rebound (stroke velocity > 0), N·s/m.
    pub damper_rebound_strut_ns_per_m: f64,
    /// Motion ratio strut/wheel (dimensionless); wheel rate = strut rate × ratio².
    pub motion_ratio: f64,
    /// Wheel travel in compression from static equilibrium before the bump stop, m (> 0).
    pub travel_compression_m: f64,
    /// Wheel travel in rebound from static equilibrium before the rebound stop, m (> 0).
    pub travel_rebound_m: f64,
    /// Bump-stop stiffness at the wheel beyond either travel limit, N/m (0 = none).
    pub bump_stop_wheel_n_per_m: f64,
}

impl SuspensionParams {
    /// Spring rate at the wheel, N/m.
    pub fn wheel_rate_n_per_m(&self) -> f64 {
        self.spring_strut_n_per_m * self.motion_ratio * self.motion_ratio
    }
    /// Compression damping at the wheel, N·s/m.
    pub fn wheel_damping_compression_ns_per_m(&self) -> f64 {
        self.damper_compression_strut_ns_per_m * self.motion_ratio * self.motion_ratio
    }
    /// Rebound damping at the wheel, N·s/m.
    pub fn wheel_damping_rebound_ns_per_m(&self) -> f64 {
        self.damper_rebound_strut_ns_per_m * self.motion_ratio * self.motion_ratio
    }

    fn validate(&self) -> Result<(), ParamError> {
        nonneg("spring_strut_n_per_m", self.spring_strut_n_per_m)?;
        nonneg(
            "damper_compression_strut_ns_per_m",
            self.damper_compression_strut_ns_per_m,
        )?;
        nonneg(
            "damper_rebound_strut_ns_per_m",
            self.damper_rebound_strut_ns_per_m,
        )?;
        positive("motion_ratio", self.motion_ratio)?;
        positive("travel_compression_m", self.travel_compression_m)?;
        positive("travel_rebound_m", self.travel_rebound_m)?;
        nonneg("bump_stop_wheel_n_per_m", self.bump_stop_wheel_n_per_m)
    }
}

/// Vertical tire model: a spring and damper that can lift off (never pulls).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TireParams {
    /// Vertical stiffness, N/m.
    pub stiffness_n_per_m: f64,
    /// Vertical damping, N·s/m.
    pub damping_ns_per_m: f64,
}

impl TireParams {
    fn validate(&self) -> Result<(), ParamError> {
        positive("tire.stiffness_n_per_m", self.stiffness_n_per_m)?;
        nonneg("tire.damping_ns_per_m", self.damping_ns_per_m)
    }
}

/// One corner of the full vehicle: unsprung mass, suspension and tire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CornerParams {
    /// Unsprung mass of the corner, kg.
    pub unsprung_mass_kg: f64,
    /// Suspension.
    pub suspension: SuspensionParams,
    /// Tire.
    pub tire: TireParams,
}

impl CornerParams {
    fn validate(&self) -> Result<(), ParamError> {
        positive("unsprung_mass_kg", self.unsprung_mass_kg)?;
        self.suspension.validate()?;
        self.tire.validate()
    }
}

/// A quarter car (2-DOF): sprung and unsprung mass on one suspension and tire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuarterCarParams {
    /// Name of the set.
    pub name: String,
    /// Where the values come from.
    pub source: String,
    /// Sprung mass carried by the corner, kg.
    pub sprung_mass_kg: f64,
    /// Unsprung mass, kg.
    pub unsprung_mass_kg: f64,
    /// Suspension.
    pub suspension: SuspensionParams,
    /// Tire.
    pub tire: TireParams,
}

const QC_HMMWV_MOD_FRONT: &str = include_str!("../presets/quarter_hmmwv_modified_front.toml");
const QC_HMMWV_MOD_REAR: &str = include_str!("../presets/quarter_hmmwv_modified_rear.toml");
const QC_ASTR_RIG: &str = include_str!("../presets/quarter_astr_rig.toml");
const QC_MATHWORKS: &str = include_str!("../presets/quarter_mathworks.toml");
const FC_HMMWV_BASIC: &str = include_str!("../presets/hmmwv_basic.toml");
const FC_HMMWV_MOD_REPORT: &str = include_str!("../presets/hmmwv_modified_report.toml");
const FC_HMMWV_MOD: &str = include_str!("../presets/hmmwv_modified.toml");

impl QuarterCarParams {
    /// Parse and validate a TOML parameter set; `name` labels errors.
    pub fn from_toml_str(text: &str, name: &str) -> Result<Self, ParamError> {
        let p: Self = toml::from_str(text).map_err(|source| ParamError::Toml {
            name: name.to_owned(),
            source,
        })?;
        p.validate()?;
        Ok(p)
    }
    /// Read, parse and validate a TOML parameter file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ParamError> {
        let text = read(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }
    /// Check every value (finite, positive masses and stiffnesses, ...).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("sprung_mass_kg", self.sprung_mass_kg)?;
        positive("unsprung_mass_kg", self.unsprung_mass_kg)?;
        self.suspension.validate()?;
        self.tire.validate()
    }
    /// Names of the presets, the default first (the names experiment files use).
    pub const PRESETS: [&'static str; 4] = [
        "hmmwv-modified-front",
        "hmmwv-modified-rear",
        "astr-rig",
        "mathworks",
    ];

    /// The preset called `name` (one of [`Self::PRESETS`]), or `None`.
    ///
    /// ```
    /// use vehicle_dyn::QuarterCarParams;
    /// assert_eq!(QuarterCarParams::preset("astr-rig"), Some(QuarterCarParams::astr_rig()));
    /// assert_eq!(QuarterCarParams::preset("astr_rig"), None);
    /// ```
    pub fn preset(name: &str) -> Option<Self> {
        Some(match name {
            "hmmwv-modified-front" => Self::hmmwv_modified_front(),
            "hmmwv-modified-rear" => Self::hmmwv_modified_rear(),
            "astr-rig" => Self::astr_rig(),
            "mathworks" => Self::mathworks(),
            _ => return None,
        })
    }
    /// HMMWV modified, front corner (docs/design.md §9.3): 1250 / 100 kg, 60 kN/m, 3.6 kN·s/m at
    /// the wheel.
    pub fn hmmwv_modified_front() -> Self {
        Self::from_toml_str(QC_HMMWV_MOD_FRONT, "quarter_hmmwv_modified_front.toml")
            .expect("embedded preset is valid")
    }
    /// HMMWV modified, rear corner (docs/design.md §9.3): 1250 / 100 kg, 96 kN/m, 7.2 kN·s/m.
    pub fn hmmwv_modified_rear() -> Self {
        Self::from_toml_str(QC_HMMWV_MOD_REAR, "quarter_hmmwv_modified_rear.toml")
            .expect("embedded preset is valid")
    }
    /// The ASTR 2-DOF test rig (docs/design.md §9.3): 250 / 35 kg.
    pub fn astr_rig() -> Self {
        Self::from_toml_str(QC_ASTR_RIG, "quarter_astr_rig.toml").expect("embedded preset is valid")
    }
    /// MathWorks "Robust Control of Active Suspension" example (docs/design.md §9.3): 300 / 60 kg.
    pub fn mathworks() -> Self {
        Self::from_toml_str(QC_MATHWORKS, "quarter_mathworks.toml")
            .expect("embedded preset is valid")
    }
    /// Static tire load, N: (m_s + m_u)·g.
    pub fn static_wheel_load_n(&self) -> f64 {
        (self.sprung_mass_kg + self.unsprung_mass_kg) * GRAVITY_MPS2
    }
}

/// The 7-DOF full vehicle (ISO 8855 axes: x forward, y left, z up).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FullCarParams {
    /// Name of the set.
    pub name: String,
    /// Where the values come from.
    pub source: String,
    /// Sprung mass, kg.
    pub sprung_mass_kg: f64,
    /// Roll inertia about the CG, kg·m².
    pub roll_inertia_kgm2: f64,
    /// Pitch inertia about the CG, kg·m².
    pub pitch_inertia_kgm2: f64,
    /// Distance CG to front axle (a), m.
    pub cg_to_front_axle_m: f64,
    /// Distance CG to rear axle (b), m.
    pub cg_to_rear_axle_m: f64,
    /// Front track, m.
    pub track_front_m: f64,
    /// Rear track, m.
    pub track_rear_m: f64,
    /// Front anti-roll bar roll stiffness, N·m/rad (0 = none).
    pub anti_roll_bar_front_nm_per_rad: f64,
    /// Rear anti-roll bar roll stiffness, N·m/rad (0 = none).
    pub anti_roll_bar_rear_nm_per_rad: f64,
    /// Actuator force limit per corner, N (information for the controller; the plant
    /// applies whatever force it is given).
    pub actuator_force_limit_n: f64,
    /// Front corners (left and right identical).
    pub front: CornerParams,
    /// Rear corners (left and right identical).
    pub rear: CornerParams,
}

impl FullCarParams {
    /// Parse and validate a TOML parameter set; `name` labels errors.
    pub fn from_toml_str(text: &str, name: &str) -> Result<Self, ParamError> {
        let p: Self = toml::from_str(text).map_err(|source| ParamError::Toml {
            name: name.to_owned(),
            source,
        })?;
        p.validate()?;
        Ok(p)
    }
    /// Read, parse and validate a TOML parameter file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ParamError> {
        let text = read(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }
    /// Check every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("sprung_mass_kg", self.sprung_mass_kg)?;
        positive("roll_inertia_kgm2", self.roll_inertia_kgm2)?;
        positive("pitch_inertia_kgm2", self.pitch_inertia_kgm2)?;
        positive("cg_to_front_axle_m", self.cg_to_front_axle_m)?;
        positive("cg_to_rear_axle_m", self.cg_to_rear_axle_m)?;
        positive("track_front_m", self.track_front_m)?;
        positive("track_rear_m", self.track_rear_m)?;
        nonneg(
            "anti_roll_bar_front_nm_per_rad",
            self.anti_roll_bar_front_nm_per_rad,
        )?;
        nonneg(
            "anti_roll_bar_rear_nm_per_rad",
            self.anti_roll_bar_rear_nm_per_rad,
        )?;
        positive("actuator_force_limit_n", self.actuator_force_limit_n)?;
        self.front.validate()?;
        self.rear.validate()
    }
    /// Names of the presets, the default first (the names experiment files use).
    pub const PRESETS: [&'static str; 3] =
        ["hmmwv-modified", "hmmwv-basic", "hmmwv-modified-report"];

    /// The preset called `name` (one of [`Self::PRESETS`]), or `None`.
    ///
    /// ```
    /// use vehicle_dyn::FullCarParams;
    /// assert_eq!(FullCarParams::preset("hmmwv-basic"), Some(FullCarParams::hmmwv_basic()));
    /// assert_eq!(FullCarParams::preset("hmmwv"), None);
    /// ```
    pub fn preset(name: &str) -> Option<Self> {
        Some(match name {
            "hmmwv-modified" => Self::hmmwv_modified(),
            "hmmwv-basic" => Self::hmmwv_basic(),
            "hmmwv-modified-report" => Self::hmmwv_modified_report(),
            _ => return None,
        })
    }
    /// HMMWV with the report's basic suspension (docs/design.md §9.2, seed Table 1).
    pub fn hmmwv_basic() -> Self {
        Self::from_toml_str(FC_HMMWV_BASIC, "hmmwv_basic.toml").expect("embedded preset is valid")
    }
    /// HMMWV with the report's modified suspension (docs/design.md §9.2; the default vehicle).
    pub fn hmmwv_modified() -> Self {
        Self::from_toml_str(FC_HMMWV_MOD, "hmmwv_modified.toml").expect("embedded preset is valid")
    }
    /// [`Self::hmmwv_modified`] with its pitch inertia fitted so that the open-loop Sine
    /// objective peaks at 50 km/h, as in the report's figure 7 (8642 kg·m² against 7083;
    /// `ridectl calibrate`).
    ///
    /// ```
    /// use vehicle_dyn::FullCarParams;
    /// let (r, m) = (FullCarParams::hmmwv_modified_report(), FullCarParams::hmmwv_modified());
    /// assert!(r.pitch_inertia_kgm2 > m.pitch_inertia_kgm2);
    /// assert_eq!(r.sprung_mass_kg, m.sprung_mass_kg);
    /// ```
    pub fn hmmwv_modified_report() -> Self {
        Self::from_toml_str(FC_HMMWV_MOD_REPORT, "hmmwv_modified_report.toml")
            .expect("embedded preset is valid")
    }
    /// Wheelbase a + b, m.
    pub fn wheelbase_m(&self) -> f64 {
        self.cg_to_front_axle_m + self.cg_to_rear_axle_m
    }
    /// Total mass (sprung + four unsprung), kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.sprung_mass_kg + 2.0 * (self.front.unsprung_mass_kg + self.rear.unsprung_mass_kg)
    }
    /// Static tire loads FL, FR, RL, RR, N, from moment balance of the sprung mass (CG on
    /// the centre line) plus each unsprung weight.
    pub fn static_wheel_loads_n(&self) -> [f64; 4] {
        let l = self.wheelbase_m();
        let ws = self.sprung_mass_kg * GRAVITY_MPS2;
        let front =
            0.5 * ws * self.cg_to_rear_axle_m / l + self.front.unsprung_mass_kg * GRAVITY_MPS2;
        let rear =
            0.5 * ws * self.cg_to_front_axle_m / l + self.rear.unsprung_mass_kg * GRAVITY_MPS2;
        [front, front, rear, rear]
    }
}

impl Default for FullCarParams {
    fn default() -> Self {
        Self::hmmwv_modified()
    }
}

impl Default for QuarterCarParams {
    fn default() -> Self {
        Self::hmmwv_modified_front()
    }
}

fn read(path: &Path) -> Result<String, ParamError> {
    std::fs::read_to_string(path).map_err(|source| ParamError::Io {
        path: path.to_owned(),
        source,
    })
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::Invalid {
            field,
            value,
            reason: "must be finite and > 0",
        })
    }
}

pub(crate) fn nonneg(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::Invalid {
            field,
            value,
            reason: "must be finite and >= 0",
        })
    }
}
