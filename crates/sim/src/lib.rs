//! ridectl's simulation layer: the report's closed-loop experiments end to end.
//!
//! An [`Experiment`](config::Experiment) (TOML) names a vehicle, roads, speeds and
//! controllers. [`Setup`](setup::Setup) prepares what the runs share: the identification
//! experiment of `docs/design.md` §12 and the GPC designs. [`run::run`] simulates one road ×
//! speed × controller at the control rate and returns its [`Trace`](trace::Trace); the metrics
//! module scores it (report eqs 27–32 and the ride metrics of `docs/design.md` §13); [`sweep`]
//! runs the grid in parallel, deterministically, and writes the summary tables, the MCAP
//! log and the SVG plots.
//!
//! Dependencies point one way: sim uses gpc-core, vehicle-dyn and mr-damper, which know
//! nothing of each other; the MR damper is adapted to vehicle-dyn's force element here
//! ([`mr_element`]).

pub mod baselines;
pub mod bound;
pub mod bound_semi_active;
pub mod calibrate;
pub mod config;
pub mod damper;
pub mod error;
pub mod identification;
pub mod law;
pub mod laws;
pub mod matching;
pub mod mcap_log;
pub mod merge;
pub mod metrics;
pub mod mr_element;
pub mod open_loop;
pub mod output;
pub mod param_overrides;
pub mod plots;
pub mod presets;
pub mod report;
pub mod reproduce;
pub mod roads;
pub mod run;
pub mod sensing;
pub mod setup;
pub mod summary;
pub mod sweep;
pub mod trace;
pub mod units;
pub mod vehicle;

pub use config::{ControllerKind, Experiment};
pub use error::{ConfigError, SimError};
pub use setup::Setup;
