//! The fit report, as text for people and as JSON for programs.

use crate::error::CliError;
use gpc_core::{ArxSpec, FitReport};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// What was identified from what, and how well it fits.
#[derive(Debug)]
pub struct Summary<'a> {
    /// The data source as named in messages.
    pub source: &'a str,
    /// Data rows read.
    pub rows: usize,
    /// Experiments (segments) the rows were split into.
    pub experiments: usize,
    /// The identification spec.
    pub spec: &'a ArxSpec,
    /// Output column names, in model order.
    pub outputs: &'a [String],
    /// Input (control) column names, in model order.
    pub inputs: &'a [String],
    /// Disturbance column names, in model order.
    pub disturbances: &'a [String],
    /// gpc-core's fit report.
    pub fit: &'a FitReport,
    /// Where the model was written, if it was.
    pub written_to: Option<&'a Path>,
}

/// The JSON form of the report: the summary's fields plus the order and options.
#[derive(Serialize)]
struct JsonReport<'a> {
    source: &'a str,
    rows: usize,
    experiments: usize,
    order: usize,
    outputs: &'a [String],
    inputs: &'a [String],
    disturbances: &'a [String],
    direct_feedthrough: bool,
    direct_disturbance: bool,
    remove_mean: bool,
    model_file: Option<String>,
    fit_report: &'a FitReport,
}

/// The report as pretty JSON (with a final newline).
///
/// # Errors
/// [`CliError::Internal`] if serialisation fails.
pub fn json(s: &Summary<'_>) -> Result<String, CliError> {
    let report = JsonReport {
        source: s.source,
        rows: s.rows,
        experiments: s.experiments,
        order: s.spec.order,
        outputs: s.outputs,
        inputs: s.inputs,
        disturbances: s.disturbances,
        direct_feedthrough: s.spec.direct_control,
        direct_disturbance: s.spec.direct_disturbance,
        remove_mean: s.spec.remove_mean,
        model_file: s.written_to.map(|p| p.display().to_string()),
        fit_report: s.fit,
    };
    let mut text = serde_json::to_string_pretty(&report)
        .map_err(|e| CliError::Internal(format!("cannot serialise the report: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// The kebab-case name of a solver, as in the JSON files.
fn solver_name(fit: &FitReport) -> String {
    serde_json::to_value(fit.solver)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_else(|| format!("{:?}", fit.solver))
}

/// A short explanation of a solver name.
fn solver_note(name: &str) -> &'static str {
    match name {
        "gram-cholesky" => " (Gram fast path with iterative refinement)",
        "col-piv-qr" => " (column-pivoted QR)",
        "complete-orthogonal" => " (column-pivoted QR + complete orthogonal decomposition)",
        "streaming-cholesky" => " (accumulated Gram matrix, Cholesky)",
        "streaming-eigen" => " (accumulated Gram matrix, truncated eigendecomposition)",
        _ => "",
    }
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_owned()
    } else {
        names.join(", ")
    }
}

fn yes_no(on: bool) -> &'static str {
    if on { "yes" } else { "no" }
}

/// The report as text.
#[must_use]
pub fn human(s: &Summary<'_>) -> String {
    let fit = s.fit;
    let spec = s.spec;
    let mut t = String::new();
    // Writing to a String cannot fail, so the results of writeln! are ignored.
    let _ = writeln!(t, "ridectl identify: ARX model of order {}", spec.order);
    let _ = writeln!(
        t,
        "  data          {}: {} rows, {} experiment{}",
        s.source,
        s.rows,
        s.experiments,
        if s.experiments == 1 { "" } else { "s" }
    );
    let _ = writeln!(t, "  outputs       {}", list(s.outputs));
    let _ = writeln!(t, "  inputs        {}", list(s.inputs));
    let _ = writeln!(t, "  disturbances  {}", list(s.disturbances));
    let _ = writeln!(
        t,
        "  options       direct feed-through of inputs {}, of disturbances {}; mean removal {}; ridge {}",
        yes_no(spec.direct_control),
        if s.disturbances.is_empty() {
            "n/a"
        } else {
            yes_no(spec.direct_disturbance)
        },
        yes_no(spec.remove_mean),
        fit.ridge
    );
    let rank = if fit.rank_deficient() {
        format!(
            "rank {} of {}: minimum-norm solution",
            fit.rank, fit.n_regressors
        )
    } else {
        format!("rank {} of {} (full rank)", fit.rank, fit.n_regressors)
    };
    let _ = writeln!(
        t,
        "  least squares {} windows, {} regressors per output, {rank}",
        fit.windows, fit.n_regressors
    );
    let _ = writeln!(
        t,
        "  condition     {:.3e} (estimate, internally scaled regressors)",
        fit.condition_estimate
    );
    let name = solver_name(fit);
    let _ = writeln!(t, "  solver        {name}{}", solver_note(&name));
    let _ = writeln!(t);
    let width = s
        .outputs
        .iter()
        .map(String::len)
        .max()
        .unwrap_or(0)
        .max("output".len());
    let _ = writeln!(
        t,
        "  {:<width$}  {:>12}  {:>7}",
        "output", "residual RMS", "fit"
    );
    for (a, name) in s.outputs.iter().enumerate() {
        let rms = fit.residual_rms.get(a).copied().unwrap_or(f64::NAN);
        let f = fit.fit.get(a).copied().unwrap_or(f64::NAN);
        let _ = writeln!(t, "  {name:<width$}  {rms:>12.4e}  {:>5.2} %", 100.0 * f);
    }
    let _ = writeln!(t);
    let _ = match s.written_to {
        Some(path) => writeln!(t, "model written to {}", path.display()),
        None => writeln!(t, "model not saved (give --out FILE.json to save it)"),
    };
    t
}
