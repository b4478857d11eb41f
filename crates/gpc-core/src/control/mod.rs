//! Generalized predictive control from an identified ARX model (`docs/design.md` §6–§7).

mod design;
mod prediction;
mod settings;

pub use design::GpcGains;
pub use prediction::{BeyondControlHorizon, Horizons, PredictionMatrices};
pub use settings::{
    FutureDisturbance, GpcSettings, OutputConstraint, TABLE2_ORDER, TABLE2_Q1, TABLE2_R1, Variant,
    WarmUp, Weight,
};
mod controller;
pub use controller::{GpcController, StepStatus};
mod bilinear;
pub use bilinear::{BilinearGpc, BilinearMethod, BilinearSettings, BilinearStatus};
mod coefficient;
pub use coefficient::{CoefficientGpc, CoefficientSettings, CoefficientStatus};
mod constrained;
mod dual_qp;
pub use constrained::{
    ConstrainedGpc, ConstrainedStatus, ConstraintHandling, ConstraintSettings, Passivity,
    PassivityMode, QpSettings, QpSolver, SoftConstraints,
};
pub use dual_qp::{DualActiveSet, DualQpError};
mod export;
pub use export::{GAINS_FORMAT, GAINS_FORMAT_VERSION, GainExport};
mod adaptive;
pub use adaptive::{
    AdaptiveEvent, AdaptiveGpc, AdaptiveSettings, closed_loop_radius, predicted_closed_loop_cost,
};
