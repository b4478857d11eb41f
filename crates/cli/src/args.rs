//! Command-line arguments (clap derive).

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// ridectl: predictive suspension control toolkit.
///
/// Identifies ARX (observer Markov parameter) models of a suspension from measured data;
/// GPC design, quarter-car / 7-DOF simulation and scoring are planned.
#[derive(Debug, Parser)]
#[command(name = "ridectl", version, about, propagate_version = true)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Identify an ARX model from CSV data, print its fit report and optionally save it.
    ///
    /// Without --data it runs on the embedded sample data set (data/quarter_car_id.csv: a
    /// linear quarter car driven by a random actuator force over a random road), with
    /// outputs body_accel_mps2,susp_travel_m, inputs force_N and disturbances road_m.
    Identify(IdentifyArgs),
}

/// Options of `ridectl identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// CSV file with a header row naming the columns, one row per sample at a fixed
    /// sample period [default: the embedded sample data set].
    #[arg(long, value_name = "FILE.csv", requires_all = ["outputs", "inputs"])]
    pub data: Option<PathBuf>,

    /// ARX order p: the number of past samples the model uses.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub order: u32,

    /// Measured output columns y, comma-separated (required with --data).
    #[arg(long, value_name = "COLS", value_delimiter = ',')]
    pub outputs: Option<Vec<String>>,

    /// Control input columns u (e.g. actuator forces), comma-separated (required with --data).
    #[arg(long, value_name = "COLS", value_delimiter = ',')]
    pub inputs: Option<Vec<String>>,

    /// Measured disturbance columns d (e.g. road elevation), comma-separated; none by
    /// default with --data (an implicit-disturbance model).
    #[arg(long, value_name = "COLS", value_delimiter = ',')]
    pub disturbances: Option<Vec<String>>,

    /// Write the identified model to this JSON file (written atomically; nothing is
    /// written on error).
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,

    /// Do not estimate β₀, the direct feed-through of u(t) to y(t).
    #[arg(long)]
    pub no_direct_feedthrough: bool,

    /// Do not estimate γ₀, the direct feed-through of d(t) to y(t).
    #[arg(long)]
    pub no_direct_disturbance: bool,

    /// Ridge weight λ ≥ 0, dimensionless: λ·N·‖θ‖² is added on the internally scaled
    /// problem, N being the number of regression windows.
    #[arg(long, default_value_t = 0.0, value_parser = parse_ridge, allow_negative_numbers = true)]
    pub ridge: f64,

    /// Fit an intercept (remove the means of all channels); the intercept is kept as
    /// the model's offset.
    #[arg(long)]
    pub remove_mean: bool,

    /// Least-squares method.
    #[arg(long, value_enum, default_value_t = Method::Auto)]
    pub method: Method,

    /// Column whose value changes mark the start of a new experiment; no regression
    /// window spans two experiments.
    #[arg(long, value_name = "NAME")]
    pub segment_column: Option<String>,

    /// Print the fit report as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The least-squares method (`gpc_core::LstsqMethod`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Gram fast path when its condition estimate allows, else column-pivoted QR.
    Auto,
    /// Always column-pivoted QR.
    Qr,
}

impl From<Method> for gpc_core::LstsqMethod {
    fn from(m: Method) -> Self {
        match m {
            Method::Auto => Self::Auto,
            Method::Qr => Self::Qr,
        }
    }
}

fn parse_ridge(text: &str) -> Result<f64, String> {
    let value: f64 = text
        .parse()
        .map_err(|_| format!("\"{text}\" is not a number"))?;
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(format!(
            "the ridge weight must be finite and ≥ 0, got {text}"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn clap_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn ridge_rejects_negative_and_non_finite() {
        assert_eq!(parse_ridge("1e-6"), Ok(1e-6));
        assert!(parse_ridge("-1").is_err());
        assert!(parse_ridge("nan").is_err());
        assert!(parse_ridge("inf").is_err());
        assert!(parse_ridge("x").is_err());
    }
}
