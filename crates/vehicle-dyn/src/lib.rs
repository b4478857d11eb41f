//! Ride-dynamics plants for ridectl: a 2-DOF quarter car and a 7-DOF full vehicle (heave,
//! pitch, roll and four wheel hops, ISO 8855 axes), the HMMWV presets of the ARL report, road
//! profiles (CSV, sine, curb, ISO 8608, the Perryman 3 surrogate), wheel inputs with the
//! rear-axle delay and a road preview sampler.
//!
//! Everything is SI (m, s, N, kg, rad) inside. States are deviations from static
//! equilibrium on a flat road, so a plant starts at rest with no transient. The crate knows
//! nothing of control: a plant steps over one control period with the actuator forces held
//! (zero-order hold) and, optionally, a [`ForceElement`] per corner that the integrator
//! evaluates at every RK4 substep (for MR dampers, adapted in `crates/sim`).
//!
//! ```
//! use vehicle_dyn::{FullCar, FullCarParams, Plant, road::{SineRoad, WheelInputs}};
//! let params = FullCarParams::hmmwv_modified();
//! let mut car = FullCar::new(&params, Default::default()).unwrap();
//! let road = WheelInputs::new(SineRoad::report(), 40.0 / 3.6, params.wheelbase_m());
//! for _ in 0..10 {
//!     car.step(&road, &[0.0; 4], &mut []).unwrap();
//! }
//! assert!((car.time_s() - 0.1).abs() < 1e-12);
//! ```
//!
//! All `unsafe` code is in `kernels` (one multiversioned step, with its switch).

#![deny(unsafe_code)]

pub mod corner;
pub mod error;
pub mod force_element;
pub mod full_car;
pub mod integrate;
#[allow(unsafe_code)]
pub mod kernels;
pub mod linear;
pub mod params;
pub mod plant;
pub mod quantity;
pub mod quantity_names;
pub mod quarter_car;
pub mod road;
pub mod sensors;

pub use error::{ParamError, RoadError, SensorError, SensorSpecError, StepError, UnknownQuantity};
pub use force_element::{ELEMENT_STATES, ElementState, ForceElement};
pub use full_car::FullCar;
pub use integrate::Integrator;
pub use linear::{LinearModel, Mode};
pub use params::{CornerParams, FullCarParams, QuarterCarParams, SuspensionParams, TireParams};
pub use plant::Plant;
pub use quantity::{Corner, Quantity, QuantitySource};
pub use quantity_names::QUANTITY_NAMES;
pub use quarter_car::QuarterCar;
pub use sensors::{SensorChannel, SensorModel};

/// Standard gravity, m/s² (ISO 80000-3).
pub const GRAVITY_MPS2: f64 = 9.806_65;
