//! Command-line arguments (clap derive).

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// ridectl: predictive suspension control toolkit.
///
/// Runs the ARL report's GPC suspension experiments end to end: identification, GPC
/// design, quarter-car / 7-DOF closed-loop simulation over roads, metrics, speed sweeps,
/// MCAP logs and plots.
#[derive(Debug, Parser)]
#[command(
    name = "ridectl",
    version,
    about,
    propagate_version = true,
    after_help = "Examples:\n  ridectl sweep                          # the report's Sine sweep (embedded default) into ridectl-out/\n  ridectl sweep --config exp.toml --out results --speeds 20,50,80\n  ridectl run --speed 50 --road perryman3\n  ridectl roads show roads/perryman3_surrogate.csv\n  ridectl identify --data id.csv --outputs y1,y2 --inputs u1 --out model.json\n\nExit codes: 0 success, 2 bad usage or input, 1 failure while running."
)]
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
    /// Run a speed sweep: roads × speeds × controllers with the open loop beside each.
    ///
    /// Without --config it runs the embedded default experiment (the report's set-up:
    /// modified HMMWV, 7-DOF, Sine road, open loop and the three GPC variants, 5 … 80 km/h).
    /// Writes summary.csv, summary.json, log.mcap (Foxglove), plots/*.svg, identification/
    /// and points/ into --out. Example: ridectl sweep --speeds 20,50,80 --out results
    Sweep(SweepArgs),
    /// Run one road at one speed with every controller, logging full time histories.
    ///
    /// Example: ridectl run --speed 50 --road perryman3 --out run50
    Run(RunArgs),
    /// Merge the output directories of a sharded sweep (--shard K/N) into one.
    ///
    /// Example: ridectl merge shard1 shard2 --out merged
    Merge(MergeArgs),
    /// List, inspect or generate road profiles.
    Roads(RoadsArgs),
    /// MR damper tools.
    Damper(DamperArgs),
    /// List the vehicle, damper and road presets and the controllers.
    Presets,
    /// Reproduce the report: figures 6–12, 14, 15, the claims table and the semi-active
    /// MR-damper study, as Markdown with SVG figures in --out.
    ///
    /// Example: ridectl reproduce --out report   (then open report/README.md)
    Reproduce(ReproduceArgs),
    /// The clairvoyant active-suspension bound beside the passive vehicle: full-state
    /// linear MPC with the road known 1 s ahead, |travel| ≤ 0.09 m (issue 18 item 7).
    ///
    /// Prints absorbed power 1 m ahead of and behind the CG, peak travel, stop contact
    /// and peak force per road and speed; writes bound.csv and bound.json into --out.
    /// Example: ridectl bound --roads sine,perryman3 --speeds 20,50,80
    Bound(BoundArgs),
    /// Fit the full car's pitch inertia so that the open-loop Sine objective peaks where
    /// the report's figure 7 has it (50 km/h), by bisection on passive sweeps.
    ///
    /// Prints the fitted inertia, its scale on the experiment's, the peak speed and the
    /// pitch dynamic index. The `hmmwv-modified-report` preset holds its result for the
    /// default experiment. Example: ridectl calibrate --target-kmh 50
    Calibrate(CalibrateArgs),
}

/// Options of `ridectl calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Experiment file (TOML) [default: the embedded report set-up]; its vehicle is
    /// calibrated (a full car).
    #[arg(long, short, value_name = "FILE.toml")]
    pub config: Option<std::path::PathBuf>,
    /// Speed at which the open-loop Sine objective J_y should peak, km/h.
    #[arg(long, default_value_t = 50.0)]
    pub target_kmh: f64,
}

/// Options of `ridectl bound`.
#[derive(Debug, Args)]
pub struct BoundArgs {
    /// Experiment file (TOML) [default: the embedded report set-up]; its vehicle, run
    /// length, roads and speeds are used (its controllers are not).
    #[arg(long, short, value_name = "FILE.toml")]
    pub config: Option<std::path::PathBuf>,
    /// Roads, comma-separated (overrides sweep.roads).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub roads: Option<Vec<String>>,
    /// Speeds in km/h, comma-separated (overrides sweep.speeds_kmh).
    #[arg(long, value_delimiter = ',', value_name = "KMH")]
    pub speeds: Option<Vec<f64>>,
    /// Output directory (created; files are replaced atomically).
    #[arg(long, short, value_name = "DIR", default_value = "ridectl-bound")]
    pub out: std::path::PathBuf,
    /// Prediction and preview horizon, control periods [default: 100].
    #[arg(long, value_name = "STEPS")]
    pub horizon: Option<usize>,
    /// Move blocks over the horizon [default: 12].
    #[arg(long, value_name = "N")]
    pub blocks: Option<usize>,
    /// Travel limit at every corner, m [default: 0.09].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub travel_limit_m: Option<f64>,
    /// Force weight, per N² [default: 1e-10].
    #[arg(long, value_name = "W", allow_negative_numbers = true)]
    pub force_weight: Option<f64>,
    /// The clairvoyant semi-active bound instead of the active one: the MR damper's
    /// coil current chosen with the road known, by sequential convex programming
    /// (`docs/sim.md`, "The clairvoyant semi-active bound").
    #[arg(long)]
    pub semi_active: bool,
    /// SCP passes per control period of the semi-active bound [default: 3].
    #[arg(long, value_name = "N", requires = "semi_active")]
    pub scp_iterations: Option<usize>,
    /// Fraction of the re-predicted stroke velocities taken into the next SCP pass, in
    /// (0, 1] [default: 0.5].
    #[arg(
        long,
        value_name = "BETA",
        requires = "semi_active",
        allow_negative_numbers = true
    )]
    pub scp_relaxation: Option<f64>,
    /// Predict with the vehicle without dampers (the damper force alone boxed at the
    /// previous pass's stroke velocity) instead of the stock damping as the nominal part.
    #[arg(long, requires = "semi_active")]
    pub undamped_model: bool,
    /// Worker threads (0 = one per core). Results do not depend on it.
    #[arg(long, short = 'j', default_value_t = 0, value_parser = threads)]
    pub threads: usize,
}

/// Options of `ridectl reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, short, value_name = "DIR", default_value = "report")]
    pub out: std::path::PathBuf,
    /// The reduced grid CI runs (20, 40, 50, 55, 80 km/h) instead of 5 … 80 km/h.
    #[arg(long)]
    pub quick: bool,
    /// Worker threads (0 = one per core).
    #[arg(long, short = 'j', default_value_t = 0, value_parser = threads)]
    pub threads: usize,
}

/// Options of `ridectl sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Experiment file (TOML) [default: the embedded report set-up].
    #[arg(long, short, value_name = "FILE.toml")]
    pub config: Option<std::path::PathBuf>,
    /// Output directory (created; files are replaced atomically).
    #[arg(long, short, value_name = "DIR", default_value = "ridectl-out")]
    pub out: std::path::PathBuf,
    /// Speeds in km/h, comma-separated (overrides sweep.speeds_kmh).
    #[arg(long, value_delimiter = ',', value_name = "KMH")]
    pub speeds: Option<Vec<f64>>,
    /// Roads, comma-separated (overrides sweep.roads).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub roads: Option<Vec<String>>,
    /// Controllers, comma-separated (overrides sweep.controllers; passive always runs).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub controllers: Option<Vec<String>>,
    /// Speeds (km/h) whose time histories go into log.mcap and the time-history plots.
    #[arg(long, value_delimiter = ',', value_name = "KMH")]
    pub log_speeds: Option<Vec<f64>>,
    /// Worker threads (0 = one per core). Results do not depend on it.
    #[arg(long, short = 'j', default_value_t = 0, value_parser = threads)]
    pub threads: usize,
    /// Run only shard K of N of the grid (for cluster array jobs); merge with `ridectl merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Skip the grid points already finished in --out (points/*.json).
    #[arg(long)]
    pub resume: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Print the experiment (with overrides applied) as TOML and exit.
    #[arg(long)]
    pub print_config: bool,
    /// Make the GPC variants adaptive (online identification and redesign; `[adaptive]`).
    #[arg(long)]
    pub adaptive: bool,
    /// What explicit GPC assumes for the road it does not measure ahead (overrides
    /// `gpc.future_disturbance`): `hold` the last measured height, or `zero`.
    #[arg(long, value_enum, value_name = "MODE")]
    pub future_disturbance: Option<FutureDisturbanceArg>,
    /// The report's response-matched protocol (§6.2; sets `response_match.to`): every other
    /// linear GPC controller gets, per road and speed, the R1 that matches this
    /// controller's J_y within `response_match.tolerance` (2 %); the chosen R1 is in
    /// summary.csv (`r1_matched`) and plotted. Example: `--match-response-to gpc-explicit`.
    #[arg(long, value_name = "CONTROLLER")]
    pub match_response_to: Option<String>,
}

/// `--future-disturbance` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FutureDisturbanceArg {
    /// The last measured road height held over the horizon (the default).
    Hold,
    /// Zero road height ahead (the earlier convention).
    Zero,
}

/// Options of `ridectl run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Experiment file (TOML) [default: the embedded report set-up].
    #[arg(long, short, value_name = "FILE.toml")]
    pub config: Option<std::path::PathBuf>,
    /// Vehicle speed, km/h.
    #[arg(long, default_value_t = 50.0)]
    pub speed: f64,
    /// Road [default: the experiment's first road].
    #[arg(long)]
    pub road: Option<String>,
    /// Controllers, comma-separated [default: the experiment's].
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub controllers: Option<Vec<String>>,
    /// Output directory.
    #[arg(long, short, value_name = "DIR", default_value = "ridectl-run")]
    pub out: std::path::PathBuf,
    /// Make the GPC variants adaptive (online identification and redesign; `[adaptive]`).
    #[arg(long)]
    pub adaptive: bool,
    /// What explicit GPC assumes for the road it does not measure ahead (overrides
    /// `gpc.future_disturbance`): `hold` the last measured height, or `zero`.
    #[arg(long, value_enum, value_name = "MODE")]
    pub future_disturbance: Option<FutureDisturbanceArg>,
}

/// Options of `ridectl merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output directories of the shards.
    #[arg(required = true)]
    pub dirs: Vec<std::path::PathBuf>,
    /// Output directory of the merged sweep.
    #[arg(long, short, value_name = "DIR", default_value = "ridectl-out")]
    pub out: std::path::PathBuf,
}

/// Options of `ridectl roads`.
#[derive(Debug, Args)]
pub struct RoadsArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: RoadsCommand,
}

/// `ridectl roads` subcommands.
#[derive(Debug, Subcommand)]
pub enum RoadsCommand {
    /// List the built-in roads.
    List,
    /// Load a road file or built-in road; print its length, RMS height per track and
    /// estimated ISO 8608 class. Example: ridectl roads show perryman3
    Show {
        /// A built-in road name or a CSV file.
        road: String,
    },
    /// Write a road CSV: an ISO 8608 class road or a built-in road sampled every 0.05 m.
    /// Example: ridectl roads generate --iso8608 D --length-m 500 --seed 4 --out d.csv
    Generate {
        /// ISO 8608 class A … H.
        #[arg(long, value_name = "CLASS")]
        iso8608: Option<String>,
        /// A built-in road to sample (sine, curb, perryman3, flat).
        #[arg(long, value_name = "NAME")]
        preset: Option<String>,
        /// Length, m.
        #[arg(long, default_value_t = 250.0)]
        length_m: f64,
        /// Seed of the random phases.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output CSV file.
        #[arg(long, short, value_name = "FILE.csv", default_value = "road.csv")]
        out: std::path::PathBuf,
    },
}

/// Options of `ridectl damper characterize`.
#[derive(Debug, Args)]
pub struct DamperArgs {
    /// What to do (only `characterize`).
    #[command(subcommand)]
    pub command: DamperCommand,
    /// Coil currents, A.
    #[arg(long, value_delimiter = ',', default_values_t = [-1.0, 0.0, 0.5, 1.0, 1.5], global = true)]
    pub currents: Vec<f64>,
    /// Stroke amplitude, m.
    #[arg(long, default_value_t = 0.02, global = true)]
    pub amplitude_m: f64,
    /// Frequency, Hz.
    #[arg(long, default_value_t = 2.0, global = true)]
    pub frequency_hz: f64,
    /// Output directory.
    #[arg(
        long,
        short,
        value_name = "DIR",
        default_value = "ridectl-damper",
        global = true
    )]
    pub out: std::path::PathBuf,
}

/// `ridectl damper` subcommands.
#[derive(Debug, Subcommand)]
pub enum DamperCommand {
    /// Sinusoidal stroke tests of the HMMWV bidirectional MR damper at several currents:
    /// force–velocity loops, energy per cycle (CSV and SVG).
    Characterize,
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

/// `-j N`: a thread count, clamped with a warning to [`sim::sweep::max_threads`] (more
/// threads than that only add memory and contention; results do not depend on it).
fn threads(text: &str) -> Result<usize, String> {
    let n: usize = text
        .parse()
        .map_err(|_| format!("`{text}` is not a whole number of threads"))?;
    let max = sim::sweep::max_threads();
    if n > max {
        eprintln!("warning: -j {n} is more than {max} (4 per core); using {max}");
        return Ok(max);
    }
    Ok(n)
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
